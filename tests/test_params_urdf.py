"""The URDFs and the parameter tables say the same thing; resources are found by package."""

import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from resarm_drake.arms.armfile import ARMS
from resarm_drake.resources import find_resource, urdf_dir


def test_resources_found_by_package_not_cwd(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for name in ("linear1.urdf", "ra1.urdf", "ra2.urdf", "package.xml"):
        assert find_resource(name).is_file()
    assert urdf_dir().is_absolute()
    with pytest.raises(FileNotFoundError, match="not found"):
        find_resource("nope.urdf")


def test_torque_limits_are_tmotor_n_eta():
    # thesis Table 6.2: 3.99 Nm and 14.64 Nm
    ra2 = ARMS["ra2"]
    np.testing.assert_allclose(ra2.torque_limits, [0.085 * 54 * 0.87, 0.085 * 198 * 0.87], rtol=1e-15)
    assert round(ra2.torque_limits[0], 2) == 3.99 and round(ra2.torque_limits[1], 2) == 14.64


@pytest.mark.parametrize("name", ["linear1", "ra1"])
def test_one_dof_inertia_at_joint(arms, name):
    # MODEL.md: I1,tot = 0.03 + 0.6 (0.4 * 0.5)^2 + 33.5e-7 * 54^2 = 0.0637686 kg m^2
    M = arms[name].mass_matrix([0.3])
    np.testing.assert_allclose(M, [[0.0637686]], rtol=1e-12)


def test_ra2_mass_matrix_matches_model_md(arms):
    # MODEL.md: I2,tot = 0.1853334, c1 = 0.048, c2 = 0.096; relative coordinates at q2 = 0
    M = arms["ra2"].mass_matrix([0.1, 0.0])
    i1, i2, c1, c2 = 0.0637686, 0.1853334, 0.048, 0.096
    expected = [[i1 + c2 + i2 + 2 * c1, i2 + c1], [i2 + c1, i2]]
    np.testing.assert_allclose(M, expected, rtol=1e-12)


@pytest.mark.parametrize("name", ["linear1", "ra1", "ra2"])
def test_urdf_agrees_with_parameters(arms, name):
    p = ARMS[name]
    root = ET.parse(find_resource(p.urdf)).getroot()
    joints = [j for j in root.findall("joint") if j.get("type") == "revolute"]
    assert len(joints) == p.ndof
    for j, (lo, hi), motor in zip(joints, p.joint_limits, p.motors):
        lim = j.find("limit")
        assert float(lim.get("lower")) == pytest.approx(lo, abs=1e-15)
        assert float(lim.get("upper")) == pytest.approx(hi, abs=1e-15)
        assert float(lim.get("effort")) == pytest.approx(motor.max_torque, rel=1e-12)
    plant = arms[name].plant
    np.testing.assert_allclose(plant.GetPositionUpperLimits(), [hi for _, hi in p.joint_limits])
    assert plant.num_collision_geometries() == p.ndof  # one stick per link
    # the rotor inertia of motor 1 is a Drake transmission on joint 1
    from pydrake.multibody.tree import JointActuatorIndex
    act = plant.get_joint_actuator(JointActuatorIndex(0))
    assert act.default_rotor_inertia() == pytest.approx(33.5e-7)
    assert act.default_gear_ratio() == pytest.approx(54.0)


def test_ra2_joint_limits():
    p = ARMS["ra2"]
    assert p.joint_limits[0] == pytest.approx((-math.pi / 3, math.pi / 3))
    assert p.joint_limits[1] == pytest.approx((-130 / 180 * math.pi, 130 / 180 * math.pi))
