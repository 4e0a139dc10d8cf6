"""Long-HOT episodes: levels, sampling, datasets."""
