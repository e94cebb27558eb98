"""Phase-plane constructions of the one-dof arms: where bang arcs cross, pumping chains and
proofs that no motion exists.

The one-switch guesses of ``bang_bang_one_dof`` intersect two
maximum-effort curves as graphs theta(omega), which they are only while the motor
overpowers spring and friction.  A stiffer spring bends them back (the arm slows under full
torque), and stiffer still it stops them: one push cannot cross the spring's barrier and the
fastest motion pumps energy in over several swings.  This module gives the pieces that hold
for any spring:

- ``polyline_crossings``: every crossing of two sampled curves in the (theta, omega)
  plane, whatever their shape;
- ``pumping_chain``: bang arcs of alternating sign, each run until the arm stops (the
  push that follows the motion, forward from the start or backward from the goal), whose
  crossings give multi-switch guesses (``chain_guesses``);
- ``braking_certificate``: the reachability argument behind an ``infeasible`` answer;
- ``monotone_speed_profile``: the fastest motion that does not turn back, under a top
  speed, as the speed along the angle (the phase-plane form of a time-optimal path
  parameterization of the one-dof arm's own path).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..arms.fast.kernels import spring_torque_and_slope
from ..arms.fast.layout import A1, FC0, FV0

#: Segments per block of the crossings' broad phase.
_BLOCK = 32
#: Angles of a speed profile's grid.
PROFILE_POINTS = 4001


@njit(cache=True)
def _boxes(a, b, block):
    """Bounding boxes (lo_a, hi_a, lo_b, hi_b) of the segments of the polyline (a, b) and of
    blocks of ``block`` segments."""
    n = a.size - 1
    nb = (n + block - 1) // block
    seg = np.empty((n, 4))
    blk = np.empty((nb, 4))
    for i in range(n):
        seg[i, 0], seg[i, 1] = min(a[i], a[i + 1]), max(a[i], a[i + 1])
        seg[i, 2], seg[i, 3] = min(b[i], b[i + 1]), max(b[i], b[i + 1])
    for k in range(nb):
        lo, hi = k * block, min((k + 1) * block, n)
        blk[k, 0], blk[k, 1] = seg[lo:hi, 0].min(), seg[lo:hi, 1].max()
        blk[k, 2], blk[k, 3] = seg[lo:hi, 2].min(), seg[lo:hi, 3].max()
    return seg, blk


@njit(cache=True, inline="always")
def _overlap(p, q):
    return p[0] <= q[1] and q[0] <= p[1] and p[2] <= q[3] and q[2] <= p[3]


@njit(cache=True)
def _polyline_crossings(t1s, a1, b1, t2s, a2, b2, block):
    n, m = a1.size - 1, a2.size - 1
    out = np.empty((0, 2))
    if n < 1 or m < 1:
        return out
    seg1, blk1 = _boxes(a1, b1, block)
    seg2, blk2 = _boxes(a2, b2, block)
    rows = []
    for k1 in range(blk1.shape[0]):
        for k2 in range(blk2.shape[0]):
            if not _overlap(blk1[k1], blk2[k2]):
                continue
            for i in range(k1 * block, min((k1 + 1) * block, n)):
                for j in range(k2 * block, min((k2 + 1) * block, m)):
                    if not _overlap(seg1[i], seg2[j]):
                        continue
                    ra, rb = a1[i + 1] - a1[i], b1[i + 1] - b1[i]
                    sa, sb = a2[j + 1] - a2[j], b2[j + 1] - b2[j]
                    den = ra * sb - rb * sa
                    if den == 0.0:
                        continue  # parallel: the curves touch along a segment, no crossing
                    qa, qb = a2[j] - a1[i], b2[j] - b1[i]
                    s = (qa * sb - qb * sa) / den
                    u = (qa * rb - qb * ra) / den
                    # half-open segments, so that a crossing at a shared vertex counts once
                    if (0.0 <= s < 1.0 or (s == 1.0 and i == n - 1)) and \
                            (0.0 <= u < 1.0 or (u == 1.0 and j == m - 1)):
                        rows.append((t1s[i] + s * (t1s[i + 1] - t1s[i]),
                                     t2s[j] + u * (t2s[j + 1] - t2s[j])))
    out = np.empty((len(rows), 2))
    for r in range(len(rows)):
        out[r, 0], out[r, 1] = rows[r]
    return out


def polyline_crossings(t1s, x1s, t2s, x2s, omega_scale: float = 0.1):
    """Every crossing of two sampled curves in the (theta, omega) plane.

    ``x1s`` and ``x2s`` are (k, 2) states along each curve at the times ``t1s`` and
    ``t2s``; the curves are the polylines through them (omega scaled by ``omega_scale``,
    the metric's weight, which changes no crossing but the conditioning of the test).
    Returns a list of (t1, t2), the time along each curve at each crossing, by linear
    interpolation on the samples, sorted by t1 + t2.
    """
    x1s, x2s = np.asarray(x1s, dtype=float), np.asarray(x2s, dtype=float)
    out = _polyline_crossings(np.ascontiguousarray(t1s, dtype=float),
                              np.ascontiguousarray(x1s[:, 0]),
                              np.ascontiguousarray(omega_scale * x1s[:, 1]),
                              np.ascontiguousarray(t2s, dtype=float),
                              np.ascontiguousarray(x2s[:, 0]),
                              np.ascontiguousarray(omega_scale * x2s[:, 1]), _BLOCK)
    pairs = sorted(((float(a), float(b)) for a, b in out), key=lambda p: p[0] + p[1])
    distinct = []
    for p in pairs:  # a crossing at a vertex of both curves can come twice within rounding
        if not any(abs(p[0] - q[0]) < 1e-9 and abs(p[1] - q[1]) < 1e-9 for q in distinct):
            distinct.append(p)
    return distinct


def pumping_chain(fast, x, first_sign: float, torque: float, n_arcs: int, backward: bool,
                  h: float, theta_bounds, omega_bound: float, t_max: float):
    """Bang arcs of alternating sign from ``x``, each until the arm stops.

    Forward in time (``backward`` False) from a start, or backward from a goal: the k-th arc
    runs under ``(-1)^k first_sign torque`` until the speed reaches zero (the turning point
    of a swing), the joint bounds or ``t_max``.  The push that follows the motion pumps
    energy into a spring arm that one push cannot carry over its barrier.  Returns a list of
    (sign, times, states), one per arc; the chain ends early where an arc leaves the bounds,
    outlasts ``t_max`` or cannot move.
    """
    arcs = []
    sign = float(np.sign(first_sign))
    x = np.asarray(x, dtype=float)
    for _ in range(int(n_arcs)):
        ts, xs = fast.trace(x, sign * torque, h=h, backward=backward, t_max=t_max,
                            theta_bounds=theta_bounds, omega_bound=omega_bound)
        if ts.size < 2:
            break  # the arm sticks under this torque
        stops = np.flatnonzero(xs[1:, 1] == 0.0)
        if stops.size == 0:  # it left the bounds or ran out of time: the chain's last arc
            arcs.append((sign, ts, xs))
            break
        end = int(stops[0]) + 2
        arcs.append((sign, ts[:end], xs[:end]))
        x = xs[end - 1].copy()
        sign = -sign
    return arcs


def chain_guesses(forward, backward, max_guesses: int = 8):
    """Switching structures and duration guesses where a forward and a backward chain cross.

    ``forward`` and ``backward`` are ``pumping_chain`` outputs (from the start, and
    backward from the goal).  Where forward arc i crosses backward arc j of the opposite
    sign, the arm may follow the forward chain up to the crossing, switch, and follow the
    backward chain into the goal.  Returns up to ``max_guesses`` (signs, durations), the
    fastest first, consecutive arcs of one sign merged.
    """
    out = []
    for i, (sf, tf, xf) in enumerate(forward):
        for j, (sb, tb, xb) in enumerate(backward):
            if sf == sb:
                continue  # one torque's curves through one point coincide: no switch
            for a, b in polyline_crossings(tf, xf, tb, xb):
                signs = [s for s, _t, _x in forward[:i + 1]] + \
                        [s for s, _t, _x in reversed(backward[:j + 1])]
                durs = [float(t[-1]) for _s, t, _x in forward[:i]] + [a, b] + \
                       [float(t[-1]) for _s, t, _x in reversed(backward[:j])]
                out.append(merged_arcs(signs, durs))
    out.sort(key=lambda g: float(np.sum(g[1])))
    distinct = []
    for signs, durs in out:
        if not any(s == signs and np.allclose(d, durs, atol=1e-6) for s, d in distinct):
            distinct.append((signs, durs))
    return distinct[:max_guesses]


def merged_arcs(signs, durs):
    """Consecutive arcs of one sign as one; arcs of zero duration dropped."""
    s_out, d_out = [], []
    for s, d in zip(signs, durs):
        if d <= 0.0:
            continue
        if s_out and s_out[-1] == s:
            d_out[-1] += d
        else:
            s_out.append(s)
            d_out.append(d)
    return tuple(s_out), np.array(d_out)


#: A curve proves a limit crossed only where it reaches the limit at least this fast, and
#: the other end lies off its side only by more than this [rad/s]: far above the 1 ms RK4
#: trace's error (about 1e-8 rad/s on the thesis arms).
PROOF_SPEED_MARGIN = 1e-4


def _one_way_curve(fast, x, u, backward, lower, upper, h, t_max):
    """The curve through ``x`` under torque ``u`` while the speed keeps its sign: (angles,
    |speeds|, the limit it leaves the joint range through or None, the speed there)."""
    s = float(np.sign(x[1]))
    ts, xs = fast.trace(x, u, h=h, backward=backward, t_max=t_max,
                        theta_bounds=(lower, upper), omega_bound=1e6)
    w = s * xs[:, 1]
    stops = np.flatnonzero(w[1:] <= 0.0)
    end = int(stops[0]) + 2 if stops.size else ts.size
    th, w = xs[:end, 0], w[:end]
    if stops.size or th.size < 2 or lower <= th[-1] <= upper:
        return th, w, None, 0.0  # it stops (or runs out of time) within the joint range
    limit = upper if th[-1] > upper else lower
    speed = w[-2] + (w[-1] - w[-2]) * (limit - th[-2]) / (th[-1] - th[-2])
    if speed < PROOF_SPEED_MARGIN:
        return th, w, None, 0.0
    return th, w, float(limit), float(speed)


def _speed_on(curve, theta):
    """The curve's |speed| at ``theta``, or None where the curve does not pass it moving."""
    th, w = curve[0], curve[1]
    lo, hi = min(th[0], th[-1]), max(th[0], th[-1])
    if not lo <= theta <= hi or th.size < 2:
        return None
    order = np.argsort(th)
    return float(np.interp(theta, th[order], w[order]))


def braking_certificate(fast, x_from, x_to, torque: float, lower: float, upper: float,
                        h: float = 1e-3, t_max: float = 20.0):
    """A proof that no torque within +-``torque`` takes a one-dof arm from ``x_from`` to
    ``x_to`` within its joint limits, or None.

    Moving with speed sign s, the arm's speed as a function of its angle obeys
    d omega / d theta = a(theta, omega, u) / omega, and a grows with the torque u.  By the
    comparison theorem every admissible torque keeps |omega(theta)| at or above the curve of
    full braking from the start (u = -s torque) while the speed keeps its sign, and, traced
    back in time from the goal, at or above the curve of full push into it (u = +s torque).
    Every motion either goes straight to the goal, or stops somewhere on the way.  Where one
    of the two curves leaves the joint range still moving, no motion can stop (after the
    start, or before the goal) within it; where, besides, the goal does not lie ahead of the
    start, moving its way, on or above the braking curve, with the start on or above the
    push curve, no motion goes straight either.  The certificate states both.
    """
    x_from, x_to = np.asarray(x_from, dtype=float), np.asarray(x_to, dtype=float)
    s_from, s_to = float(np.sign(x_from[1])), float(np.sign(x_to[1]))
    braking = push = None
    if s_from != 0.0:
        braking = _one_way_curve(fast, x_from, -s_from * torque, False, lower, upper, h, t_max)
    if s_to != 0.0:
        push = _one_way_curve(fast, x_to, s_to * torque, True, lower, upper, h, t_max)
    no_stop = [(name, c) for name, c in (("braking from the start", braking),
                                         ("pushing into the goal, traced back", push))
               if c is not None and c[2] is not None]
    if not no_stop:
        return None
    why_not_straight = _why_not_straight(x_from, x_to, s_from, s_to, braking, push)
    if why_not_straight is None:
        return None
    name, curve = no_stop[0]
    return {"kind": "phase-plane comparison", "curve": name, "limit_rad": curve[2],
            "speed_at_limit": curve[3],
            "reason": f"at full torque ({torque:.4g} Nm), {name}, the arm reaches its joint "
                      f"limit {curve[2]:+.4f} rad still moving at {curve[3]:.4g} rad/s, and "
                      f"every admissible torque moves it faster there, so no motion stops "
                      f"within the limits; nor can it go straight: {why_not_straight}"}


def _why_not_straight(x_from, x_to, s_from, s_to, braking, push):
    """Why no motion goes from start to goal without stopping (None if one may)."""
    if s_from == 0.0 or s_to == 0.0:
        return "one end is at rest"
    if s_from != s_to:
        return "the two ends move opposite ways"
    if (x_to[0] - x_from[0]) * s_from <= 0.0:
        return "the goal lies behind the start"
    w = _speed_on(braking, x_to[0]) if braking is not None else None
    if w is not None and abs(x_to[1]) < w - PROOF_SPEED_MARGIN:
        return (f"even full braking reaches the goal's angle at {w:.6g} rad/s, faster than "
                f"the goal's {abs(x_to[1]):.6g}")
    w = _speed_on(push, x_from[0]) if push is not None else None
    if w is not None and abs(x_from[1]) < w - PROOF_SPEED_MARGIN:
        return (f"the goal's speed needs at least {w:.6g} rad/s at the start's angle, more "
                f"than the start's {abs(x_from[1]):.6g}")
    return None


@njit(cache=True)
def _speed_profile(th, s, z0, z1, zlim, tmax, P):
    """The two passes of ``monotone_speed_profile`` on the angle grid ``th``: z = omega^2
    / 2 forward at full push clipped to ``zlim``, then backward at full braking clipped to
    the forward pass.  Returns z, or z with a negative entry where the arm would stall."""
    n = th.size
    zf = np.empty(n)
    zf[0] = min(z0, zlim)
    inertia = P[A1]
    for i in range(n - 1):
        d = abs(th[i + 1] - th[i])
        w = math.sqrt(2.0 * max(zf[i], 0.0))
        ts, _ = spring_torque_and_slope(th[i], P)
        a = s * (ts + s * tmax - s * P[FC0] - P[FV0] * s * w) / inertia
        zf[i + 1] = min(zlim, zf[i] + a * d)
        if zf[i + 1] <= 0.0 and i + 1 < n - 1:
            zf[i + 1] = -1.0  # full push cannot carry the arm on: it would stall here
            return zf
    z = zf.copy()
    z[n - 1] = min(z1, zf[n - 1])
    if z1 > zf[n - 1] + 1e-12:
        z[0] = -1.0  # even full push from the start does not reach the goal's speed
        return z
    for i in range(n - 2, -1, -1):
        d = abs(th[i + 1] - th[i])
        w = math.sqrt(2.0 * max(z[i + 1], 0.0))
        ts, _ = spring_torque_and_slope(th[i + 1], P)
        a = s * (ts - s * tmax - s * P[FC0] - P[FV0] * s * w) / inertia
        z[i] = min(zf[i], z[i + 1] - a * d)
        if z[i] <= 0.0 and i > 0:
            z[i] = -1.0  # braking into the goal would need the arm to stop before
            return z
    if z[0] < zf[0] - 1e-12:
        z[0] = -1.0  # the start is too fast to brake into the goal without turning back
    return z


def monotone_speed_profile(fast, x_from, x_to, torque: float, top_speed: float,
                           points: int = PROFILE_POINTS):
    """The fastest one-dof motion from ``x_from`` to ``x_to`` that never turns back, with
    |torque| <= ``torque`` and |speed| <= ``top_speed``, as (angles, speeds), or None.

    Along a motion in one direction s the speed is a function of the angle, and
    z = omega^2 / 2 obeys dz / dtheta = s a(theta, omega, u).  The fastest such motion has,
    at every angle, the largest z that the start can reach (full push, clipped at the top
    speed) and from which full braking still reaches the goal: a forward pass and a
    backward one over ``points`` angles (the classic phase-plane construction of
    time-optimal path parameterization, on the arm's own path).  Where full push cannot
    keep the arm moving (a spring barrier it cannot cross) or the ends move against the
    motion, it returns None.
    """
    x_from, x_to = np.asarray(x_from, dtype=float), np.asarray(x_to, dtype=float)
    s = float(np.sign(x_to[0] - x_from[0]))
    if s == 0.0 or s * x_from[1] < 0.0 or s * x_to[1] < 0.0:
        return None
    th = np.linspace(x_from[0], x_to[0], int(points))
    z = _speed_profile(th, s, 0.5 * x_from[1] ** 2, 0.5 * x_to[1] ** 2,
                       0.5 * top_speed ** 2, float(torque), fast.P)
    if np.any(z < 0.0):
        return None
    return th, s * np.sqrt(2.0 * z)


def profile_duration(th, om) -> float:
    """The time [s] a speed profile (``monotone_speed_profile``) takes: the sum over its
    grid of each step's angle over its mean speed."""
    return float(np.sum(2.0 * np.abs(np.diff(th)) / np.abs(om[1:] + om[:-1])))


def profile_arcs(fast, th, om, s, torque, top_speed):
    """A speed profile (``monotone_speed_profile``) as arcs in order: (+1 or -1 for
    full push or braking, or "hold" at the top speed; the angle where the arc ends)."""
    z = 0.5 * om ** 2
    arcs = []
    for i in range(th.size - 1):
        if abs(om[i]) >= top_speed - 1e-9 and abs(om[i + 1]) >= top_speed - 1e-9:
            kind = "hold"
        else:
            # the profile rises at full push or falls at full braking: which one, from the
            # acceleration it has (the two differ by 2 torque / inertia)
            a = (z[i + 1] - z[i]) / (th[i + 1] - th[i])
            ts = fast.spring_torque(0.5 * (th[i] + th[i + 1]))
            u = fast.P[A1] * a - ts + s * fast.P[FC0] + fast.P[FV0] * 0.5 * (om[i] + om[i + 1])
            kind = 1.0 if u > 0.0 else -1.0
        if arcs and arcs[-1][0] == kind:
            arcs[-1] = (kind, th[i + 1])
        else:
            arcs.append((kind, th[i + 1]))
    return arcs
