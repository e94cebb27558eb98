"""The spring mechanism of Appendix A: equilibria, bound, energy, Drake system for float and AutoDiff."""

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd
from scipy.optimize import brentq

from resarm_drake.arms.armfile import ARMS
from resarm_drake.arms.spring import SpringForce, spring_energy, spring_torque
from reference import spring_torque as thesis_a11

SP = ARMS["ra1"].spring  # the thesis's spring, from the shipped arm file


def ts(th):
    return float(spring_torque(th, SP))


@pytest.mark.parametrize("bracket, expected, stable", [
    ((-0.1, 0.1), 0.0, True), ((0.8, 0.95), 0.878, True), ((-0.95, -0.8), -0.878, True),
    ((0.6, 0.8), 0.704, False), ((-0.8, -0.6), -0.704, False)])
def test_equilibria(bracket, expected, stable):
    # docs/model.md: stable at 0 and +-0.878 rad, unstable at +-0.704 rad (3 digits given)
    root = brentq(ts, *bracket, xtol=1e-14)
    assert root == pytest.approx(expected, abs=5e-4)
    slope = (ts(root + 1e-6) - ts(root - 1e-6)) / 2e-6
    assert (slope < 0) == stable  # restoring torque where stable


def test_torque_bound_and_odd_symmetry():
    th = np.linspace(-np.pi / 3, np.pi / 3, 4001)
    vals = np.array([ts(t) for t in th])
    assert np.max(np.abs(vals)) == pytest.approx(2.03, abs=0.005)  # docs/model.md |Ts| <= 2.03 Nm
    np.testing.assert_allclose(vals, -vals[::-1], atol=1e-12)


def test_torque_is_minus_energy_gradient_and_matches_eq_a11():
    for th in np.linspace(-1.0, 1.0, 41):
        a = AutoDiffXd(th, np.array([1.0]))
        dE = spring_energy(a, SP).derivatives()[0]
        assert ts(th) == pytest.approx(-dE, rel=1e-12, abs=1e-12)
        assert ts(th) == pytest.approx(thesis_a11(th), rel=1e-12, abs=1e-12)


def test_spring_system_float_and_autodiff():
    sys_f = SpringForce(SP, np.array([1.0, 0.0]))
    ctx = sys_f.CreateDefaultContext()
    sys_f.get_input_port(0).FixValue(ctx, [0.4, 0.2, 1.0, 0.0])
    out = sys_f.get_output_port(0).Eval(ctx)
    np.testing.assert_allclose(out, [ts(0.4), 0.0], rtol=1e-14)
    sys_ad = sys_f.ToAutoDiffXd()
    ctx_ad = sys_ad.CreateDefaultContext()
    x = np.array([AutoDiffXd(0.4, np.array([1.0])), AutoDiffXd(0.2), AutoDiffXd(1.0), AutoDiffXd(0.0)])
    sys_ad.get_input_port(0).FixValue(ctx_ad, x)
    out_ad = sys_ad.get_output_port(0).Eval(ctx_ad)
    assert out_ad[0].value() == pytest.approx(ts(0.4), rel=1e-14)
    fd = (ts(0.4 + 1e-6) - ts(0.4 - 1e-6)) / 2e-6
    assert out_ad[0].derivatives()[0] == pytest.approx(fd, rel=1e-6)


def test_spring_acts_on_plant_in_diagram(arms):
    """The diagram's plant sees the spring as an applied generalized force."""
    arm = arms["ra1"]
    ctx = arm.diagram.CreateDefaultContext()
    arm.diagram.get_input_port(0).FixValue(ctx, [0.0])
    plant_ctx = arm.plant.GetMyContextFromRoot(ctx)
    arm.plant.SetPositions(plant_ctx, [0.5])
    deriv = arm.diagram.EvalTimeDerivatives(ctx).get_vector().CopyToVector()
    assert deriv[1] == pytest.approx(ts(0.5) / 0.0637686, rel=1e-9)
