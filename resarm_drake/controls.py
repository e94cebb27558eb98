"""The controls type: piecewise-constant motor torques, one row per segment.

Every answer of this package (a steering call, a planned or polished path, a
collocation snapped to bang-bang) is a sequence of segments: a torque vector
[Nm] held for a duration [s], from the answer's start state.  ``Controls``
holds them as two arrays, ``torques`` (m, nu) and ``durations`` (m,), and reads
as the list of ``(torque, duration)`` pairs that the integrators take, so it
goes wherever segments go.  Its one JSON form is::

    [{"torque": [tau_1, ..., tau_nu], "duration": s}, ...]

``Controls.from_json`` checks a JSON list read from a file or a user;
``Controls.of`` takes either form.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .errors import ParameterError

#: Longest duration of one segment accepted from a file [s] (every motion of these arms
#: takes under 2 s).
MAX_SEGMENT_DURATION = 100.0


class Controls(Sequence):
    """Segments ``(torque (nu,), duration)``: ``torques`` (m, nu) [Nm], ``durations`` (m,) [s]."""

    __slots__ = ("durations", "torques")

    def __init__(self, torques, durations):
        d = np.asarray(durations, dtype=float).reshape(-1)
        t = np.asarray(torques, dtype=float)
        if t.ndim == 1 and t.size == d.size:
            t = t.reshape(-1, 1)  # one torque per segment: a one-dof arm
        if d.size == 0 and t.size == 0:
            t = t.reshape(0, t.shape[-1] if t.ndim == 2 else 0)
        if t.ndim != 2 or t.shape[0] != d.size:
            raise ParameterError(f"controls: torques of shape {t.shape} for {d.size} durations "
                                 "(one row per segment)")
        self.torques = t
        self.durations = d

    # --------------------------------------------------------------- building
    @classmethod
    def from_segments(cls, segments) -> Controls:
        """From ``[(torque, duration), ...]`` (a Controls is returned as it is)."""
        if isinstance(segments, Controls):
            return segments
        segments = list(segments)
        if not segments:
            return cls(np.zeros((0, 0)), np.zeros(0))
        return cls(np.array([np.atleast_1d(np.asarray(t, dtype=float)) for t, _ in segments]),
                   [float(d) for _, d in segments])

    @classmethod
    def from_json(cls, data, nu: int) -> Controls:
        """The controls of a JSON ``segments`` list, checked.

        Raises ParameterError for a list that is empty, holds a torque of another
        size than ``nu`` or not finite, or a duration that is negative, not finite
        or beyond ``MAX_SEGMENT_DURATION``.
        """
        if not isinstance(data, list) or not data:
            raise ParameterError("segments: a non-empty list of {torque, duration}")
        torques, durations = [], []
        for i, s in enumerate(data):
            try:
                t = np.asarray(s["torque"], dtype=float).reshape(-1)
                d = float(s["duration"])
            except (KeyError, TypeError, ValueError, IndexError):
                raise ParameterError(f"segment {i}: needs a torque list and a duration") from None
            if t.size != nu or not np.all(np.isfinite(t)):
                raise ParameterError(f"segment {i}: needs {nu} finite torques, got {t.tolist()}")
            if not (math.isfinite(d) and 0.0 <= d <= MAX_SEGMENT_DURATION):
                raise ParameterError(f"segment {i}: duration must lie in [0, "
                                     f"{MAX_SEGMENT_DURATION:g}] s, got {d}")
            torques.append(t)
            durations.append(d)
        return cls(np.array(torques), durations)

    @classmethod
    def of(cls, segments, nu: int) -> Controls:
        """Controls from either form: JSON dicts (checked) or ``(torque, duration)`` pairs."""
        if isinstance(segments, Controls):
            return segments
        segments = list(segments)
        if segments and isinstance(segments[0], dict):
            return cls.from_json(segments, nu)
        return cls.from_segments(segments)

    # --------------------------------------------------------------- reading
    def __len__(self) -> int:
        return self.durations.size

    def __getitem__(self, i):
        if isinstance(i, slice):
            return Controls(self.torques[i], self.durations[i])
        return self.torques[i], float(self.durations[i])

    def __eq__(self, other):
        if not isinstance(other, Controls):
            return NotImplemented
        return (self.torques.shape == other.torques.shape
                and np.array_equal(self.torques, other.torques)
                and np.array_equal(self.durations, other.durations))

    __hash__ = None

    def __repr__(self):
        return f"Controls({len(self)} segments, {self.duration:.6f} s)"

    @property
    def duration(self) -> float:
        """Total duration [s]."""
        return float(self.durations.sum())

    @property
    def nu(self) -> int:
        """Torques per segment (the arm's degrees of freedom)."""
        return self.torques.shape[1]

    def switch_times(self) -> np.ndarray:
        """Times [s] of the segment boundaries after the start (the last is the end)."""
        return np.cumsum(self.durations)

    def to_json(self) -> list:
        """The JSON form: ``[{"torque": [...], "duration": s}, ...]``."""
        return [{"torque": [float(v) for v in t], "duration": float(d)}
                for t, d in zip(self.torques, self.durations)]

    @classmethod
    def json_of(cls, segments) -> list:
        """The JSON form of segments in memory form (or of a Controls)."""
        return cls.from_segments(segments).to_json()


class WithControls:
    """Mixin of a result that has ``controls``: its ``torques`` and ``durations`` arrays."""

    @property
    def torques(self) -> np.ndarray:
        """Segment torques (m, n) [Nm]."""
        return self.controls.torques

    @property
    def durations(self) -> np.ndarray:
        """Segment durations (m,) [s]."""
        return self.controls.durations


__all__ = ["MAX_SEGMENT_DURATION", "Controls", "WithControls"]
