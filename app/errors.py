"""The errors that mean "the user's input is wrong", at the bottom of ``app/``: every layer
raises them (it imports no other module of ``app``), and the command line's one error path
(``app.cli.main``) reports each in one line naming the file, key, option or device and what
was expected, with exit status 2; never a traceback.
"""

from __future__ import annotations

from modalities.errors import AudioError, CalibrationError, CameraError, RecogniserError, WorkplaneError
from modalities.models import ModelError
from modalities.schema import ConfigError


class InputError(ValueError):
    """An option or a file given on the command line is missing or not what was expected."""


USER_ERRORS = (
    ConfigError, CalibrationError, WorkplaneError, InputError, ModelError, CameraError, AudioError, RecogniserError,
)  # fmt: skip
