"""PD trajectory tracker for paths planned with the approximate steering (thesis 5.4.2).

The approximate steering's edges live in its constant-torque model, so the
planned path is not a trajectory of the real arm.  The tracker turns it into
one: a PD law on the current set point (a vertex of the path),

    tau = clip(Kp (theta_sp - theta) + Kd (omega_sp - omega), -Tmax, Tmax),

with Kp = 5, Kd = 50 (thesis values), moving to the next set point when the
link passes the current set point's angle or when the planned time between
the set points has elapsed; the trajectory ends when the link reaches the
last set point's (the goal's) angle, or comes within ``arrival_tolerance``
of it (Coulomb friction can hold the link a fraction of a milliradian short
of the goal, where it never "reaches" it exactly), and its remaining speed
error is reported by the caller.  The real dynamics (spring, friction with the
sticking rule) are integrated with a fixed-step RK4 of the compiled model.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..arms.fast import FastArm


@dataclass
class TrackResult:
    duration: float | None  # time at which the link reaches the goal angle [s]; None if never
    final_state: np.ndarray
    times: np.ndarray
    states: np.ndarray
    torques: np.ndarray


def track_path(arm, setpoints, times, kp: float = 5.0, kd: float = 50.0, dt: float = 1e-4,
               t_extra: float = 0.2, arrival_tolerance: float = 0.0,
               stop_at_goal: bool = True) -> TrackResult:
    """Track one-dof ``setpoints`` (m, 2) planned to be reached at ``times`` (m,) [s].

    ``duration`` is the time at which the link reaches the goal angle (or comes within
    ``arrival_tolerance`` of it).  With ``stop_at_goal`` False the tracker holds the goal
    set point after that until ``t_extra`` past the plan's end, so that other arrival
    criteria can be read off the recorded states.
    """
    fast = FastArm(arm.params)
    tmax = float(arm.torque_limits[0])
    sp = np.asarray(setpoints, dtype=float)
    tp = np.asarray(times, dtype=float)
    x = sp[0].copy()
    k, t, t_k = 1, 0.0, 0.0  # current set point, time, time the current one became active
    ts, xs, us = [0.0], [x.copy()], []
    t_end = tp[-1] + t_extra
    done_at = None

    def f(z, u):
        vdot, _fr, _st = fast.acceleration(z, np.array([u]), 1e-9)
        return np.array([z[1], vdot[0]])

    while t < t_end and k < len(sp):
        u = float(np.clip(kp * (sp[k, 0] - x[0]) + kd * (sp[k, 1] - x[1]), -tmax, tmax))
        k1 = f(x, u)
        k2 = f(x + 0.5 * dt * k1, u)
        k3 = f(x + 0.5 * dt * k2, u)
        k4 = f(x + dt * k3, u)
        x_new = x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        t += dt
        # the set point is passed when the angle crosses it in the planned direction
        direction = np.sign(sp[k, 0] - sp[k - 1, 0]) or 1.0
        passed = (x_new[0] - sp[k, 0]) * direction >= 0.0
        elapsed = t - t_k >= tp[k] - tp[k - 1]
        x = x_new
        ts.append(t)
        xs.append(x.copy())
        us.append(u)
        if k == len(sp) - 1:
            near = abs(x_new[0] - sp[k, 0]) <= arrival_tolerance
            if done_at is None and (passed or near):
                done_at = t  # the goal counts only when the link reaches it (or comes near)
                if stop_at_goal:
                    break
        elif passed or elapsed:
            k += 1
            t_k = t
    return TrackResult(done_at, x, np.array(ts), np.array(xs), np.array(us))
