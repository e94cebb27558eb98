"""The ``resarm`` command line: JSON contract, plots, and bad input -> exit 2 with one line."""

import json
import subprocess
import sys

import pytest


def run(*args):
    return subprocess.run([sys.executable, "-m", "resarm_drake.cli", *args],
                          capture_output=True, text=True, timeout=300)


def test_optimal_json_default_ra1():
    p = run("optimal", "--arm", "ra1", "--json")
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    for key in ("arm", "start", "goal", "status", "duration", "segments", "final_state", "wall_s"):
        assert key in out
    assert out["arm"] == "ra1" and out["status"] == "success"
    assert out["start"] == [-0.88, 0.0] and out["goal"] == [0.88, 0.0]
    assert out["duration"] == pytest.approx(0.3290, abs=5e-5)  # thesis 5.3.3
    assert [s["torque"][0] > 0 for s in out["segments"]] == [True, False]
    assert sum(s["duration"] for s in out["segments"]) == pytest.approx(out["duration"], rel=1e-12)
    assert out["verified"] is True


def test_optimal_linear1_with_plot(tmp_path):
    png = tmp_path / "lin.png"
    p = run("optimal", "--arm", "linear1", "--start", "-0.5", "2", "--goal", "0.7", "-1",
            "--json", "--plot", str(png))
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert out["status"] == "success" and out["steering"] == "analytic"
    assert png.stat().st_size > 10_000
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_optimal_text_output_mentions_verification():
    p = run("optimal", "--arm", "ra1", "--steering", "approx-analytic")
    assert p.returncode == 0, p.stderr
    assert "approximation error on the real dynamics" in p.stdout


def test_infeasible_exits_1_with_status():
    p = run("optimal", "--arm", "linear1", "--start", "1.0", "12", "--goal", "0.5", "0", "--json")
    assert p.returncode == 1
    out = json.loads(p.stdout)
    assert out["status"] == "infeasible" and out["duration"] is None and out["segments"] == []


@pytest.mark.parametrize("args, needle", [
    (["--arm", "ra1", "--start", "2", "0"], "joint limits"),
    (["--arm", "ra1", "--goal", "0", "nan"], "non-finite"),
    (["--arm", "ra1", "--start", "0.1"], "needs 2 values"),
    (["--arm", "nope"], "unknown arm"),
    (["--arm", "ra1", "--steering", "analytic"], "does not apply"),
    (["--arm", "ra1", "--start", "0", "abc"], "not a number"),
    (["--arm", "linear1", "--goal", "0", "30"], "velocity bounds"),
    (["--arm", "ra1", "--plot", "out.jpg"], ".png"),
])
def test_bad_input_exit_2_one_line(args, needle):
    p = run("optimal", *args)
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1, p.stderr
    assert needle in lines[0] and "Traceback" not in p.stderr
