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


def require_int(name: str, value, lo: int | None = None, hi: int | None = None) -> int:
    """``value`` as an int, or a ParameterError: not an integer (bools and 2.5 are not) or
    outside ``[lo, hi]``."""
    import numbers
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        if isinstance(value, float) and value.is_integer() and abs(value) < 2 ** 53:
            value = int(value)
        else:
            raise ParameterError(f"{name} must be an integer, got {value!r}")
    value = int(value)
    if (lo is not None and value < lo) or (hi is not None and value > hi):
        raise ParameterError(f"{name} must lie in [{lo if lo is not None else '-inf'}, "
                             f"{hi if hi is not None else 'inf'}], got {value}")
    return value


def require_number(name: str, value, lo: float | None = None, hi: float | None = None,
                   lo_open: bool = False) -> float:
    """``value`` as a finite float, or a ParameterError: not a number, NaN, +-inf, or
    outside ``[lo, hi]`` (``(lo, hi]`` with ``lo_open``)."""
    import math
    import numbers
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ParameterError(f"{name} must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ParameterError(f"{name} must be a finite number, got {value}")
    below = lo is not None and (value <= lo if lo_open else value < lo)
    if below or (hi is not None and value > hi):
        left = "(" if lo_open else "["
        lo_s = "-inf" if lo is None else f"{lo:g}"
        hi_s = "inf" if hi is None else f"{hi:g}"
        raise ParameterError(f"{name} must lie in {left}{lo_s}, {hi_s}], got {value:g}")
    return value


class ScreenshotError(ResarmError, RuntimeError):
    """Headless Chromium gave no readable screenshot of an animation in any of its tries."""
