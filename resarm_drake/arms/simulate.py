"""Independent, accurate re-simulation of piecewise-constant torques.

This is the check every reported trajectory passes: it uses the
MultibodyPlant (mass matrix and bias terms from Drake), the spring through
``pydrake.math``, SciPy's DOP853 at tight tolerances, and SciPy's event
location for the friction switches -- nothing it shares with the compiled
steering integrator except the model equations.

The friction state is a *mode* per motor axis: +1 / -1 slipping in that
direction (Coulomb torque -fc * mode), 0 sticking (axis speed held at zero
by a friction torque within +-fc).  Events end a mode: a slipping axis's
speed crossing zero, or a sticking axis's holding torque reaching fc.  At an
event the next mode is chosen by the coupled sticking rule
(``ArmModel.acceleration``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

from .model import ArmModel

#: Relative / absolute tolerances of the reference integration.  DOP853 at
#: these settings reproduces the end state of the default ra1 problem to
#: better than 1e-10 (compared with rtol 1e-13 in tests/test_simulate.py).
RTOL, ATOL = 1e-11, 1e-12


@dataclass
class Simulation:
    """Outcome of ``resimulate``."""

    times: np.ndarray  # (k,) [s]
    states: np.ndarray  # (k, 2n)
    final_state: np.ndarray  # (2n,)
    q_min: np.ndarray  # (n,) smallest joint angles along the trajectory [rad]
    q_max: np.ndarray  # (n,) largest joint angles [rad]
    events: list = field(default_factory=list)  # (time, axis, kind)
    #: with ``dense=True``: (t_start, t_end, interpolant) of each piece between events,
    #: DOP853's own dense output (of the integration's order), for states between samples
    pieces: list | None = None
    max_step: float | None = None  # the integration's largest step [s]

    def states_between(self, t0: float, t1: float, k: int) -> tuple[np.ndarray, np.ndarray]:
        """(times, states) at k + 1 evenly spaced times from t0 to t1, which lie within one
        piece (consecutive samples do: every event is a sample), from the integrator's
        dense output."""
        mid = 0.5 * (t0 + t1)
        for a, b, sol in self.pieces:
            if a <= mid <= b:
                times = np.linspace(t0, t1, k + 1)
                return times, np.asarray(sol(np.clip(times, a, b))).T
        raise ValueError(f"no piece of the simulation holds [{t0}, {t1}]")


def _constants(arm: ArmModel):
    """The motor Jacobian's rows, viscous and Coulomb coefficients as Python floats (the field
    below runs at every stage of every step, where NumPy's per-call cost on arrays of two
    exceeds the arithmetic)."""
    c = arm.__dict__.get("_field_constants")
    if c is None:
        c = (np.asarray(arm.motor_jacobian, dtype=float).tolist(), arm.viscous.tolist(),
             arm.coulomb.tolist(), arm.params.gravity != 0.0)
        arm.__dict__["_field_constants"] = c
    return c


def _mode_field(arm: ArmModel, x, tau, mode):
    """State derivative in a fixed friction mode, and the sticking axes' holding torques."""
    n = arm.ndof
    J, viscous, coulomb, gravity = _constants(arm)
    M, bias = arm.mass_and_bias(x)  # the plant's state set once for both
    xs = x.tolist()
    v = xs[n:]
    # torques on the motor axes: the command, viscous and Coulomb friction, the spring
    axis = [float(tau[j]) - viscous[j] * sum(J[j][i] * v[i] for i in range(n)) for j in range(n)]
    axis[0] += arm.spring_torque(xs[0])
    stuck = []
    for j in range(n):
        if mode[j] != 0:
            axis[j] -= coulomb[j] * mode[j]
        else:
            stuck.append(j)
    rhs = bias.tolist()
    rhs = [sum(J[j][i] * axis[j] for j in range(n)) - rhs[i] for i in range(n)]
    if gravity:
        rhs = [r + g for r, g in zip(rhs, arm.gravity_forces(x[:n]).tolist())]
    k = len(stuck)
    if k == 0 and n == 2:  # every axis slips: M vdot = rhs in closed form
        (a, b), (c, d) = M.tolist()
        det = a * d - b * c
        return np.array([v[0], v[1], (d * rhs[0] - b * rhs[1]) / det,
                         (a * rhs[1] - c * rhs[0]) / det]), {}
    A = np.zeros((n + k, n + k))
    A[:n, :n] = M
    b = np.zeros(n + k)
    b[:n] = rhs
    for i, j in enumerate(stuck):
        A[:n, n + i] = [-e for e in J[j]]
        A[n + i, :n] = J[j]
    sol = _solve_small(A, b)
    return np.concatenate([v, sol[:n]]), dict(zip(stuck, sol[n:]))


def _solve_small(A, b):
    """A x = b; one and two unknowns in closed form (``np.linalg.solve``'s checks cost more
    than the solve itself at this size, and this runs at every step of the integration)."""
    if len(b) == 1:
        return b / A[0, 0]
    if len(b) == 2:
        det = A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]
        if det != 0.0 and np.isfinite(det):
            return np.array([A[1, 1] * b[0] - A[0, 1] * b[1],
                             A[0, 0] * b[1] - A[1, 0] * b[0]]) / det
    return np.linalg.solve(A, b)


#: Where a friction mode chosen at an event ends at once (within the event tolerance), the
#: reference integration steps this long [s] in it before choosing again.
AT_START_STEP = 1e-9


def _choose_mode(arm: ArmModel, x, tau, rest_tol=1e-12):
    """Mode per axis at state x: moving axes keep their direction; resting ones follow the rule."""
    n = arm.ndof
    y = arm.motor_jacobian @ x[n:]
    vdot, _fr, stuck = arm.acceleration(x, tau, rest_tol=rest_tol)
    acc = arm.motor_jacobian @ vdot
    mode = []
    for j in range(n):
        if abs(y[j]) > rest_tol or arm.coulomb[j] == 0.0:
            # frictionless axes never stick: their "mode" is only a direction
            s = np.sign(y[j]) if abs(y[j]) > rest_tol else np.sign(acc[j])
            mode.append(int(s) if s != 0 else 1)
        elif stuck[j]:
            mode.append(0)
        else:
            mode.append(int(np.sign(acc[j])) or 1)
    return mode


def _zero_axis_speed(arm: ArmModel, x, axis):
    """Project the velocity so that motor axis ``axis`` is exactly at rest."""
    n = arm.ndof
    J = arm.motor_jacobian
    v = x[n:].copy()
    row = J[axis]
    v -= row * (row @ v) / (row @ row)
    out = x.copy()
    out[n:] = v
    return out


def resimulate(arm: ArmModel, x0, segments, rtol: float = RTOL, atol: float = ATOL,
               max_step: float = 0.01, dense: bool = False) -> Simulation:
    """Integrate ``segments`` = [(torque vector, duration), ...] from ``x0``.

    Returns a ``Simulation`` sampled at the integrator's steps and the
    events.  The joint extrema include every event and step.  With ``dense`` it keeps the
    integrator's dense output between the samples (``Simulation.states_between``).
    """
    n = arm.ndof
    x = np.asarray(x0, dtype=float).copy()
    t_now = 0.0
    times, states, events = [0.0], [x.copy()], []
    pieces = [] if dense else None
    qmin, qmax = x[:n].copy(), x[:n].copy()
    for tau, dur in segments:
        tau = np.atleast_1d(np.asarray(tau, dtype=float))
        t_end = t_now + float(dur)
        mode = _choose_mode(arm, x, tau)
        guard = 0
        while t_now < t_end - 1e-15:
            guard += 1
            if guard > 1000:
                raise RuntimeError("too many friction events in one segment (chattering?)")
            evs = []
            for j in range(n):
                if arm.coulomb[j] == 0.0:
                    continue
                if mode[j] != 0:
                    def ev(t, z, j=j):
                        return arm.motor_jacobian[j] @ z[n:]
                    ev.direction = -mode[j]  # the speed leaves its sign, not its zero
                else:
                    def ev(t, z, j=j, m=tuple(mode)):
                        return abs(_mode_field(arm, z, tau, m)[1][j]) - arm.coulomb[j]
                    ev.direction = 1  # the holding torque exceeds fc
                ev.terminal = True
                evs.append((j, ev))

            def rhs(t, z, m=tuple(mode)):
                return _mode_field(arm, z, tau, m)[0]

            sol = solve_ivp(rhs, (t_now, t_end), x, method="DOP853", rtol=rtol, atol=atol,
                            max_step=max_step, events=[e for _, e in evs] or None,
                            dense_output=dense)
            if not sol.success:
                raise RuntimeError(f"reference integration failed: {sol.message}")
            hit = None
            if evs:
                for (j, _e), te in zip(evs, sol.t_events):
                    # skip an event at the very start (the mode was just chosen there)
                    te = [t for t in te if t > t_now + 1e-13]
                    if te and (hit is None or te[0] < hit[0]):
                        hit = (te[0], j)
            if hit is None and sol.status == 1:
                # stopped by an event at the very start of the interval: the mode just chosen
                # there holds for less than the event tolerance (an axis that barely slips
                # and comes back to rest).  Step over it without events for AT_START_STEP in
                # that mode and choose the mode again from there; never skip ahead further.
                t_step = min(t_end, t_now + AT_START_STEP)
                sol = solve_ivp(rhs, (t_now, t_step), x, method="DOP853", rtol=rtol,
                                atol=atol, max_step=max_step, dense_output=dense)
                if not sol.success:
                    raise RuntimeError(f"reference integration failed: {sol.message}")
                if dense:
                    pieces.append((t_now, t_step, sol.sol))
                ts, zs = sol.t[1:], sol.y[:, 1:].T
                t_now, x = t_step, sol.y[:, -1].copy()
                mode = _choose_mode(arm, x, tau)
            elif hit is None:
                ts, zs = sol.t[1:], sol.y[:, 1:].T
                if dense:
                    pieces.append((t_now, t_end, sol.sol))
                t_now, x = t_end, sol.y[:, -1].copy()
            else:
                th, j = hit
                k = np.searchsorted(sol.t, th)
                ts, zs = sol.t[1:k], sol.y[:, 1:k].T
                x = sol.y_events[[e for e, _ in evs].index(j)][0].copy()
                if mode[j] != 0:
                    x = _zero_axis_speed(arm, x, j)
                if dense:
                    pieces.append((t_now, th, sol.sol))
                t_now = th
                events.append((th, j, "rest" if mode[j] != 0 else "slip"))
                ts, zs = np.append(ts, th), np.vstack([zs, x]) if len(zs) else x[None, :]
                was_held = mode[j] == 0
                lam = _mode_field(arm, x, tau, mode)[1].get(j, 0.0) if was_held else 0.0
                mode = _choose_mode(arm, x, tau)
                if was_held and mode[j] == 0:
                    # at the located instant |holding torque| = fc to rounding and the rule may
                    # still hold the axis: it gives way in the direction it was being held against
                    mode[j] = -1 if lam > 0.0 else 1
            for tt, zz in zip(ts, zs):
                times.append(tt)
                states.append(np.asarray(zz))
                qmin = np.minimum(qmin, zz[:n])
                qmax = np.maximum(qmax, zz[:n])
    return Simulation(np.array(times), np.array(states), x, qmin, qmax, events, pieces,
                      max_step)
