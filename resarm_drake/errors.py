"""Typed exceptions: bad *input* raises one of these with a message a user can act on.

Solver outcomes are not exceptions: steering returns a result with a status.
"""


class ResarmError(Exception):
    """Base class of every error this package raises on purpose."""


class ParameterError(ResarmError, ValueError):
    """A parameter or setting is out of its valid range."""


class UnknownArmError(ResarmError, KeyError):
    """The arm name is not one of the known arms."""

    def __str__(self):  # KeyError quotes its argument; keep the message readable
        return str(self.args[0]) if self.args else ""


class UnknownSteeringError(ResarmError, KeyError):
    """The steering function name does not apply to this arm."""

    def __str__(self):
        return str(self.args[0]) if self.args else ""


class InvalidStateError(ResarmError, ValueError):
    """A state has the wrong size, is not finite, or lies outside the arm's bounds."""
