"""Analytic bang-bang steering for one dof (thesis 4.3 and 5.4).

* ``AnalyticSteering`` is exact for the linear arm (a double
  integrator): by Pontryagin's principle the time-optimal control is
  +-Tmax with at most one switch (eq. 4.7-4.15).  The four candidates (two
  sequences, two roots of the switch speed, eq. 4.22-4.27) are formed, those
  with a negative segment time dropped, and the fastest one that stays within
  the joint limits is returned.
* ``ApproxAnalyticSteering`` treats the spring-plus-friction torque of
  the Resonating Arm as a constant, F1 at the start and F2 at the goal
  (eq. 5.18-5.27), which turns each segment into a double-integrator arc.  The
  result is the trajectory of that approximate model; ``info["model_error"]``
  is the scaled distance by which the same torques miss the goal on the real
  dynamics, and ``info["real_final_state"]`` where they end.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..errors import ParameterError
from .common import SteeringBase, goal_distance
from .result import SteerResult, SteerStatus

SEQUENCES_1DOF = ((1.0, -1.0), (-1.0, 1.0))


def switch_candidates(th0, w0, th1, w1, a1, a2):
    """Two-arc solutions: accelerate a1 from (th0, w0), then a2 into (th1, w1).

    Each arc has constant acceleration.  Returns a list of (t1, t2, w_switch)
    with both durations >= 0.  Solves

        th0 + (v^2 - w0^2) / (2 a1) = th1 - (w1^2 - v^2) / (2 a2)

    for the switch speed v (eq. 4.23 / 5.25 in general form).
    """
    out = []
    if a1 == 0.0 or a2 == 0.0:
        return out
    D = 0.5 / a1 - 0.5 / a2
    rhs = th1 - th0 - w1 * w1 / (2.0 * a2) + w0 * w0 / (2.0 * a1)
    if D == 0.0:
        return out
    v2 = rhs / D
    if v2 < -1e-12:
        return out
    v = math.sqrt(max(v2, 0.0))
    for vs in ((v, -v) if v > 0 else (0.0,)):
        t1 = (vs - w0) / a1
        t2 = (w1 - vs) / a2
        if t1 >= -1e-12 and t2 >= -1e-12:
            out.append((max(t1, 0.0), max(t2, 0.0), vs))
    return out


class AnalyticSteering(SteeringBase):
    """Exact time-optimal steering of a one-dof double integrator (linear arm)."""

    name = "analytic"
    exact_connections = True

    def __init__(self, arm, **kw):
        super().__init__(arm, **kw)
        p = arm.params
        if p.ndof != 1 or p.spring is not None or p.friction[0].coulomb or p.friction[0].viscous:
            raise ParameterError(
                f"analytic steering needs a linear one-dof arm; {arm.name} is not one "
                "(use 'approx-analytic' or 'bang-bang')")
        self.inertia = float(arm.mass_matrix([0.0])[0, 0])
        self.tmax = float(arm.torque_limits[0])

    def _steer(self, x_from, x_to):
        t0 = time.perf_counter()
        a = self.tmax / self.inertia
        cands = []
        for s1, s2 in SEQUENCES_1DOF:
            for t1, t2, v in switch_candidates(x_from[0], x_from[1], x_to[0], x_to[1], s1 * a, s2 * a):
                cands.append((t1 + t2, (s1, s2), (t1, t2), v))
        return _pick_feasible(self, x_from, x_to, sorted(cands), t0, approximate=False)


class ApproxAnalyticSteering(SteeringBase):
    """Constant spring-plus-friction approximation of the one-dof Resonating Arm."""

    name = "approx-analytic"
    exact_connections = True  # in its own (approximate) model

    def __init__(self, arm, **kw):
        super().__init__(arm, **kw)
        if arm.params.ndof != 1:
            raise ParameterError("approx-analytic steering is for one-dof arms")
        self.inertia = float(arm.mass_matrix([0.0])[0, 0])
        self.tmax = float(arm.torque_limits[0])
        self.fc = float(arm.coulomb[0])
        self.fv = float(arm.viscous[0])

    def constant_torque(self, theta, omega, direction):
        """F = Ts(theta) + friction, friction opposing the motion.

        ``direction`` is the sign of the motion to assume when omega = 0.
        """
        moving = np.sign(omega) if omega != 0.0 else direction
        return self.fast.spring_torque(theta) - self.fc * moving - self.fv * omega

    def _steer(self, x_from, x_to):
        t0 = time.perf_counter()
        cands = []
        for s1, s2 in SEQUENCES_1DOF:
            u1, u2 = s1 * self.tmax, s2 * self.tmax
            # at rest, the arm leaves the start in the direction of u1 and enters the
            # goal against u2 (it decelerates into it)
            F1 = self.constant_torque(x_from[0], x_from[1], s1)
            F2 = self.constant_torque(x_to[0], x_to[1], -s2)
            a1, a2 = (F1 + u1) / self.inertia, (F2 + u2) / self.inertia
            for t1, t2, v in switch_candidates(x_from[0], x_from[1], x_to[0], x_to[1], a1, a2):
                cands.append((t1 + t2, (s1, s2), (t1, t2), v, (a1, a2)))
        return _pick_feasible(self, x_from, x_to, sorted(cands), t0, approximate=True)


def _arc_states(x_from, accs, durations, n_per_arc=50):
    """Samples of a sequence of constant-acceleration arcs, with angle extrema."""
    th, w = float(x_from[0]), float(x_from[1])
    ts, xs = [0.0], [(th, w)]
    t_now = 0.0
    lo = hi = th
    for a, d in zip(accs, durations):
        tt = np.linspace(0.0, d, n_per_arc + 1)[1:]
        for t in tt:
            ts.append(t_now + t)
            xs.append((th + w * t + 0.5 * a * t * t, w + a * t))
        if a != 0.0 and 0.0 < -w / a < d:  # the angle turns inside the arc
            t_ext = -w / a
            ext = th + w * t_ext + 0.5 * a * t_ext * t_ext
            lo, hi = min(lo, ext), max(hi, ext)
        th, w = th + w * d + 0.5 * a * d * d, w + a * d
        lo, hi = min(lo, th), max(hi, th)
        t_now += d
    return np.array(ts), np.array(xs), lo, hi


def _pick_feasible(steer, x_from, x_to, cands, t0, approximate):
    tried = []
    for cand in cands:
        total, seq, durs = cand[0], cand[1], cand[2]
        torques = np.array([[seq[0] * steer.tmax], [seq[1] * steer.tmax]])
        if approximate:
            accs = cand[4]
            ts, xs, lo, hi = _arc_states(x_from, accs, durs)
        else:
            sim = steer.simulate(x_from, torques, durs)
            lo, hi = sim.qmin, sim.qmax
        ok = steer.limits_ok(lo, hi)
        recorded = None
        if ok and not approximate:  # the velocity limits too (the motors' top speeds)
            ok, recorded = steer.speed_check(x_from, torques, durs)
        elif ok:
            ok = steer.arm.within_velocity_limits(xs)
        tried.append({"sequence": list(seq), "durations": list(durs), "duration": total,
                      "within_limits": ok})
        if not ok:
            continue
        info = {"steering": steer.name, "sequence": list(seq), "switch_speed": cand[3],
                "candidates": tried}
        if approximate:
            xf_real, *_ = steer.simulate(x_from, torques, durs)
            info["model_error"] = goal_distance(xf_real, x_to)
            info["real_final_state"] = xf_real.tolist()
            info["wall_s"] = time.perf_counter() - t0
            segs = [(torques[i].copy(), float(d)) for i, d in enumerate(durs)]
            return SteerResult(SteerStatus.SUCCESS, float(total), segs, ts, xs, xs[-1].copy(),
                               goal_distance(xs[-1], x_to), x_from, x_to, info)
        info["wall_s"] = time.perf_counter() - t0
        return steer.make_result(x_from, x_to, torques, durs, info, sim=recorded)
    # no one-switch motion: "infeasible" only with a proof that no motion at all exists
    from .phase_plane import braking_certificate
    cert = braking_certificate(steer.fast, x_from, x_to, float(np.ravel(steer.tmax)[0]),
                               float(steer.arm.joint_lower[0]), float(steer.arm.joint_upper[0]),
                               h=steer.h_max)
    if cert is None:
        return SteerResult.failure(SteerStatus.NO_SOLUTION, x_from, x_to, steering=steer.name,
                                   candidates=tried, wall_s=time.perf_counter() - t0)
    return SteerResult.failure(SteerStatus.INFEASIBLE, x_from, x_to, steering=steer.name,
                               candidates=tried, certificate=cert,
                               wall_s=time.perf_counter() - t0)
