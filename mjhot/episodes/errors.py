"""`DatasetError`: what loading a dataset, an episode or a distractor record raises on bad input."""


class DatasetError(ValueError):
    """A dataset or episode record is malformed; the message names the field and what is expected."""
