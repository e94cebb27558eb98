"""Trajectories out: Drake ``PiecewisePolynomial`` s and CSV, from the re-simulation.

A result's controls are its ``segments``: piecewise-constant motor torques,
``[(torque vector, duration), ...]`` from its start state (JSON:
``[{"torque": [...], "duration": s}, ...]``, see :func:`segments_from_json`).
The states are never taken from the planner or the steering: they come from
the independent re-simulation on the MultibodyPlant
(:func:`resarm_drake.arms.simulate.resimulate`, DOP853, steps of at most
1 ms, every friction event located).

* :func:`trajectories` -> (states, torques): states as a first-order hold
  through the re-simulation's samples, torques as a zero-order hold on the
  segment boundaries (``PiecewisePolynomial.ZeroOrderHold``).
* :func:`sample` -> t, states, torques on a uniform grid (default 1 ms) plus
  the final instant; :func:`write_csv` writes them (``resarm optimal|plan
  --csv FILE``) with a header naming every column.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass

import numpy as np

from .errors import ParameterError
from .files import atomic_write_text

#: Longest duration of one segment accepted from a file [s] (every motion of these arms
#: takes under 2 s).
MAX_SEGMENT_DURATION = 100.0


def segments_from_json(data, ndof: int) -> list:
    """``[(torque (ndof,), duration)]`` of a JSON ``segments`` list, checked.

    Raises ParameterError for a list that is empty, holds a torque of another
    size or not finite, or a duration that is negative, not finite or beyond
    :data:`MAX_SEGMENT_DURATION`.
    """
    if not isinstance(data, list) or not data:
        raise ParameterError("segments: a non-empty list of {torque, duration}")
    out = []
    for i, s in enumerate(data):
        try:
            t = np.asarray(s["torque"], dtype=float).reshape(-1)
            d = float(s["duration"])
        except (KeyError, TypeError, ValueError):
            raise ParameterError(f"segment {i}: needs a torque list and a duration") from None
        if t.size != ndof or not np.all(np.isfinite(t)):
            raise ParameterError(f"segment {i}: needs {ndof} finite torques, got {t.tolist()}")
        if not (math.isfinite(d) and 0.0 <= d <= MAX_SEGMENT_DURATION):
            raise ParameterError(f"segment {i}: duration must lie in [0, "
                                 f"{MAX_SEGMENT_DURATION:g}] s, got {d}")
        out.append((t, d))
    return out


def segments_to_json(segments) -> list:
    return [{"torque": [float(v) for v in np.atleast_1d(t)], "duration": float(d)}
            for t, d in segments]


def as_segments(segments, ndof: int) -> list:
    """Segments in memory form from either form (JSON dicts or (torque, duration) pairs)."""
    segments = list(segments)
    if segments and isinstance(segments[0], dict):
        return segments_from_json(segments, ndof)
    return [(np.atleast_1d(np.asarray(tq, dtype=float)), float(d)) for tq, d in segments]


@dataclass(frozen=True)
class Trajectory:
    """A re-simulated motion with its piecewise-constant controls: what the plots and a
    collocation start read (the attributes a :class:`~resarm_drake.steering.SteerResult`
    has too), for controls that did not come from a steering call."""

    times: np.ndarray
    states: np.ndarray
    torques: np.ndarray  # (m, ndof)
    durations: np.ndarray  # (m,)
    duration: float
    success: bool = True

    @classmethod
    def resimulated(cls, arm, start, segments, duration=None, simulation=None):
        """The segments (either form) re-simulated from ``start`` on the plant at 1 ms steps
        (or the given ``simulation`` of them); ``duration`` defaults to their sum."""
        segs = as_segments(segments, arm.ndof)
        sim = simulation
        if sim is None:
            from .arms.simulate import resimulate
            sim = resimulate(arm, np.asarray(start, dtype=float), segs, max_step=1e-3)
        durations = np.array([d for _, d in segs], dtype=float)
        return cls(sim.times, sim.states, np.array([np.atleast_1d(t) for t, _ in segs]),
                   durations, float(durations.sum()) if duration is None else float(duration))


def _resimulated(arm, start, segments):
    from .arms.simulate import resimulate
    sim = resimulate(arm, np.asarray(start, dtype=float), segments, max_step=1e-3)
    t = np.asarray(sim.times, dtype=float)
    X = np.asarray(sim.states, dtype=float)
    # an event repeats its instant (or one 1e-12 s away): keep the later sample of such a
    # pair, so that the last sample, at the end of the motion, is always kept
    keep = np.concatenate([np.diff(t) > 1e-12, [True]])
    return t[keep], X[keep]


def _torque_at(segments, t):
    """Torque of the segment that holds at each time (the last one at the very end)."""
    ends = np.cumsum([d for _tq, d in segments])
    idx = np.minimum(np.searchsorted(ends, t, side="right"), len(segments) - 1)
    T = np.array([np.atleast_1d(tq) for tq, _d in segments], dtype=float)
    return T[idx]


def trajectories(arm, start, segments):
    """(states, torques) as Drake ``PiecewisePolynomial`` s over [0, total duration]."""
    from pydrake.trajectories import PiecewisePolynomial
    segments = as_segments(segments, arm.ndof)
    t, X = _resimulated(arm, start, segments)
    states = PiecewisePolynomial.FirstOrderHold(t, X.T)
    nz = [(tq, d) for tq, d in segments if d > 0]
    breaks = np.concatenate([[0.0], np.cumsum([d for _tq, d in nz])])
    values = np.array([tq for tq, _d in nz] + [nz[-1][0]], dtype=float).T
    torques = PiecewisePolynomial.ZeroOrderHold(breaks, values)
    return states, torques


def sample(arm, start, segments, dt: float = 1e-3):
    """(t, states, torques) on a uniform grid of step ``dt`` plus the final instant."""
    if not (math.isfinite(dt) and dt > 0):
        raise ParameterError(f"sample step must be > 0, got {dt}")
    segments = as_segments(segments, arm.ndof)
    ts, X = _resimulated(arm, start, segments)
    total = ts[-1]
    grid = np.arange(0.0, total, dt)
    grid = np.concatenate([grid, [total]]) if grid.size == 0 or grid[-1] < total - 1e-12 \
        else grid
    states = np.column_stack([np.interp(grid, ts, X[:, j]) for j in range(X.shape[1])])
    return grid, states, _torque_at(segments, grid)


def write_csv(path, arm, start, segments, dt: float = 1e-3) -> None:
    """CSV of :func:`sample`: t, the state components, the motor torques."""
    t, X, U = sample(arm, start, segments, dt)
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(["t"] + list(arm.state_names()) + [f"torque{j + 1}" for j in range(U.shape[1])])
    for i in range(t.size):
        w.writerow([f"{t[i]:.6f}"] + [f"{v:.10g}" for v in X[i]] + [f"{v:.10g}" for v in U[i]])
    atomic_write_text(path, buf.getvalue())


__all__ = ["as_segments", "sample", "segments_from_json", "segments_to_json", "trajectories", "write_csv"]
