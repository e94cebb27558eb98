"""Trajectories out: PiecewisePolynomials and CSV from the re-simulation, --csv, --version."""

import csv
import subprocess
import sys

import numpy as np
import pytest

import resarm_drake as rd
from resarm_drake.controls import Controls
from resarm_drake.export import Trajectory, sample, trajectories
from resarm_drake.steering.verify import check_segments


def test_trajectories_and_samples_follow_the_resimulation():
    arm = rd.load_arm("ra2")
    res = rd.make_steering(arm, "bang-bang")(arm.default_start, arm.default_goal)
    states, torques = trajectories(arm, arm.default_start, res.segments)
    assert abs(states.end_time() - res.duration) < 1e-12 and torques.end_time() == states.end_time()
    # the state trajectory ends where the independent re-simulation ends: at the goal
    # (the check's own re-simulation takes steps of up to 10 ms: agreement to 1e-8)
    chk = check_segments(arm, arm.default_start, arm.default_goal, res.segments)
    end = chk.simulation.final_state
    assert np.allclose(states.value(states.end_time()).ravel(), end, atol=1e-8)
    assert np.linalg.norm((states.value(states.end_time()).ravel() - arm.default_goal)
                          * [1, 1, 0.1, 0.1]) <= 1e-6
    assert np.allclose(states.value(0.0).ravel(), arm.default_start)
    # torques: the segment that holds at each instant (zero-order hold)
    t_mid = [sum(d for _t, d in res.segments[:i]) + 0.5 * d for i, (_tq, d) in
             enumerate(res.segments) if d > 0]
    for tm, (tq, d) in zip(t_mid, [s for s in res.segments if s[1] > 0]):
        assert np.allclose(torques.value(tm).ravel(), tq)
    t, X, U = sample(arm, arm.default_start, res.segments, dt=1e-3)
    assert t[0] == 0.0 and abs(t[-1] - res.duration) < 1e-12
    assert np.all(np.diff(t) <= 1e-3 + 1e-12) and X.shape == (t.size, 4) and U.shape == (t.size, 2)
    assert np.allclose(X[-1], end, atol=1e-8)
    assert np.all(np.abs(U) <= np.asarray(arm.torque_limits) + 1e-12)


def test_controls_json_round_trip_and_refusals():
    segs = [(np.array([1.0, -2.0]), 0.1), (np.array([3.0, 4.0]), 0.25)]
    c = Controls.from_segments(segs)
    back = Controls.from_json(c.to_json(), 2)
    assert back == c and Controls.of(c.to_json(), 2) == c and Controls.of(segs, 2) == c
    assert all(np.array_equal(a[0], b[0]) and a[1] == b[1] for a, b in zip(segs, back))
    assert len(c) == 2 and c.nu == 2 and c.duration == 0.35 and c[1:] == Controls.from_segments(segs[1:])
    np.testing.assert_array_equal(c.torques, [[1.0, -2.0], [3.0, 4.0]])
    np.testing.assert_allclose(c.switch_times(), [0.1, 0.35])
    with pytest.raises(rd.ParameterError, match="one row per segment"):
        Controls(np.zeros((3, 2)), [0.1, 0.2])
    for bad in ([], [{"torque": [1.0], "duration": 0.1}], [{"torque": [1, 2], "duration": -1}],
                [{"torque": [1, float("nan")], "duration": 0.1}], [{"duration": 0.1}],
                [{"torque": [1, 2], "duration": 1e3}], "segments", [[1, 2]]):
        with pytest.raises(rd.ParameterError):
            Controls.from_json(bad, 2)


def test_trajectory_reads_either_form(arms):
    """A Trajectory from JSON or memory controls: the same re-simulation, its controls kept."""
    arm = arms["ra2"]
    res = rd.make_steering(arm, "bang-bang")(arm.default_start, arm.default_goal)
    a = Trajectory.resimulated(arm, arm.default_start, res.segments)
    b = Trajectory.resimulated(arm, arm.default_start, res.segments_json())
    assert a.controls == b.controls == res.controls
    np.testing.assert_array_equal(a.states, b.states)
    assert a.duration == pytest.approx(res.duration, abs=1e-12)
    np.testing.assert_array_equal(a.torques, res.torques)


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "resarm_drake", *args], capture_output=True,
                          text=True, timeout=600)


def test_csv_flag_of_optimal_and_version(tmp_path):
    path = tmp_path / "opt.csv"
    p = _cli("optimal", "--arm", "ra1", "--csv", str(path))
    assert p.returncode == 0, p.stderr
    rows = list(csv.reader(path.open()))
    assert rows[0] == ["t", "theta", "omega", "torque1"] or rows[0][0] == "t"
    t = np.array([float(r[0]) for r in rows[1:]])
    assert t[0] == 0.0 and abs(t[-1] - 0.329009) < 1e-5 and np.all(np.diff(t) > 0)
    v = _cli("--version")
    assert v.returncode == 0 and v.stdout.startswith("resarm_drake ")
    bad = _cli("optimal", "--arm", "ra1", "--csv", str(tmp_path / "missing" / "x.csv"))
    assert bad.returncode == 2 and "Traceback" not in bad.stderr
