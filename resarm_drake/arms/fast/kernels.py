"""Closed-form dynamics (numba): spring, mass matrix, bias term, the coupled sticking rule.

The same model as ``ArmModel`` (MultibodyPlant +
spring + friction with the sticking rule); ``tests/test_fast.py`` checks them
equal to 1e-9 relative on random states.

Closed forms (planar, z joints, relative angles, link i with mass m_i,
com distance c_i, com inertia I_i):

* one dof: ``M = I1 + m1 c1^2 + Ir n1^2``, no bias term; gravity (a vertical arm) with
  the spring, ``-g m1 c1 cos q1``.
* two dof (motor 2's rotor inertia folded into I2', docs/model.md):
  ``M11 = A1 + I2' + m2 (l1^2 + c2^2 + 2 l1 c2 cos q2)``,
  ``M12 = I2' + m2 (c2^2 + l1 c2 cos q2)``, ``M22 = I2' + m2 c2^2``,
  ``C v = h [-(2 w1 w2 + w2^2), w1^2]`` with ``h = m2 l1 c2 sin q2``; gravity (a vertical
  arm) ``G = -g [(m1 c1 + m2 l1) cos q1 + m2 c2 cos(q1 + q2), m2 c2 cos(q1 + q2)]``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .layout import (A1, C2, FC0, FC1, FV0, FV1, GA, GB, GM, HAS_SPRING, I2P, J00, J01, J10, J11, L1, M2,
                     NDOF, NPARAMS, SP_D, SP_DL, SP_F0, SP_K, SP_L0, SP_R1, SP_R2, SP_RATIO,
                     SP_T0, SP_TABLE, SP_TINV, SP_TN)


#: A resting axis is held while its holding torque |lambda| <= fc (1 + HOLD_TOLERANCE):
#: the sticking rule's tolerance, here and in the two-dof integrator's mode choice and
#: event function alike (so that an axis the rule holds with |lambda| within rounding
#: above fc is not released at once by its event).
HOLD_TOLERANCE = 1e-12

@njit(cache=True)
def spring_torque_and_slope(theta, P):
    """The angle-dependent torque on joint 1, Ts(theta) [Nm], and dTs/dtheta [Nm/rad]: the
    spring's, plus gravity's on a vertical one-dof arm (-GM cos theta); zeros without
    either."""
    ts, dts = _spring_alone(theta, P)
    if P[GM] != 0.0:
        ts -= P[GM] * math.cos(theta)
        dts += P[GM] * math.sin(theta)
    return ts, dts


@njit(cache=True)
def gravity_two_dof(q1, q2, P):
    """Gravity's generalized forces on a vertical two-dof arm [Nm], (G0, G1), and their
    slopes (dG0/dq1, dG0/dq2, dG1/dq, the same for both angles); zeros when horizontal."""
    if P[GA] == 0.0 and P[GB] == 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0
    c12, s12 = math.cos(q1 + q2), math.sin(q1 + q2)
    g1 = -P[GB] * c12
    d1 = P[GB] * s12
    return g1 - P[GA] * math.cos(q1), g1, P[GA] * math.sin(q1) + d1, d1, d1


@njit(cache=True)
def _spring_alone(theta, P):
    """The spring's torque on joint 1 [Nm] and its slope [Nm/rad]; zeros without one."""
    if P[HAS_SPRING] == 0.0:
        return 0.0, 0.0
    if P[SP_TABLE] != 0.0:
        # the cubic Hermite interpolant of with_spring_table's knots (below)
        u = (theta - P[SP_T0]) * P[SP_TINV]
        if u >= 0.0 and u < P[SP_TN] - 1.0:
            k = int(u)
            s = u - k
            b = NPARAMS + 2 * k
            y0, d0, y1, d1 = P[b], P[b + 1], P[b + 2], P[b + 3]
            dx = 1.0 / P[SP_TINV]
            s2 = s * s
            s3 = s2 * s
            ts = ((2.0 * s3 - 3.0 * s2 + 1.0) * y0 + (s3 - 2.0 * s2 + s) * dx * d0
                  + (3.0 * s2 - 2.0 * s3) * y1 + (s3 - s2) * dx * d1)
            dts = ((6.0 * s2 - 6.0 * s) * (y0 - y1) * P[SP_TINV]
                   + (3.0 * s2 - 4.0 * s + 1.0) * d0 + (3.0 * s2 - 2.0 * s) * d1)
            return ts, dts
        if P[SP_R1] == 0.0:  # a table without a closed form: its end torques hold outside
            b = NPARAMS if u < 0.0 else NPARAMS + 2 * (int(P[SP_TN]) - 1)
            return P[b], 0.0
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


def with_spring_table(P: np.ndarray, lo: float, hi: float, spacing: float) -> np.ndarray:
    """A copy of the packed parameters ``P`` whose spring torque is the cubic Hermite
    interpolant of the closed form, from its value and slope at knots ``spacing`` apart over
    [lo, hi] (the closed form outside).  The closed form's two sine-cosine pairs and square
    root are about a quarter of the two-dof RK4 step's price; the table is a few loads and
    multiplies.  At 2 mrad the torque is within 1e-9 Nm of the closed form and its slope
    within 1e-5 Nm/rad (``tests/test_fast.py``).  For the two-dof screen, whose 20 ms steps
    are far coarser than that; its points are refined on the closed form.  (sin and cos of
    q2 tabulated alike were measured no faster than the library's sincos.)
    """
    if P[HAS_SPRING] == 0.0 or (P[SP_TABLE] != 0.0 and P[SP_R1] == 0.0):
        return np.array(P, dtype=float)  # no spring, or one that is a table already
    P = np.asarray(P[:NPARAMS], dtype=float)
    n = int(np.ceil((hi - lo) / spacing)) + 1
    table = np.empty(2 * n)
    for k in range(n):
        table[2 * k], table[2 * k + 1] = spring_torque_and_slope(float(lo + spacing * k), P)
    out = np.concatenate([P, table])
    out[SP_TABLE], out[SP_T0], out[SP_TINV], out[SP_TN] = 1.0, lo, 1.0 / spacing, n
    return out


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
def joint_forces(q, v, axis, J, P):
    """The right side of M(q) v' = J^T axis - C(q, v) v + G(q) [Nm]: ``axis``, the torques on
    the motor axes (command and friction), gets the spring's added to its first (in place:
    the callers build it for this)."""
    n = q.size
    ts, _ = spring_torque_and_slope(q[0], P)
    axis[0] += ts
    rhs = J.T @ axis - bias_term(q, v, P)
    if n == 2:
        g0, g1, _, _, _ = gravity_two_dof(q[0], q[1], P)
        rhs[0] += g0
        rhs[1] += g1
    return rhs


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
    rhs = joint_forces(q, v, axis, J, P)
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
                        if abs(sol[n + ki]) > fc[j] * (1.0 + HOLD_TOLERANCE):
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


@njit(cache=True)
def smooth_field(x, u, P, width):
    """d/dt [q, v] of the smoothed-friction model: M v' = J^T (u - fv y - fc tanh(y / w))
    + J0^T Ts(q0) - C(q, v) v + G(q), y = J v (the model of ``collocation.smooth_diagram``, which the compiled collocation and the
    Dynobench transcription solve)."""
    n = int(P[NDOF])
    q = x[:n]
    v = x[n:]
    J = motor_jacobian(P)
    y = J @ v
    axis = u.copy()
    axis[0] -= P[FV0] * y[0] + P[FC0] * math.tanh(y[0] / width)
    if n == 2:
        axis[1] -= P[FV1] * y[1] + P[FC1] * math.tanh(y[1] / width)
    rhs = joint_forces(q, v, axis, J, P)
    M = mass_matrix(q, P)
    out = np.empty(2 * n)
    out[:n] = v
    if n == 1:
        out[1] = rhs[0] / M[0, 0]
    else:
        det = M[0, 0] * M[1, 1] - M[0, 1] * M[1, 0]
        out[2] = (M[1, 1] * rhs[0] - M[0, 1] * rhs[1]) / det
        out[3] = (M[0, 0] * rhs[1] - M[1, 0] * rhs[0]) / det
    return out


@njit(cache=True)
def record_capacity(durations, h_max, per_segment):
    """Rows an integrator records at most: the start, every RK4 step (ceil(t / h_max) per
    segment) and up to ``per_segment`` friction events per segment."""
    cap = 4
    for i in range(durations.shape[0]):
        cap += int(math.ceil(durations[i] / h_max)) + per_segment
    return cap
