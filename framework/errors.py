"""Errors the command line turns into one-line messages."""


class ConfigError(ValueError):
    """A setting is wrong; the message names the setting, its value and what is allowed."""


class SimulationUnstable(RuntimeError):
    """The run blew up (non-finite values or a CFL number above one)."""


class ConfigWarning(UserWarning):
    """A setting will not be used, or sits in a range where results degrade."""
