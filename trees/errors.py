"""Typed errors of the decision layer."""


class TreeSetupError(RuntimeError):
    """``setup()`` did not get a port a behaviour needs (named in the message)."""
