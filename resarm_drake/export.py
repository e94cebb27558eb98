"""Trajectories out: Drake ``PiecewisePolynomial`` s and CSV, from the re-simulation.

A result's controls are its ``segments``: piecewise-constant motor torques
from its start state, a ``Controls`` (or the
``(torque vector, duration)`` pairs it reads as; JSON:
``[{"torque": [...], "duration": s}, ...]``).
The states are never taken from the planner or the steering: they come from
the independent re-simulation on the MultibodyPlant
(``resarm_drake.arms.simulate.resimulate``, DOP853, steps of at most
1 ms, every friction event located).

* ``trajectories`` -> (states, torques): states as a first-order hold
  through the re-simulation's samples, torques as a zero-order hold on the
  segment boundaries (``PiecewisePolynomial.ZeroOrderHold``).
* ``sample`` -> t, states, torques on a uniform grid (default 1 ms) plus
  the final instant; ``write_csv`` writes them (``resarm optimal|plan
  --csv FILE``) with a header naming every column.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass

import numpy as np

from .controls import Controls, WithControls
from .errors import ParameterError
from .files import atomic_write_text

@dataclass(frozen=True)
class Trajectory(WithControls):
    """A re-simulated motion with its piecewise-constant controls: what the plots and a
    collocation start read (the attributes a ``SteerResult``
    has too), for controls that did not come from a steering call."""

    times: np.ndarray
    states: np.ndarray
    controls: Controls
    duration: float
    success: bool = True

    @property
    def segments(self) -> Controls:
        return self.controls

    @classmethod
    def resimulated(cls, arm, start, segments, duration=None, simulation=None):
        """The segments (either form) re-simulated from ``start`` on the plant at 1 ms steps
        (or the given ``simulation`` of them); ``duration`` defaults to their sum."""
        controls = Controls.of(segments, arm.ndof)
        sim = simulation
        if sim is None:
            from .arms.simulate import resimulate
            from .steering.verify import RESIM_STEP_FINE
            sim = resimulate(arm, np.asarray(start, dtype=float), controls,
                             max_step=RESIM_STEP_FINE)
        return cls(sim.times, sim.states, controls,
                   controls.duration if duration is None else float(duration))


def _resimulated(arm, start, segments):
    from .arms.simulate import resimulate
    from .steering.verify import RESIM_STEP_FINE
    sim = resimulate(arm, np.asarray(start, dtype=float), segments, max_step=RESIM_STEP_FINE)
    t = np.asarray(sim.times, dtype=float)
    X = np.asarray(sim.states, dtype=float)
    # an event repeats its instant (or one 1e-12 s away): keep the later sample of such a
    # pair, so that the last sample, at the end of the motion, is always kept
    keep = np.concatenate([np.diff(t) > 1e-12, [True]])
    return t[keep], X[keep]


def _torque_at(controls: Controls, t):
    """Torque of the segment that holds at each time (the last one at the very end)."""
    idx = np.minimum(np.searchsorted(controls.switch_times(), t, side="right"), len(controls) - 1)
    return controls.torques[idx]


def trajectories(arm, start, segments):
    """(states, torques) as Drake ``PiecewisePolynomial`` s over [0, total duration]."""
    from pydrake.trajectories import PiecewisePolynomial
    segments = Controls.of(segments, arm.ndof)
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
    segments = Controls.of(segments, arm.ndof)
    ts, X = _resimulated(arm, start, segments)
    total = ts[-1]
    grid = np.arange(0.0, total, dt)
    grid = np.concatenate([grid, [total]]) if grid.size == 0 or grid[-1] < total - 1e-12 \
        else grid
    states = np.column_stack([np.interp(grid, ts, X[:, j]) for j in range(X.shape[1])])
    return grid, states, _torque_at(segments, grid)


def write_csv(path, arm, start, segments, dt: float = 1e-3) -> None:
    """CSV of ``sample``: t, the state components, the motor torques."""
    t, X, U = sample(arm, start, segments, dt)
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(["t"] + list(arm.state_names()) + [f"torque{j + 1}" for j in range(U.shape[1])])
    for i in range(t.size):
        w.writerow([f"{t[i]:.6f}"] + [f"{v:.10g}" for v in X[i]] + [f"{v:.10g}" for v in U[i]])
    atomic_write_text(path, buf.getvalue())


__all__ = ["Controls", "Trajectory", "sample", "trajectories", "write_csv"]
