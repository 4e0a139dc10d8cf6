"""Rendering: one-pass RGB-D cameras, top-down maps, episode videos."""
