"""An independent reference for the one-dof arms, for tests only.

Nothing here uses resarm_drake's dynamics: the model is written from the
thesis's printed equations (eq. 5.1-5.5, the torque in the form of eq. A.11),
integrated by SciPy's DOP853 at tight tolerances with fine steps and event
location at zero speed, and the bang-bang switch is found by a scan plus
Brent's method on the switch time (shooting), not by an optimizer.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

# thesis values (Fig. 5.1, Table 4.1 / 5.1, Fig. A.1; I1 = 0.03 per docs/model.md)
ITOT = 0.03 + 0.6 * (0.4 * 0.5) ** 2 + 33.5e-7 * 54.0**2
TMAX = 0.085 * 54.0 * 0.87
R1, R2, RR, DL, D, K, L0, F0 = 0.105, 0.02, 5.4, 0.1, 0.005, 150.0, 0.1, 6.0
LIMIT = math.pi / 3
RTOL, ATOL, MAX_STEP = 1e-11, 1e-13, 2e-3


def spring_torque(th, k=K, f0=F0):
    """Eq. A.11 (stiffness ``k`` [N/m] and pre-stress ``f0`` [N], the thesis's by default)."""
    root = math.sqrt((DL + R1 + R2 - R2 * math.cos(RR * th) - R1 * math.cos(th)) ** 2
                     + (R2 * math.sin(RR * th) + R1 * math.sin(th)) ** 2)
    num = ((R1 + DL + R2) * (R1 * math.sin(th) + RR * R2 * math.sin(RR * th))
           + (1 - RR) * R1 * R2 * math.sin(th * (RR - 1)))
    return -(f0 + k * (D + root - L0)) * num / root


class OneDof:
    """Thesis model of a one-dof arm; ``spring``/``friction`` off gives the linear arm."""

    def __init__(self, spring: bool, fc: float, fv: float, k: float = K, f0: float = F0):
        self.spring, self.fc, self.fv, self.k, self.f0 = spring, fc, fv, k, f0

    def external(self, th):
        return spring_torque(th, self.k, self.f0) if self.spring else 0.0

    def accel(self, th, om, u, direction):
        """Eq. 5.5 with eq. 5.1: ``direction`` is the sign of motion (used when om == 0)."""
        s = np.sign(om) if om != 0.0 else direction
        return (self.external(th) + u - self.fc * s - self.fv * om) / ITOT

    def flow(self, x, u, t_end, stop_omega=None, bound=LIMIT + 0.1):
        """Integrate under constant u for t_end, or until omega == stop_omega.

        Stops early, returning ``None``, when |theta| exceeds ``bound`` (beyond
        the joint limits a trajectory is infeasible anyway, and there the spring
        can beat the motor and trap the arm in an oscillation).
        Returns (t reached, end state, theta min, theta max).
        """
        th, om = float(x[0]), float(x[1])
        t, lo, hi = 0.0, th, th
        while t < t_end - 1e-15:
            if om != 0.0:
                s = np.sign(om)
            else:  # eq. 5.1 at rest
                net = self.external(th) + u
                if abs(net) <= self.fc:
                    return t_end, np.array([th, 0.0]), lo, hi  # sticks for good
                s = np.sign(net)

            def rest(_t, z):
                return z[1]
            rest.terminal, rest.direction = True, -s

            def out(_t, z):
                return bound - abs(z[0])
            out.terminal = True
            events = [rest, out]
            if stop_omega is not None:
                def hit(_t, z):
                    return z[1] - stop_omega
                hit.terminal, hit.direction = True, np.sign(u)  # the speed moves with u
                events.append(hit)
            sol = solve_ivp(lambda tt, z: [z[1], self.accel(z[0], z[1], u, s)], (t, t_end),
                            [th, om], method="DOP853", rtol=RTOL, atol=ATOL, max_step=MAX_STEP,
                            events=events)
            if sol.t[-1] <= t:  # an event at the very start: nothing moves
                if stop_omega is not None and om == stop_omega:
                    return t, np.array([th, om]), lo, hi
                raise RuntimeError("reference integration made no progress")
            lo, hi = min(lo, sol.y[0].min()), max(hi, sol.y[0].max())
            th, om, t = sol.y[0, -1], sol.y[1, -1], sol.t[-1]
            if sol.t_events[1].size:
                return None
            if stop_omega is not None and sol.t_events[2].size and sol.t_events[2][0] > 0:
                return t, np.array([th, stop_omega]), lo, hi
            if sol.status == 1 and sol.t_events[0].size:
                om = 0.0  # exactly at rest, then eq. 5.1 decides
        return t, np.array([th, om]), lo, hi


LINEAR1 = OneDof(spring=False, fc=0.0, fv=0.0)
RA1 = OneDof(spring=True, fc=0.4793, fv=0.0003)


def reference_steer(model: OneDof, x_from, x_to, t_max=1.0, n_scan=24):
    """Fastest one-switch bang-bang trajectory within the joint limits, by shooting.

    For each sequence (+-, -+): scan the switch time t1; from the switch state
    apply the second torque until the speed equals the goal speed; the angle
    miss there is a scalar function of t1 whose roots (Brent) are the
    solutions.  Returns (duration, (t1, t2), sequence) or None.
    """
    best = None
    for s1 in (1.0, -1.0):
        u1, u2 = s1 * TMAX, -s1 * TMAX

        def miss(t1):
            if t1 > 0:
                f1 = model.flow(x_from, u1, t1)
                if f1 is None:
                    return None
                _t, xs, lo1, hi1 = f1
            else:
                xs, lo1, hi1 = np.asarray(x_from, dtype=float), x_from[0], x_from[0]
            # under u2 the speed moves monotonically towards -s1
            if (x_to[1] - xs[1]) * (-s1) < 0:
                return None
            f2 = model.flow(xs, u2, t_max, stop_omega=x_to[1])
            if f2 is None:
                return None
            t2, xe, lo2, hi2 = f2
            if t2 >= t_max - 1e-12 and abs(xe[1] - x_to[1]) > 1e-9:
                return None
            return xe[0] - x_to[0], t2, min(lo1, lo2), max(hi1, hi2)

        grid = list(np.linspace(0.0, t_max, n_scan + 1))
        vals = [miss(t) for t in grid]
        # where the miss is defined on one side only (the other side leaves the joint
        # limits), sample that interval finer so that a root next to it is bracketed
        for _ in range(3):
            extra = []
            for i in range(len(grid) - 1):
                if (vals[i] is None) != (vals[i + 1] is None):
                    extra += list(np.linspace(grid[i], grid[i + 1], 8)[1:-1])
            if not extra:
                break
            pairs = sorted(zip(grid + extra, vals + [miss(t) for t in extra]), key=lambda p: p[0])
            grid, vals = [p[0] for p in pairs], [p[1] for p in pairs]
        for i in range(len(grid) - 1):
            a, b = vals[i], vals[i + 1]
            if a is None or b is None or a[0] * b[0] > 0:
                continue
            t1 = grid[i] if a[0] == 0 else brentq(lambda t: miss(t)[0] if miss(t) else np.nan,
                                                     grid[i], grid[i + 1], xtol=1e-14, rtol=1e-14)
            m = miss(t1)
            if m is None:
                continue
            _, t2, lo, hi = m
            if lo < -LIMIT - 1e-9 or hi > LIMIT + 1e-9:
                continue
            if best is None or t1 + t2 < best[0]:
                best = (t1 + t2, (t1, t2), (s1, -s1))
    return best
