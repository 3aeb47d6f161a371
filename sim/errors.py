"""Errors raised by the simulation."""


class ConfigError(ValueError):
    """A scene's physics description is invalid; the message names the key."""


class SimError(RuntimeError):
    """The simulation failed (NaN/Inf, an escaped particle, an unstable time step).

    The message names the step and the quantity; the app resets the scene on it.
    """
