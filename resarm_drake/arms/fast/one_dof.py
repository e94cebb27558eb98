"""Compiled one-dof integrator and maximum-effort curve tracer.

``simulate_1dof`` integrates piecewise-constant torques with RK4, locates
the instants where the speed crosses zero (friction switches there; the
integrator never steps across them) and propagates the state-transition
matrix with saltation at those events, which gives the exact derivative of
the end state with respect to each segment's duration.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .kernels import record_capacity, spring_torque_and_slope
from .layout import A1, FC0, FV0
from .results import SimResult


@njit(cache=True)
def _field1(th, om, u, mode, P):
    """Acceleration and its partials for one dof in a fixed friction mode.

    mode: +1 / -1 slipping in that direction (Coulomb -fc*mode), 0 stuck.
    """
    if mode == 0:
        return 0.0, 0.0, 0.0
    ts, dts = spring_torque_and_slope(th, P)
    inv = 1.0 / P[A1]
    a = (ts + u - P[FC0] * mode - P[FV0] * om) * inv
    return a, dts * inv, -P[FV0] * inv


@njit(cache=True)
def _mode_at_rest1(th, u, P):
    """Eq. 5.1 at zero speed: 0 if it sticks, else the direction it slips."""
    ts, _ = spring_torque_and_slope(th, P)
    net = ts + u
    if abs(net) <= P[FC0]:
        return 0
    return 1 if net > 0.0 else -1


@njit(cache=True)
def _start_mode1(th, om, u, P):
    """Friction mode at a state: the sign of the speed, or eq. 5.1 at rest."""
    if om > 0.0:
        return 1
    if om < 0.0:
        return -1
    return _mode_at_rest1(th, u, P)


@njit(cache=True, inline="always")
def _stage1(th, om, u, mode, P, p00, p01, p10, p11, c, kt, kw, q00, q01, q10, q11):
    """One RK4 stage at (th, om) + c (kt, kw) and Phi + c dPhi: the state's derivative there and
    Phi's, dPhi = A Phi with A = [[0, 1], [at, aw]] (c = 0: the first stage)."""
    ths, oms = th + c * kt, om + c * kw
    r00, r01 = p00 + c * q00, p01 + c * q01
    r10, r11 = p10 + c * q10, p11 + c * q11
    a, at, aw = _field1(ths, oms, u, mode, P)
    return oms, a, r10, r11, at * r00 + aw * r10, at * r01 + aw * r11


@njit(cache=True)
def _rk4_1(th, om, u, mode, P, h, p00, p01, p10, p11):
    """One RK4 step of the state and of the state-transition matrix Phi."""
    k1t, k1w, q1_00, q1_01, q1_10, q1_11 = _stage1(th, om, u, mode, P, p00, p01, p10, p11,
                                                   0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    k2t, k2w, q2_00, q2_01, q2_10, q2_11 = _stage1(th, om, u, mode, P, p00, p01, p10, p11,
                                                   0.5 * h, k1t, k1w, q1_00, q1_01, q1_10, q1_11)
    k3t, k3w, q3_00, q3_01, q3_10, q3_11 = _stage1(th, om, u, mode, P, p00, p01, p10, p11,
                                                   0.5 * h, k2t, k2w, q2_00, q2_01, q2_10, q2_11)
    k4t, k4w, q4_00, q4_01, q4_10, q4_11 = _stage1(th, om, u, mode, P, p00, p01, p10, p11,
                                                   h, k3t, k3w, q3_00, q3_01, q3_10, q3_11)
    w = h / 6.0
    thn = th + w * (k1t + 2.0 * k2t + 2.0 * k3t + k4t)
    omn = om + w * (k1w + 2.0 * k2w + 2.0 * k3w + k4w)
    n00 = p00 + w * (q1_00 + 2.0 * q2_00 + 2.0 * q3_00 + q4_00)
    n01 = p01 + w * (q1_01 + 2.0 * q2_01 + 2.0 * q3_01 + q4_01)
    n10 = p10 + w * (q1_10 + 2.0 * q2_10 + 2.0 * q3_10 + q4_10)
    n11 = p11 + w * (q1_11 + 2.0 * q2_11 + 2.0 * q3_11 + q4_11)
    return thn, omn, n00, n01, n10, n11


@njit(cache=True)
def _zero_speed_step(th, om, om_end, u, mode, P, h):
    """RK4 step length in [0, h] (h may be negative: backward) at which the speed is zero.

    Newton on the step length, started from linear interpolation between the
    speeds at the two ends of the step (om, om_end), using the acceleration at
    the trial point as the derivative.
    """
    lo, hi = min(0.0, h), max(0.0, h)
    tau = h * om / (om - om_end) if om != om_end else h
    for _ in range(30):
        tht, omt, _a, _b, _c, _d = _rk4_1(th, om, u, mode, P, tau, 1.0, 0.0, 0.0, 1.0)
        at, _x, _y = _field1(tht, omt, u, mode, P)
        if at == 0.0:
            break
        dtau = -omt / at
        tau = min(max(tau + dtau, lo), hi)
        if abs(dtau) <= 1e-15 * (1.0 + abs(h)):
            break
    return tau


@njit(cache=True)
def simulate_1dof(x0, torques, durations, P, h_max, record, smooth_end=False):
    """Integrate piecewise-constant torques on a one-dof arm.

    Parameters
    ----------
    x0 : (2,) start state [theta, omega].
    torques : (m,) motor torque of each segment [Nm].
    durations : (m,) segment durations [s], >= 0.
    P : packed parameters (``resarm_drake.arms.fast.layout.pack_params``).
    h_max : largest RK4 step [s]; each segment uses ceil(t / h_max) equal steps,
        split at the zero-speed events.
    record : store every step (for plots and checks) when True.
    smooth_end : keep the friction mode of the last segment through a zero
        crossing of the speed (no switch, no saltation).  An optimizer that
        steers *to rest* meets the friction switch exactly at its solution,
        where the end state has a kink; this extension is smooth there and
        exact at the solution itself (the crossing is at the end).  Callers
        must re-check the end state with ``smooth_end=False``.

    Returns
    -------
    A ``SimResult``:
    xf : (2,) end state.
    grad : (2, m) d xf / d duration_i.
    theta_min, theta_max : extreme angles along the trajectory (exact at the
        zero-speed events, where a one-dof angle has its extrema).
    times, states : recorded samples (empty unless ``record``).
    segment_ends : (m, 2) the state at the end of each segment.
    """
    m = torques.shape[0]
    th, om = x0[0], x0[1]
    thmin, thmax = th, th
    # per-segment transition matrices and end vector fields
    seg_phi = np.zeros((m, 2, 2))
    seg_f = np.zeros((m, 2))
    seg_x = np.zeros((m, 2))
    cap = record_capacity(durations, h_max, 8) if record else 0
    times = np.zeros(cap)
    states = np.zeros((cap, 2))
    k = 0
    t_now = 0.0
    if record:
        times[0], states[0, 0], states[0, 1] = 0.0, th, om
        k = 1
    for i in range(m):
        u = torques[i]
        T = durations[i]
        p00, p01, p10, p11 = 1.0, 0.0, 0.0, 1.0
        mode = _start_mode1(th, om, u, P)
        nsteps = int(math.ceil(T / h_max)) if T > 0.0 else 0
        h = T / nsteps if nsteps > 0 else 0.0
        for s in range(nsteps):
            left = h
            while left > 0.0:
                if mode == 0:  # stuck: one dof under a constant torque stays stuck
                    p10, p11 = 0.0, 0.0
                    left = 0.0
                    break
                thn, omn, n00, n01, n10, n11 = _rk4_1(th, om, u, mode, P, left, p00, p01, p10, p11)
                if omn * mode > 0.0 or (smooth_end and i == m - 1):
                    th, om, p00, p01, p10, p11 = thn, omn, n00, n01, n10, n11
                    left = 0.0
                    break
                # the speed reaches zero inside this step: locate the instant
                tau = _zero_speed_step(th, om, omn, u, mode, P, left)
                thn, omn, n00, n01, n10, n11 = _rk4_1(th, om, u, mode, P, tau, p00, p01, p10, p11)
                th, om = thn, 0.0
                a_minus, _x, _y = _field1(th, 0.0, u, mode, P)
                new_mode = _mode_at_rest1(th, u, P)
                a_plus, _x, _y = _field1(th, 0.0, u, new_mode, P)
                # saltation: S = diag(1, a+/a-) for the event surface omega = 0
                ratio = a_plus / a_minus if a_minus != 0.0 else 0.0
                p00, p01, p10, p11 = n00, n01, ratio * n10, ratio * n11
                mode = new_mode
                thmin = min(thmin, th)
                thmax = max(thmax, th)
                left -= tau
                if record and k < cap:
                    times[k], states[k, 0], states[k, 1] = t_now + (h * s + (h - left)), th, om
                    k += 1
                if left <= 1e-15:
                    left = 0.0
            thmin = min(thmin, th)
            thmax = max(thmax, th)
            if record and k < cap:
                times[k], states[k, 0], states[k, 1] = t_now + h * (s + 1), th, om
                k += 1
        t_now += T
        seg_x[i, 0], seg_x[i, 1] = th, om
        seg_phi[i, 0, 0], seg_phi[i, 0, 1], seg_phi[i, 1, 0], seg_phi[i, 1, 1] = p00, p01, p10, p11
        a_end, _x, _y = _field1(th, om, u, mode, P)
        seg_f[i, 0], seg_f[i, 1] = om, a_end
    grad = np.zeros((2, m))
    b00, b01, b10, b11 = 1.0, 0.0, 0.0, 1.0  # product of later transition matrices
    for i in range(m - 1, -1, -1):
        grad[0, i] = b00 * seg_f[i, 0] + b01 * seg_f[i, 1]
        grad[1, i] = b10 * seg_f[i, 0] + b11 * seg_f[i, 1]
        q00, q01, q10, q11 = seg_phi[i, 0, 0], seg_phi[i, 0, 1], seg_phi[i, 1, 0], seg_phi[i, 1, 1]
        b00, b01, b10, b11 = (b00 * q00 + b01 * q10, b00 * q01 + b01 * q11,
                              b10 * q00 + b11 * q10, b10 * q01 + b11 * q11)
    xf = np.array([th, om])
    return SimResult(xf, grad, thmin, thmax, times[:k], states[:k], seg_x)


@njit(cache=True)
def trace_1dof(x0, u, P, h, backward, t_max, th_lo, th_hi, om_bound):
    """Follow the maximum-effort curve of a constant torque through ``x0``.

    Integrates forward (or, with ``backward``, backward) in time from ``x0``
    under torque ``u`` until ``t_max`` or until the state leaves
    [th_lo, th_hi] x [-om_bound, om_bound].  A zero crossing of the speed is
    located and the friction direction flipped there (backward in time the
    arm came from the other direction; forward, the curve ends where the arm
    sticks, which a spring stronger than the motor can make it do).  Returns
    (elapsed times, states), both including x0.
    """
    n_max = int(math.ceil(t_max / h)) + 4
    ts = np.zeros(n_max + 64)
    xs = np.zeros((n_max + 64, 2))
    th, om = x0[0], x0[1]
    hs = -h if backward else h
    mode = _start_mode1(th, om, u, P)
    if om == 0.0:
        if backward:
            a_f, _x, _y = _field1(th, 0.0, u, mode, P)
            # backward from rest the arm came from speeds of sign -sign(a)
            mode = -1 if a_f > 0.0 else 1
    if mode == 0:
        ts[0], xs[0, 0], xs[0, 1] = 0.0, th, om
        return ts[:1], xs[:1]
    ts[0], xs[0, 0], xs[0, 1] = 0.0, th, om
    k = 1
    t = 0.0
    while k < ts.shape[0] and t < t_max:
        thn, omn, _a, _b, _c, _d = _rk4_1(th, om, u, mode, P, hs, 1.0, 0.0, 0.0, 1.0)
        if omn * mode <= 0.0 and om != 0.0:
            tau = _zero_speed_step(th, om, omn, u, mode, P, hs)
            thn, omn, _a, _b, _c, _d = _rk4_1(th, om, u, mode, P, tau, 1.0, 0.0, 0.0, 1.0)
            th, om = thn, 0.0
            t += abs(tau)
            if backward:
                mode = -mode  # backward in time the arm came from the other direction
            else:
                # forward, a spring stronger than the motor can hold the arm (eq. 5.1):
                # the curve ends where it sticks
                mode = _mode_at_rest1(th, u, P)
                if mode == 0:
                    ts[k], xs[k, 0], xs[k, 1] = t, th, om
                    k += 1
                    break
        else:
            th, om = thn, omn
            t += h
        ts[k], xs[k, 0], xs[k, 1] = t, th, om
        k += 1
        if th < th_lo or th > th_hi or abs(om) > om_bound:
            break
    return ts[:k], xs[:k]
