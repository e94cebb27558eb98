"""The arm model: a Drake MultibodyPlant from URDF plus the spring and friction.

The MultibodyPlant is the truth for the rigid-body terms (mass matrix with the
rotors' reflected inertia, bias terms).  Motor torques, the spring (joint 1)
and friction act on *motor axes* whose velocities are ``J v``
(``ArmParams.motor_jacobian``), so their generalized force is
``J^T tau_axis``.

Friction follows eq. 5.1-5.3 with the coupled sticking rule of docs/model.md: an
axis at rest sticks while the friction torque needed to hold it at rest,
given the other axes' motion, is within +-fc; otherwise it slips in the
direction it then accelerates, with fc opposing.  For one dof this is exactly
eq. 5.1.  ``ArmModel.acceleration`` implements the rule on the plant;
``resarm_drake.arms.fast`` is the compiled closed form of the same
dynamics, tested equal to this one.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder

from ..errors import InvalidStateError, ParameterError, UnknownArmError
from ..resources import find_resource
from .armfile import ARMS
from .params import ArmParams
from .spring import SpringForce, spring_torque


def add_arm_to_plant(plant, params: ArmParams):
    """Parse the arm's URDF into ``plant``, weld its base to the world and finalize the plant.

    Returns the model instance.  Every plant of an arm (the model, the
    collocation diagram, the collision checker) is built by this function.
    """
    parser = Parser(plant)
    parser.package_map().AddPackageXml(str(find_resource("package.xml")))
    try:
        instances = parser.AddModels(str(find_resource(params.urdf)))
    except RuntimeError as exc:  # Drake's parser: not XML, not a URDF, a bad element
        first = " ".join(str(exc).split())[:300]
        raise ParameterError(f"urdf {params.urdf}: Drake cannot read it ({first})") from None
    if len(instances) != 1:
        raise ParameterError(f"urdf {params.urdf}: one robot expected, got {len(instances)}")
    (instance,) = instances
    check_urdf_structure(plant, params)
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base"))
    if params.gravity > 0.0:
        # a vertical arm: the joints turn about z, so gravity along -y works on them (the
        # default field, along -z, does no work on a planar arm)
        plant.mutable_gravity_field().set_gravity_vector([0.0, -params.gravity, 0.0])
    plant.Finalize()
    return instance


class ArmModel:
    """One arm: its MultibodyPlant (from URDF) and everything steering needs.

    Attributes
    ----------
    params : ArmParams
        The thesis parameters this model was built from.
    plant : pydrake.multibody.plant.MultibodyPlant
        Continuous-time plant parsed from the arm's URDF.
    scene_graph : pydrake.geometry.SceneGraph
        Holds the links' collision geometry.
    diagram : pydrake.systems.framework.Diagram
        Plant + scene graph, with the spring connected as a generalized force
        on joint 1 for the Resonating Arms.  Its exported input port
        ``actuation`` takes the plant's joint actuation.
    torque_limits : ndarray (n,)
        Tmax per motor [Nm].
    joint_lower, joint_upper : ndarray (n,)
        Joint limits [rad] (read from the URDF).
    velocity_lower, velocity_upper : ndarray (n,)
        State bounds on the joint velocities [rad/s].
    motor_jacobian : ndarray (n, n)
        Axis velocities are ``motor_jacobian @ v``.
    """

    def __init__(self, params: ArmParams):
        self.params = params
        self.name = params.name
        #: what ``load_arm`` takes to build this arm again (a child process does): the
        #: name of a built-in arm, or the path of its arm file
        self.source = params.name
        self.ndof = params.ndof
        self.nx = 2 * self.ndof
        builder = DiagramBuilder()
        plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
        self.model_instance = add_arm_to_plant(plant, params)
        self.plant, self.scene_graph = plant, scene_graph
        self.motor_jacobian = np.array(params.motor_jacobian, dtype=float)
        self.spring_system = None
        if params.spring is not None:
            self.spring_system = builder.AddSystem(
                SpringForce(params.spring, self.motor_jacobian[0]))
            self.spring_system.set_name("spring")
            builder.Connect(plant.get_state_output_port(), self.spring_system.get_input_port(0))
            builder.Connect(self.spring_system.get_output_port(0),
                            plant.get_applied_generalized_force_input_port())
        builder.ExportInput(plant.get_actuation_input_port(), "actuation")
        builder.ExportOutput(plant.get_state_output_port(), "state")
        self.diagram = builder.Build()
        self._context = plant.CreateDefaultContext()
        check_collision_geometry(plant, scene_graph, params)

        self.joint_lower = plant.GetPositionLowerLimits().copy()
        self.joint_upper = plant.GetPositionUpperLimits().copy()
        self.velocity_lower = np.array([lo for lo, _ in params.velocity_limits])
        self.velocity_upper = np.array([hi for _, hi in params.velocity_limits])
        self.torque_limits = np.array(params.torque_limits)
        self.coulomb = np.array([f.coulomb for f in params.friction])
        self.viscous = np.array([f.viscous for f in params.friction])
        self.default_start = np.array(params.default_start, dtype=float)
        self.default_goal = np.array(params.default_goal, dtype=float)

    def __repr__(self):
        return f"ArmModel({self.name!r}, ndof={self.ndof})"

    # ----------------------------------------------------------------- plant terms
    def mass_matrix(self, q) -> np.ndarray:
        """M(q) from the MultibodyPlant, including reflected rotor inertia [kg m^2]."""
        self.plant.SetPositions(self._context, np.asarray(q, dtype=float))
        return self.plant.CalcMassMatrix(self._context)

    def bias_term(self, q, v) -> np.ndarray:
        """C(q, v) v from the MultibodyPlant [Nm] (no gravity work: the arm is planar)."""
        self.plant.SetPositions(self._context, np.asarray(q, dtype=float))
        self.plant.SetVelocities(self._context, np.asarray(v, dtype=float))
        return self.plant.CalcBiasTerm(self._context)

    def mass_and_bias(self, x) -> tuple[np.ndarray, np.ndarray]:
        """(``mass_matrix``, ``bias_term``) at state x = [q, v], the plant's state set once."""
        self.plant.SetPositionsAndVelocities(self._context, np.asarray(x, dtype=float))
        return self.plant.CalcMassMatrix(self._context), self.plant.CalcBiasTerm(self._context)

    def gravity_forces(self, q) -> np.ndarray:
        """The generalized forces of gravity from the MultibodyPlant [Nm] (zero for the
        horizontal arms, whose plant's gravity along -z does no work: not asked there, the
        re-simulation calls this at every step)."""
        if self.params.gravity == 0.0:
            return np.zeros(self.ndof)
        self.plant.SetPositions(self._context, np.asarray(q, dtype=float))
        return self.plant.CalcGravityGeneralizedForces(self._context)

    def spring_torque(self, theta1: float) -> float:
        """Spring torque on motor axis 0 (joint 1) [Nm]; 0 for arms without spring."""
        if self.params.spring is None:
            return 0.0
        return float(spring_torque(float(theta1), self.params.spring))

    def axis_velocity(self, v) -> np.ndarray:
        """Velocities of the motor axes, J v [rad/s]."""
        return self.motor_jacobian @ np.asarray(v, dtype=float)

    # ---------------------------------------------------------------- dynamics
    def acceleration(self, x, tau, rest_tol: float = 0.0):
        """Joint accelerations v_dot and the friction torques, with the sticking rule.

        Parameters
        ----------
        x : array (2n,)
            State [q, v].
        tau : array (n,)
            Motor torques [Nm] (not clipped).
        rest_tol : float
            An axis whose speed is at most this is treated as at rest [rad/s].

        Returns
        -------
        vdot : ndarray (n,)
        friction : ndarray (n,)
            Total friction torque on each motor axis (Coulomb + viscous) [Nm].
        stuck : tuple of bool
            Which axes stick.
        """
        x = np.asarray(x, dtype=float)
        tau = np.asarray(tau, dtype=float)
        n = self.ndof
        q, v = x[:n], x[n:]
        J = self.motor_jacobian
        y = J @ v
        rest = [j for j in range(n) if abs(y[j]) <= rest_tol and self.coulomb[j] > 0]
        friction = -self.viscous * y
        for j in range(n):
            if j not in rest:
                friction[j] -= self.coulomb[j] * np.sign(y[j])
        axis = tau + friction
        axis[0] += self.spring_torque(q[0])
        rhs = J.T @ axis - self.bias_term(q, v) + self.gravity_forces(q)
        vdot, coulomb, stuck = _resolve_sticking(self.mass_matrix(q), J, rhs, rest, self.coulomb)
        for j, f in coulomb.items():
            friction[j] += f
        return vdot, friction, stuck

    def dynamics(self, x, tau, rest_tol: float = 0.0) -> np.ndarray:
        """State derivative [v, v_dot] with the sticking rule."""
        x = np.asarray(x, dtype=float)
        vdot, _, _ = self.acceleration(x, tau, rest_tol)
        return np.concatenate([x[self.ndof:], vdot])

    # ---------------------------------------------------------------- kinematics
    def link_points(self, q) -> np.ndarray:
        """Joint and tip positions in the base frame, shape (n + 1, 2) [m].

        Row 0 is the base, row n the end effector (x to the front, y to the
        right, eqs. 6.10-6.13).
        """
        q = np.asarray(q, dtype=float)
        pts = np.zeros((self.ndof + 1, 2))
        angle = 0.0
        for i, link in enumerate(self.params.links):
            angle += q[i]
            pts[i + 1] = pts[i] + link.length * np.array([math.cos(angle), math.sin(angle)])
        return pts

    # ---------------------------------------------------------------- validation
    def check_state(self, x, what: str = "state") -> np.ndarray:
        """Return ``x`` as a float array or raise ``InvalidStateError``.

        Checks the size, finiteness, the joint limits and the velocity bounds.
        """
        try:
            raw = np.asarray(x)
        except (TypeError, ValueError) as exc:
            raise InvalidStateError(f"{what} must be numbers, got {x!r}") from exc
        # real numbers only: booleans, complex values, strings and None are not states
        if raw.dtype.kind not in "iuf":
            raise InvalidStateError(f"{what} must be real numbers, got {x!r}")
        if raw.ndim != 1:
            raise InvalidStateError(f"{what} must be a flat list of {self.nx} numbers, "
                                    f"got shape {raw.shape}")
        arr = raw.astype(float)
        if arr.size != self.nx:
            raise InvalidStateError(
                f"{what} of arm {self.name} needs {self.nx} values "
                f"({', '.join(self.state_names())}), got {arr.size}")
        if not np.all(np.isfinite(arr)):
            raise InvalidStateError(f"{what} contains a non-finite value: {arr.tolist()}")
        n = self.ndof
        names = self.state_names()
        for i in range(n):
            if not self.joint_lower[i] <= arr[i] <= self.joint_upper[i]:
                raise InvalidStateError(
                    f"{what}: {names[i]} = {arr[i]:g} rad is outside the joint limits "
                    f"[{self.joint_lower[i]:.4f}, {self.joint_upper[i]:.4f}]")
            w = arr[n + i]
            if not self.velocity_lower[i] <= w <= self.velocity_upper[i]:
                raise InvalidStateError(
                    f"{what}: {names[n + i]} = {w:g} rad/s is outside the velocity bounds "
                    f"[{self.velocity_lower[i]:g}, {self.velocity_upper[i]:g}]")
        return arr

    def state_names(self) -> list[str]:
        n = self.ndof
        return [f"theta{i + 1}" for i in range(n)] + [f"omega{i + 1}" for i in range(n)]

    @property
    def angle_span(self):
        """(lower, upper) angles [rad] over which the model's angle-dependent terms range: the
        joint limits, and one turn [-pi, pi] for a joint without limits (its terms are
        periodic there: mass matrix, gravity; no spring acts on it)."""
        lo = np.where(np.isfinite(self.joint_lower), self.joint_lower, -np.pi)
        hi = np.where(np.isfinite(self.joint_upper), self.joint_upper, np.pi)
        return lo, hi

    @property
    def unlimited_joints(self) -> list[int]:
        """The joints without limits (continuous joints)."""
        return [k for k in range(self.ndof)
                if not (np.isfinite(self.joint_lower[k]) and np.isfinite(self.joint_upper[k]))]

    def within_joint_limits(self, q, tol: float = 1e-9) -> bool:
        q = np.asarray(q, dtype=float)
        return bool(np.all(q >= self.joint_lower - tol) and np.all(q <= self.joint_upper + tol))

    def within_velocity_limits(self, states, tol: float = 1e-9) -> bool:
        """Whether every joint speed of ``states`` (k, 2n) lies within the velocity limits
        (the arm file's ``velocity_limits``: the motors' top speeds, enforced on every
        trajectory as well as bounding the states one may ask for)."""
        v = np.asarray(states, dtype=float).reshape(-1, 2 * self.ndof)[:, self.ndof:]
        return bool(np.all(v >= self.velocity_lower - tol)
                    and np.all(v <= self.velocity_upper + tol))


#: How far the URDF's collision capsules may differ from the arm file's links [m].
GEOMETRY_TOLERANCE = 1e-9


def check_urdf_structure(plant, params):
    """Raise ParameterError unless the URDF is the arm file's chain: bodies ``base``,
    ``link1`` .. ``link{n}``, revolute joints ``joint1`` .. ``joint{n}`` about z, each
    from the previous body, no other joint, and the arm file's joint limits."""
    from pydrake.multibody.tree import RevoluteJoint
    where = f"urdf {params.urdf}"
    n = params.ndof
    names = ["base"] + [f"link{k + 1}" for k in range(n)]
    for name in names:
        if not plant.HasBodyNamed(name):
            raise ParameterError(f"{where}: no body named {name!r} (the arm's bodies are "
                                 f"{', '.join(names)})")
    joints = [plant.get_joint(j) for j in plant.GetJointIndices()]
    if len(joints) != n:
        raise ParameterError(f"{where}: {len(joints)} joint(s) for an arm of {n} link(s)")
    for k in range(n):
        name = f"joint{k + 1}"
        if not plant.HasJointNamed(name):
            raise ParameterError(f"{where}: no joint named {name!r}")
        joint = plant.GetJointByName(name)
        if not isinstance(joint, RevoluteJoint) or \
                not np.allclose(np.abs(joint.revolute_axis()), [0.0, 0.0, 1.0]):
            raise ParameterError(f"{where}: {name} must be a revolute joint about z")
        if (joint.parent_body().name(), joint.child_body().name()) != (names[k], names[k + 1]):
            raise ParameterError(f"{where}: {name} must join {names[k]} to {names[k + 1]}")
        lo, hi = params.joint_limits[k]
        if not np.allclose([joint.position_lower_limits()[0], joint.position_upper_limits()[0]],
                           [lo, hi], rtol=0.0, atol=1e-9, equal_nan=False):
            raise ParameterError(f"{where}: {name}'s limits [{joint.position_lower_limits()[0]:g},"
                                 f" {joint.position_upper_limits()[0]:g}] rad are not the arm "
                                 f"file's joint_limits[{k}] [{lo:g}, {hi:g}]")


def check_collision_geometry(plant, scene_graph, params):
    """Raise ParameterError unless each link of the URDF carries exactly the collision
    geometry the arm file describes: one capsule along the link (from joint to tip, less
    its caps), of the links' radius (``link_capsules``).  The
    clearance behind ``verified`` is computed from the arm file; Drake's distance on the
    URDF is its second check, so the two must describe the same arm."""
    from pydrake.geometry import Capsule

    from .params import link_capsules as capsules
    inspector = scene_graph.model_inspector()
    for k, (rc, a, b) in enumerate(capsules(params)):
        name = f"link{k + 1}"
        ids = plant.GetCollisionGeometriesForBody(plant.GetBodyByName(name))
        if len(ids) != 1:
            raise ParameterError(f"the URDF's {name} has {len(ids)} collision geometries; it "
                                 f"needs one capsule along the link (radius {rc:g} m, length "
                                 f"{b - a:g} m)")
        shape = inspector.GetShape(ids[0])
        X = inspector.GetPoseInFrame(ids[0])
        axis = X.rotation().matrix()[:, 2]  # a capsule's axis is its frame's z
        centre = X.translation()
        ok = (isinstance(shape, Capsule)
              and abs(shape.radius() - rc) <= GEOMETRY_TOLERANCE
              and abs(shape.length() - (b - a)) <= GEOMETRY_TOLERANCE
              and np.allclose(centre, [0.5 * (a + b), 0.0, 0.0], atol=GEOMETRY_TOLERANCE)
              and abs(abs(axis[0]) - 1.0) <= GEOMETRY_TOLERANCE)
        if not ok:
            what = type(shape).__name__.lower()
            raise ParameterError(
                f"the URDF's {name} collision geometry ({what}) is not the arm file's link: "
                f"a capsule of radius {rc:g} m and length {b - a:g} m along x, centred at "
                f"{0.5 * (a + b):g} m")


def _resolve_sticking(M, J, rhs, rest, fc):
    """Solve M vdot = rhs + J_rest^T f for the Coulomb torques f of the axes at rest.

    Tries every split of the resting axes into sticking (their axis
    acceleration is zero, |f| <= fc) and slipping (f = -fc sign(accel), the
    axis accelerates in that direction), most sticking first, and returns the
    first consistent one as (vdot, {axis: f}, stuck flags).
    """
    n = M.shape[0]
    if not rest:
        return np.linalg.solve(M, rhs), {}, (False,) * n
    for n_stuck in range(len(rest), -1, -1):
        for stuck in itertools.combinations(rest, n_stuck):
            slip = [j for j in rest if j not in stuck]
            for signs in itertools.product((1.0, -1.0), repeat=len(slip)):
                k = len(stuck)
                A = np.zeros((n + k, n + k))
                A[:n, :n] = M
                b = np.zeros(n + k)
                b[:n] = rhs
                for j, s in zip(slip, signs):
                    b[:n] -= J[j] * fc[j] * s
                for i, j in enumerate(stuck):
                    A[:n, n + i] = -J[j]
                    A[n + i, :n] = J[j]
                sol = np.linalg.solve(A, b)
                vdot, f = sol[:n], sol[n:]
                if not all(abs(f[i]) <= fc[j] * (1 + 1e-12) for i, j in enumerate(stuck)):
                    continue
                if not all((J[j] @ vdot) * s > 0 for j, s in zip(slip, signs)):
                    continue
                coulomb = {j: f[i] for i, j in enumerate(stuck)}
                coulomb.update({j: -fc[j] * s for j, s in zip(slip, signs)})
                return vdot, coulomb, tuple(j in stuck for j in range(n))
    raise RuntimeError("no consistent friction state found")  # cannot happen for fc >= 0


def load_arm(name: str) -> ArmModel:
    """Build the model of arm ``name``: ``"linear1"``, ``"ra1"``, ``"ra2"``, or the path of
    an arm file (``*.yaml``, ``resarm_drake.arms.armfile``), whose compiled fast path is
    checked against its plant at random states.

    Raises ``UnknownArmError`` for other names.
    """
    from pathlib import Path
    if isinstance(name, (str, Path)) and str(name).lower().endswith((".yaml", ".yml")):
        from .armfile import check_fast_path, check_well_posed, load_arm_file
        params = load_arm_file(name)
        if params.name in ("linear1", "ra1", "ra2") and params != ARMS[params.name]:
            raise ParameterError(f"arm file {name}: the name {params.name!r} is a built-in "
                                 "arm's; choose another")
        ARMS.setdefault(params.name, params)
        if ARMS[params.name] != params:
            raise ParameterError(f"arm file {name}: another arm named {params.name!r} was "
                                 "loaded in this process; choose another name")
        model = ArmModel(params)
        model.source = _SOURCES[params.name] = str(Path(name).resolve())
        check_well_posed(model)
        check_fast_path(model)
        return model
    try:
        params = ARMS[name]
    except (KeyError, TypeError):
        raise UnknownArmError(
            f"unknown arm {name!r}; choose one of {', '.join(sorted(ARMS))} or an arm file "
            "(*.yaml)") from None
    model = ArmModel(params)
    model.source = _SOURCES.get(name, name)
    return model


#: name -> arm file of the arm files loaded in this process (a child process loads the file)
_SOURCES: dict = {}