"""The verification's joint limits hold between the re-simulation's samples, not only at them."""

from pathlib import Path

import numpy as np
import yaml

import resarm_drake.arms

from resarm_drake.arms import load_arm
from resarm_drake.arms.simulate import resimulate
from resarm_drake.steering.verify import check_segments

START = np.array([0.5, 3.5])  # moving towards the upper limit; full reverse torque turns it


def _turn(arm):
    """The reverse-torque segment, and its joint's highest angle: at the 10 ms samples and
    the true one (DOP853's dense output at 1 us)."""
    segments = [(np.array([-arm.torque_limits[0]]), 0.2)]
    sim = resimulate(arm, START, segments, max_step=0.01, dense=True)
    fine = np.concatenate([sol(np.linspace(a, b, max(2, int((b - a) / 1e-6))))[0]
                           for a, b, sol in sim.pieces])
    return segments, sim, float(sim.q_max[0]), float(fine.max())


def test_a_turn_beyond_the_limit_between_two_samples_is_not_verified(tmp_path):
    linear1 = load_arm("linear1")  # frictionless: the turn is no friction event, no sample
    segments, sim, sampled, true = _turn(linear1)
    assert true - sampled > 1e-4  # the samples miss the turn's top by this much
    spec = yaml.safe_load((Path(resarm_drake.arms.__file__).parent / "files" / "linear1.yaml").read_text())
    spec.update(name="linear1_low", joint_limits=[[-1.0, 0.5 * (sampled + true)]],
                default_start=[-0.5, 0.0], default_goal=[0.5, 0.0])
    spec.pop("urdf")
    path = tmp_path / "linear1_low.yaml"
    path.write_text(yaml.safe_dump(spec))
    arm = load_arm(str(path))
    check = check_segments(arm, START, sim.final_state, segments)
    assert arm.within_joint_limits(sim.q_max)  # every 10 ms sample lies within the limit
    assert check.resim_goal_error < 1e-9
    assert not check.within_joint_limits and not check.verified


def test_the_same_turn_within_the_limit_is_verified():
    arm = load_arm("linear1")
    segments, sim, _sampled, true = _turn(arm)
    assert true < arm.joint_upper[0]
    check = check_segments(arm, START, sim.final_state, segments)
    assert check.verified and check.within_joint_limits


# ---------------------------------------------------------------- speeds between samples
PEAK_START = np.array([-1.0, 0.0])  # at rest: the motor's 1 Nm against the spring
PEAK_SEGMENTS = [(np.array([1.0]), 0.4)]  # the speed peaks where the spring catches up


def _speed_peak():
    """The ra1 motion's highest speed at the 1 ms samples and the true one (DOP853's dense
    output at 1 us), and its end state."""
    sim = resimulate(load_arm("ra1"), PEAK_START, PEAK_SEGMENTS, max_step=1e-3, dense=True)
    fine = np.concatenate([sol(np.linspace(a, b, max(2, int((b - a) / 1e-6))))[1]
                           for a, b, sol in sim.pieces])
    return float(sim.states[:, 1].max()), float(fine.max()), sim.final_state


def _ra1_with_top_speed(tmp_path, name, top):
    spec = yaml.safe_load((Path(resarm_drake.arms.__file__).parent / "files" / "ra1.yaml").read_text())
    spec.update(name=name, velocity_limits=[[-top, top]])  # a name per test: one per process
    spec.pop("urdf")
    path = tmp_path / f"{spec['name']}.yaml"
    path.write_text(yaml.safe_dump(spec))
    return load_arm(str(path))


def test_a_speed_peak_beyond_the_top_speed_between_two_samples_is_not_verified(tmp_path):
    sampled, true, end = _speed_peak()
    assert true - sampled > 1e-5  # even the 1 ms samples miss the peak by this much
    arm = _ra1_with_top_speed(tmp_path, "ra1_top_between", 0.5 * (sampled + true))
    check = check_segments(arm, PEAK_START, end, PEAK_SEGMENTS)
    assert check.resim_goal_error < 1e-9 and check.within_joint_limits
    assert max(check.peak_speeds) < arm.velocity_upper[0]  # every sample is within
    assert not check.within_velocity_limits and not check.verified


def test_the_same_peak_just_under_the_top_speed_is_verified(tmp_path):
    """1e-7 rad/s above the true peak: the bound A dt / 2 between samples cannot prove it
    (A dt / 2 is ~1e-1 rad/s at 1 ms); the dense output's exact extremes do."""
    _sampled, true, end = _speed_peak()
    arm = _ra1_with_top_speed(tmp_path, "ra1_top_above", true + 1e-7)
    check = check_segments(arm, PEAK_START, end, PEAK_SEGMENTS)
    assert check.within_velocity_limits and check.verified


def test_dense_extremes_are_the_continuous_extension_s_extremes():
    """Over the whole motion and over one 1 ms interval, against the dense output sampled
    at 0.1 us (between such samples a smooth extreme lies at most |v''| dt^2 / 8 < 1e-10
    rad/s higher, with |v''| < 1e5 rad/s^3 here)."""
    from resarm_drake.steering.verify import dense_extremes
    sim = resimulate(load_arm("ra1"), PEAK_START, PEAK_SEGMENTS, max_step=1e-3, dense=True)
    i = int(np.argmax(sim.states[:, 1]))
    for t0, t1 in [(0.0, float(sim.times[-1])), (float(sim.times[i]), float(sim.times[i + 1]))]:
        ts = np.linspace(t0, t1, int((t1 - t0) / 1e-7) + 2)
        fine = np.concatenate([sol(ts[(ts >= a) & (ts <= b)])[1] for a, b, sol in sim.pieces])
        lo, hi = dense_extremes(sim, t0, t1, 1)
        assert fine.max() - 1e-12 <= hi <= fine.max() + 1e-10
        assert fine.min() - 1e-10 <= lo <= fine.min() + 1e-12


def test_a_verification_made_already_is_reported_not_repeated(monkeypatch):
    # a polish's check of the segments it returns (with its simulation, at the tolerance
    # asked) is what ``verify`` reports, with the distance to the steering's end added; one
    # at another tolerance, or without its simulation, is made again
    import resarm_drake as rd
    from resarm_drake.steering import verify as verify_module
    ra1 = load_arm("ra1")
    res = rd.make_steering(ra1)(ra1.default_start, ra1.default_goal)
    made = check_segments(ra1, res.x_from, res.x_to, res.segments, 1e-6)
    fresh = verify_module.verify(ra1, res, 1e-6)
    calls = []
    real = verify_module.check_segments
    monkeypatch.setattr(verify_module, "check_segments",
                        lambda *a, **k: calls.append(1) or real(*a, **k))
    reused = verify_module.verify(ra1, res, 1e-6, check=made)
    assert not calls and reused.verified
    assert reused.resim_vs_steering == fresh.resim_vs_steering
    assert reused.to_json() == fresh.to_json()
    verify_module.verify(ra1, res, 1e-5, check=made)
    verify_module.verify(ra1, res, 1e-6, check=made.without_simulation())
    assert len(calls) == 2
