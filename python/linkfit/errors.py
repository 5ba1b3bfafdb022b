"""linkfit's exceptions.

Each carries the message that the ``linkfit`` command line prints after ``error:`` (the file,
and where it applies the frame, marker, segment or joint, and what to do).
"""


class LinkfitError(Exception):
    """Base of linkfit's exceptions."""


class ReadError(LinkfitError):
    """A trial, static trial, label map or force file could not be read (or is not one)."""


class TrialNotFoundError(ReadError, FileNotFoundError):
    """The file does not exist."""


class ModelError(LinkfitError):
    """The model could not be loaded, or does not match the trial's labels."""


class FitError(LinkfitError):
    """Conditioning, calibration, Steps 1-3, dynamics or the skin analysis failed."""


class OutputError(LinkfitError):
    """The output folder is unsafe (an input, holding one, or not empty) or could not be written."""


__all__ = [
    "LinkfitError",
    "ReadError",
    "TrialNotFoundError",
    "ModelError",
    "FitError",
    "OutputError",
]
