"""Dynobench's acrobot_v0 as an arm file: a passive shoulder, the elbow's motor, gravity, joints
without limits; its accelerations against Dynobench's own equations."""

import math

import numpy as np
import pytest

import resarm_drake as rd
from resarm_drake.arms.armfile import FILES
from resarm_drake.arms.fast import FastArm

#: Dynobench's acrobot parameters (models/acrobot_v0.yaml, Model_acrobot::g): inertias
#: about the pivots as that file gives them
L1, LC1, LC2, M1, M2, I1, I2, G = 1.0, 0.5, 0.5, 1.0, 1.0, 0.33333, 0.33333, 9.81


def dynobench_acceleration(q1, q2, w1, w2, u):
    """(q1'', q2'') of Dynobench's Model_acrobot::calcV (src/acrobot.cpp) as written there:
    q1 from straight down, the torque u at the elbow."""
    den = I1 * I2 + I2 * L1**2 * M2 - L1**2 * LC2**2 * M2**2 * math.cos(q2) ** 2
    a = (G * LC1 * M1 * math.sin(q1) + G * M2 * (L1 * math.sin(q1) + LC2 * math.sin(q1 + q2))
         - 2.0 * L1 * LC2 * M2 * w1 * w2 * math.sin(q2) - L1 * LC2 * M2 * w2**2 * math.sin(q2))
    b = G * LC2 * M2 * math.sin(q1 + q2) + L1 * LC2 * M2 * w1**2 * math.sin(q2) - u
    m12 = I2 + L1 * LC2 * M2 * math.cos(q2)
    q1dd = (-I2 * a + m12 * b) / den
    q2dd = (m12 * a - b * (I1 + I2 + L1**2 * M2 + 2.0 * L1 * LC2 * M2 * math.cos(q2))) / den
    return np.array([q1dd, q2dd])


@pytest.fixture(scope="module")
def acrobot():
    return rd.load_arm(str(FILES / "acrobot_v0.yaml"))


def test_the_acrobot_file_is_dynobench_s_model(acrobot):
    assert acrobot.unlimited_joints == [0, 1]
    assert list(acrobot.torque_limits) == [0.0, 10.0]
    assert acrobot.plant.num_actuators() == 1
    fast = FastArm(acrobot.params)
    rng = np.random.default_rng(0)
    for _ in range(200):
        # any angles (the joints have no limits), speeds within Dynobench's 8 rad/s
        q = rng.uniform(-3.0 * math.pi, 3.0 * math.pi, 2)
        w = rng.uniform(-8.0, 8.0, 2)
        u = rng.uniform(-10.0, 10.0)
        expected = dynobench_acceleration(q[0], q[1], w[0], w[1], u)
        x = np.r_[q[0] - math.pi / 2.0, q[1], w]  # theta1 from the horizontal
        tau = np.array([0.0, u])
        scale = max(1.0, float(np.max(np.abs(expected))))
        # 1e-9 relative: the two evaluate the same equations in a different order
        assert np.max(np.abs(acrobot.acceleration(x, tau)[0] - expected)) <= 1e-9 * scale
        assert np.max(np.abs(fast.acceleration(x, tau)[0] - expected)) <= 1e-9 * scale


def test_plan_refuses_joints_without_limits_in_one_line(acrobot):
    with pytest.raises(rd.ParameterError, match="plan needs limits on every joint"):
        rd.plan(acrobot, iterations=1)


def test_an_arm_file_with_a_spring_on_a_free_joint_is_refused(tmp_path):
    text = (FILES / "acrobot_v0.yaml").read_text().replace(
        "spring: null", "spring: {r1: 0.105, r2: 0.02, ratio: 5.4, dl: 0.1, d: 0.005, "
                        "k: 150.0, l0: 0.1, f0: 6.0}")
    path = tmp_path / "acrobot_spring.yaml"
    path.write_text(text)
    with pytest.raises(rd.ParameterError, match="joint 1 needs limits for a spring"):
        rd.load_arm(str(path))
