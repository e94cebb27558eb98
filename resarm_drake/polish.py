"""Polish: from a planned path to a verified local optimum on the true model (beyond the thesis).

A planned path is a chain of bang-bang edges: a list of segments (torque
vector, duration).  ``polish`` keeps the torques and optimizes the
durations with one Drake ``MathematicalProgram`` solved by SNOPT:

    minimize   sum_i t_i
    subject to W (x(t) - x_goal) = 0                     (goal, eq. 4.28 weights)
               q_lower + m_q <= min / max of q over each segment <= q_upper - m_q
               v_lower + m_v <= min / max of v over each segment <= v_upper - m_v
               min over each segment of the clearance to each obstacle >= m_c
               0 <= t_i <= T_MAX

with x(t) from the compiled integrator (friction modes, events, saltation)
and exact gradients: the two-dof samples carry their derivatives with respect
to the durations (``resarm_drake.arms.fast.two_dof.simulate_2dof_sensitivity``),
the clearance of the link capsules to each obstacle is differentiated in
closed form, and the extremum over a segment is taken with the envelope
theorem (the gradient of the sample where it is attained).  The margins
m_q (1e-4 rad), m_v (5e-3 rad/s) and m_c (1e-4 m) cover what can happen between two
samples at most ``h_max`` (1 ms) apart.

Around the solve: consecutive segments with the same torque are merged and
zero-length ones dropped, then solved again; where an obstacle constraint is
active inside a segment, that segment is split there and two zero-length
segments (each motor's torque flipped) are inserted, so that the program may
add a switch the planner's path did not have; where a speed limit (a motor's top
speed) binds, a zero-length segment of the torques that hold that speed is inserted
(``holding_torques``), so that the program may grow a hold.  Of more than
``collision.MAX_PROGRAM_OBSTACLES`` obstacles the program keeps those near the input
path (the verification sees every one).  A result is reported only
after it is re-simulated independently on the MultibodyPlant (DOP853, 1 ms
steps) to the goal, within the joint limits and, with obstacles, clear of
every obstacle by Drake's SceneGraph (``resarm_drake.steering.verify.check_segments``).
The polished duration is never above the planned one: when no candidate
verifies shorter, the planned path is returned unchanged (status
``not_improved``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from enum import Enum

import numpy as np
from numba import njit

from .errors import ParameterError
from .steering.solvers import autodiff_constraint, snopt_options
from .steering.verify import Verification

#: Margin kept from the joint limits inside the program [rad] (between-sample rounding).
JOINT_MARGIN = 1e-4
#: Margin kept from the speed limits inside the program [rad/s]: a speed's peak between two
#: samples 1 ms apart lies above the higher one by at most |jerk| h^2 / 8, about 1e-3 rad/s.
VELOCITY_MARGIN = 5e-3
#: Margin kept from every grown obstacle inside the program [m]: between two samples 1 ms
#: apart the capsule clearance can dip by at most (v h)^2 / (8 rho) ~ 2e-5 m at 6 m/s.
CLEARANCE_MARGIN = 1e-4
#: Longest segment the program may choose [s].
T_MAX = 2.0
#: A segment shorter than this after a solve is dropped [s].
ZERO_SEGMENT = 1e-7
#: Goal tolerance a polished path must meet in the re-simulation (scaled metric).
POLISH_TOLERANCE = 1e-5
#: A candidate whose compiled simulation ends more than this many tolerances from the goal
#: is not re-simulated: the compiled integration and the plant's re-simulation agree to far
#: less than a tolerance (``_Program.goal_error``), so it could not pass, and the
#: re-simulation at 1 ms costs seconds.
SCREEN_TOLERANCES = 2.0
#: A candidate is re-simulated only when it is this much shorter than the best verified one
#: of the polish [s]: far below what any report shows, and each re-simulation costs seconds.
MIN_GAIN_S = 1e-7
#: An obstacle constraint within this much of its margin is active [m] (insert a switch there).
ACTIVE_TOL = 1e-5
#: ``hold_segments``: a motor's torque within this share of its limit is taken as the limit.
HOLD_SNAP = 0.02
#: A speed limit within this much of its margin binds [rad/s] (insert a hold there).
SPEED_ACTIVE_TOL = 1e-4


class PolishStatus(str, Enum):
    """Outcome of ``polish`` (compares equal to its value)."""

    IMPROVED = "improved"  # a shorter verified path
    NOT_IMPROVED = "not_improved"  # the input is returned
    FAILED = "failed"  # no verified path (an infeasible input that did not come clear)


@dataclass
class PolishResult:
    """Outcome of ``polish``: the best verified segments and how they were obtained."""

    status: PolishStatus
    duration: float | None  # the returned path's duration [s]
    segments: list  # [(torque array, duration), ...]
    initial_duration: float | None
    verified: bool = False
    check: Verification | None = None  # the returned path's, with its re-simulation
    rounds: list = field(default_factory=list)  # per candidate: round, segments, status, wall
    wall_s: float = 0.0

    @property
    def improved(self) -> bool:
        return self.status is PolishStatus.IMPROVED


# ------------------------------------------------------------------ clearance
@njit(cache=True)
def clearance_and_gradient(q, link_len, cap_r, ox, oy, rho):
    """Clearance [m] of the link capsules to one grown obstacle and its gradient in q.

    The capsule of link k has its axis from ``cap_r[k]`` to ``link_len[k] - cap_r[k]``
    along the link; the clearance is the smallest axis-to-centre distance minus
    ``rho + cap_r[k]`` over the links (same closed form as
    ``resarm_drake.collision.FastCollisionChecker``).
    """
    nl = link_len.shape[0]
    best = 1e300
    g = np.zeros(nl)
    bx, by, ang = 0.0, 0.0, 0.0
    # derivatives of the link base point with respect to the angles
    dbx = np.zeros(nl)
    dby = np.zeros(nl)
    for k in range(nl):
        ang += q[k]
        c, s = math.cos(ang), math.sin(ang)
        ra, rb = cap_r[k], link_len[k] - cap_r[k]
        ax_, ay_ = bx + ra * c, by + ra * s
        ex, ey = bx + rb * c, by + rb * s
        dx, dy = ex - ax_, ey - ay_
        dd = dx * dx + dy * dy
        px, py = ox - ax_, oy - ay_
        t = (px * dx + py * dy) / dd if dd > 0 else 0.0
        t = min(1.0, max(0.0, t))
        qx, qy = px - t * dx, py - t * dy  # centre minus the closest axis point
        dist = math.sqrt(qx * qx + qy * qy)
        d = dist - rho - cap_r[k]
        if d < best:
            best = d
            g[:] = 0.0
            if dist > 0:
                nx_, ny_ = -qx / dist, -qy / dist  # d(dist)/d(closest point)
                r = ra + t * (rb - ra)  # the closest point lies r along link k from its base
                for j in range(nl):
                    # closest point = base_k + r (cos ang_k, sin ang_k); ang_k depends on q_j, j<=k
                    cx, cy = dbx[j], dby[j]
                    if j <= k:
                        cx += -r * s
                        cy += r * c
                    g[j] = nx_ * cx + ny_ * cy
        # base of the next link and its derivatives
        for j in range(nl):
            if j <= k:
                dbx[j] += -link_len[k] * s
                dby[j] += link_len[k] * c
        bx, by = bx + link_len[k] * c, by + link_len[k] * s
    return best, g


@njit(cache=True)
def _vertex(t0, t1, t2, dm, d0, dp):
    """The smallest value of the parabola through (t0, dm), (t1, d0), (t2, dp) when it opens
    upwards and its vertex lies between t0 and t2, else d0 (never below d0 by more than 1 mm)."""
    a1 = (d0 - dm) / (t1 - t0)
    a2 = (dp - d0) / (t2 - t1)
    c2 = (a2 - a1) / (t2 - t0)
    if c2 <= 0.0:
        return d0
    b = a1 + c2 * (t1 - t0)  # the slope at t1
    low = d0 - b * b / (4.0 * c2)
    return max(min(low, d0), d0 - 1e-3)


@njit(cache=True)
def _between_samples(T, states, dX, j, link_len, cap_r, ox, oy, rho, d0, g0, out_grad):
    """The smallest clearance near sample j (the smallest sample, d0 with gradient g0 in the
    durations) between the samples: the vertex of the parabola through samples j - 1, j and
    j + 1 (``_vertex``), with its gradient through the three samples' (written to
    ``out_grad``).  Returns d0 (and g0) where j has no neighbour on either side."""
    k = states.shape[0]
    m = out_grad.shape[0]
    nl = link_len.shape[0]
    for v in range(m):
        out_grad[v] = g0[v]
    if j <= 0 or j >= k - 1:
        return d0
    t0, t1, t2 = T[j - 1], T[j], T[j + 1]
    if not (t0 < t1 < t2):
        return d0
    dm, gm = clearance_and_gradient(states[j - 1], link_len, cap_r, ox, oy, rho)
    dp, gp = clearance_and_gradient(states[j + 1], link_len, cap_r, ox, oy, rho)
    low = _vertex(t0, t1, t2, dm, d0, dp)
    if low >= d0:
        return d0
    eps = 1e-7  # the clearances are centimetres: a central difference is exact enough
    wm = (_vertex(t0, t1, t2, dm + eps, d0, dp) - _vertex(t0, t1, t2, dm - eps, d0, dp)) / (2 * eps)
    w0 = (_vertex(t0, t1, t2, dm, d0 + eps, dp) - _vertex(t0, t1, t2, dm, d0 - eps, dp)) / (2 * eps)
    wp = (_vertex(t0, t1, t2, dm, d0, dp + eps) - _vertex(t0, t1, t2, dm, d0, dp - eps)) / (2 * eps)
    for v in range(m):
        accm = 0.0
        accp = 0.0
        for a in range(nl):
            accm += gm[a] * dX[j - 1, a, v]
            accp += gp[a] * dX[j + 1, a, v]
        out_grad[v] = wm * accm + w0 * g0[v] + wp * accp
    return low


@njit(cache=True)
def _segment_envelopes(states, seg, dX, m, link_len, cap_r, obs, qlo, qhi, vlo, vhi, T):
    """Per segment: the smallest clearance to each obstacle, the joint extrema and the speed
    extrema, with gradients.

    The samples of segment i are its own plus the state where it starts (the
    last sample before it), so a zero-length segment is judged at its start.
    Returns (values (m, n_obs + 8), gradients (m, n_obs + 8, m), the sample where each is
    attained (m, n_obs + 8)): columns are the clearances, then q1 - qlo1, q2 - qlo2
    (minima), qhi1 - q1, qhi2 - q2 (maxima), v1 - vlo1, v2 - vlo2, vhi1 - v1, vhi2 - v2.
    """
    k = states.shape[0]
    no = obs.shape[0]
    nl = link_len.shape[0]
    nc = no + 4 * nl
    val = np.full((m, nc), 1e300)
    grad = np.zeros((m, nc, m))
    arg = np.zeros((m, nc), dtype=np.int64)
    first = np.full(m, -1, dtype=np.int64)
    for j in range(k):
        i = seg[j]
        if i >= 0 and first[i] < 0:
            first[i] = j
    prev = 0
    for i in range(m):
        j0 = first[i] - 1 if first[i] >= 0 else prev
        j1 = j0
        if first[i] >= 0:
            j1 = first[i]
            while j1 + 1 < k and seg[j1 + 1] == i:
                j1 += 1
            prev = j1
        for j in range(j0, j1 + 1):
            q = states[j, :nl]
            for o in range(no):
                d, g = clearance_and_gradient(q, link_len, cap_r, obs[o, 0], obs[o, 1], obs[o, 2])
                if d < val[i, o]:
                    val[i, o] = d
                    arg[i, o] = j
                    for v in range(m):
                        acc = 0.0
                        for a in range(nl):
                            acc += g[a] * dX[j, a, v]
                        grad[i, o, v] = acc
            if j == j1:
                # the samples are 1 ms apart at most: between them the clearance dips below
                # its smallest sample (by tens of um where an obstacle binds); the program
                # keeps the parabola's vertex clear, so the re-simulation's certified bound
                # holds too
                gv = np.zeros(m)
                for o in range(no):
                    if val[i, o] < 1e299:
                        val[i, o] = _between_samples(T, states, dX, arg[i, o], link_len, cap_r,
                                                     obs[o, 0], obs[o, 1], obs[o, 2],
                                                     val[i, o], grad[i, o].copy(), gv)
                        for v in range(m):
                            grad[i, o, v] = gv[v]
            # the joints' angles (state a) and speeds (state nl + a) within their limits
            for b in range(2):
                for a in range(nl):
                    x = states[j, b * nl + a]
                    lo = x - (qlo[a] if b == 0 else vlo[a])
                    c = no + 2 * b * nl + a
                    if lo < val[i, c]:
                        val[i, c] = lo
                        arg[i, c] = j
                        for v in range(m):
                            grad[i, c, v] = dX[j, b * nl + a, v]
                    hi = (qhi[a] if b == 0 else vhi[a]) - x
                    if hi < val[i, c + nl]:
                        val[i, c + nl] = hi
                        arg[i, c + nl] = j
                        for v in range(m):
                            grad[i, c + nl, v] = -dX[j, b * nl + a, v]
    return val, grad, arg


# --------------------------------------------------------------------- segments
def simplify_segments(segments, zero: float = ZERO_SEGMENT):
    """Drop segments shorter than ``zero`` and merge neighbours with the same torque."""
    out = []
    for t, d in segments:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        if d < zero:
            continue
        if out and np.array_equal(out[-1][0], t):
            out[-1] = (out[-1][0], out[-1][1] + float(d))
        else:
            out.append((t.copy(), float(d)))
    return out


def segments_duration(segments) -> float:
    return float(sum(d for _t, d in segments))


class _Program:
    """The duration program for one torque sequence (two-dof: obstacles and joint limits)."""

    def __init__(self, arm, fast, start, goal, torques, obstacles, h_max, max_iterations,
                 deadline=None, should_stop=None):
        from pydrake.solvers import MathematicalProgram

        from .collision import SAFETY_MARGIN, capsules
        from .steering.common import state_scale

        self.arm, self.fast = arm, fast
        self.start = np.asarray(start, dtype=float)
        self.goal = np.asarray(goal, dtype=float)
        self.torques = np.ascontiguousarray(np.asarray(torques, dtype=float).reshape(len(torques), -1))
        self.m = len(self.torques)
        self.h_max = h_max
        self.W = state_scale(arm.ndof)
        self.to_rest = bool(np.all(self.goal[arm.ndof:] == 0.0))
        caps = capsules(arm.params)
        self.link_len = np.array([lk.length for lk in arm.params.links])
        self.cap_r = np.array([c[0] for c in caps])
        self.obs = np.array([[o.x, o.y, o.r + SAFETY_MARGIN] for o in obstacles]).reshape(-1, 3)
        self.qlo = np.asarray(arm.joint_lower, dtype=float) + JOINT_MARGIN
        self.qhi = np.asarray(arm.joint_upper, dtype=float) - JOINT_MARGIN
        self.vlo = np.asarray(arm.velocity_lower, dtype=float) + VELOCITY_MARGIN
        self.vhi = np.asarray(arm.velocity_upper, dtype=float) - VELOCITY_MARGIN
        self.no = self.obs.shape[0]
        self._cache = (None, None)
        self._last_envelopes = (None, None)
        #: perf_counter time after which the program stops simulating (see ``_eval``)
        self.deadline = deadline
        #: an interrupt flag: once True the program stops simulating as at its deadline
        self.should_stop = should_stop
        prog = MathematicalProgram()
        t = prog.NewContinuousVariables(self.m, "t")
        prog.AddBoundingBoxConstraint(0.0, T_MAX, t)
        prog.AddLinearCost(np.ones(self.m), 0.0, t)
        n = arm.nx
        prog.AddConstraint(self._goal, np.zeros(n), np.zeros(n), t, description="goal")
        # two-dof, per segment: the clearance to each obstacle, the four joint margins, the
        # four speed margins
        lo = (np.tile(np.r_[np.full(self.no, CLEARANCE_MARGIN), np.zeros(4 * arm.ndof)], self.m)
              if arm.ndof == 2 else np.zeros(2))
        prog.AddConstraint(self._paths, lo, np.full(lo.size, np.inf), t,
                           description="joint limits and obstacles along the path")
        self.prog, self.t = prog, t
        self.options = snopt_options(max_iterations=max_iterations)

    def _envelopes(self, tv):
        """Two-dof: (xf, d xf / d t, sample times, samples, per-segment envelopes, gradients,
        the sample of each), kept for the last duration vector: a round's switches and
        holds (``active_splits``, ``active_holds``) read the same simulation."""
        key = np.asarray(tv, dtype=float).tobytes()
        if self._last_envelopes[0] == key:
            return self._last_envelopes[1]
        from .arms.fast import simulate_2dof_sensitivity
        xf, grad, T, X, seg, dX = simulate_2dof_sensitivity(
            self.start.copy(), self.torques, tv, self.fast.P, self.h_max, self.to_rest)
        val, g, arg = _segment_envelopes(X, seg, dX, self.m, self.link_len, self.cap_r,
                                         self.obs, self.qlo, self.qhi, self.vlo, self.vhi, T)
        self._last_envelopes = (key, (xf, grad, T, X, val, g, arg))
        return self._last_envelopes[1]

    # evaluation (value and exact Jacobian), cached per duration vector
    def _eval(self, tv):
        key = tv.tobytes()
        if self._cache[0] == key:
            return self._cache[1]
        if self._cache[1] is not None and self._stopped():
            # past the deadline (or once interrupted) SNOPT cannot be stopped from here (an
            # exception in its callback is not safe): it gets the last values again, so its
            # remaining iterations cost no simulation, and the answer is judged by the
            # re-simulation
            return self._cache[1]
        if self.arm.ndof == 2:
            xf, grad, _T, _X, val, g, _arg = self._envelopes(tv)
            pv, pg = val.reshape(-1), g.reshape(-1, self.m)
        else:
            sim = self.fast.simulate(self.start, self.torques.reshape(-1), tv, h_max=self.h_max,
                                     smooth_end=self.to_rest)
            xf, grad, lo, hi = sim.xf, sim.grad, sim.qmin, sim.qmax
            # one-dof extrema: values only (the limits rarely bind; the re-simulation checks)
            pv = np.array([float(np.min(lo)) - self.qlo[0], self.qhi[0] - float(np.max(hi))])
            pg = np.zeros((2, self.m))
        out = (self.W * (xf - self.goal), self.W[:, None] * grad, pv, pg)
        self._cache = (key, out)
        return out

    def _stopped(self) -> bool:
        if self.deadline is not None and time.perf_counter() > self.deadline:
            return True
        return self.should_stop is not None and bool(self.should_stop())

    def _goal(self, t):
        return autodiff_constraint(t, lambda tv: self._eval(tv)[0:2], 0.0, T_MAX)

    def _paths(self, t):
        return autodiff_constraint(t, lambda tv: self._eval(tv)[2:4], 0.0, T_MAX)

    def goal_error(self, tv) -> float:
        """The scaled distance (``goal_distance``) from the goal of the compiled simulation
        of durations ``tv`` (simulated even past the deadline)."""
        limits = self.deadline, self.should_stop
        self.deadline = self.should_stop = None
        try:
            r = self._eval(np.clip(np.asarray(tv, dtype=float), 0.0, T_MAX))[0]
        finally:
            self.deadline, self.should_stop = limits
        return float(np.sqrt(r @ r))

    def solve(self, t0):
        from pydrake.solvers import SnoptSolver
        res = SnoptSolver().Solve(self.prog, np.asarray(t0, dtype=float), self.options)
        tv = np.clip(res.GetSolution(self.t), 0.0, T_MAX)
        return tv, str(res.get_solution_result())

    def active_splits(self, tv):
        """(segment, offset [s]) of every obstacle constraint active inside a segment."""
        if self.arm.ndof != 2 or not self.no:
            return []
        _xf, _g, T, _X, val, _gr, arg = self._envelopes(tv)
        starts = np.concatenate([[0.0], np.cumsum(tv)])
        out = []
        for i in range(self.m):
            for o in range(self.no):
                if val[i, o] <= CLEARANCE_MARGIN + ACTIVE_TOL:
                    off = float(T[arg[i, o]] - starts[i])
                    if 1e-4 < off < tv[i] - 1e-4:
                        out.append((i, off))
        return out

    def active_holds(self, tv):
        """(segment, offset [s], torques) where a speed limit binds: a segment of the torques
        that hold that joint's speed there (``holding_torques``), to insert."""
        if self.arm.ndof != 2:
            return []
        _xf, _g, T, X, val, _gr, arg = self._envelopes(tv)
        starts = np.concatenate([[0.0], np.cumsum(tv)])
        nl, out = self.arm.ndof, []
        for i in range(self.m):
            for a in range(nl):
                for c in (self.no + 2 * nl + a, self.no + 3 * nl + a):  # lowest, highest speed
                    if val[i, c] > SPEED_ACTIVE_TOL:
                        continue
                    j = int(arg[i, c])
                    hold = holding_torques(self.fast, X[j], self.torques[i], a,
                                           self.arm.torque_limits)
                    if hold is not None:
                        out.append((i, float(np.clip(T[j] - starts[i], 0.0, tv[i])), hold))
        return out


def holding_torques(fast, x, torques, joint: int, tmax):
    """Motor torques near ``torques`` under which ``joint``'s speed stays put at state ``x``
    (its acceleration zero): one motor changed (the one that needs the smaller share of its
    limit), the other kept; None where neither can within its limit.  With the joints
    moving the acceleration is affine in the torques (friction depends on the speeds)."""
    tau = np.asarray(torques, dtype=float)
    a0 = fast.acceleration(x, tau)[0][joint]
    best = None
    for m in range(tau.size):
        e = np.zeros(tau.size)
        e[m] = 1.0
        slope = fast.acceleration(x, tau + e)[0][joint] - a0
        if abs(slope) < 1e-12:
            continue
        new = tau.copy()
        new[m] -= a0 / slope
        share = abs(new[m] - tau[m]) / tmax[m]
        if abs(new[m]) <= tmax[m] and (best is None or share < best[0]):
            best = (share, new)
    return None if best is None else best[1]


#: Which motors an inserted switch flips: motor 1, motor 2, or both (the opposite corner).
SWITCH_KINDS = ((0,), (1,), (0, 1))


def _split(segments, splits, tmax, flip=(0, 1)):
    """At each (segment, offset), split the segment and insert a zero-length segment.

    The inserted segment's torque is the segment's own with the motors in ``flip``
    reversed (a switch the program may grow).
    """
    inserts = []
    for i, off in splits:
        f = np.asarray(segments[i][0], dtype=float).copy()
        for j in flip:
            f[j] = -f[j] if f[j] != 0 else tmax[j]
        inserts.append((i, off, f))
    return _insert(segments, inserts)


def _insert(segments, inserts):
    """At each (segment, offset, torques), split the segment there and insert a zero-length
    segment of those torques (one per offset)."""
    out = []
    by_seg = {}
    for i, off, torques in inserts:
        by_seg.setdefault(i, {}).setdefault(off, torques)
    for i, (t, d) in enumerate(segments):
        last = 0.0
        for off, torques in sorted(by_seg.get(i, {}).items()):
            out.append((t.copy(), off - last))
            out.append((np.asarray(torques, dtype=float).copy(), 0.0))
            last = off
        out.append((t.copy(), d - last))
    return out


def _checked_segments(arm, segments) -> list:
    """``segments`` as [(torque array (n,), duration), ...], or a ParameterError: each a pair
    of n real finite torques and a real finite duration >= 0, at least one."""
    bad = ParameterError(f"segments: a list of (torques ({arm.ndof} real numbers), duration "
                         f"[s] >= 0) pairs, got {segments!r:.200}")
    if isinstance(segments, (str, bytes)) or not hasattr(segments, "__iter__"):
        raise bad
    out = []
    try:
        for t, d in segments:
            tq = np.atleast_1d(np.asarray(t))
            if tq.dtype.kind not in "iuf" or tq.ndim != 1 or isinstance(d, (bool, complex, str)):
                raise bad
            out.append((tq.astype(float), float(d)))
    except (TypeError, ValueError):
        raise bad from None
    if not out:
        raise ParameterError("polish needs a path of at least one segment")
    for tq, d in out:
        if tq.size != arm.ndof or not np.all(np.isfinite(tq)) or not (math.isfinite(d) and d >= 0):
            raise ParameterError(f"every segment needs {arm.ndof} finite torques and a finite "
                                 "duration >= 0")
    return out


def polish(arm, start, goal, segments, obstacles=(), h_max: float = 1e-3,
           max_iterations: int = 300, rounds: int = 3,
           tolerance: float = POLISH_TOLERANCE, fast=None,
           feasible_input: bool = True, should_stop=None, budget=None,
           on_verified=None) -> PolishResult:
    """Locally optimize the durations of ``segments`` (start -> goal) on the true model.

    Returns a ``PolishResult`` whose ``segments`` are re-simulated and
    verified (see the module docstring).  With ``feasible_input`` (a planned,
    verified path) the result is never longer than the input; with False
    (a seed that may collide or miss the goal, e.g. an unobstructed optimum or
    a snapped collocation) any verified result counts, and ``not_improved``
    means none was found.  ``should_stop()`` (an interrupt flag) is asked before every
    program after the first and by a running one: True ends the polish with what it has
    (a stopped program's answer still has to pass the re-simulation).  ``budget``: a
    ``resarm_drake.scene.Budget`` past whose deadline no program starts and a running one
    stops simulating, likewise.  ``on_verified(duration, segments, check)`` is called each time a
    candidate passes the verification and is the best so far, before the rounds that follow
    (a planning run reports it at once).
    """
    from .arms.fast import FastArm
    from .collision import MAX_PROGRAM_OBSTACLES, Obstacle, near_obstacles
    from .steering.verify import check_segments

    t_wall = time.perf_counter()
    obstacles = [o if isinstance(o, Obstacle) else Obstacle(*o) for o in obstacles]
    if obstacles and arm.ndof != 2:
        raise ParameterError("obstacles apply to the two-dof arm (ra2)")
    start = arm.check_state(start, "start state")
    goal = arm.check_state(goal, "goal state")
    segments = _checked_segments(arm, segments)
    fast = fast or FastArm(arm.params)
    tmax = np.asarray(arm.torque_limits, dtype=float)
    initial = segments_duration(segments)
    log = []
    # the program keeps the obstacles near the input path clear (of many, a far one cannot
    # bind); the verification checks every one
    deadline = None if budget is None else budget.end
    near = obstacles
    if len(obstacles) > MAX_PROGRAM_OBSTACLES:
        path = fast.simulate(start, [t for t, _d in segments], [d for _t, d in segments],
                             h_max, record=True)
        near = near_obstacles(arm, obstacles, path.states)

    def solve(segs):
        prog = _Program(arm, fast, start, goal, [t for t, _d in segs], near, h_max,
                        max_iterations, deadline, should_stop)
        tv, status = prog.solve([d for _t, d in segs])
        new = [(t, float(d)) for (t, _d), d in zip(segs, tv)]
        return prog, tv, new, status

    def check(segs):  # with its simulation: the returned path's is kept (``PolishResult``)
        return check_segments(arm, start, goal, segs, tolerance, obstacles=obstacles)

    def interrupted():
        return should_stop is not None and bool(should_stop())

    best = None  # (duration, segments, check)
    frontier = [simplify_segments(segments)]
    for r in range(rounds):
        tried = []
        for current in frontier:
            if tried and (interrupted() or (deadline is not None
                                            and time.perf_counter() > deadline)):
                break
            prog, tv, new, status = solve(current)
            simple = simplify_segments(new)
            if simple and len(simple) != len(new) and not interrupted():
                # the structure changed: solve once more
                prog, tv, new, status = solve(simple)
                simple = simplify_segments(new)
            dur = segments_duration(simple)
            ok = None
            shorter = dur < initial - 1e-9 or not feasible_input
            if simple and shorter and (best is None or dur < best[0] - MIN_GAIN_S):
                if prog.goal_error(tv) > SCREEN_TOLERANCES * tolerance:
                    ok = False  # it misses the goal on the compiled model already
                else:
                    c = check(simple)
                    ok = c.verified
                    if ok:
                        best = (dur, simple, c)
                        if on_verified is not None:
                            on_verified(dur, simple, c.without_simulation())
            log.append({"round": r + 1, "segments_in": len(current),
                        "segments_out": len(simple), "duration": dur,
                        "solver_status": status, "verified": ok,
                        "wall_s": time.perf_counter() - t_wall})  # since the polish began
            tried.append((ok is not False and "Found" in status, -dur, prog, tv, new))
        if r + 1 == rounds or interrupted():
            break
        # go on from the best solved candidate: add a switch where an obstacle binds
        tried.sort(key=lambda c: (c[0], c[1]), reverse=True)
        _ok, _d, prog, tv, new = tried[0]
        splits, holds = prog.active_splits(tv), prog.active_holds(tv)
        if not splits and not holds:
            break
        frontier = [_split(new, splits, tmax, kind) for kind in SWITCH_KINDS] if splits else []
        if holds:  # a speed limit binds: the program may grow a hold there
            frontier.append(_insert(new, holds))
    wall = time.perf_counter() - t_wall
    if best is None:
        if not feasible_input:
            return PolishResult(PolishStatus.FAILED, None, [], initial, False, None, log, wall)
        return PolishResult(PolishStatus.NOT_IMPROVED, initial, segments, initial, False, None,
                            log, wall)
    return PolishResult(PolishStatus.IMPROVED, best[0], best[1], initial, True, best[2], log,
                        wall)


def hold_segments(times, inputs, tmax, snap: float = HOLD_SNAP):
    """Piecewise-constant segments of a collocation's input that keep its holds: one per knot
    interval at the mean of its two knots' inputs, a motor within ``snap`` of its limit (a
    share) snapped to the limit (its bang arcs), equal neighbours merged.  Where a top
    speed binds, the optimum holds it under a torque inside the limits, which
    ``snap_to_bang_bang`` would lose."""
    times = np.asarray(times, dtype=float)
    inputs = np.asarray(inputs, dtype=float).reshape(len(times), -1)
    tmax = np.asarray(tmax, dtype=float)
    mid = 0.5 * (inputs[:-1] + inputs[1:])
    mid = np.where(np.abs(mid) >= (1.0 - snap) * tmax, np.sign(mid) * tmax, mid)
    return simplify_segments([(mid[i], float(times[i + 1] - times[i]))
                              for i in range(len(mid))])


def snap_to_bang_bang(times, inputs, tmax, grid_step: float = 1e-4):
    """Bang-bang segments with the switching structure of a smooth input (e.g. a collocation's).

    Each motor's torque becomes ``sign(u) * Tmax`` of its first-order-hold
    input sampled every ``grid_step``; a segment ends where either sign flips.
    """
    times = np.asarray(times, dtype=float)
    inputs = np.asarray(inputs, dtype=float).reshape(len(times), -1)
    tmax = np.asarray(tmax, dtype=float)
    grid = np.arange(times[0], times[-1], grid_step)
    if grid.size == 0:
        raise ParameterError("snap_to_bang_bang needs a trajectory of positive duration")
    u = np.column_stack([np.interp(grid, times, inputs[:, j]) for j in range(inputs.shape[1])])
    signs = np.where(u >= 0.0, 1.0, -1.0)
    segs = []
    t_prev = float(times[0])
    for k in range(1, grid.size):
        if np.any(signs[k] != signs[k - 1]):
            t_sw = 0.5 * (grid[k] + grid[k - 1])
            segs.append((signs[k - 1] * tmax, t_sw - t_prev))
            t_prev = t_sw
    segs.append((signs[-1] * tmax, float(times[-1]) - t_prev))
    return simplify_segments(segs)


__all__ = ["PolishResult", "PolishStatus", "clearance_and_gradient", "hold_segments",
           "holding_torques", "polish", "simplify_segments", "snap_to_bang_bang"]
