"""Minimum-time collocation reference on the Drake plant (the role GPOPS played in thesis 6.3.3).

The optimizer needs smooth dynamics, so Coulomb friction is smoothed:
``fc * tanh(y / width)`` on each motor axis speed y (viscous friction as is),
width ``FRICTION_WIDTH`` unless told otherwise.  The system is a Drake
diagram: the MultibodyPlant from the URDF, ``
SpringForce`` on joint 1 and ``MotorFriction`` (motor torques and the
smoothed friction as generalized forces ``J^T (u + friction)``), summed into
the plant's applied-generalized-force port.  ``DirectCollocation`` (Hermite-
Simpson states, first-order-hold inputs, equal intervals) minimizes the
duration subject to the torque limits, the joint limits and the start and
goal states, solved by SNOPT.  Drake converts the diagram to AutoDiffXd for
the gradients.

The answer is re-simulated on the true non-smooth model (coupled sticking
rule, ``resimulate``) with the collocation
input held piecewise constant on a 1 ms grid; that open-loop re-simulation
error is reported, not hidden.  The *singular-arc check* is the share of
time where a torque is more than 5 % inside its limit.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from enum import Enum

import numpy as np
from pydrake.math import tanh
from pydrake.multibody.plant import MultibodyPlant
from pydrake.planning import DirectCollocation
from pydrake.solvers import SnoptSolver
from pydrake.systems.framework import DiagramBuilder, LeafSystem_
from pydrake.systems.primitives import Adder, ConstantVectorSource
from pydrake.systems.scalar_conversion import TemplateSystem
from pydrake.trajectories import PiecewisePolynomial

from .arms.model import add_arm_to_plant
from .arms.spring import SpringForce
from .errors import ParameterError
from .steering.solvers import autodiff_constraint, snopt_options

#: Width of the smoothed Coulomb friction tanh(y / width) [rad/s].
FRICTION_WIDTH = 0.05
#: Friction width of the first stage when starting from a straight line [rad/s].
LINEAR_STAGE_WIDTH = 1.0
#: Default number of knots.
KNOTS = 61
#: The knots a collocation takes.
KNOTS_RANGE = (5, 2000)
#: The friction widths it takes [rad/s]: above 1 rad/s the smoothed friction no longer
#: resembles Coulomb friction at the arm's speeds.
FRICTION_WIDTH_RANGE = (0.0, 1.0)
#: A torque counts as off its limit when |u| < (1 - OFF_LIMIT) Tmax (the issue's 5 %).
OFF_LIMIT = 0.05


@TemplateSystem.define("MotorFriction_")
def MotorFriction_(T):
    """Motor torques plus smoothed friction on the motor axes, as generalized forces.

    Inputs ``motor_torque`` (n) and ``state`` (2n); output
    ``generalized_force`` = J^T (u - fv y - fc tanh(y / width)), y = J v.
    """

    class Impl(LeafSystem_[T]):
        def _construct(self, J, fc, fv, width, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._J = np.asarray(J, dtype=float)
            self._fc = np.asarray(fc, dtype=float)
            self._fv = np.asarray(fv, dtype=float)
            self._width = float(width)
            n = self._J.shape[0]
            self.DeclareVectorInputPort("motor_torque", n)
            self.DeclareVectorInputPort("state", 2 * n)
            self.DeclareVectorOutputPort("generalized_force", n, self._calc)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._J, other._fc, other._fv, other._width, converter=converter)

        def _calc(self, context, output):
            u = self.get_input_port(0).Eval(context)
            x = self.get_input_port(1).Eval(context)
            J = self._J
            n = J.shape[0]
            v = x[n:]
            axis = []
            for j in range(n):
                y = sum(float(J[j, c]) * v[c] for c in range(n))
                axis.append(u[j] - float(self._fv[j]) * y - float(self._fc[j]) * tanh(y / self._width))
            output.SetFromVector(np.array([sum(float(J[j, c]) * axis[j] for j in range(n))
                                           for c in range(n)]))

    return Impl


MotorFriction = MotorFriction_[None]


def smooth_diagram(arm, width: float = FRICTION_WIDTH):
    """(diagram, plant) of ``arm`` with spring and smoothed friction; input 0 = motor torques."""
    p = arm.params
    builder = DiagramBuilder()
    plant = builder.AddSystem(MultibodyPlant(0.0))
    add_arm_to_plant(plant, p)
    n = arm.ndof
    motors = builder.AddSystem(MotorFriction(arm.motor_jacobian, arm.coulomb, arm.viscous, width))
    adder = builder.AddSystem(Adder(2, n))
    builder.Connect(plant.get_state_output_port(), motors.get_input_port(1))
    builder.Connect(motors.get_output_port(0), adder.get_input_port(0))
    if p.spring is not None:
        spring = builder.AddSystem(SpringForce(p.spring, arm.motor_jacobian[0]))
        builder.Connect(plant.get_state_output_port(), spring.get_input_port(0))
        builder.Connect(spring.get_output_port(0), adder.get_input_port(1))
    else:
        zero = builder.AddSystem(ConstantVectorSource(np.zeros(n)))
        builder.Connect(zero.get_output_port(0), adder.get_input_port(1))
    builder.Connect(adder.get_output_port(0), plant.get_applied_generalized_force_input_port())
    # the motors act through MotorFriction (motor 2 drives link 2's absolute angle); the
    # plant's own actuators only carry the rotor inertia, so their input is zero
    act = builder.AddSystem(ConstantVectorSource(np.zeros(plant.num_actuated_dofs())))
    builder.Connect(act.get_output_port(0), plant.get_actuation_input_port())
    builder.ExportInput(motors.get_input_port(0), "motor_torque")
    builder.ExportOutput(plant.get_state_output_port(), "state")
    return builder.Build(), plant


class CollocationStatus(str, Enum):
    """Outcome of a collocation (``solver_status`` keeps the solver's own words)."""

    SUCCESS = "success"  # SNOPT solved the program
    SOLVER_FAILURE = "solver_failure"  # it did not (iterations, infeasible, ...)


@dataclass
class CollocationResult:
    """Outcome of ``collocate`` (``status``: ``CollocationStatus``)."""

    success: bool
    solver_status: str
    duration: float  # [s]
    times: np.ndarray  # knot times (N,)
    states: np.ndarray  # (N, 2n)
    inputs: np.ndarray  # (N, n) motor torques at the knots (first-order hold between)
    knots: int
    friction_width: float
    wall_s: float
    off_limit_share: list  # per motor: share of time with |u| < 0.95 Tmax
    off_limit_share_any: float  # share of time where any torque is off its limit
    resim_final_state: np.ndarray | None = None
    resim_goal_error: float | None = None
    resim_within_limits: bool | None = None
    segments: list = field(default_factory=list)  # the 1 ms piecewise-constant hold
    min_clearance_m: float | None = None  # with obstacles: along the collocation's own
    # cubic state trajectory at 1 ms, by Drake's geometry (not the open-loop re-simulation)
    #: the answer verified as ``plan`` verifies (``verify_collocation``): snapped to
    #: bang-bang, polished on the true model, re-simulated on the plant (and clear by
    #: Drake's geometry); False when ``collocate`` ran with ``check=False``
    verified: bool = False
    verification: str = "not checked"  # how it was verified, or why not
    verified_duration: float | None = None  # [s] of the verified bang-bang path
    verified_segments: list = field(default_factory=list)  # its (torques, duration)
    verified_check: dict = field(default_factory=dict)  # its re-simulation's record

    def verification_json(self) -> dict:
        """The verification's record as the commands print it (``verified``,
        ``verification``, and the verified path's ``verified_*`` fields)."""
        out = {"verified": self.verified, "verification": self.verification}
        if self.verified:
            from .controls import Controls
            out.update(verified_duration=self.verified_duration,
                       verified_segments=Controls.json_of(self.verified_segments),
                       **{f"verified_{k}": v for k, v in self.verified_check.items()
                          if k != "verified"})
        return out

    @property
    def status(self) -> CollocationStatus:
        return CollocationStatus.SUCCESS if self.success else CollocationStatus.SOLVER_FAILURE

    def input_at(self, t):
        return np.array([np.interp(t, self.times, self.inputs[:, i])
                         for i in range(self.inputs.shape[1])]).T


def collocate(arm, start, goal, init: str = "bang-bang", knots: int = KNOTS,
              width: float = FRICTION_WIDTH, initial=None, max_iterations: int = 3000,
              hold_step: float = 1e-3, obstacles=(), route=None,
              check: bool = True, should_stop=None) -> CollocationResult:
    """Minimum-time trajectory from ``start`` to ``goal`` by DirectCollocation on the plant.

    ``init``: ``"bang-bang"`` starts from the three-switch steering's answer
    (or ``initial``: anything with ``success``, ``duration``, ``times``,
    ``states``, ``durations`` and ``torques``, e.g. a SteerResult or a
    planner's path), ``"linear"`` from a straight line in state space with
    zero torque over 0.6 s, ``"route"`` from configurations ``route`` (m, n) from the
    start to the goal (a route of ``resarm_drake.planning.cspace``), followed at rest-to-
    rest speed over a time that grows with its length.  ``obstacles``: round obstacles (grown by the
    safety margin) kept clear at every knot (``obstacle_clearance``);
    between knots the result's ``min_clearance_m`` tells.  ``check=False`` skips the
    open-loop re-simulation and that clearance (a seed that is snapped and verified later).
    With ``check`` the answer is also verified (``verify_collocation``: the result's
    ``verified``, ``verified_duration`` and ``verified_segments``); ``should_stop()`` True
    ends that polish early.
    """
    from .arms.simulate import resimulate
    from .errors import require_int, require_number
    from .steering.common import goal_distance

    arm, start, goal, knots, width, obstacles = checked_problem(arm, start, goal, knots, width,
                                                                obstacles)
    max_iterations = require_int("max_iterations", max_iterations, 1)
    hold_step = require_number("hold step [s]", hold_step, 0.0, 1.0, lo_open=True)
    if init not in ("bang-bang", "linear", "route"):
        raise ParameterError(f"unknown init {init!r}; choose bang-bang, linear or route")
    if init == "route" and (route is None or np.asarray(route).ndim != 2
                            or len(route) < 2 or np.asarray(route).shape[1] != arm.ndof):
        raise ParameterError(f"init 'route' needs configurations of shape (m >= 2, {arm.ndof})")
    t0 = time.perf_counter()
    diagram, _plant = smooth_diagram(arm, width)
    context = diagram.CreateDefaultContext()
    n = arm.ndof
    dircol = DirectCollocation(diagram, context, knots, 1e-4, 0.05,
                               diagram.get_input_port(0).get_index())
    prog = dircol.prog()
    dircol.AddEqualTimeIntervalsConstraints()
    tmax = arm.torque_limits
    for k in range(knots):
        prog.AddBoundingBoxConstraint(-tmax, tmax, dircol.input(k))
        prog.AddBoundingBoxConstraint(arm.joint_lower, arm.joint_upper, dircol.state(k)[:n])
        # the velocity limits are the motors' top speeds: a bound on every knot's speeds
        prog.AddBoundingBoxConstraint(arm.velocity_lower, arm.velocity_upper,
                                      dircol.state(k)[n:])
    prog.AddBoundingBoxConstraint(start, start, dircol.initial_state())
    prog.AddBoundingBoxConstraint(goal, goal, dircol.final_state())
    dircol.AddFinalCost(dircol.time()[0])
    if obstacles:
        geometry = capsule_geometry(arm, obstacles)
        for k in range(knots):
            add_obstacle_constraints(prog, geometry, dircol.state(k)[:n])

    if init == "bang-bang":
        res = initial
        if res is None:
            from .steering import make_steering
            res = make_steering(arm, "bang-bang")(start, goal)
        if not res.success:
            raise ParameterError("the bang-bang steering found no trajectory to start from; "
                                 "use --init linear")
        ts = np.linspace(0.0, res.duration, knots)
        xs = np.array([[np.interp(t, res.times, res.states[:, i]) for i in range(2 * n)] for t in ts])
        edges = np.cumsum(res.durations)
        us = np.array([res.torques[min(np.searchsorted(edges, t, side="right"), len(edges) - 1)]
                       for t in ts])
    elif width < LINEAR_STAGE_WIDTH:
        # from a straight line SNOPT does not converge at a narrow friction width (iteration
        # limit after 3000 iterations at 0.05 rad/s); it does at 1 rad/s, and from there at any
        # width: continuation in the width
        first = collocate(arm, start, goal, init=init, knots=knots, width=LINEAR_STAGE_WIDTH,
                          max_iterations=max_iterations, hold_step=hold_step, obstacles=obstacles,
                          route=route, check=False)
        ts, xs, us = first.times, first.states, first.inputs
    elif init == "route":
        ts, xs = route_guess(start, goal, np.asarray(route, dtype=float), knots)
        us = np.zeros((knots, n))
    else:
        ts, xs = linear_guess(start, goal, knots)
        us = np.zeros((knots, n))
    dircol.SetInitialTrajectory(PiecewisePolynomial.FirstOrderHold(ts, us.T),
                                PiecewisePolynomial.FirstOrderHold(ts, xs.T))
    solver = SnoptSolver()
    opts = snopt_options(1e-8, 1e-6, max_iterations, derivative_linesearch=False)
    result = solver.Solve(prog, None, opts)
    info = int(getattr(result.get_solver_details(), "info", -1))
    times = dircol.GetSampleTimes(result)
    X = dircol.GetStateSamples(result).T
    U = dircol.GetInputSamples(result).T
    wall = time.perf_counter() - t0
    duration = float(times[-1])
    # singular-arc check on a fine grid of the first-order-hold input
    grid = np.linspace(0.0, duration, 20001)
    ug = np.array([np.interp(grid, times, U[:, i]) for i in range(n)]).T
    off = np.abs(ug) < (1.0 - OFF_LIMIT) * tmax
    out = CollocationResult(
        success=bool(result.is_success()),
        solver_status=f"{result.get_solution_result().name} (SNOPT info {info})",
        duration=duration, times=times, states=X, inputs=U, knots=knots, friction_width=width,
        wall_s=wall, off_limit_share=[float(v) for v in off.mean(axis=0)],
        off_limit_share_any=float(off.any(axis=1).mean()))
    # open-loop re-simulation on the true model: input held constant over hold_step
    m = max(1, int(np.ceil(duration / hold_step)))
    edges = np.linspace(0.0, duration, m + 1)
    mids = 0.5 * (edges[:-1] + edges[1:])
    segs = [(np.clip(out.input_at(t), -tmax, tmax), float(edges[i + 1] - edges[i]))
            for i, t in enumerate(mids)]
    out.segments = segs
    if not check:
        return out
    try:
        sim = resimulate(arm, start, segs)
    except RuntimeError:  # the reference integration gave up (chattering): not verified
        out.resim_final_state = np.full(2 * n, np.nan)
        out.resim_goal_error = float("inf")
        out.resim_within_limits = False
    else:
        out.resim_final_state = sim.final_state
        out.resim_goal_error = goal_distance(sim.final_state, goal)
        out.resim_within_limits = bool(arm.within_joint_limits(sim.q_min)
                                       and arm.within_joint_limits(sim.q_max))
    if obstacles:
        from .collision import DrakeCollisionChecker
        traj = dircol.ReconstructStateTrajectory(result)
        drake = DrakeCollisionChecker(arm, obstacles)
        grid = np.linspace(0.0, duration, max(2, int(np.ceil(duration / 1e-3)) + 1))
        out.min_clearance_m = float(min(drake.distance(traj.value(t).ravel()[:n]) for t in grid))
    return verify_collocation(arm, start, goal, out, obstacles, should_stop)


def verify_collocation(arm, start, goal, res: CollocationResult, obstacles=(),
                       should_stop=None) -> CollocationResult:
    """Verify a collocation's answer as ``plan`` verifies its paths, in place: snapped to
    bang-bang (sign(u) Tmax), polished to the goal on the true model and re-simulated on the
    plant (DOP853; with obstacles at 1 ms, checked with Drake's geometry).  The
    smoothed-friction optimum itself never meets the true model's goal within the
    tolerance, so only its polished snap can be verified."""
    from .polish import polish, snap_to_bang_bang
    if not res.success or not math.isfinite(res.duration):
        res.verified, res.verification = False, "the collocation did not converge"
        return res
    segs = snap_to_bang_bang(res.times, res.inputs, arm.torque_limits)
    pol = polish(arm, start, goal, segs, list(obstacles), feasible_input=False,
                 should_stop=should_stop or (lambda: False))
    if not pol.improved:
        res.verified = False
        res.verification = (f"its bang-bang snap ({len(segs)} segments) did not polish to a "
                            f"verified path ({pol.status.value})")
        return res
    res.verified, res.verification = True, "snapped to bang-bang, polished, re-simulated"
    res.verified_duration = pol.duration
    res.verified_segments = [(np.asarray(t, dtype=float), float(d)) for t, d in pol.segments]
    res.verified_check = pol.check.to_json()
    return res


def checked_problem(arm, start, goal, knots: int = KNOTS, width: float = FRICTION_WIDTH,
                    obstacles=()):
    """(arm model, start, goal, knots, width, obstacles) as ``collocate`` takes them, checked:
    a ParameterError naming what is wrong (the command asks this before it hands the
    collocation to a child process, so that bad input is its one line)."""
    from .arms import ArmModel, load_arm
    from .collision import as_obstacles, endpoint_conflict
    from .errors import require_int, require_number
    from .steering.common import require_distinct
    arm = arm if isinstance(arm, ArmModel) else load_arm(arm)
    knots = require_int("knots", knots, *KNOTS_RANGE)
    width = require_number("friction width [rad/s]", width, FRICTION_WIDTH_RANGE[0],
                           FRICTION_WIDTH_RANGE[1], lo_open=True)
    obstacles = as_obstacles(obstacles)
    start = arm.check_state(start, "start state")
    goal = arm.check_state(goal, "goal state")
    require_distinct(start, goal)
    if obstacles and arm.ndof != 2:
        raise ParameterError("obstacles apply to the two-dof arm (ra2)")
    if obstacles and (msg := endpoint_conflict(arm, obstacles, start, goal)):
        raise ParameterError(msg)
    return arm, start, goal, knots, width, obstacles


def collocate_named(arm_name: str, *args, **kwargs) -> CollocationResult:
    """``collocate`` on the arm of that name (what a child process is handed: a name
    pickles, a model with its Drake plant does not)."""
    from .arms import load_arm
    return collocate(load_arm(arm_name), *args, **kwargs)


#: Duration [s] of the straight-line guess; a route's guess scales it by the square root
#: of its length over the straight line's (time ~ sqrt(distance) at full acceleration).
LINEAR_GUESS_S = 0.6


def linear_guess(start, goal, knots: int):
    """Knot times and states of the straight line in state space over LINEAR_GUESS_S."""
    ts = np.linspace(0.0, LINEAR_GUESS_S, knots)
    return ts, np.array([start + (goal - start) * t / LINEAR_GUESS_S for t in ts])


def route_guess(start, goal, route, knots: int):
    """Knot times and states along ``route`` (configurations), rest-to-rest in arc length
    (3 tau^2 - 2 tau^3), with the start's and goal's own speeds at the two end knots."""
    n = route.shape[1]
    seg = np.linalg.norm(np.diff(route, axis=0), axis=1)
    s = np.r_[0.0, np.cumsum(seg)]
    straight = max(float(np.linalg.norm(goal[:n] - start[:n])), 1e-6)
    T = LINEAR_GUESS_S * math.sqrt(max(1.0, s[-1] / straight))
    ts = np.linspace(0.0, T, knots)
    tau = ts / T
    arc = s[-1] * (3 * tau ** 2 - 2 * tau ** 3)
    q = np.column_stack([np.interp(arc, s, route[:, i]) for i in range(n)])
    # (bending the ends towards a moving start's speeds made SNOPT's start worse, not better)
    v = np.gradient(q, ts, axis=0)
    v[0], v[-1] = start[n:], goal[n:]
    return ts, np.hstack([q, v])


def initial_from_segments(arm, x0, segments):
    """A collocation start from piecewise-constant torques (e.g. a planner's path), re-simulated."""
    from .export import Trajectory

    try:
        return Trajectory.resimulated(arm, x0, segments)
    except RuntimeError as exc:
        from .errors import ParameterError
        raise ParameterError(f"the segments cannot be re-simulated ({exc})") from None


def obstacle_clearance(arm, q, obstacles):
    """Squared distance from each obstacle's centre to each link's capsule axis less the
    grown radius squared, at configuration ``q``, and its Jacobian in q: (g (links * obs,),
    dg/dq (links * obs, ndof)); g >= 0 exactly where the arm clears the obstacles grown by
    the safety margin (``capsule_clearance``, the geometry of ``FastCollisionChecker``)."""
    g, J = capsule_clearance(capsule_geometry(arm, obstacles),
                             np.asarray(q, dtype=float)[None, :])
    return g[0], J[0]


def capsule_geometry(arm, obstacles):
    """Per link: (length, start and end of the capsule's axis, grown radii rho (obs,) =
    r + margin + capsule radius, centres (obs, 2)): the geometry of ``capsule_clearance``."""
    from .collision import SAFETY_MARGIN, Obstacle, capsules

    obstacles = [o if isinstance(o, Obstacle) else Obstacle(*o) for o in obstacles]
    centres = np.array([[o.x, o.y] for o in obstacles]).reshape(-1, 2)
    radii = np.array([o.r for o in obstacles]) + SAFETY_MARGIN
    return [(link.length, a, b, radii + rc, centres)
            for link, (rc, a, b) in zip(arm.params.links, capsules(arm.params))]


def capsule_clearance(geometry, Q):
    """Squared distance from each obstacle's centre to each link's capsule axis, less rho^2,
    at configurations ``Q`` (K, ndof), and its Jacobian in q: (g (K, links * obs),
    dg/dq (K, links * obs, ndof)).

    g >= 0 exactly when the capsule (the axis grown by its radius) clears the obstacle grown
    by the safety margin: one row per link and obstacle.  The squared distance to a segment
    is continuously differentiable in q (the distance to a convex set), and its gradient is
    that at the nearest point held fixed.
    """
    Q = np.asarray(Q, dtype=float)
    K, ndof = Q.shape
    g, J = [], []
    base = np.zeros((K, 2))
    dbase = np.zeros((K, 2, ndof))  # d base / dq
    angle = np.zeros(K)
    for k, (length, a, b, rho, centres) in enumerate(geometry):
        angle = angle + Q[:, k]
        u = np.column_stack([np.cos(angle), np.sin(angle)])  # (K, 2)
        du = np.zeros((K, 2, ndof))
        du[:, :, : k + 1] = np.column_stack([-u[:, 1], u[:, 0]])[:, :, None]  # angle q1+...+qk
        rel = base[:, None, :] - centres[None, :, :]  # (K, obs, 2)
        s = np.clip(-np.einsum("koi,ki->ko", rel, u), a, b)  # the nearest point on the axis
        d = rel + s[:, :, None] * u[:, None, :]  # (K, obs, 2)
        g.append(np.sum(d * d, axis=2) - rho[None, :] ** 2)
        dp = dbase[:, None, :, :] + s[:, :, None, None] * du[:, None, :, :]  # (K, obs, 2, ndof)
        J.append(2.0 * np.einsum("koi,koij->koj", d, dp))
        base = base + length * u
        dbase = dbase + length * du
    return np.concatenate(g, axis=1), np.concatenate(J, axis=1)


def add_obstacle_constraints(prog, geometry, q_vars):
    """g(q) >= 0 of ``obstacle_clearance`` on the knot's angles, with its exact gradient.

    ``geometry``: ``capsule_geometry``, built once rather than in every evaluation.
    """
    def evaluate(qv):
        g, J = capsule_clearance(geometry, qv[None, :])
        return g[0], J[0]

    def clearance(q):  # AutoDiffXd: chain rule through the closed-form Jacobian
        return autodiff_constraint(q, evaluate)

    m = evaluate(np.zeros(len(q_vars)))[0].size
    prog.AddConstraint(clearance, np.zeros(m), np.full(m, np.inf), q_vars)
