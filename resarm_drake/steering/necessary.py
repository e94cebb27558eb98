"""Pontryagin's necessary conditions, checked on a one-dof bang-bang answer.

For the minimum-time problem x' = f(x, u), |u| <= Tmax, x(0) = x_from, x(T) = x_to, the
Hamiltonian H = 1 + lambda' f is zero along an optimum, and the torque minimizes it:
u = -Tmax sign(sigma) with the switching function sigma(t) = lambda(t)' df/du.  The costate
is lambda(t)' = nu' Phi(T, t) for a constant nu, so sigma(t) = nu' Phi(T, t) b with
b = (0, 1 / I): it vanishes at every switch, and H(T) = 0 fixes nu's scale.  From the
answer alone this module finds nu (least squares on those conditions: exact for one
switch, a test of consistency for more) and samples sigma on every arc.  It says which
conditions hold; a state-constrained motion (held at a top speed) obeys other conditions,
and is not checked here.
"""

from __future__ import annotations

import numpy as np

#: Finite-difference step on the speed for Phi(T, t) b [rad/s].
FD_SPEED = 1e-6
#: Samples of the switching function per arc, and the share of an arc's length at each end
#: left out (the function crosses zero at the switches).
SAMPLES = 40
END_SHARE = 0.02
#: Largest costate residual that counts as consistent: the sensitivities are central
#: differences of the compiled integrator, across friction events (one costate fits the
#: pumping optimum of a 6000 N/m spring to 1.5e-6; a structure that is not stationary, to
#: 1e-3 or worse).
COSTATE_TOLERANCE = 1e-4


def _sensitivity(steer, x_from, torques, durations, t):
    """Phi(T, t) e_omega: how the end state moves per unit of speed added at time t."""
    edges = np.r_[0.0, np.cumsum(durations)]
    k = min(int(np.searchsorted(edges, t, side="right")) - 1, len(durations) - 1)
    head = np.r_[durations[:k], t - edges[k]]
    tail = np.r_[edges[k + 1] - t, durations[k + 1:]]
    x_t = steer.simulate(x_from, torques[:k + 1], head).xf
    up = steer.simulate(x_t + np.array([0.0, FD_SPEED]), torques[k:], tail).xf
    down = steer.simulate(x_t - np.array([0.0, FD_SPEED]), torques[k:], tail).xf
    return (up - down) / (2.0 * FD_SPEED)


def check_switching_function(steer, result) -> dict:
    """The necessary conditions on a one-dof bang-bang ``result`` of ``steer``.

    Returns a dict: ``costate_residual`` (how far the switches and H(T) = 0 are from one
    costate: 0 for one switch, small when the switches are consistent), and per arc its
    torque's sign and whether the switching function has the opposite sign on all of its
    samples (``arcs``); ``holds`` when every arc does and the residual is below
    ``COSTATE_TOLERANCE``.
    """
    tq = np.array([np.ravel(t)[0] for t, _d in result.segments])
    du = np.array([float(d) for _t, d in result.segments])
    if steer.arm.ndof != 1 or len(du) < 2:
        return {"checked": False, "reason": "one-dof answers with a switch only"}
    tmax = float(steer.tmax[0]) if hasattr(steer, "tmax") else float(steer.arm.torque_limits[0])
    if np.any(np.abs(np.abs(tq) - tmax) > 1e-9 * tmax):
        return {"checked": False, "reason": "not bang-bang (held at a top speed): the "
                                            "state-constrained conditions differ"}
    torques = tq[:, None]
    x_from = np.asarray(result.x_from, dtype=float)
    switches = np.cumsum(du)[:-1]
    rows = [_sensitivity(steer, x_from, torques, du, s) for s in switches]
    x_end = steer.simulate(x_from, torques, du).xf
    vdot, _f, _s = steer.fast.acceleration(x_end, np.array([tq[-1]]))
    f_end = np.array([x_end[1], float(np.ravel(vdot)[0])])
    A = np.vstack(rows + [f_end])
    rhs = np.r_[np.zeros(len(rows)), -1.0]
    nu, *_ = np.linalg.lstsq(A, rhs, rcond=None)
    residual = float(np.linalg.norm(A @ nu - rhs))
    edges = np.r_[0.0, np.cumsum(du)]
    arcs = []
    for k in range(len(du)):
        ts = edges[k] + du[k] * np.linspace(END_SHARE, 1.0 - END_SHARE, SAMPLES)
        sigma = np.array([nu @ _sensitivity(steer, x_from, torques, du, t) for t in ts])
        agree = np.sign(tq[k]) * sigma < 0.0
        arcs.append({"sign": float(np.sign(tq[k])), "holds": bool(np.all(agree)),
                     "share": float(np.mean(agree))})
    return {"checked": True, "costate": nu.tolist(), "costate_residual": residual,
            "arcs": arcs,
            "holds": bool(residual < COSTATE_TOLERANCE and all(a["holds"] for a in arcs))}
