"""Arm files: a one- or two-dof spring-and-friction arm described in YAML.

``rd.load_arm("my_arm.yaml")`` and ``resarm plan|optimal|collocate --arm my_arm.yaml``
read one; the three built-in arms are such files too (``resarm_drake/arms/files/``).  A
file gives, with these units (every field is checked; a bad one raises a one-line
``ParameterError`` naming it)::

    name: my_arm                      # letters, digits, - and _
    description: one line
    links:                            # proximal to distal, one or two
      - {mass: 0.6, inertia_com: 0.03, length: 0.4, com_ratio: 0.5}   # kg, kg m^2, m, -
    motors:                           # one per link: motor k drives link k's absolute angle
      - {gear_ratio: 54.0, efficiency: 0.87, rotor_inertia: 3.35e-6, max_motor_torque: 0.085}
                                      # null: a passive joint (no motor, its torque zero)
    friction:                         # on each motor axis: Coulomb [Nm], viscous [Nm s/rad]
      - {coulomb: 0.4793, viscous: 0.0003}
    spring: {r1: 0.105, r2: 0.02, ratio: 5.4, dl: 0.1, d: 0.005, k: 150.0, l0: 0.1, f0: 6.0}
                                      # thesis Appendix A (m, m, -, m, m, N/m, m, N); null: none
    # or a measured spring, its torque on motor axis 0 at evenly spaced angles (rad, rad,
    # Nm; cubic Hermite between them, covering joint 1's limits):
    # spring: {torque_table: {angle_start: -1.1, angle_step: 0.1, torque: [...]}}
    joint_limits: [[-1.0472, 1.0472]]            # rad, per joint; null: no limits (a
                                                 # continuous joint; no spring on it)
    velocity_limits: [[-12.5, 12.5]]             # rad/s, per joint (the state bounds)
    motor_jacobian: [[1.0]]                      # motor axis speeds = J v; two links:
                                                 # [[1, 0], [1, 1]] (motor 2 at the base
                                                 # drives link 2's absolute angle) or
                                                 # [[1, 0], [0, 1]] (it drives the elbow)
    default_start: [-0.88, 0.0]                  # angles [rad], then speeds [rad/s]
    default_goal: [0.88, 0.0]
    urdf: my_arm.urdf                 # optional; without it the URDF is generated
    gravity: 9.81                     # optional, m/s^2: the arm's plane vertical,
                                      # gravity along -y, joint 1's angle from the
                                      # horizontal x axis (joint 2's relative to link 1);
                                      # 0 or absent: horizontal

With a URDF of one's own (bodies ``base``, ``link1``, ``link2``; revolute joints about z),
a link may give its ``length`` alone: its mass, centre of mass and inertia are then taken
from the URDF, whose inertia holds the motor's reflected rotor inertia as the generated
URDF writes it.

The generated URDF puts each motor's reflected rotor inertia (rotor inertia times the
gear ratio squared) on the link whose absolute angle it drives, the model of the compiled
fast path; ``check_fast_path`` compares the two at random states when a file is
loaded.
"""

from __future__ import annotations

import hashlib
import math
import re
from pathlib import Path

import numpy as np

from ..errors import ParameterError
from .params import (ArmParams, FrictionParams, LinkParams, MotorParams, SpringParams,
                     SpringTable)

FILES = Path(__file__).resolve().parent / "files"

#: field -> (unit, check) for each record; a check returns an error text or None
_POSITIVE = (lambda v: None if v > 0 else "must be > 0")
_NONNEGATIVE = (lambda v: None if v >= 0 else "must be >= 0")
_ANY = (lambda v: None)
#: Shortest link [m]: its collision capsule (radius 1 mm, arms.params.link_capsules) must
#: have an axis of its own.
MIN_LINK_LENGTH = 0.01
LINK_FIELDS = {"mass": ("kg", _POSITIVE), "inertia_com": ("kg m^2", _NONNEGATIVE),
               "length": ("m", lambda v: None if v >= MIN_LINK_LENGTH
                          else f"must be at least {MIN_LINK_LENGTH:g}"),
               "com_ratio": ("-", lambda v: None if 0 <= v <= 1 else "must lie in [0, 1]")}
MOTOR_FIELDS = {"gear_ratio": ("-", _POSITIVE),
                "efficiency": ("-", lambda v: None if 0 < v <= 1 else "must lie in (0, 1]"),
                "rotor_inertia": ("kg m^2", _NONNEGATIVE),
                "max_motor_torque": ("Nm", _POSITIVE)}
FRICTION_FIELDS = {"coulomb": ("Nm", _NONNEGATIVE), "viscous": ("Nm s/rad", _NONNEGATIVE)}
SPRING_FIELDS = {"r1": ("m", _POSITIVE), "r2": ("m", _POSITIVE), "ratio": ("-", _POSITIVE),
                 "dl": ("m", _NONNEGATIVE), "d": ("m", _NONNEGATIVE), "k": ("N/m", _POSITIVE),
                 "l0": ("m", _NONNEGATIVE), "f0": ("N", _ANY)}
TABLE_FIELDS = {"angle_start": ("rad", _ANY), "angle_step": ("rad", _POSITIVE)}
#: Most entries of a spring torque table.
MAX_TABLE = 100_000
TOP_FIELDS = ("name", "description", "links", "motors", "friction", "spring", "joint_limits",
              "velocity_limits", "motor_jacobian", "default_start", "default_goal", "urdf",
              "gravity")
#: Largest |value| of any number of a file (the arm is a table-top robot, not a crane).
MAX_VALUE = 1e6


def _number(where: str, value, unit: str, check=_ANY) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(f"{where} [{unit}] must be a number, got {value!r}")
    try:
        value = float(value)
    except OverflowError:  # an integer of hundreds of digits
        raise ParameterError(f"{where} [{unit}] must be finite (at most {MAX_VALUE:g}), got an "
                             f"integer of {len(str(abs(value)))} digits") from None
    if not math.isfinite(value) or abs(value) > MAX_VALUE:
        raise ParameterError(f"{where} [{unit}] must be finite (at most {MAX_VALUE:g}), "
                             f"got {value}")
    problem = check(value)
    if problem:
        raise ParameterError(f"{where} [{unit}] {problem}, got {value:g}")
    return value


def _record(where: str, raw, fields: dict) -> dict:
    if not isinstance(raw, dict):
        raise ParameterError(f"{where} must be a mapping of {', '.join(fields)}, got {raw!r}")
    unknown = sorted(set(raw) - set(fields))
    if unknown:
        raise ParameterError(f"{where}: unknown field {unknown[0]!r} (known: {', '.join(fields)})")
    missing = [f for f in fields if f not in raw]
    if missing:
        raise ParameterError(f"{where}: missing field {missing[0]!r} [{fields[missing[0]][0]}]")
    return {f: _number(f"{where}.{f}", raw[f], unit, check) for f, (unit, check) in fields.items()}


def _list(where: str, raw, n: int | None = None) -> list:
    if not isinstance(raw, (list, tuple)) or (n is not None and len(raw) != n):
        size = "a list" if n is None else f"a list of {n}"
        raise ParameterError(f"{where} must be {size}, got {raw!r}")
    return list(raw)


def _pairs(where: str, raw, n: int, unit: str) -> tuple:
    out = []
    for k, pair in enumerate(_list(where, raw, n)):
        lo, hi = (_number(f"{where}[{k}]", v, unit) for v in _list(f"{where}[{k}]", pair, 2))
        if not lo < hi:
            raise ParameterError(f"{where}[{k}] [{unit}]: the lower bound must lie below the "
                                 f"upper, got [{lo:g}, {hi:g}]")
        out.append((lo, hi))
    return tuple(out)


def _spring(raw, joint1) -> SpringParams | SpringTable | None:
    """The spring of an arm file: Appendix A's mechanism, a torque table, or none; either
    with an optional ``max_torque`` (its rated strength, ``check_well_posed`` holds it)."""
    if raw is None:
        return None
    max_torque = None
    if isinstance(raw, dict) and "max_torque" in raw:
        max_torque = _number("spring.max_torque", raw["max_torque"], "Nm", _POSITIVE)
        raw = {k: v for k, v in raw.items() if k != "max_torque"}
    if not (isinstance(raw, dict) and "torque_table" in raw):
        return SpringParams(**_record("spring", raw, SPRING_FIELDS), max_torque=max_torque)
    if set(raw) != {"torque_table"}:
        raise ParameterError("spring: a torque_table stands alone (no other spring field "
                             "than max_torque)")
    raw = raw["torque_table"]
    if not isinstance(raw, dict):
        raise ParameterError(f"spring.torque_table must be a mapping of angle_start, angle_step "
                             f"and torque, got {raw!r}")
    where = "spring.torque_table"
    torque = _list(f"{where}.torque", raw.get("torque"))
    if not 3 <= len(torque) <= MAX_TABLE:
        raise ParameterError(f"{where}.torque must list 3 to {MAX_TABLE} torques, "
                             f"got {len(torque)}")
    torque = tuple(_number(f"{where}.torque[{k}]", v, "Nm") for k, v in enumerate(torque))
    fields = _record(where, {k: v for k, v in raw.items() if k != "torque"}, TABLE_FIELDS)
    table = SpringTable(fields["angle_start"], fields["angle_step"], torque, max_torque)
    if table.angle_start > joint1[0] or table.angle_end < joint1[1]:
        raise ParameterError(f"{where}: its angles [{table.angle_start:g}, {table.angle_end:g}] "
                             f"rad must cover joint_limits[0] [{joint1[0]:g}, {joint1[1]:g}]")
    return table


def parse_arm(data: dict, folder: Path | None = None) -> ArmParams:
    """An ``ArmParams`` from the mapping of an arm file (see the module docstring)."""
    if not isinstance(data, dict):
        raise ParameterError(f"an arm file holds a mapping of {', '.join(TOP_FIELDS)}")
    unknown = sorted(set(data) - set(TOP_FIELDS))
    if unknown:
        raise ParameterError(f"arm file: unknown field {unknown[0]!r} "
                             f"(known: {', '.join(TOP_FIELDS)})")
    for f in ("name", "links", "motors", "friction", "joint_limits", "velocity_limits",
              "motor_jacobian", "default_start", "default_goal"):
        if f not in data:
            raise ParameterError(f"arm file: missing field {f!r}")
    name = data["name"]
    if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9_-]{1,64}", name):
        raise ParameterError(f"name must be 1-64 letters, digits, - or _, got {name!r}")
    links = _list("links", data["links"])
    n = len(links)
    if n not in (1, 2):
        raise ParameterError(f"links: one or two links (the compiled path's arms), got {n}")
    motors = tuple(MotorParams.none() if r is None
                   else MotorParams(**_record(f"motors[{k}]", r, MOTOR_FIELDS))
                   for k, r in enumerate(_list("motors", data["motors"], n)))
    if all(m.passive for m in motors):
        raise ParameterError("motors: at least one joint needs a motor (null: a passive joint)")
    urdf = _urdf_path(data.get("urdf"), folder)
    links = tuple(_link(k, r, urdf, motors[k]) for k, r in enumerate(links))
    friction = tuple(FrictionParams(**_record(f"friction[{k}]", r, FRICTION_FIELDS))
                     for k, r in enumerate(_list("friction", data["friction"], n)))
    raw_joints = _list("joint_limits", data["joint_limits"], n)
    # null: a joint without limits (a continuous joint)
    limited = _pairs("joint_limits", [[-1.0, 1.0] if r is None else r for r in raw_joints],
                     n, "rad")
    joints = tuple((-math.inf, math.inf) if r is None else lim
                   for r, lim in zip(raw_joints, limited))
    if any(lo < -math.pi or hi > math.pi for lo, hi in joints if math.isfinite(lo)):
        raise ParameterError("joint_limits [rad] must lie within [-pi, pi] (null: a joint "
                             "without limits)")
    if data.get("spring") is not None and not math.isfinite(joints[0][0]):
        raise ParameterError("spring: joint 1 needs limits for a spring (it winds up without "
                             "end on a joint that turns freely)")
    spring = _spring(data.get("spring"), joints[0])
    speeds = _pairs("velocity_limits", data["velocity_limits"], n, "rad/s")
    J = tuple(tuple(_number(f"motor_jacobian[{i}][{j}]", v, "-")
                    for j, v in enumerate(_list(f"motor_jacobian[{i}]", row, n)))
              for i, row in enumerate(_list("motor_jacobian", data["motor_jacobian"], n)))
    absolute = [[1.0] * (k + 1) + [0.0] * (n - k - 1) for k in range(n)]
    relative = [[1.0 if i == k else 0.0 for i in range(n)] for k in range(n)]
    if [list(row) for row in J] == relative and n == 2:
        # the elbow's motor rides on link 1 and drives the relative angle; the compiled
        # path puts a rotor's reflected inertia on link 2's absolute angle, so it has none
        if motors[1].reflected_inertia != 0.0:
            raise ParameterError("motor_jacobian [[1, 0], [0, 1]] (the elbow's motor drives the "
                                 "relative angle) needs motors[1].rotor_inertia 0")
    elif [list(row) for row in J] != absolute:
        raise ParameterError(f"motor_jacobian must be {absolute} (motor k drives link k's "
                             f"absolute angle) or, with two links, {relative} (the elbow's "
                             "motor drives the relative angle)")
    states = {}
    for f in ("default_start", "default_goal"):
        x = tuple(_number(f"{f}[{i}]", v, "rad" if i < n else "rad/s")
                  for i, v in enumerate(_list(f, data[f], 2 * n)))
        for i in range(n):
            if not joints[i][0] <= x[i] <= joints[i][1]:
                raise ParameterError(f"{f}[{i}] [rad] lies outside joint_limits[{i}]")
            if not speeds[i][0] <= x[n + i] <= speeds[i][1]:
                raise ParameterError(f"{f}[{n + i}] [rad/s] lies outside velocity_limits[{i}]")
        states[f] = x
    description = data.get("description", "")
    if not isinstance(description, str):
        raise ParameterError(f"description must be text, got {description!r}")
    gravity = _number("gravity", data.get("gravity", 0.0), "m/s^2",
                      lambda v: None if 0 <= v <= 100 else "must lie in [0, 100]")
    params = ArmParams(name=name, urdf="", links=links, motors=motors, friction=friction,
                       spring=spring, joint_limits=joints, velocity_limits=speeds,
                       motor_jacobian=J, description=description, gravity=gravity, **states)
    import dataclasses
    return dataclasses.replace(params, urdf=urdf or str(write_urdf(params)))


def _urdf_path(urdf, folder) -> str | None:
    """The file of an arm file's ``urdf`` field (beside the arm file, or shipped with the
    package); None without one."""
    if urdf is None:
        return None
    if not isinstance(urdf, str):
        raise ParameterError(f"urdf must be a file name, got {urdf!r}")
    from ..resources import urdf_dir
    given = Path(urdf) if folder is None or Path(urdf).is_absolute() else folder / urdf
    if given.is_file():
        return str(given.resolve())
    if not (urdf_dir() / urdf).is_file():
        raise ParameterError(f"urdf {urdf!r}: no such file")
    return urdf


#: The link fields that a URDF of one's own may give instead of the file.
URDF_LINK_FIELDS = ("mass", "inertia_com", "com_ratio")


def _link(k: int, raw, urdf: str | None, motor: MotorParams) -> LinkParams:
    """Link k from its record; with a URDF of one's own, a record of its ``length`` alone
    takes the mass, centre of mass and inertia from the URDF's ``link{k+1}``."""
    where = f"links[{k}]"
    if urdf is not None and isinstance(raw, dict) and not set(URDF_LINK_FIELDS) & set(raw):
        length = _record(where, raw, {"length": LINK_FIELDS["length"]})["length"]
        return LinkParams(length=length, **urdf_link_inertia(urdf, k, length, motor))
    return LinkParams(**_record(where, raw, LINK_FIELDS))


def urdf_link_inertia(urdf: str, k: int, length: float, motor: MotorParams) -> dict:
    """Mass [kg], centre of mass (as a share of ``length``) and inertia about it [kg m^2]
    of link k as the URDF's body ``link{k+1}`` has them.  The URDF's inertia holds the
    motor's reflected rotor inertia, as the generated URDF writes it (motor k drives link
    k's absolute angle, which Drake's joint rotor inertia would not model), so that is
    taken off."""
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import MultibodyPlant

    from ..resources import find_resource
    where = f"urdf: link{k + 1}"
    plant = MultibodyPlant(0.0)
    parser = Parser(plant)
    parser.package_map().AddPackageXml(str(find_resource("package.xml")))
    try:
        parser.AddModels(str(find_resource(urdf)))
        body = plant.GetBodyByName(f"link{k + 1}")
    except RuntimeError as exc:
        raise ParameterError(f"{where}: {' '.join(str(exc).split())[:200]}") from None
    M = body.default_spatial_inertia()
    com = np.asarray(M.get_com())
    if abs(com[1]) > 1e-9 * length:
        raise ParameterError(f"{where}: the centre of mass must lie on the link's x axis "
                             f"(y = {com[1]:g} m)")
    izz = float(M.Shift(com).CalcRotationalInertia().CopyToFullMatrix3()[2, 2])
    inertia = izz - motor.reflected_inertia
    if inertia < 0:
        raise ParameterError(f"{where}: its inertia {izz:g} kg m^2 is below motor {k}'s "
                             f"reflected rotor inertia {motor.reflected_inertia:g}")
    ratio = float(com[0]) / length
    if not 0.0 <= ratio <= 1.0:
        raise ParameterError(f"{where}: the centre of mass (x = {com[0]:g} m) must lie "
                             f"between the joint and the link's end ({length:g} m)")
    return {"mass": float(M.get_mass()), "inertia_com": inertia, "com_ratio": ratio}


#: Largest input file read (an arm file, a scene, a URDF) [bytes]: a torque table of
#: MAX_TABLE entries fits; a device or a runaway file is refused, not read without end.
MAX_FILE_BYTES = 4 << 20


def read_text_file(path, what: str) -> str:
    """The text of a small input file, as UTF-8; a one-line ParameterError when it cannot be
    read, is not a regular file, is larger than ``MAX_FILE_BYTES`` or is not UTF-8."""
    path = Path(path)
    try:
        if path.exists() and not path.is_file():
            raise ParameterError(f"{what} {path}: not a regular file")
        with open(path, "rb") as f:
            raw = f.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise ParameterError(f"{what} {path}: cannot read it ({exc.strerror or exc})") from None
    if len(raw) > MAX_FILE_BYTES:
        raise ParameterError(f"{what} {path}: larger than {MAX_FILE_BYTES >> 20} MiB")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ParameterError(f"{what} {path}: not UTF-8 text (byte {exc.start})") from None


def load_yaml_strict(text: str):
    """YAML as ``yaml.safe_load`` reads it, but a key given twice in one mapping is an
    error (PyYAML keeps the last one silently)."""
    import yaml

    # libyaml's loader where PyYAML has it: a scene of a thousand obstacles reads in
    # milliseconds, not a second
    class StrictLoader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):
        pass

    def mapping(loader, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            key = loader.construct_object(key_node, deep=deep)
            try:
                duplicate = key in seen
            except TypeError:  # an unhashable key: construct_mapping says so
                break
            if duplicate:
                raise yaml.constructor.ConstructorError(
                    None, None, f"the key {key!r} is given twice", key_node.start_mark)
            seen.add(key)
        return loader.construct_mapping(node, deep=deep)

    StrictLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, mapping)
    return yaml.load(text, Loader=StrictLoader)  # noqa: S506 (a SafeLoader subclass)


def read_yaml_file(path, what: str):
    """The YAML of a small input file (``read_text_file``, ``load_yaml_strict``); a one-line
    ParameterError naming ``what`` when it cannot be read or is not YAML."""
    import yaml
    text = read_text_file(path, what)
    try:
        return load_yaml_strict(text)
    except yaml.YAMLError as exc:
        raise ParameterError(f"{what} {path}: not YAML ({' '.join(str(exc).split())})") \
            from None


def load_arm_file(path) -> ArmParams:
    """Read an arm file (YAML); a one-line ParameterError for anything wrong in it."""
    path = Path(path)
    data = read_yaml_file(path, "arm file")
    try:
        return parse_arm(data, path.parent)
    except ParameterError as exc:
        raise ParameterError(f"arm file {path}: {exc}") from None
    except (TypeError, ValueError, OverflowError) as exc:  # a dataclass's own check
        raise ParameterError(f"arm file {path}: {exc}") from None


def _spring_dict(spring, rec):
    if spring is None:
        return None
    if isinstance(spring, SpringTable):
        out = {"torque_table": {"angle_start": spring.angle_start,
                                "angle_step": spring.angle_step,
                                "torque": list(spring.torque)}}
    else:
        out = rec(spring, SPRING_FIELDS)
    if spring.max_torque is not None:
        out["max_torque"] = float(spring.max_torque)
    return out


def arm_dict(p: ArmParams) -> dict:
    """The mapping of an arm file that gives ``p`` back (``parse_arm``)."""
    def rec(obj, fields):
        return {f: float(getattr(obj, f)) for f in fields}
    return {"name": p.name, "description": p.description,
            "links": [rec(link, LINK_FIELDS) for link in p.links],
            "motors": [None if m.passive else rec(m, MOTOR_FIELDS) for m in p.motors],
            "friction": [rec(f, FRICTION_FIELDS) for f in p.friction],
            "spring": _spring_dict(p.spring, rec),
            "joint_limits": [[float(a), float(b)] if math.isfinite(a) else None
                             for a, b in p.joint_limits],
            "velocity_limits": [[float(a), float(b)] for a, b in p.velocity_limits],
            "motor_jacobian": [[float(v) for v in row] for row in p.motor_jacobian],
            "default_start": [float(v) for v in p.default_start],
            "default_goal": [float(v) for v in p.default_goal],
            "urdf": p.urdf, **({"gravity": float(p.gravity)} if p.gravity else {})}


def dump_arm(p: ArmParams, path) -> Path:
    """Write ``p`` as an arm file (numbers as Python writes them: read back, the same)."""
    import yaml
    path = Path(path)
    path.write_text(yaml.safe_dump(arm_dict(p), sort_keys=False, default_flow_style=None))
    return path


def builtin(name: str) -> ArmParams:
    """The built-in arm ``name`` from its shipped file."""
    return load_arm_file(FILES / f"{name}.yaml")


def urdf_text(p: ArmParams) -> str:
    """A URDF of the arm: planar links about z, capsule collision geometry along each link,
    each motor's reflected rotor inertia on the link whose absolute angle it drives."""
    r = repr
    out = ['<?xml version="1.0"?>',
           f'<!-- generated by resarm_drake from the arm file of {p.name} -->',
           f'<robot name="{p.name}" xmlns:drake="http://drake.mit.edu">', '  <link name="base"/>']
    for k, (link, motor) in enumerate(zip(p.links, p.motors)):
        izz = link.inertia_com + motor.reflected_inertia
        c = link.com_distance
        out += [f'  <link name="link{k + 1}">', '    <inertial>',
                f'      <origin xyz="{r(c)} 0 0" rpy="0 0 0"/>',
                f'      <mass value="{r(link.mass)}"/>',
                # ixx = iyy = izz: moments that Drake accepts as physical for any izz >= 0
                # (only izz acts on a planar arm)
                f'      <inertia ixx="{r(izz)}" ixy="0" ixz="0" iyy="{r(izz)}" iyz="0" '
                f'izz="{r(izz)}"/>', '    </inertial>',
                '    <visual>',
                f'      <origin xyz="{r(link.length / 2)} 0 0" rpy="0 1.5707963267948966 0"/>',
                f'      <geometry><cylinder radius="0.01" length="{r(link.length)}"/></geometry>',
                '    </visual>', '    <collision>',
                f'      <origin xyz="{r(link.length / 2)} 0 0" rpy="0 1.5707963267948966 0"/>',
                f'      <geometry><capsule radius="0.001" length="{r(link.length - 0.002)}"/>'
                '</geometry>', '    </collision>', '  </link>']
    for k, (lo, hi) in enumerate(p.joint_limits):
        x = 0.0 if k == 0 else p.links[k - 1].length
        # a joint without limits is URDF's continuous joint (Drake: a revolute joint
        # whose limits are infinite)
        kind, bounds = (("revolute", f'lower="{r(lo)}" upper="{r(hi)}" ')
                        if math.isfinite(lo) else ("continuous", ""))
        out += [f'  <joint name="joint{k + 1}" type="{kind}">',
                f'    <parent link="{"base" if k == 0 else f"link{k}"}"/>',
                f'    <child link="link{k + 1}"/>',
                f'    <origin xyz="{r(x)} 0 0" rpy="0 0 0"/>', '    <axis xyz="0 0 1"/>',
                f'    <limit {bounds}'
                f'effort="{r(p.motors[k].max_torque)}" velocity="100"/>', '  </joint>']
    for k, motor in enumerate(p.motors):
        if motor.passive:
            continue  # no actuator: the plant's actuation input is the motors' torques
        out += [f'  <transmission name="motor{k + 1}">',
                '    <type>transmission_interface/SimpleTransmission</type>',
                f'    <joint name="joint{k + 1}"><hardwareInterface>EffortJointInterface'
                '</hardwareInterface></joint>',
                f'    <actuator name="motor{k + 1}">', '      <drake:rotor_inertia value="0.0"/>',
                f'      <drake:gear_ratio value="{r(motor.gear_ratio)}"/>', '    </actuator>',
                '  </transmission>']
    out.append('</robot>')
    return "\n".join(out) + "\n"


def generated_urdf_folder() -> Path:
    """The cache folder of the generated URDFs."""
    import tempfile
    return Path(tempfile.gettempdir()) / "resarm_drake_urdf"


def write_urdf(p: ArmParams) -> Path:
    """The generated URDF in a cache folder, named by its content (the same file gives the
    same path)."""
    text = urdf_text(p)
    folder = generated_urdf_folder()
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{p.name}-{hashlib.sha256(text.encode()).hexdigest()[:16]}.urdf"
    if not path.is_file():
        tmp = path.with_suffix(f".tmp{np.random.randint(1 << 30)}")
        tmp.write_text(text)
        tmp.replace(path)
    return path


def check_fast_path(model, states: int = 5, seed: int = 0, tol: float = 1e-9):
    """The compiled path's accelerations against the plant's at random states of the arm's
    bounds (every torque sign); a ParameterError naming the largest difference."""
    from .fast import FastArm
    fast = FastArm(model.params)
    rng = np.random.default_rng(seed)
    n = model.ndof
    worst = 0.0
    for _ in range(states):
        x = np.r_[rng.uniform(*model.angle_span),
                  rng.uniform(0.5 * model.velocity_lower, 0.5 * model.velocity_upper)]
        tau = rng.choice((-1.0, 1.0), size=n) * model.torque_limits
        a_plant = np.asarray(model.acceleration(x, tau)[0])
        a_fast = np.asarray(fast.acceleration(x, tau)[0])
        scale = max(1.0, float(np.max(np.abs(a_plant))))
        worst = max(worst, float(np.max(np.abs(a_plant - a_fast))) / scale)
    if worst > tol:
        raise ParameterError(f"arm {model.name}: the compiled path and the plant disagree "
                             f"(relative acceleration difference {worst:.2e} > {tol:g})")
    return worst


def peak_spring_torque(params, points: int = 2001) -> float:
    """The spring's largest |torque| on joint 1 over joint 1's range [Nm], on ``points``
    evenly spaced angles with both limits (0 without a spring; joint 1 must have limits)."""
    from .fast import FastArm, spring_torque_and_slope
    if params.spring is None:
        return 0.0
    P = FastArm(params).P
    return max(abs(spring_torque_and_slope(float(t), P)[0])
               for t in np.linspace(*params.joint_limits[0], points))


#: Bounds that keep an arm's model well posed for the steering's fixed-step integration
#: and the reference's: the fastest acceleration within the limits [rad/s^2] (the thesis
#: arms reach about 600), the spring's fastest small oscillation [rad/s] (about 14 on the
#: thesis arms; at 300 the compiled integration takes 20 000 steps per second of motion)
#: and the mass matrix's condition number over the joint range.
MAX_ACCELERATION = 1e5
MAX_SPRING_FREQUENCY = 300.0
MAX_MASS_CONDITION = 1e8


def check_well_posed(model):
    """A ParameterError unless the arm's model is well posed: a mass matrix positive definite
    and well conditioned over the joint range, accelerations and a spring stiffness within
    what a fixed-step integration of a table-top arm can follow (the bounds above)."""
    from .fast import FastArm, spring_torque_and_slope
    name = f"arm {model.name}"
    lo, hi = model.angle_span
    grid = ([np.zeros(1)] if model.ndof == 1 else
            [np.array([0.0, q2]) for q2 in np.linspace(lo[1], hi[1], 41)])
    inverses = []
    for q in grid:
        M = np.asarray(model.mass_matrix(q))
        eig = np.linalg.eigvalsh(M)
        if not (np.all(np.isfinite(eig)) and eig[0] > 0.0
                and eig[-1] <= MAX_MASS_CONDITION * eig[0]):
            raise ParameterError(f"{name}: its mass matrix is singular or ill conditioned at "
                                 f"q = {np.round(q, 3).tolist()} (eigenvalues {eig[0]:.3g}, "
                                 f"{eig[-1]:.3g} kg m^2): give each link an inertia about its "
                                 "joint")
        inverses.append(np.linalg.inv(M))
    fast = FastArm(model.params)
    q1 = np.linspace(lo[0], hi[0], 401)
    spring = [spring_torque_and_slope(float(t), fast.P) for t in q1]
    torque_s = max(abs(ts) for ts, _ in spring)
    slope = max(abs(k) for _, k in spring)
    rated = getattr(model.params.spring, "max_torque", None)
    if rated is not None and (peak := peak_spring_torque(model.params)) > rated:
        raise ParameterError(f"{name}: its spring puts up to {peak:.6g} Nm on joint 1 over "
                             f"the joint's range, beyond its max_torque {rated:g} Nm")
    J = model.motor_jacobian
    axis = model.torque_limits + model.coulomb
    from .fast.layout import gravity_bound
    gravity = gravity_bound(fast.P)
    accel = max(float(np.max(np.abs(Mi @ J.T) @ axis + np.abs(Mi[:, 0]) * torque_s
                             + np.abs(Mi) @ gravity)) for Mi in inverses)
    if not accel <= MAX_ACCELERATION:
        raise ParameterError(f"{name}: its torques, spring and gravity accelerate it at up to "
                             f"{accel:.3g} rad/s^2, beyond the {MAX_ACCELERATION:g} a table-top "
                             "arm's model is checked for (too strong for its inertia)")
    frequency = math.sqrt(slope * max(float(Mi[0, 0]) for Mi in inverses))
    if not frequency <= MAX_SPRING_FREQUENCY:
        raise ParameterError(f"{name}: its spring is too stiff for its inertia (it oscillates at "
                             f"up to {frequency:.3g} rad/s, beyond {MAX_SPRING_FREQUENCY:g})")


#: The built-in arms by name, read from their shipped files (an arm file loaded later joins
#: under its own name).
ARMS: dict[str, ArmParams] = {name: builtin(name) for name in ("linear1", "ra1", "ra2")}

__all__ = ["ARMS", "arm_dict", "builtin", "check_fast_path", "check_well_posed", "dump_arm",
           "load_arm_file", "parse_arm", "peak_spring_torque", "urdf_text", "write_urdf"]
