"""Arm files: the three built-in arms are files that give today's models bit for bit, an arm
of our own plans and verifies, and every bad field is one line naming it."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

import resarm_drake as rd
from resarm_drake.arms.armfile import FILES, check_fast_path, load_arm_file, urdf_text
from resarm_drake.cli import EXIT_USAGE, main
from resarm_drake.errors import ParameterError

#: Our own prototype: longer upper link, lighter forearm, a stiffer and more pre-stressed
#: spring, other gears and motors.
PROTO = {
    "name": "proto2", "description": "a stiffer-spring prototype",
    "links": [{"mass": 0.8, "inertia_com": 0.04, "length": 0.45, "com_ratio": 0.45},
              {"mass": 0.5, "inertia_com": 0.02, "length": 0.35, "com_ratio": 0.5}],
    "motors": [{"gear_ratio": 60.0, "efficiency": 0.85, "rotor_inertia": 3.0e-6,
                "max_motor_torque": 0.1},
               {"gear_ratio": 150.0, "efficiency": 0.85, "rotor_inertia": 3.0e-6,
                "max_motor_torque": 0.1}],
    "friction": [{"coulomb": 0.4, "viscous": 0.0003}, {"coulomb": 0.5, "viscous": 0.0005}],
    "spring": {"r1": 0.105, "r2": 0.02, "ratio": 5.4, "dl": 0.1, "d": 0.005, "k": 250.0,
               "l0": 0.1, "f0": 8.0},
    "joint_limits": [[-1.0, 1.0], [-2.2, 2.2]],
    "velocity_limits": [[-15.0, 15.0], [-20.0, 20.0]],
    "motor_jacobian": [[1.0, 0.0], [1.0, 1.0]],
    "default_start": [-0.8, 0.0, 0.0, 0.0], "default_goal": [0.8, 0.0, 0.0, 0.0],
}


@pytest.fixture(scope="module")
def proto_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("arm") / "proto2.yaml"
    path.write_text(yaml.safe_dump(PROTO))
    return path


@pytest.fixture(scope="module")
def proto(proto_file):
    return rd.load_arm(str(proto_file))


@pytest.mark.parametrize("name,optimum", [("linear1", 0.335292), ("ra1", 0.329009),
                                          ("ra2", 0.521375)])
def test_the_built_in_files_give_todays_models_and_optima(name, optimum):
    from resarm_drake.arms.armfile import arm_dict, parse_arm
    params = load_arm_file(FILES / f"{name}.yaml")
    assert parse_arm(arm_dict(params)) == params  # written and read back: every double
    model = rd.load_arm(str(FILES / f"{name}.yaml"))
    res = rd.make_steering(model)(model.default_start, model.default_goal)
    assert round(res.duration, 6) == optimum


def test_an_arm_of_our_own_checks_its_fast_path_and_steers(proto):
    assert proto.name == "proto2" and proto.ndof == 2
    assert check_fast_path(proto, states=10, seed=3) <= 1e-9
    res = rd.make_steering(proto)(proto.default_start, proto.default_goal)
    assert res.success
    from resarm_drake.steering.verify import verify
    assert verify(proto, res).verified
    # its own numbers, not the thesis arm's
    assert proto.torque_limits[0] == pytest.approx(0.1 * 60 * 0.85)
    assert "0.45" in urdf_text(proto.params) and "0.4 " not in urdf_text(proto.params)


def test_a_urdf_of_ones_own_gives_the_links_inertias(proto, tmp_path):
    """A file whose links give their length alone takes mass, centre of mass and inertia from
    its URDF (here the prototype's, written out): the same arm as the file that gives them,
    and the fast path checked against the plant at load."""
    (tmp_path / "proto_urdf.urdf").write_text(urdf_text(proto.params))
    data = json.loads(json.dumps(PROTO))
    data.update(name="proto_urdf", urdf="proto_urdf.urdf",
                links=[{"length": link["length"]} for link in PROTO["links"]])
    path = tmp_path / "proto_urdf.yaml"
    path.write_text(yaml.safe_dump(data))
    arm = rd.load_arm(str(path))
    for mine, given in zip(arm.params.links, proto.params.links):
        assert mine.mass == pytest.approx(given.mass, rel=1e-12)
        assert mine.com_ratio == pytest.approx(given.com_ratio, rel=1e-12)
        assert mine.inertia_com == pytest.approx(given.inertia_com, rel=1e-9)
    assert check_fast_path(arm, states=5, seed=1) <= 1e-9
    # a URDF link lighter in inertia than its motor's reflected rotor inertia: one line
    data["motors"][1]["rotor_inertia"] = 1.0
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ParameterError, match="link2: its inertia .* below motor 1's"):
        rd.load_arm(str(path))


def _table(fn, lo=-1.2, hi=1.2, step=0.01):
    angles = np.arange(round((hi - lo) / step) + 1) * step + lo
    return {"torque_table": {"angle_start": lo, "angle_step": step,
                             "torque": [float(fn(a)) for a in angles]}}


def test_a_torsion_spring_given_as_a_table_is_that_spring_on_the_plant_and_compiled(tmp_path):
    """A linear torsion spring (-4 Nm/rad) as a torque table: central differences and cubic
    Hermite interpolation reproduce a linear torque exactly, so the plant's spring and the
    compiled one equal -4 theta between the knots too (to rounding); the two paths agree."""
    data = json.loads(json.dumps(PROTO))
    data.update(name="torsion", spring=_table(lambda a: -4.0 * a))
    path = tmp_path / "torsion.yaml"
    path.write_text(yaml.safe_dump(data))
    arm = rd.load_arm(str(path))
    from resarm_drake.arms.fast import FastArm
    fast = FastArm(arm.params)
    for theta in np.random.default_rng(0).uniform(-1.0, 1.0, 20):
        assert arm.spring_torque(theta) == pytest.approx(-4.0 * theta, abs=1e-12)
        assert fast.spring_torque(theta) == pytest.approx(-4.0 * theta, abs=1e-12)
    assert check_fast_path(arm, states=10, seed=1) <= 1e-9
    res = rd.make_steering(arm)(arm.default_start, arm.default_goal)
    from resarm_drake.steering.verify import verify
    assert res.success and verify(arm, res).verified
    # the file round-trips
    from resarm_drake.arms.armfile import arm_dict, parse_arm
    assert parse_arm(arm_dict(arm.params)).spring == arm.params.spring


def test_the_thesis_spring_as_a_table_gives_its_optimum(tmp_path):
    """ra2 with its Appendix A spring sampled every 10 mrad: the optimum within 0.01 % of
    the closed form's 0.521375 s (the table's interpolation error, O(h^3) ~ 1e-4 Nm of a
    spring torque of several Nm, moves the optimum by far less)."""
    from resarm_drake.arms.armfile import arm_dict
    from resarm_drake.arms.spring import spring_torque
    ra2 = rd.load_arm("ra2")
    data = arm_dict(ra2.params)
    data.update(name="ra2_table", spring=_table(lambda a: spring_torque(a, ra2.params.spring)))
    data.pop("urdf")
    path = tmp_path / "ra2_table.yaml"
    path.write_text(yaml.safe_dump(data))
    arm = rd.load_arm(str(path))
    for theta in np.linspace(-1.0, 1.0, 41):
        assert arm.spring_torque(theta) == pytest.approx(ra2.spring_torque(theta), abs=1e-3)
    res = rd.make_steering(arm)(arm.default_start, arm.default_goal)
    assert res.success
    assert abs(res.duration / 0.521375 - 1) < 1e-4


@pytest.mark.slow
@pytest.mark.parametrize("obstacles", [[], [(0.75, 0.0, 0.15)]])
def test_an_arm_of_our_own_plans_and_verifies(proto, obstacles):
    from resarm_drake.collision import Obstacle
    from resarm_drake.steering.verify import check_segments
    res = rd.plan(proto, obstacles=obstacles, seed=0, time_budget=30)
    assert res.success, res["status"]
    # at the goal tolerance the run states for its answer (a polished one: the polish's)
    v = check_segments(proto, res.start, res.goal, res.segments, res["tolerance"],
                       obstacles=[Obstacle(*o) for o in obstacles] or None)
    assert v.verified


def _bad(tmp_path, change):
    data = json.loads(json.dumps(PROTO))
    change(data)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


BAD = {
    "missing link mass": (lambda d: d["links"][0].pop("mass"), "links[0]: missing field 'mass'"),
    "negative stiffness": (lambda d: d["spring"].update(k=-5.0), "spring.k [N/m] must be > 0"),
    "non-finite friction": (lambda d: d["friction"][1].update(coulomb=float("nan")),
                            "friction[1].coulomb [Nm] must be finite"),
    "unknown field": (lambda d: d.update(colour="red"), "unknown field 'colour'"),
    "unknown link field": (lambda d: d["links"][1].update(width=0.1),
                           "links[1]: unknown field 'width'"),
    "efficiency above 1": (lambda d: d["motors"][0].update(efficiency=1.5),
                           "motors[0].efficiency [-] must lie in (0, 1]"),
    "start outside the limits": (lambda d: d.update(default_start=[2.0, 0, 0, 0]),
                                 "default_start[0] [rad] lies outside joint_limits[0]"),
    "a string for a number": (lambda d: d["links"][0].update(length="long"),
                              "links[0].length [m] must be a number"),
    "a motor at the elbow with a rotor": (
        lambda d: d.update(motor_jacobian=[[1.0, 0.0], [0.0, 1.0]]),
        "needs motors[1].rotor_inertia 0"),
    "a motor jacobian of neither kind": (
        lambda d: d.update(motor_jacobian=[[1.0, 0.0], [1.0, 2.0]]), "motor_jacobian must be"),
    "no motor at all": (lambda d: d.update(motors=[None, None]), "at least one joint needs"),
    "a torque table short of the joint limits": (
        lambda d: d.update(spring=_table(lambda a: -a, lo=-0.5, hi=0.5)),
        "must cover joint_limits[0]"),
    "a torque table with a NaN": (
        lambda d: d.update(spring={"torque_table": {"angle_start": -1.0, "angle_step": 1.0,
                                                    "torque": [1.0, float("nan"), 0.0]}}),
        "spring.torque_table.torque[1] [Nm] must be finite"),
    "a torque table beside other spring fields": (
        lambda d: d["spring"].update(torque_table={}), "a torque_table stands alone"),
    "a torque table without a step": (
        lambda d: d.update(spring={"torque_table": {"angle_start": -1.0, "torque": [0, 0, 0]}}),
        "spring.torque_table: missing field 'angle_step'"),
    "a 400-digit mass": (lambda d: d["links"][0].update(mass=10 ** 400),
                         "links[0].mass [kg] must be finite"),
    "a 1 mm link": (lambda d: d["links"][1].update(length=0.001),
                    "links[1].length [m] must be at least"),
    "a spring rated at no torque": (lambda d: d["spring"].update(max_torque=0.0),
                                    "spring.max_torque [Nm] must be > 0"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_a_bad_arm_file_is_one_line_naming_the_field(case, tmp_path, capsys):
    change, needle = BAD[case]
    path = _bad(tmp_path, change)
    with pytest.raises(ParameterError, match=None) as err:
        load_arm_file(path)
    assert needle in str(err.value)
    assert main(["optimal", "--arm", str(path)]) == EXIT_USAGE
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], lines


def _urdf_of(arm_name, change=lambda text: text):
    from resarm_drake.arms.armfile import ARMS
    return change(urdf_text(ARMS[arm_name]))


#: Arm files whose fields each pass but whose model is not the arm's or not well posed:
#: (change of the file's mapping, URDF text beside it or None, words of the one line).
BAD_MODELS = {
    "zero inertia about the elbow": (
        lambda d: [d["links"][1].update(inertia_com=0.0, com_ratio=0.0),
                   d["motors"][1].update(rotor_inertia=0.0)], None, "mass matrix is singular"),
    "a motor far too strong for the arm": (
        lambda d: d["motors"][1].update(max_motor_torque=1e6), None, "rad/s^2, beyond"),
    "a spring far too stiff for the arm": (
        lambda d: d["spring"].update(k=1e6), None, "spring is too stiff"),
    "a spring stronger than its rating": (
        lambda d: d["spring"].update(max_torque=1.0), None, "beyond its max_torque 1 Nm"),
    "a URDF that is not XML": (lambda d: None, '<robot name="x"><link', "Drake cannot read it"),
    "a URDF that is text": (lambda d: None, "hello\n", "Drake cannot read it"),
    "a one-dof URDF for two links": (lambda d: None, _urdf_of("ra1"), "no body named 'link2'"),
    "a URDF with its links renamed": (
        lambda d: None, _urdf_of("ra2", lambda t: t.replace("link2", "forearm")),
        "no body named 'link2'"),
    "a URDF with other joint limits": (
        lambda d: d.update(joint_limits=[[-1.0471975511965976, 1.0471975511965976],
                                         [-2.2689280275926285, 2.2689280275926285]]),
        _urdf_of("ra2", lambda t: t.replace('lower="-1.0471975511965976"', 'lower="-1.2"')),
        "are not the arm file's joint_limits[0]"),
}


@pytest.mark.parametrize("case", sorted(BAD_MODELS))
def test_an_arm_whose_model_is_bad_is_one_line_at_load(case, tmp_path, capsys):
    change, urdf, needle = BAD_MODELS[case]
    data = json.loads(json.dumps(PROTO))
    data["name"] = "bad_" + case.replace(" ", "_").replace("-", "_")
    change(data)
    if urdf is not None:
        # the links from the URDF, as an arm of one's own gives them
        (tmp_path / "own.urdf").write_text(urdf)
        data["urdf"] = "own.urdf"
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ParameterError) as err:
        rd.load_arm(str(path))
    assert needle in str(err.value)
    assert main(["optimal", "--arm", str(path)]) == EXIT_USAGE
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], lines


def test_an_arm_file_is_read_as_bounded_utf8_with_unique_keys(tmp_path, capsys):
    """Bytes that are not UTF-8, a device that reads without end, a key given twice: each
    one line and exit 2, before any model is built."""
    base = yaml.safe_dump(PROTO)
    (tmp_path / "latin1.yaml").write_bytes(base.encode() + b"# caf\xe9\n")
    (tmp_path / "zero.yaml").symlink_to("/dev/zero")
    (tmp_path / "twice.yaml").write_text(base + "name: other\n")
    for name, needle in (("latin1.yaml", "not UTF-8"), ("zero.yaml", "not a regular file"),
                         ("twice.yaml", "given twice")):
        with pytest.raises(ParameterError, match=needle):
            load_arm_file(tmp_path / name)
        assert main(["optimal", "--arm", str(tmp_path / name)]) == EXIT_USAGE
        lines = capsys.readouterr().err.strip().splitlines()
        assert len(lines) == 1 and needle in lines[0], lines


def test_a_file_that_is_not_yaml_or_missing_is_one_line(tmp_path, capsys):
    (tmp_path / "x.yaml").write_text("links: [unclosed\n")
    for path in (tmp_path / "x.yaml", tmp_path / "missing.yaml"):
        assert main(["optimal", "--arm", str(path)]) == EXIT_USAGE
        assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_the_commands_take_an_arm_file_and_verify_on_it(proto_file, capsys):
    """``resarm optimal`` and ``resarm plan`` with ``--arm FILE.yaml``, end to end: exit 0
    only with an answer verified on that arm's plant."""
    assert main(["optimal", "--arm", str(proto_file), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["arm"] == "proto2" and out["verified"] is True
    assert main(["plan", "--arm", str(proto_file), "--json", "--iterations", "30",
                 "--seed", "1"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["arm"] == "proto2" and out["status"] == "success" and out["verified"] is True


@pytest.mark.slow
def test_collocate_takes_an_arm_file(proto_file, capsys):
    code = main(["collocate", "--arm", str(proto_file), "--json"])
    out = json.loads(capsys.readouterr().out)
    assert out["arm"] == "proto2"
    assert code == (0 if out["verified"] else 1)


@pytest.mark.parametrize("table", [False, True])
def test_a_spring_within_its_rating_loads_and_keeps_it(table, tmp_path):
    """``spring.max_torque`` at the spring's own peak torque over joint 1's range (the
    thesis's spring: 2.0328 Nm) loads, and the file written back keeps it; 1 % below it
    is refused."""
    from resarm_drake.arms.armfile import ARMS, arm_dict, parse_arm, peak_spring_torque
    data = arm_dict(ARMS["ra1"])
    data.pop("urdf", None)
    if table:  # the same spring as a torque table on 2001 angles over the joint's range
        lo, hi = ARMS["ra1"].joint_limits[0]
        from resarm_drake.arms.fast import FastArm, spring_torque_and_slope
        P = FastArm(ARMS["ra1"]).P
        data["spring"] = {"torque_table": {
            "angle_start": lo, "angle_step": (hi - lo) / 2000,
            "torque": [spring_torque_and_slope(float(t), P)[0]
                       for t in np.linspace(lo, hi, 2001)]}}
    peak = peak_spring_torque(parse_arm({**data, "name": "peak_probe"}))
    assert 2.03 < peak < 2.04
    for name, rating, loads in ((f"rated_{table}", peak, True),
                                (f"overrated_{table}", 0.99 * peak, False)):
        data.update(name=name)
        data["spring"]["max_torque"] = rating
        path = tmp_path / f"{name}.yaml"
        path.write_text(yaml.safe_dump(data))
        if loads:
            arm = rd.load_arm(str(path))
            assert arm.params.spring.max_torque == rating
            assert arm_dict(arm.params)["spring"]["max_torque"] == rating
        else:
            with pytest.raises(ParameterError, match="beyond its max_torque"):
                rd.load_arm(str(path))
