"""Nothing lost, no traceback: signals at random moments of a real ``resarm plan``, SIGKILL and
resume, and checkpoints or settings that are corrupt, truncated or of another run.

The moments are drawn from a seeded generator, measured from the run's first
progress line (``starting``, printed once Ctrl-C is handled as a flag) and
spread over the seeds, the tree's steering solves and the polish.  The runs
of one test go in parallel, two at a time, to keep the suite short; the
load only moves the moments, which are random anyway.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from resarm_drake.cli import EXIT_INTERRUPTED, EXIT_OK, EXIT_USAGE, main

pytestmark = pytest.mark.slow  # real runs signalled at random moments

MARKER = "starting"
RNG = np.random.default_rng(20261215)


def _launch(args, tmp_path, name):
    err = tmp_path / f"{name}.stderr"
    f = open(err, "w")
    p = subprocess.Popen([sys.executable, "-m", "resarm_drake.cli", "plan", *args],
                         stdout=subprocess.PIPE, stderr=f, text=True)
    return {"p": p, "err": err, "file": f, "name": name}


def _wait_for(run, predicate, timeout=120.0):
    t0 = time.monotonic()
    while not predicate():
        if run["p"].poll() is not None or time.monotonic() - t0 > timeout:
            return False
        time.sleep(0.02)
    return True


def _finish(run, timeout=240):
    out, _ = run["p"].communicate(timeout=timeout)
    run["file"].close()
    return run["p"].returncode, out, run["err"].read_text()


def _signal_cases():
    cases = []
    for arm, spread in (("linear1", 3.0), ("ra1", 4.0), ("ra2", 6.0)):
        for sig in ("SIGINT", "SIGTERM"):
            # one moment within the first second of the run, one anywhere in its spread
            for delay in (RNG.uniform(0.0, 1.0), RNG.uniform(0.0, spread)):
                cases.append((arm, sig, round(float(delay), 2)))
    return cases


SIGNAL_CASES = _signal_cases()


def _in_pairs(cases, start, check):
    """Run the cases two at a time: ``start(case) -> run``, then ``check(case, run)``."""
    for i in range(0, len(cases), 2):
        batch = [(c, start(c)) for c in cases[i:i + 2]]
        for c, run in batch:
            check(c, run)


def test_sigint_and_sigterm_at_random_moments_keep_a_verified_answer(tmp_path):
    """Exit 130, one valid JSON object on stdout, a complete verified result.json, no traceback;
    a second signal 50 ms after the first (while the run verifies and saves) changes nothing."""

    def start(case):
        arm, sig, delay = case
        name = f"{arm}-{sig}-{delay}"
        run = _launch(["--arm", arm, "--time-budget", "300", "--out", str(tmp_path / name),
                       "--json"], tmp_path, name)
        assert _wait_for(run, lambda: MARKER in run["err"].read_text()), run["err"].read_text()
        run["t_marker"] = time.monotonic()
        return run

    def check(case, run):
        arm, sig, delay = case
        s = getattr(signal, sig)
        time.sleep(max(0.0, run["t_marker"] + delay - time.monotonic()))
        run["p"].send_signal(s)
        time.sleep(0.05)
        if run["p"].poll() is None:
            run["p"].send_signal(s)
        code, stdout, err = _finish(run)
        assert code == EXIT_INTERRUPTED, (case, code, err[-2000:])
        assert "Traceback" not in err, (case, err[-2000:])
        out = json.loads(stdout)  # one strict JSON object
        assert out["interrupted"] is True
        # without obstacles the steering's direct answer (verified) is there from the start
        assert out["status"] == "success" and out["verified"], (case, out["status"])
        saved = json.loads((tmp_path / run["name"] / "result.json").read_text())
        assert saved["duration"] == out["duration"] and saved["interrupted"] is True
        assert saved["segments"] == out["segments"] and saved["verified"]
        for f in out["figures"].values():
            assert Path(f).is_file()

    _in_pairs(SIGNAL_CASES, start, check)


def test_sigint_with_an_obstacle_ends_the_collocation_process(tmp_path):
    """Around an obstacle the run has a collocation process beside it: it ends with the run."""
    run = _launch(["--arm", "ra2", "--obstacle", "0.8", "0", "0.2", "--time-budget", "300",
                   "--out", str(tmp_path / "run"), "--json"], tmp_path, "obstacle")
    assert _wait_for(run, lambda: "second process" in run["err"].read_text())
    time.sleep(1.0)
    children = _children(run["p"].pid)
    run["p"].send_signal(signal.SIGINT)
    code, stdout, err = _finish(run)
    assert code == EXIT_INTERRUPTED and "Traceback" not in err, err[-2000:]
    out = json.loads(stdout)
    assert out["interrupted"] is True
    # a path is reported only when verified; interrupted this early there may be none
    assert out["verified"] == (out["status"] == "success")
    assert json.loads((tmp_path / "run" / "result.json").read_text())["interrupted"] is True
    time.sleep(0.5)
    assert not [c for c in children if _alive(c)], "the collocation process was ended"


def _children(pid):
    try:
        text = Path(f"/proc/{pid}/task/{pid}/children").read_text()
    except OSError:
        return []
    return [int(c) for c in text.split()]


def _alive(pid):
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False
    return "State:\tZ" not in status


KILL_CASES = [("ra1", 0.0), ("ra1", round(float(RNG.uniform(0.5, 4.0)), 2)),
              ("ra2", 0.0), ("ra2", round(float(RNG.uniform(1.0, 6.0)), 2))]


def test_sigkill_at_any_moment_leaves_a_folder_that_resumes(tmp_path):
    """kill -9 right after settings.json appears (before any checkpoint) and later: --resume
    grows the tree on (or afresh when no checkpoint was written) and reports a verified path."""

    def start(case):
        arm, delay = case
        name = f"{arm}-{delay}"
        folder = tmp_path / name
        run = _launch(["--arm", arm, "--time-budget", "300", "--out", str(folder),
                       "--checkpoint-every", "1"], tmp_path, name)
        assert _wait_for(run, lambda: (folder / "settings.json").exists())
        run["t0"] = time.monotonic()
        return run

    def check(case, run):
        arm, delay = case
        time.sleep(max(0.0, run["t0"] + delay - time.monotonic()))
        run["p"].send_signal(signal.SIGKILL)
        _finish(run)
        folder = tmp_path / run["name"]
        had_checkpoint = (folder / "checkpoint.npz").exists()
        p = subprocess.run([sys.executable, "-m", "resarm_drake.cli", "plan", "--resume",
                            str(folder), "--iterations", "3", "--json"],
                           capture_output=True, text=True, timeout=240)
        assert p.returncode == EXIT_OK, (case, p.stderr[-2000:])
        assert "Traceback" not in p.stderr
        out = json.loads(p.stdout)
        assert out["verified"] and out["arm"] == arm
        if had_checkpoint:
            assert out["iterations"] >= 3
        assert json.loads((folder / "result.json").read_text())["duration"] == out["duration"]

    _in_pairs(KILL_CASES, start, check)


@pytest.fixture(scope="module")
def ra1_run(tmp_path_factory):
    """A finished ra1 run folder and one of another problem (made in this process)."""
    import resarm_drake as rd
    base = tmp_path_factory.mktemp("runs")
    rd.plan("ra1", iterations=15, out_dir=base / "run")
    rd.plan("ra1", goal=[0.5, 0.0], iterations=15, out_dir=base / "other")
    return base


def _resume(folder, capsys, *extra):
    code = main(["plan", "--resume", str(folder), "--iterations", "2", *extra])
    cap = capsys.readouterr()
    return code, cap.out, cap.err


def _corrupt(name, folder, other):
    ck, st = folder / "checkpoint.npz", folder / "settings.json"
    if name == "checkpoint truncated":
        ck.write_bytes(ck.read_bytes()[: ck.stat().st_size // 2])
    elif name == "checkpoint empty":
        ck.write_bytes(b"")
    elif name == "checkpoint garbage":
        ck.write_bytes(os.urandom(4096))
    elif name == "checkpoint of another problem":
        shutil.copy(other / "checkpoint.npz", ck)
    elif name == "checkpoint of another format":
        np.savez(ck, states=np.zeros((3, 2)))
    elif name == "checkpoint of another version":
        with np.load(ck) as d:
            arrays = {k: d[k] for k in d.files}
        meta = json.loads(str(arrays["meta"]))
        meta["version"] = 1
        arrays["meta"] = np.array(json.dumps(meta))
        np.savez(ck, **arrays)
    elif name == "checkpoint arrays inconsistent":
        with np.load(ck) as d:
            arrays = {k: d[k] for k in d.files}
        arrays["parent"] = arrays["parent"][:-1]
        np.savez(ck, **arrays)
    elif name == "settings truncated":
        st.write_text(st.read_text()[:40])
    elif name == "settings garbage":
        st.write_bytes(os.urandom(300))
    elif name == "settings of another version":
        d = json.loads(st.read_text())
        d["version"] = 1
        st.write_text(json.dumps(d))
    elif name == "settings with NaN":
        d = json.loads(st.read_text())
        d["config"]["velocity_weight"] = float("nan")
        st.write_text(json.dumps(d))
    elif name == "settings missing":
        st.unlink()
    elif name == "settings of another arm":
        d = json.loads(st.read_text())
        d["problem"]["arm"] = "ra2"
        st.write_text(json.dumps(d))
    else:  # pragma: no cover
        raise AssertionError(name)


@pytest.mark.parametrize("name", [
    "checkpoint truncated", "checkpoint empty", "checkpoint garbage",
    "checkpoint of another problem", "checkpoint of another format",
    "checkpoint of another version", "checkpoint arrays inconsistent", "settings truncated",
    "settings garbage", "settings of another version", "settings with NaN", "settings missing",
    "settings of another arm"])
def test_corrupt_or_foreign_run_folder_is_one_line_and_exit_2(ra1_run, tmp_path, name, capsys):
    folder = tmp_path / "run"
    shutil.copytree(ra1_run / "run", folder)
    _corrupt(name, folder, ra1_run / "other")
    code, out, err = _resume(folder, capsys)
    assert code == EXIT_USAGE, (name, code, err)
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert out == ""


def test_resume_out_and_overwrite_rules(ra1_run, tmp_path, capsys):
    folder = tmp_path / "run"
    shutil.copytree(ra1_run / "run", folder)
    code, _out, err = _resume(folder, capsys, "--seed", "3")  # its own settings only
    assert code == EXIT_USAGE and "resume" in err
    code, _out, err = _resume(folder, capsys, "--out", str(tmp_path / "x"))
    assert code == EXIT_USAGE and "--out" in err
    code = main(["plan", "--arm", "ra1", "--iterations", "2", "--out", str(folder)])
    err = capsys.readouterr().err
    assert code == EXIT_USAGE and "overwrite" in err  # an earlier run is not replaced silently
    before = json.loads((folder / "result.json").read_text())
    code = main(["plan", "--arm", "ra1", "--iterations", "2", "--out", str(folder),
                 "--overwrite", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == EXIT_OK and out["iterations"] == 2 and before["iterations"] == 15
    assert json.loads((folder / "result.json").read_text())["iterations"] == 2
    # a good folder resumes, and the checkpoint round trip keeps the tree
    code, stdout, _err = _resume(folder, capsys, "--json")
    out = json.loads(stdout)
    assert code == EXIT_OK and out["iterations"] == 4 and out["verified"]


def test_run_folder_removed_during_the_run_still_returns_the_answer(tmp_path):
    """The folder goes away mid-run (a full disk or a removed folder): the answer is still
    returned, with the failed writes listed, and not called ok."""
    import resarm_drake as rd
    folder = tmp_path / "run"

    def remove_it():
        if folder.exists():
            shutil.rmtree(folder)
        return False

    out = rd.plan("ra1", iterations=10, out_dir=folder, should_stop=remove_it)
    assert out["verified"] and out["status"] == "success"
    assert out["write_errors"] and not out["ok"]
    assert "figures" not in out


def test_a_run_of_an_arm_file_resumes_from_its_folder_alone(tmp_path, capsys):
    """Issue 49 item 7: the arm file's contents go into the run folder, and ``--resume`` uses
    them (the original file may be gone); ``--arm`` beside ``--resume`` is refused."""
    import yaml

    from resarm_drake.cli import main
    from test_armfile import PROTO
    arm_file = tmp_path / "proto2.yaml"
    arm_file.write_text(yaml.safe_dump(PROTO))
    folder = tmp_path / "run"
    assert main(["plan", "--arm", str(arm_file), "--iterations", "20", "--out", str(folder),
                 "--json"]) == EXIT_OK
    capsys.readouterr()
    assert yaml.safe_load((folder / "arm.yaml").read_text())["name"] == "proto2"
    arm_file.unlink()
    assert main(["plan", "--resume", str(folder), "--arm", "ra2", "--iterations", "5"]) == 2
    assert "--resume takes the run's own arm" in capsys.readouterr().err
    assert main(["plan", "--resume", str(folder), "--iterations", "5", "--json"]) == EXIT_OK
    out = json.loads(capsys.readouterr().out)
    assert out["arm"] == "proto2" and out["verified"]


@pytest.mark.slow
def test_a_resumed_run_keeps_the_polished_path_of_the_run_it_resumes(tmp_path):
    """Issue 49 item 7: the best verified path is saved as it improves (``best.json``); after
    kill -9 the resumed run starts from it, verified again, rather than from the tree alone
    (one iteration of the tree does not get around the obstacle)."""
    folder = tmp_path / "run"
    argv = [sys.executable, "-m", "resarm_drake.cli", "plan", "--arm", "ra2", "--obstacle",
            "0.8", "0", "0.2", "--time-budget", "300", "--out", str(folder)]
    p = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 280  # a fresh install compiles its kernels first
    while not (folder / "best.json").exists() and time.monotonic() < deadline:
        time.sleep(0.2)
    p.send_signal(signal.SIGKILL)
    p.wait()
    saved = json.loads((folder / "best.json").read_text())
    r = subprocess.run([sys.executable, "-m", "resarm_drake.cli", "plan", "--resume",
                        str(folder), "--iterations", "1", "--json"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == EXIT_OK, r.stderr[-2000:]
    out = json.loads(r.stdout)
    assert out["verified"] and out["duration"] <= saved["duration"] + 1e-12
    # the saved path, verified again, is the resumed run's first answer (the polish saves
    # each verified candidate as it comes, so the run's own seeds may then beat it)
    when, duration, source = out["timeline"][0]
    assert source.startswith("resumed") and duration == saved["duration"], out["timeline"]
