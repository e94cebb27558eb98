"""Compiled two-dof integrator with coupled friction modes and exact duration gradients.

The two-dof counterpart of ``resarm_drake.arms.fast.one_dof.simulate_1dof``.
Piecewise-constant motor torques are integrated with RK4 (steps of at most
``h_max``) in a fixed *friction mode* per motor axis: +1 / -1 slipping in
that direction (Coulomb torque -fc * mode), 0 sticking (the axis speed
``J_j v`` held at zero by a holding torque lambda_j, |lambda_j| <= fc).  A
mode ends at an *event*, located inside the step and never stepped across:

* a slipping axis's speed reaches zero -> the next mode comes from the
  coupled sticking rule (docs/model.md; ``resarm_drake.arms.fast.kernels.acceleration``);
* a sticking axis's holding torque reaches +-fc -> it slips.

In a mode the dynamics are the KKT system

    [ M   -Js^T ] [vdot  ]   [ J^T (u - fv J v - fc*mode + Ts e1) - C(q, v) v ]
    [ Js    0   ] [lambda] = [ 0                                              ]

with Js the rows of J of the sticking axes.  Its Jacobian in closed form
(dM/dq2, dC/dx, dTs/dq1) drives the state-transition matrix Phi, and at each
event Phi is multiplied by the saltation matrix
``S = I + (f+ - f-) grad(g)^T / (grad(g) . f-)``.  The end state's derivative
with respect to segment i's duration is then ``Phi(T, s_i) f_i(x(s_i))``.

The joint extrema are taken over the RK4 steps and events (at most
``h_max`` apart); for each extremum the derivative of its value with
respect to the durations is returned too (envelope theorem: the instant of
the extremum is held fixed within its segment), which is what a program that
imposes the joint limits as constraints needs.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, types

from .kernels import (HOLD_TOLERANCE, acceleration, gravity_two_dof, motor_jacobian,
                      record_capacity, spring_torque_and_slope)
from .layout import A1, C2, FC0, FC1, FV0, FV1, I2P, J00, J01, J10, J11, L1, M2
from .results import TwoDofSimResult

#: Events one RK4 step may hold before the step is taken regardless (counted in the
#: result's ``forced_steps``; a chain that long means the event location broke down).
MAX_EVENTS_PER_STEP = 50
#: Width of the window before the end of the last segment in which ``smooth_end``
#: keeps a slipping mode through a zero crossing of the speed [s].
SMOOTH_END_WINDOW = 0.02


@njit(cache=True)
def _field2_into(x, u, m0, m1, P, f, A, lam, dlam):
    """Fixed-mode field, written into preallocated arrays (no allocation: the hot loop).

    f (4,): state derivative; A (2, 4): d(vdot)/dx (the rows of d f/dx that are
    not constant); lam (2,): holding torques of the sticking axes (0 for
    slipping ones); dlam (2, 4): their derivatives.
    """
    q1, q2, w1, w2 = x[0], x[1], x[2], x[3]
    j00, j01, j10, j11 = P[J00], P[J01], P[J10], P[J11]
    fc0, fc1, fv0, fv1 = P[FC0], P[FC1], P[FV0], P[FV1]
    y0 = j00 * w1 + j01 * w2
    y1 = j10 * w1 + j11 * w2
    ts, dts = spring_torque_and_slope(q1, P)
    a0 = u[0] - fv0 * y0 + ts
    a1 = u[1] - fv1 * y1
    if m0 != 0:
        a0 -= fc0 * m0
    if m1 != 0:
        a1 -= fc1 * m1
    m2, l1, c2, i2 = P[M2], P[L1], P[C2], P[I2P]
    s2, cq = math.sin(q2), math.cos(q2)
    h = m2 * l1 * c2 * s2
    hp = m2 * l1 * c2 * cq
    gr0, gr1, dg00, dg01, dg1 = gravity_two_dof(q1, q2, P)
    r0 = j00 * a0 + j10 * a1 + h * (2.0 * w1 * w2 + w2 * w2) + gr0
    r1 = j01 * a0 + j11 * a1 - h * w1 * w1 + gr1
    M00 = P[A1] + i2 + m2 * (l1 * l1 + c2 * c2 + 2.0 * l1 * c2 * cq)
    M01 = i2 + m2 * (c2 * c2 + l1 * c2 * cq)
    M11 = i2 + m2 * c2 * c2
    det = M00 * M11 - M01 * M01
    i00, i01, i11 = M11 / det, -M01 / det, M00 / det
    f[0], f[1] = w1, w2
    lam[0], lam[1] = 0.0, 0.0
    # d rhs / d x columns (g0[c], g1[c]) before the dM/dq2 term, kept in the rows of dlam
    # (no allocation in the hot loop); each branch reads a column before it writes it
    g0 = dlam[0]
    g1 = dlam[1]
    g0[0], g1[0] = j00 * dts + dg00, j01 * dts + dg1
    g0[1], g1[1] = hp * (2.0 * w1 * w2 + w2 * w2) + dg01, -hp * w1 * w1 + dg1
    g0[2] = -(j00 * fv0 * j00 + j10 * fv1 * j10) + 2.0 * h * w2
    g0[3] = -(j00 * fv0 * j01 + j10 * fv1 * j11) + h * (2.0 * w1 + 2.0 * w2)
    g1[2] = -(j01 * fv0 * j00 + j11 * fv1 * j10) - 2.0 * h * w1
    g1[3] = -(j01 * fv0 * j01 + j11 * fv1 * j11)
    if m0 != 0 and m1 != 0:
        v0 = i00 * r0 + i01 * r1
        v1 = i01 * r0 + i11 * r1
        f[2], f[3] = v0, v1
        g0[1] -= -2.0 * h * v0 - h * v1
        g1[1] -= -h * v0
        for c in range(4):
            a = g0[c]
            b = g1[c]
            A[0, c] = i00 * a + i01 * b
            A[1, c] = i01 * a + i11 * b
            dlam[0, c] = 0.0
            dlam[1, c] = 0.0
        return
    if m0 == 0 and m1 == 0:
        # both held: vdot = 0, J^T lam = -rhs
        jd = j00 * j11 - j01 * j10
        # lam = -J^{-T} r:  J^T = [[j00, j10], [j01, j11]]
        lam[0] = -(j11 * r0 - j10 * r1) / jd
        lam[1] = -(-j01 * r0 + j00 * r1) / jd
        f[2], f[3] = 0.0, 0.0
        for c in range(4):
            a = g0[c]
            b = g1[c]
            A[0, c] = 0.0
            A[1, c] = 0.0
            dlam[0, c] = -(j11 * a - j10 * b) / jd
            dlam[1, c] = -(-j01 * a + j00 * b) / jd
        return
    # one axis held (index jh, row (p0, p1) of J): M vdot - p lam = rhs, p . vdot = 0
    jh = 0 if m0 == 0 else 1
    p0 = j00 if jh == 0 else j10
    p1 = j01 if jh == 0 else j11
    mp0 = i00 * p0 + i01 * p1
    mp1 = i01 * p0 + i11 * p1
    pmp = p0 * mp0 + p1 * mp1
    b0 = i00 * r0 + i01 * r1
    b1 = i01 * r0 + i11 * r1
    lm = -(p0 * b0 + p1 * b1) / pmp
    v0 = b0 + mp0 * lm
    v1 = b1 + mp1 * lm
    f[2], f[3] = v0, v1
    lam[jh] = lm
    g0[1] -= -2.0 * h * v0 - h * v1
    g1[1] -= -h * v0
    for c in range(4):
        a = g0[c]
        b = g1[c]
        e0 = i00 * a + i01 * b
        e1 = i01 * a + i11 * b
        dl = -(p0 * e0 + p1 * e1) / pmp
        A[0, c] = e0 + mp0 * dl
        A[1, c] = e1 + mp1 * dl
        dlam[jh, c] = dl
        dlam[1 - jh, c] = 0.0


@njit(cache=True)
def _mode_consistent(x, u, m0, m1, r0, r1, P, f, A, lam, dlam):
    """Whether fixed mode (m0, m1) is consistent at x for the axes at rest (r0, r1): a held
    axis needs |lambda| <= fc (1 + HOLD_TOLERANCE), a slipping one an acceleration along
    its sign."""
    _field2_into(x, u, m0, m1, P, f, A, lam, dlam)
    for j in range(2):
        if not (r0 if j == 0 else r1):
            continue
        mj = m0 if j == 0 else m1
        if mj == 0:
            fc = P[FC0] if j == 0 else P[FC1]
            if abs(lam[j]) > fc * (1.0 + HOLD_TOLERANCE):
                return False
        else:
            acc = (P[J00] * f[2] + P[J01] * f[3]) if j == 0 else (P[J10] * f[2] + P[J11] * f[3])
            if acc * mj <= 0.0:
                return False
    return True


@njit(cache=True)
def _choose_mode2(x, u, P, wk):
    """Mode per axis: the sign of a moving axis's speed; the coupled rule at rest.

    The rule of ``resarm_drake.arms.fast.kernels.acceleration`` (splits of the resting
    axes, most sticking first, slipping signs + before -) written for two axes with the
    closed-form fixed-mode field (``_field2_into``, into the scratch arrays ``wk``)
    instead of a dense solve per split: a mode choice at rest is a few hundred
    nanoseconds instead of microseconds (it is made at every friction event).
    """
    y0 = P[J00] * x[2] + P[J01] * x[3]
    y1 = P[J10] * x[2] + P[J11] * x[3]
    m0 = 1 if y0 > 0.0 else (-1 if y0 < 0.0 else 0)
    m1 = 1 if y1 > 0.0 else (-1 if y1 < 0.0 else 0)
    r0 = m0 == 0 and P[FC0] > 0.0
    r1 = m1 == 0 and P[FC1] > 0.0
    # an axis at rest without Coulomb friction is never held: its mode (+1 for now; the
    # field does not depend on it) is the sign of its acceleration, set below
    free0 = m0 == 0 and not r0
    free1 = m1 == 0 and not r1
    if free0:
        m0 = 1
    if free1:
        m1 = 1
    f, A, lam, dlam = wk[0][0], wk[1][0], wk[2], wk[3]
    found = not (r0 or r1)
    if r0 and r1:
        # most sticking first: both held; one held (axis 0, then 1), the other slipping
        # + then -; both slipping (+ +, - +, + -, - -)
        for a0, a1 in ((0, 0), (0, 1), (0, -1), (1, 0), (-1, 0),
                       (1, 1), (-1, 1), (1, -1), (-1, -1)):
            if _mode_consistent(x, u, a0, a1, True, True, P, f, A, lam, dlam):
                m0, m1, found = a0, a1, True
                break
    elif r0 or r1:
        for sgn in (0, 1, -1):
            a0 = sgn if r0 else m0
            a1 = sgn if r1 else m1
            if _mode_consistent(x, u, a0, a1, r0, r1, P, f, A, lam, dlam):
                m0, m1, found = a0, a1, True
                break
    if not found:
        raise RuntimeError("no consistent friction state")
    if free0 or free1:
        _field2_into(x, u, m0, m1, P, f, A, lam, dlam)
        if free0:
            m0 = 1 if P[J00] * f[2] + P[J01] * f[3] > 0.0 else -1
        if free1:
            m1 = 1 if P[J10] * f[2] + P[J11] * f[3] > 0.0 else -1
    mode = np.empty(2, dtype=np.int64)
    mode[0], mode[1] = m0, m1
    return mode


@njit(cache=True)
def _choose_mode2_dense(x, u, P):
    """``_choose_mode2`` by ``resarm_drake.arms.fast.kernels.acceleration`` (the dense rule
    for any number of axes); kept as the reference the closed form is tested against."""
    J = motor_jacobian(P)
    mode = np.zeros(2, dtype=np.int64)
    y0 = J[0, 0] * x[2] + J[0, 1] * x[3]
    y1 = J[1, 0] * x[2] + J[1, 1] * x[3]
    ys = (y0, y1)
    need = False
    for j in range(2):
        if ys[j] > 0.0:
            mode[j] = 1
        elif ys[j] < 0.0:
            mode[j] = -1
        else:
            need = True
    if need:
        vdot, _fr, stuck = acceleration(x, u, P, 0.0)
        for j in range(2):
            if ys[j] == 0.0:
                if stuck[j] > 0.5:
                    mode[j] = 0
                else:
                    acc = J[j, 0] * vdot[0] + J[j, 1] * vdot[1]
                    mode[j] = 1 if acc > 0.0 else -1
    return mode


@njit(cache=True)
def _work():
    """Scratch arrays for ``_rk4_2`` (allocated once per simulation)."""
    return (np.empty((4, 4)), np.empty((4, 2, 4)), np.empty(2), np.empty((2, 4)), np.empty(4),
            np.empty((4, 4, 4)), np.empty((4, 4)))


@njit(cache=True)
def _rk4_2(x, Phi, u, mode, P, h, with_phi, wk=None):
    """One RK4 step of the state (and of Phi when ``with_phi``); returns new arrays."""
    if wk is None:
        wk = _work()
    f, Ab, lam, dlam, xs, Ks, Pt = wk
    m0, m1 = mode[0], mode[1]
    for st in range(4):
        c = 0.0 if st == 0 else (1.0 if st == 3 else 0.5)
        for r in range(4):
            xs[r] = x[r] if st == 0 else x[r] + c * h * f[st - 1, r]
        _field2_into(xs, u, m0, m1, P, f[st], Ab[st], lam, dlam)
    xn = np.empty(4)
    w = h / 6.0
    for r in range(4):
        xn[r] = x[r] + w * (f[0, r] + 2.0 * f[1, r] + 2.0 * f[2, r] + f[3, r])
    if not with_phi:
        return xn, Phi
    # Phi' = A Phi with A = [[0, I], [Ab]]
    for st in range(4):
        c = 0.0 if st == 0 else (1.0 if st == 3 else 0.5)
        for r in range(4):
            for cc in range(4):
                Pt[r, cc] = Phi[r, cc] if st == 0 else Phi[r, cc] + c * h * Ks[st - 1, r, cc]
        for cc in range(4):
            Ks[st, 0, cc] = Pt[2, cc]
            Ks[st, 1, cc] = Pt[3, cc]
            for r in range(2):
                acc = 0.0
                for kk in range(4):
                    acc += Ab[st, r, kk] * Pt[kk, cc]
                Ks[st, 2 + r, cc] = acc
    Pn = np.empty((4, 4))
    for r in range(4):
        for cc in range(4):
            Pn[r, cc] = Phi[r, cc] + w * (Ks[0, r, cc] + 2.0 * Ks[1, r, cc] + 2.0 * Ks[2, r, cc]
                                          + Ks[3, r, cc])
    return xn, Pn


@njit(cache=True)
def _event_value(x, u, mode, P, j):
    """Event function of axis j in ``mode``: its speed along the slip (slipping) or
    fc (1 + HOLD_TOLERANCE) - |lambda| (sticking).

    Positive while the mode holds.
    """
    if mode[j] != 0:
        if j == 0:
            return (P[J00] * x[2] + P[J01] * x[3]) * mode[j]
        return (P[J10] * x[2] + P[J11] * x[3]) * mode[j]
    f = np.empty(4)
    Ab = np.empty((2, 4))
    lam = np.empty(2)
    dlam = np.empty((2, 4))
    _field2_into(x, u, mode[0], mode[1], P, f, Ab, lam, dlam)
    fc = P[FC0] if j == 0 else P[FC1]
    return fc * (1.0 + HOLD_TOLERANCE) - abs(lam[j])


@njit(cache=True)
def _first_event(x, xn, u, mode, P, h):
    """Axis whose event function turns non-positive at the step end (-1 if none)."""
    best, jbest = 1e300, -1
    for j in range(2):
        g = _event_value(xn, u, mode, P, j)
        if g <= 0.0:
            g0 = _event_value(x, u, mode, P, j)
            # fraction of the step by linear interpolation: the earliest event wins
            frac = g0 / (g0 - g) if g0 > g else 0.0
            if frac < best:
                best, jbest = frac, j
    return jbest


@njit(cache=True)
def _event_rate(x, u, mode, P, j, wk):
    """Event function of axis j (``_event_value``) and its time derivative along the
    flow of ``mode``: one field evaluation, into the scratch arrays ``wk``."""
    f, Ab, lam, dlam = wk[0][0], wk[1][0], wk[2], wk[3]
    _field2_into(x, u, mode[0], mode[1], P, f, Ab, lam, dlam)
    if mode[j] != 0:
        r0 = P[J00] if j == 0 else P[J10]
        r1 = P[J01] if j == 0 else P[J11]
        return (r0 * x[2] + r1 * x[3]) * mode[j], (r0 * f[2] + r1 * f[3]) * mode[j]
    fc = P[FC0] if j == 0 else P[FC1]
    s = 1.0 if lam[j] >= 0.0 else -1.0
    rate = 0.0
    for c in range(4):
        rate += dlam[j, c] * f[c]
    return fc * (1.0 + HOLD_TOLERANCE) - abs(lam[j]), -s * rate


@njit(cache=True)
def _hermite_root(g0, g1, d0, d1):
    """Root in (0, 1) of the cubic Hermite interpolant with values g0 > 0 >= g1 and slopes
    d0, d1 (per unit of the interval) at 0 and 1; the secant root when it fails."""
    s = g0 / (g0 - g1)
    for _ in range(8):
        s2, s3 = s * s, s * s * s
        p = ((2 * s3 - 3 * s2 + 1) * g0 + (s3 - 2 * s2 + s) * d0 + (-2 * s3 + 3 * s2) * g1
             + (s3 - s2) * d1)
        dp = ((6 * s2 - 6 * s) * g0 + (3 * s2 - 4 * s + 1) * d0 + (-6 * s2 + 6 * s) * g1
              + (3 * s2 - 2 * s) * d1)
        if dp == 0.0:
            break
        sn = s - p / dp
        if not (0.0 < sn < 1.0):
            return g0 / (g0 - g1)
        if abs(sn - s) < 1e-12:
            return sn
        s = sn
    return s


#: Event location: the bracket [a, b] around an event is closed to this width [s] (times
#: 1 + h).
LOCATE_TOLERANCE = 1e-15


@njit(cache=True)
def _locate(x, xb, u, mode, P, h, j, wk, coarse=False):
    """Step length in (0, h] at which axis j's event function is zero.

    ``xb`` is the RK4 step of length h from x (where the event function is
    <= 0).  The first trial point is the root of the cubic Hermite
    interpolant of the event function over the step (its values and rates at
    both ends), then Newton steps on the RK4 map from x (the rate from one
    field evaluation), each kept inside the bracket (an Illinois regula falsi
    step where Newton would leave it), until the bracket is narrower than
    ``LOCATE_TOLERANCE`` (1 + h).  Typically two or three RK4 steps
    instead of six to eight by regula falsi alone.  Returns the end of the
    bracket where the event has happened (g <= 0).

    ``coarse``: return the Hermite root itself, without an RK4 step (the event is
    then placed to within the interpolant's error, not on it; the screen's use).
    """
    a, b = 0.0, h
    ga, da = _event_rate(x, u, mode, P, j, wk)
    if ga <= 0.0:
        if not (ga == 0.0 and da > 0.0):
            return 0.0
        # the mode starts on its own event surface and moves into the mode (an axis that
        # slips from rest): its event is the later return to zero.  Open the bracket at the
        # first of h/2, h/4, ... where the event function is positive (none: at once)
        c = h
        opened = False
        for _ in range(60):
            c *= 0.5
            xc, _p = _rk4_2(x, wk[6], u, mode, P, c, False, wk)
            gc, dc = _event_rate(xc, u, mode, P, j, wk)
            if gc > 0.0:
                a, ga, da = c, gc, dc
                opened = True
                break
        if not opened:
            return 0.0
    gb, db = _event_rate(xb, u, mode, P, j, wk)
    tol = LOCATE_TOLERANCE * (1.0 + h)
    w = b - a
    c = a + w * _hermite_root(ga, gb, da * w, db * w)
    if coarse:
        return c if a < c < b else b
    side = 0
    for _ in range(80):
        if not (a < c < b):
            c = b - gb * (b - a) / (gb - ga) if gb != ga else 0.5 * (a + b)
            if not (a < c < b):
                c = 0.5 * (a + b)
        xc, _p = _rk4_2(x, wk[6], u, mode, P, c, False, wk)
        gc, dc = _event_rate(xc, u, mode, P, j, wk)
        if gc > 0.0:
            a, ga = c, gc
            if side == -1:
                gb *= 0.5
            side = -1
        else:
            b, gb = c, gc
            if side == 1:
                ga *= 0.5
            side = 1
        if b - a <= tol or gc == 0.0:
            break
        # Newton from c, nudged a little past the root so that the next point lands on
        # the other side of it and closes the bracket
        if dc != 0.0:
            c = c - gc / dc + (0.4 * tol if gc > 0.0 else -0.4 * tol)
        else:
            c = -1.0  # no rate: a regula falsi step
    return b


@njit(cache=True)
def _project_rest(x, P, j):
    """Set motor axis j's speed exactly to zero (least-change projection of v)."""
    r0 = P[J00] if j == 0 else P[J10]
    r1 = P[J01] if j == 0 else P[J11]
    y = r0 * x[2] + r1 * x[3]
    nn = r0 * r0 + r1 * r1
    out = x.copy()
    out[2] -= r0 * y / nn
    out[3] -= r1 * y / nn
    return out


@njit(cache=True)
def _saltation_apply(x, u, mode_old, mode_new, P, j, Phi, wk):
    """Phi after an event of axis j from ``mode_old`` to ``mode_new``: S Phi with the
    saltation matrix S = I + (f+ - f-) g^T / (g^T f-) (g the event function's gradient),
    applied as a rank-one update into a new array (scratch arrays ``wk``)."""
    fp, fm = wk[0][1], wk[0][0]
    # the old mode's field last: its holding torques and their derivatives (left in wk[2],
    # wk[3]) give the event function's gradient
    _field2_into(x, u, mode_new[0], mode_new[1], P, fp, wk[1][1], wk[2], wk[3])
    _field2_into(x, u, mode_old[0], mode_old[1], P, fm, wk[1][0], wk[2], wk[3])
    lam, dlam = wk[2], wk[3]
    g = wk[4]
    if mode_old[j] != 0:
        g[0], g[1] = 0.0, 0.0
        g[2] = P[J00] if j == 0 else P[J10]
        g[3] = P[J01] if j == 0 else P[J11]
    else:
        s = 1.0 if lam[j] >= 0.0 else -1.0
        for c in range(4):
            g[c] = s * dlam[j, c]
    den = 0.0
    for c in range(4):
        den += g[c] * fm[c]
    out = Phi.copy()
    if den != 0.0:
        for c in range(4):
            gp = 0.0
            for k in range(4):
                gp += g[k] * Phi[k, c]
            gp /= den
            for r in range(4):
                out[r, c] += (fp[r] - fm[r]) * gp
    return out


@njit(cache=True)
def _track_extrema(x, seg, Phi, qmin, qmax, ext_seg, ext_phi, ext_f0):
    """Update the joint extrema with state x (segment ``seg``, partial Phi there)."""
    for jj in range(2):
        if x[jj] < qmin[jj]:
            qmin[jj] = x[jj]
            ext_seg[jj], ext_phi[jj], ext_f0[jj] = seg, Phi, 0.0
        if x[jj] > qmax[jj]:
            qmax[jj] = x[jj]
            ext_seg[2 + jj], ext_phi[2 + jj], ext_f0[2 + jj] = seg, Phi, 0.0


@njit(cache=True)
def _matmul4(A, B, out):
    """out = A @ B for 4x4 arrays (out distinct from A and B)."""
    for r in range(4):
        for c in range(4):
            acc = 0.0
            for k in range(4):
                acc += A[r, k] * B[k, c]
            out[r, c] = acc


#: the one signature ``_simulate_2dof_impl`` is compiled for: its callers pass flags
#: that are constants in some places and variables in others, and every such mix would
#: otherwise compile its own copy of the integrator (seconds each on a fresh install)
_VEC = types.Array(types.float64, 1, "C")
_IMPL_SIGNATURE = (_VEC, types.Array(types.float64, 2, "C"), _VEC, _VEC, types.float64,
                   types.boolean, types.boolean, types.boolean, types.boolean, types.boolean)


@njit(_IMPL_SIGNATURE, cache=True)
def _simulate_2dof_impl(x0, torques, durations, P, h_max, record, smooth_end, with_phi, rec_phi,
                        coarse_events):
    """``simulate_2dof`` (same arguments; its fields as a plain tuple, the segment ends
    and the forced steps last); with ``rec_phi``
    (and ``record``) also each recorded sample's segment and partial transition matrix
    (from its segment's start), the per-segment transition matrices and end fields, for
    ``simulate_2dof_sensitivity``.
    """
    m = torques.shape[0]
    x = x0.copy()
    qmin = x[:2].copy()
    qmax = x[:2].copy()
    seg_phi = np.zeros((m, 4, 4))
    seg_f = np.zeros((m, 4))
    seg_x = np.zeros((m, 4))
    # for each extremum: segment index and the partial Phi there (from that segment's start)
    ext_seg = np.zeros(4, dtype=np.int64)
    ext_phi = np.zeros((4, 4, 4))
    ext_f0 = np.zeros(4)  # 1 when the extremum is the start state itself
    for e in range(4):
        ext_seg[e] = -1
        ext_f0[e] = 1.0
    cap = record_capacity(durations, h_max, 16) if record else 0
    times = np.zeros(cap)
    states = np.zeros((cap, 4))
    ncap = cap if rec_phi else 0
    rec_seg = np.full(ncap, -1, dtype=np.int64)
    rec_Phi = np.zeros((ncap, 4, 4))
    k = 0
    if record:
        states[0] = x
        k = 1
    t_now = 0.0
    n_events = 0
    forced = 0
    wk = _work()
    for i in range(m):
        u = torques[i].copy()
        T = durations[i]
        Phi = np.eye(4)
        mode = _choose_mode2(x, u, P, wk)
        nsteps = int(math.ceil(T / h_max)) if T > 0.0 else 0
        h = T / nsteps if nsteps > 0 else 0.0
        t_seg = 0.0
        for s in range(nsteps):
            left = h
            guard = 0
            while left > 0.0:
                guard += 1
                if mode[0] == 0 and mode[1] == 0:
                    # both axes held: the arm stays at rest unless a holding torque exceeds fc
                    jb = _first_event(x, x, u, mode, P, left)
                    if jb < 0:
                        for r in range(4):
                            for c in range(4):
                                if r >= 2:
                                    Phi[r, c] = 0.0
                        t_seg += left
                        left = 0.0
                        break
                xn, Pn = _rk4_2(x, Phi, u, mode, P, left, with_phi, wk)
                jb = _first_event(x, xn, u, mode, P, left)
                in_window = smooth_end and i == m - 1 and (t_seg + left) > T - SMOOTH_END_WINDOW
                if jb >= 0 and in_window and mode[jb] != 0:
                    jb = -1
                if jb < 0 or guard > MAX_EVENTS_PER_STEP:
                    if jb >= 0:
                        forced += 1  # the step is taken across an event it could not resolve
                    x, Phi = xn, Pn
                    for jj in range(2):
                        if mode[jj] == 0:  # keep a held axis exactly at rest (rounding)
                            x = _project_rest(x, P, jj)
                    t_seg += left
                    left = 0.0
                    break
                tau = _locate(x, xn, u, mode, P, left, jb, wk, coarse_events)
                xn, Pn = _rk4_2(x, Phi, u, mode, P, tau, with_phi, wk)
                # the axis whose speed reached zero and every held axis are set exactly at
                # rest (rounding of the step); both at rest: v = 0
                r0 = mode[0] == 0 or jb == 0
                r1 = mode[1] == 0 or jb == 1
                if r0 and r1:
                    xn = xn.copy()
                    xn[2], xn[3] = 0.0, 0.0
                elif r0 or r1:
                    xn = _project_rest(xn, P, 0 if r0 else 1)
                new_mode = _choose_mode2(xn, u, P, wk)
                if mode[jb] == 0 and new_mode[jb] == 0:
                    # at the located instant the rule still holds it (|lambda| = fc within
                    # rounding): release it in the direction the holding torque gives way
                    _field2_into(xn, u, mode[0], mode[1], P, wk[0][0], wk[1][0], wk[2], wk[3])
                    new_mode[jb] = -1 if wk[2][jb] > 0.0 else 1
                if with_phi:
                    Pn = _saltation_apply(xn, u, mode, new_mode, P, jb, Pn, wk)
                x, Phi, mode = xn, Pn, new_mode
                n_events += 1
                t_seg += tau
                left -= tau
                _track_extrema(x, i, Phi, qmin, qmax, ext_seg, ext_phi, ext_f0)
                if record and k < cap:
                    times[k], states[k] = t_now + t_seg, x
                    if rec_phi:
                        rec_seg[k], rec_Phi[k] = i, Phi
                    k += 1
                if left <= 1e-15:
                    left = 0.0
            _track_extrema(x, i, Phi, qmin, qmax, ext_seg, ext_phi, ext_f0)
            if record and k < cap:
                times[k], states[k] = t_now + h * (s + 1), x
                if rec_phi:
                    rec_seg[k], rec_Phi[k] = i, Phi
                k += 1
        t_now += T
        seg_phi[i] = Phi
        seg_x[i] = x
        _field2_into(x, u, mode[0], mode[1], P, seg_f[i], wk[1][0], wk[2], wk[3])
    grad = np.zeros((4, m))
    ext_grad = np.zeros((4, m))
    if with_phi:
        # d xf / d t_i = (Phi_{m-1} ... Phi_{i+1}) f_i: B is the product of later
        # transition matrices (4x4 loops: no BLAS call per product)
        B = np.eye(4)
        Bn = np.empty((4, 4))
        for i in range(m - 1, -1, -1):
            for r in range(4):
                acc = 0.0
                for c in range(4):
                    acc += B[r, c] * seg_f[i, c]
                grad[r, i] = acc
            if i > 0:
                _matmul4(B, seg_phi[i], Bn)
                B, Bn = Bn, B
        row = np.empty(4)
        rown = np.empty(4)
        for e in range(4):
            kseg = ext_seg[e]
            if ext_f0[e] > 0.5 or kseg < 0:
                continue
            # only the extremum's own joint row of the product is needed
            jj = e % 2
            for c in range(4):
                row[c] = ext_phi[e, jj, c]
            for i in range(kseg - 1, -1, -1):
                acc = 0.0
                for c in range(4):
                    acc += row[c] * seg_f[i, c]
                ext_grad[e, i] = acc
                for c in range(4):
                    acc = 0.0
                    for kk in range(4):
                        acc += row[kk] * seg_phi[i, kk, c]
                    rown[c] = acc
                row, rown = rown, row
    return (x, grad, qmin, qmax, ext_grad, times[:k], states[:k], n_events,
            rec_seg[:min(k, ncap)], rec_Phi[:min(k, ncap)], seg_phi, seg_f, seg_x, forced)


@njit(cache=True)
def simulate_2dof(x0, torques, durations, P, h_max, record, smooth_end=False, with_phi=True,
                  coarse_events=False):
    """Integrate piecewise-constant motor torques on the two-dof arm.

    Parameters
    ----------
    x0 : (4,) start state [q1, q2, w1, w2].
    torques : (m, 2) motor torques of each segment [Nm].
    durations : (m,) segment durations [s], >= 0.
    P : packed parameters (``resarm_drake.arms.fast.pack_params``).
    h_max : largest RK4 step [s].
    record : store every step and event when True.
    smooth_end : in the last ``SMOOTH_END_WINDOW`` seconds of the last
        segment keep a slipping mode through a zero crossing of its speed (an
        optimizer steering to rest meets those switches exactly at its
        solution; the extension is smooth there).  Re-check with False.
    with_phi : propagate the state-transition matrix (gradients); False saves
        only about an eighth of a simulation (measured 1.14-1.16x at 20 ms and 1 ms
        steps): the field evaluations dominate.
    coarse_events : place each friction event at the root of the cubic Hermite
        interpolant of its event function over the step, without locating it by
        further RK4 steps (``_locate``).  About a fifth cheaper on bang-bang
        candidates, and not exact: for the two-dof screen only, whose points are
        refined at full accuracy before they are used.

    Returns
    -------
    A ``TwoDofSimResult``:
    xf : (4,) end state.
    grad : (4, m) d xf / d duration_i (zeros unless ``with_phi``).
    qmin, qmax : (2,) joint extrema over steps and events.
    ext_grad : (4, m) derivatives of [qmin1, qmin2, qmax1, qmax2] w.r.t. the durations.
    times, states : recorded samples (empty unless ``record``).
    n_events : number of friction events.
    segment_ends : (m, 4) the state at the end of each segment.
    forced_steps : steps taken across an event after ``MAX_EVENTS_PER_STEP`` events
        within one step (0 unless the event location broke down: a diagnostic).
    """
    r = _simulate_2dof_impl(x0, torques, durations, P, h_max, record, smooth_end, with_phi, False,
                            coarse_events)
    return TwoDofSimResult(r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[12], r[13])


@njit(cache=True)
def simulate_2dof_sensitivity(x0, torques, durations, P, h_max, smooth_end=False):
    """Recorded samples with their derivatives with respect to the segment durations.

    Returns (xf, grad, times (k,), states (k, 4), seg (k,), dstates (k, 4, m)):
    ``seg[j]`` is the segment sample j lies in (-1 for the start state) and
    ``dstates[j, :, i]`` the derivative of sample j with respect to duration i,
    the sample held at its offset within its segment (envelope theorem: an
    extremum of a smooth function of the state over a segment moves with the
    earlier durations only).  The last sample of a segment moves with that
    segment's own duration too (d x / d t_i = f there).  Samples are at most
    ``h_max`` apart, plus every friction event.
    """
    r = _simulate_2dof_impl(x0, torques, durations, P, h_max, True, smooth_end, True, True, False)
    xf, grad, times, states = r[0], r[1], r[5], r[6]
    seg, Phis, seg_phi, seg_f = r[8], r[9], r[10], r[11]
    k = states.shape[0]
    m = torques.shape[0]
    dX = np.zeros((k, 4, m))
    for j in range(k):
        i = seg[j]
        if i < 0:
            continue
        if j == k - 1 or seg[j + 1] != i:
            dX[j, :, i] = seg_f[i]  # the segment's end state moves with its own duration
        V = Phis[j].copy()
        for jj in range(i - 1, -1, -1):
            dX[j, :, jj] = V @ seg_f[jj]
            V = V @ seg_phi[jj]
    return xf, grad, times, states, seg, dX
