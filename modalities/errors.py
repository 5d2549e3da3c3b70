"""The errors a user's input can cause in the modalities (the plain ones, on their own so
that the command line's one error path can name them without loading NumPy or OpenCV; each
is also importable from the module that raises it)."""

from __future__ import annotations


class AudioError(ValueError):
    """Audio that cannot be used: unreadable file, wrong format."""


class RecogniserError(RuntimeError):
    """A recogniser cannot start: its package or model missing, or a word it cannot pronounce."""


class CalibrationError(ValueError):
    """The images do not give four corners (a marker missing, a corner without depth...)."""


class CameraError(RuntimeError):
    """A camera source is missing, unreadable or not what was expected."""


class WorkplaneError(ValueError):
    """Corners that do not make a usable workplane (behind the camera, not planar, not
    rectangular, mirrored)."""
