"""Compiled closed-form dynamics (numba) for the steering hot loops.

The closed form is the same model as :class:`~resarm_drake.arms.model.ArmModel`
(MultibodyPlant + spring + friction with the sticking rule); ``tests/
test_fast.py`` checks them equal to 1e-9 relative on random states.

Closed forms (planar, z joints, relative angles, link i with mass m_i,
com distance c_i, com inertia I_i):

* one dof: ``M = I1 + m1 c1^2 + Ir n1^2``, no bias term.
* two dof (motor 2's rotor inertia folded into I2', docs/model.md):
  ``M11 = A1 + I2' + m2 (l1^2 + c2^2 + 2 l1 c2 cos q2)``,
  ``M12 = I2' + m2 (c2^2 + l1 c2 cos q2)``, ``M22 = I2' + m2 c2^2``,
  ``C v = h [-(2 w1 w2 + w2^2), w1^2]`` with ``h = m2 l1 c2 sin q2``.

The parameters travel as one float array (see :func:`pack_params`).
:func:`simulate_1dof` integrates piecewise-constant torques with RK4, locates
the instants where the speed crosses zero (friction switches there; the
integrator never steps across them) and propagates the state-transition
matrix with saltation at those events, which gives the exact derivative of
the end state with respect to each segment's duration.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .params import ArmParams

# layout of the packed parameter vector
NDOF, HAS_SPRING = 0, 1
SP_R1, SP_R2, SP_RATIO, SP_DL, SP_D, SP_K, SP_L0, SP_F0 = range(2, 10)
FC0, FV0, FC1, FV1 = range(10, 14)
TMAX0, TMAX1 = 14, 15
A1, I2P, M2, L1, C2 = range(16, 21)  # A1: link 1 + rotor 1 about joint 1
J00, J01, J10, J11 = range(21, 25)
NPARAMS = 25


def pack_params(p: ArmParams) -> np.ndarray:
    """Pack an :class:`ArmParams` into the float vector the compiled code reads."""
    v = np.zeros(NPARAMS)
    v[NDOF] = p.ndof
    if p.spring is not None:
        s = p.spring
        v[HAS_SPRING] = 1.0
        v[SP_R1:SP_F0 + 1] = [s.r1, s.r2, s.ratio, s.dl, s.d, s.k, s.l0, s.f0]
    v[FC0], v[FV0] = p.friction[0].coulomb, p.friction[0].viscous
    v[TMAX0] = p.motors[0].max_torque
    l1 = p.links[0]
    v[A1] = l1.inertia_com + l1.mass * l1.com_distance**2 + p.motors[0].reflected_inertia
    v[J00] = p.motor_jacobian[0][0]
    if p.ndof == 2:
        l2 = p.links[1]
        v[FC1], v[FV1] = p.friction[1].coulomb, p.friction[1].viscous
        v[TMAX1] = p.motors[1].max_torque
        v[I2P] = l2.inertia_com + p.motors[1].reflected_inertia
        v[M2], v[L1], v[C2] = l2.mass, l1.length, l2.com_distance
        v[J01], v[J10], v[J11] = p.motor_jacobian[0][1], p.motor_jacobian[1][0], p.motor_jacobian[1][1]
    elif p.ndof != 1:
        raise ValueError("the compiled path supports one- and two-dof arms")
    return v


@njit(cache=True)
def spring_torque_and_slope(theta, P):
    """Spring torque Ts(theta) [Nm] and dTs/dtheta [Nm/rad]; zeros without spring."""
    if P[HAS_SPRING] == 0.0:
        return 0.0, 0.0
    r1, r2, R = P[SP_R1], P[SP_R2], P[SP_RATIO]
    sR, cR = math.sin(R * theta), math.cos(R * theta)
    s1, c1 = math.sin(theta), math.cos(theta)
    a = P[SP_DL] + r1 + r2 - r2 * cR - r1 * c1
    b = r2 * sR + r1 * s1
    da = R * r2 * sR + r1 * s1
    db = R * r2 * cR + r1 * c1
    dda = R * R * r2 * cR + r1 * c1
    ddb = -R * R * r2 * sR - r1 * s1
    L = math.sqrt(a * a + b * b)
    g = a * da + b * db  # L dL/dtheta
    dg = da * da + a * dda + db * db + b * ddb
    tension = P[SP_F0] + P[SP_K] * (L + P[SP_D] - P[SP_L0])
    ts = -tension * g / L
    dts = -(P[SP_K] * g * g / (L * L) + tension * (dg / L - g * g / (L * L * L)))
    return ts, dts


@njit(cache=True)
def mass_matrix(q, P):
    """M(q) [kg m^2], shape (n, n)."""
    n = int(P[NDOF])
    M = np.empty((n, n))
    if n == 1:
        M[0, 0] = P[A1]
        return M
    m2, l1, c2, i2 = P[M2], P[L1], P[C2], P[I2P]
    cq = math.cos(q[1])
    M[0, 0] = P[A1] + i2 + m2 * (l1 * l1 + c2 * c2 + 2.0 * l1 * c2 * cq)
    M[0, 1] = i2 + m2 * (c2 * c2 + l1 * c2 * cq)
    M[1, 0] = M[0, 1]
    M[1, 1] = i2 + m2 * c2 * c2
    return M


@njit(cache=True)
def bias_term(q, v, P):
    """C(q, v) v [Nm], shape (n,)."""
    n = int(P[NDOF])
    c = np.zeros(n)
    if n == 2:
        h = P[M2] * P[L1] * P[C2] * math.sin(q[1])
        c[0] = -h * (2.0 * v[0] * v[1] + v[1] * v[1])
        c[1] = h * v[0] * v[0]
    return c


@njit(cache=True)
def motor_jacobian(P):
    n = int(P[NDOF])
    J = np.zeros((n, n))
    J[0, 0] = P[J00]
    if n == 2:
        J[0, 1], J[1, 0], J[1, 1] = P[J01], P[J10], P[J11]
    return J


@njit(cache=True)
def acceleration(x, tau, P, rest_tol):
    """Joint accelerations with the coupled sticking rule (see ``model.py``).

    Returns (vdot (n,), friction torque per axis (n,), stuck flags (n,) as
    0/1 floats).
    """
    n = int(P[NDOF])
    q = x[:n]
    v = x[n:]
    J = motor_jacobian(P)
    y = J @ v
    fc = np.empty(n)
    fv = np.empty(n)
    fc[0], fv[0] = P[FC0], P[FV0]
    if n == 2:
        fc[1], fv[1] = P[FC1], P[FV1]
    friction = np.empty(n)
    rest = np.zeros(n, dtype=np.bool_)
    for j in range(n):
        friction[j] = -fv[j] * y[j]
        if abs(y[j]) <= rest_tol and fc[j] > 0.0:
            rest[j] = True
        elif y[j] > 0.0:
            friction[j] -= fc[j]
        elif y[j] < 0.0:
            friction[j] += fc[j]
    axis = tau + friction
    ts, _ = spring_torque_and_slope(q[0], P)
    axis[0] += ts
    rhs = J.T @ axis - bias_term(q, v, P)
    M = mass_matrix(q, P)
    stuck = np.zeros(n)
    n_rest = 0
    for j in range(n):
        if rest[j]:
            n_rest += 1
    if n_rest == 0:
        return np.linalg.solve(M, rhs), friction, stuck
    rest_idx = np.empty(n_rest, dtype=np.int64)
    k = 0
    for j in range(n):
        if rest[j]:
            rest_idx[k] = j
            k += 1
    # enumerate splits of the resting axes, most sticking first
    for n_stuck in range(n_rest, -1, -1):
        for mask in range(1 << n_rest):
            cnt = 0
            for i in range(n_rest):
                if (mask >> i) & 1:
                    cnt += 1
            if cnt != n_stuck:
                continue
            n_slip = n_rest - n_stuck
            for smask in range(1 << n_slip):
                A = np.zeros((n + n_stuck, n + n_stuck))
                b = np.zeros(n + n_stuck)
                A[:n, :n] = M
                b[:n] = rhs
                si = 0
                ki = 0
                sgn = np.zeros(n)
                for i in range(n_rest):
                    j = rest_idx[i]
                    if (mask >> i) & 1:
                        for r in range(n):
                            A[r, n + ki] = -J[j, r]
                            A[n + ki, r] = J[j, r]
                        ki += 1
                    else:
                        s = 1.0 if ((smask >> si) & 1) == 0 else -1.0
                        sgn[j] = s
                        for r in range(n):
                            b[r] -= J[j, r] * fc[j] * s
                        si += 1
                sol = np.linalg.solve(A, b)
                vdot = sol[:n]
                ok = True
                ki = 0
                for i in range(n_rest):
                    j = rest_idx[i]
                    if (mask >> i) & 1:
                        if abs(sol[n + ki]) > fc[j] * (1.0 + 1e-12):
                            ok = False
                        ki += 1
                    else:
                        acc = 0.0
                        for r in range(n):
                            acc += J[j, r] * vdot[r]
                        if acc * sgn[j] <= 0.0:
                            ok = False
                if ok:
                    ki = 0
                    for i in range(n_rest):
                        j = rest_idx[i]
                        if (mask >> i) & 1:
                            friction[j] += sol[n + ki]
                            stuck[j] = 1.0
                            ki += 1
                        else:
                            friction[j] -= fc[j] * sgn[j]
                    return vdot, friction, stuck
    raise RuntimeError("no consistent friction state")


# --------------------------------------------------------------------------- 1 dof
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


@njit(cache=True)
def _rk4_1(th, om, u, mode, P, h, p00, p01, p10, p11):
    """One RK4 step of the state and of the state-transition matrix Phi."""
    a1, at1, aw1 = _field1(th, om, u, mode, P)
    # stage derivatives of Phi: dPhi = A Phi, A = [[0, 1], [at, aw]]
    k1t, k1w = om, a1
    q1_00, q1_01 = p10, p11
    q1_10, q1_11 = at1 * p00 + aw1 * p10, at1 * p01 + aw1 * p11

    th2, om2 = th + 0.5 * h * k1t, om + 0.5 * h * k1w
    r00, r01 = p00 + 0.5 * h * q1_00, p01 + 0.5 * h * q1_01
    r10, r11 = p10 + 0.5 * h * q1_10, p11 + 0.5 * h * q1_11
    a2, at2, aw2 = _field1(th2, om2, u, mode, P)
    k2t, k2w = om2, a2
    q2_00, q2_01 = r10, r11
    q2_10, q2_11 = at2 * r00 + aw2 * r10, at2 * r01 + aw2 * r11

    th3, om3 = th + 0.5 * h * k2t, om + 0.5 * h * k2w
    r00, r01 = p00 + 0.5 * h * q2_00, p01 + 0.5 * h * q2_01
    r10, r11 = p10 + 0.5 * h * q2_10, p11 + 0.5 * h * q2_11
    a3, at3, aw3 = _field1(th3, om3, u, mode, P)
    k3t, k3w = om3, a3
    q3_00, q3_01 = r10, r11
    q3_10, q3_11 = at3 * r00 + aw3 * r10, at3 * r01 + aw3 * r11

    th4, om4 = th + h * k3t, om + h * k3w
    r00, r01 = p00 + h * q3_00, p01 + h * q3_01
    r10, r11 = p10 + h * q3_10, p11 + h * q3_11
    a4, at4, aw4 = _field1(th4, om4, u, mode, P)
    k4t, k4w = om4, a4
    q4_00, q4_01 = r10, r11
    q4_10, q4_11 = at4 * r00 + aw4 * r10, at4 * r01 + aw4 * r11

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
    P : packed parameters (:func:`pack_params`).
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
    xf : (2,) end state.
    grad : (2, m) d xf / d duration_i.
    theta_min, theta_max : extreme angles along the trajectory (exact at the
        zero-speed events, where a one-dof angle has its extrema).
    times, states : recorded samples (empty unless ``record``).
    """
    m = torques.shape[0]
    th, om = x0[0], x0[1]
    thmin, thmax = th, th
    # per-segment transition matrices and end vector fields
    seg_phi = np.zeros((m, 2, 2))
    seg_f = np.zeros((m, 2))
    cap = 4
    if record:
        for i in range(m):
            cap += int(math.ceil(durations[i] / h_max)) + 8
    times = np.zeros(cap if record else 0)
    states = np.zeros((cap if record else 0, 2))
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
    return xf, grad, thmin, thmax, times[:k], states[:k]


class FastArm:
    """Holds the packed parameters of one arm and calls the compiled kernels."""

    def __init__(self, params: ArmParams):
        self.params = params
        self.ndof = params.ndof
        self.P = pack_params(params)

    def mass_matrix(self, q):
        return mass_matrix(np.asarray(q, dtype=float), self.P)

    def bias_term(self, q, v):
        return bias_term(np.asarray(q, dtype=float), np.asarray(v, dtype=float), self.P)

    def spring_torque(self, theta):
        return spring_torque_and_slope(float(theta), self.P)[0]

    def acceleration(self, x, tau, rest_tol=0.0):
        vdot, fr, stuck = acceleration(np.asarray(x, dtype=float),
                                       np.asarray(tau, dtype=float), self.P, float(rest_tol))
        return vdot, fr, tuple(bool(s) for s in stuck)

    def simulate(self, x0, torques, durations, h_max=1e-3, record=False, smooth_end=False):
        """Piecewise-constant torques: (end state, d end / d durations, q_min, q_max, t, x).

        See :func:`simulate_1dof` and :func:`resarm_drake.arms.fast2.simulate_2dof`.
        """
        if self.ndof == 2:
            xf, grad, lo, hi, _eg, t, xs, _ne = self.simulate_full(x0, torques, durations, h_max,
                                                                   record, smooth_end)
            return xf, grad, lo, hi, t, xs
        tq = np.ascontiguousarray(np.asarray(torques, dtype=float).reshape(-1))
        du = np.ascontiguousarray(np.asarray(durations, dtype=float).reshape(-1))
        return simulate_1dof(np.asarray(x0, dtype=float), tq, du, self.P, float(h_max), bool(record),
                             bool(smooth_end))

    def simulate_full(self, x0, torques, durations, h_max=1e-3, record=False, smooth_end=False,
                      with_phi=True):
        """Two-dof integration with every output of :func:`resarm_drake.arms.fast2.simulate_2dof`."""
        from .fast2 import simulate_2dof

        if self.ndof != 2:
            raise NotImplementedError("simulate_full is the two-dof integrator")
        tq = np.ascontiguousarray(np.asarray(torques, dtype=float).reshape(-1, 2))
        du = np.ascontiguousarray(np.asarray(durations, dtype=float).reshape(-1))
        return simulate_2dof(np.asarray(x0, dtype=float).reshape(-1).copy(), tq, du, self.P,
                             float(h_max), bool(record), bool(smooth_end), bool(with_phi))

    def trace(self, x0, torque, h=1e-3, backward=False, t_max=2.0,
              theta_bounds=(-10.0, 10.0), omega_bound=100.0):
        """Constant-torque curve through ``x0``; see :func:`trace_1dof`."""
        if self.ndof != 1:
            raise NotImplementedError("curve tracing covers one-dof arms")
        return trace_1dof(np.asarray(x0, dtype=float).reshape(-1), float(np.ravel(torque)[0]),
                          self.P, float(h), bool(backward), float(t_max), float(theta_bounds[0]),
                          float(theta_bounds[1]), float(omega_bound))


@njit(cache=True)
def trace_1dof(x0, u, P, h, backward, t_max, th_lo, th_hi, om_bound):
    """Follow the maximum-effort curve of a constant torque through ``x0``.

    Integrates forward (or, with ``backward``, backward) in time from ``x0``
    under torque ``u`` until ``t_max`` or until the state leaves
    [th_lo, th_hi] x [-om_bound, om_bound].  A zero crossing of the speed is
    located and the friction direction flipped there (backward in time the
    arm came from the other direction; under a bang-bang torque the one-dof
    arms never stick).  Returns (elapsed times, states), both including x0.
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
            mode = -mode
        else:
            th, om = thn, omn
            t += h
        ts[k], xs[k, 0], xs[k, 1] = t, th, om
        k += 1
        if th < th_lo or th > th_hi or abs(om) > om_bound:
            break
    return ts[:k], xs[:k]
