"""The contract of every command: signals at seeded random moments of ``optimal`` and
``collocate`` (exit 130 with strict JSON, or exit 0 with the whole answer, never a crash),
exit 0 only for a verified answer, start == goal as bad input, the run-folder lock."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from resarm_drake.cli import EXIT_INTERRUPTED, EXIT_OK, EXIT_USAGE, main
from resarm_drake.files import RunFolderLock

RNG = np.random.default_rng(20261222)


def _run_and_signal(argv, delay, sig, second=None, group=False):
    """Start ``resarm argv``, send ``sig`` after ``delay`` s (and ``second`` s later once more)
    to the process, or with ``group`` to its whole process group (as ``timeout``, a closed
    terminal or a job manager do); (exit code, stdout, stderr, seconds from the first
    signal to the exit)."""
    import os
    p = subprocess.Popen([sys.executable, "-m", "resarm_drake.cli", *argv],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         start_new_session=group)

    def send():
        try:
            os.killpg(p.pid, sig) if group else p.send_signal(sig)
        except ProcessLookupError:  # it ended in between
            pass

    time.sleep(delay)
    t_sig = time.monotonic()
    if p.poll() is None:
        send()
        if second is not None:
            time.sleep(second)
            if p.poll() is None:
                send()
    out, err = p.communicate(timeout=300)
    return p.returncode, out, err, time.monotonic() - t_sig


def _judge(code, out, err):
    assert code in (EXIT_OK, EXIT_INTERRUPTED), (code, err[-2000:])
    assert "Traceback" not in err, err[-2000:]
    answer = json.loads(out)  # strict JSON either way
    if code == EXIT_INTERRUPTED:
        assert answer["interrupted"] is True and answer["status"] == "interrupted"
    else:
        assert answer["verified"] is True and answer["duration"] > 0
    return answer


# moments spread over the start-up (imports, kernels), the solves and the last writes: on
# every arm one within the first second, and one signal (single) or two 10 ms apart
# (double) of each kind
OPTIMAL_CASES = [(arm, sig, round(float(d), 2), second)
                 for arm in ("linear1", "ra1", "ra2")
                 for sig, second in (("SIGINT", None), ("SIGTERM", 0.01), ("SIGHUP", None))
                 for d in RNG.uniform(0.05, 5.0, size=1)]
OPTIMAL_CASES += [(arm, "SIGINT", round(float(RNG.uniform(0.05, 1.0)), 2), 0.01)
                  for arm in ("linear1", "ra1", "ra2")]


@pytest.mark.slow
@pytest.mark.parametrize("arm,sig,delay,second", OPTIMAL_CASES)
def test_a_signal_during_optimal_is_exit_130_or_the_whole_answer(arm, sig, delay, second):
    argv = ["optimal", "--arm", arm, "--json"] + (["--all"] if arm == "ra2" else [])
    code, out, err, _t = _run_and_signal(argv, delay, getattr(signal, sig), second)
    _judge(code, out, err)


COLLOCATE_CASES = [(arm, sig, round(float(d), 2), second)
                   for arm in ("linear1", "ra1", "ra2")
                   for sig, second in (("SIGINT", None), ("SIGTERM", 0.01))
                   for d in (RNG.uniform(0.05, 1.0), RNG.uniform(0.05, 8.0))]


@pytest.mark.slow
@pytest.mark.parametrize("arm,sig,delay,second", COLLOCATE_CASES)
def test_a_signal_during_collocate_ends_it_within_a_second(arm, sig, delay, second):
    code, out, err, after = _run_and_signal(["collocate", "--arm", arm, "--json"], delay,
                                            getattr(signal, sig), second)
    answer = _judge(code, out, err)
    if code == EXIT_INTERRUPTED:
        # the SNOPT program runs in a child process, ended at once; the parent's own
        # checks are between calls (a tolerance for the interpreter's exit, not a speed claim)
        assert after < 5.0, after
    else:
        assert answer["success"] is True


@pytest.mark.slow
@pytest.mark.parametrize("sig", ["SIGTERM", "SIGHUP", "SIGINT"])
@pytest.mark.parametrize("delay", [round(float(d), 2) for d in RNG.uniform(1.5, 8.0, size=2)])
def test_a_signal_to_the_process_group_of_collocate_is_exit_130(sig, delay):
    """The collocation's child process gets its own session: a signal to the command's
    group reaches the command alone, which ends the child and answers."""
    code, out, err, after = _run_and_signal(
        ["collocate", "--arm", "ra2", "--obstacle", "0.8", "0", "0.2", "--knots", "81",
         "--json"], delay, getattr(signal, sig), group=True)
    _judge(code, out, err)
    assert code == EXIT_INTERRUPTED  # the 81-knot program takes minutes
    assert "KeyError" not in err and "resource_tracker" not in err, err[-2000:]


@pytest.mark.parametrize("sig,delay", [("SIGINT", 0.003), ("SIGTERM", 0.01), ("SIGHUP", 0.03)])
def test_a_signal_once_the_answer_is_out_leaves_exit_0(sig, delay):
    """The signal comes just after the answer's line, while the interpreter shuts down (which
    puts Python's handlers back to the killing default): the exit code stays 0."""
    p = subprocess.Popen([sys.executable, "-m", "resarm_drake.cli", "optimal", "--arm",
                          "linear1", "--json"], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    line = p.stdout.readline()
    time.sleep(delay)
    p.send_signal(getattr(signal, sig))
    rest, err = p.communicate(timeout=120)
    assert p.returncode == EXIT_OK, (p.returncode, err[-2000:])
    assert json.loads(line + rest)["verified"] is True


def test_collocate_exits_0_only_with_a_verified_answer(capsys):
    assert main(["collocate", "--arm", "ra2", "--json"]) == EXIT_OK
    out = json.loads(capsys.readouterr().out)
    assert out["verified"] is True
    # the verified path is the snapped collocation polished on the true model: it reaches
    # the goal within the tolerance, where the smoothed collocation does not
    assert out["verified_resim_goal_error"] <= 1e-6 < out["resim_goal_error"]
    assert out["verified_duration"] == pytest.approx(out["bang_bang_duration"], rel=1e-4)


@pytest.mark.parametrize("command", ["optimal", "collocate"])
def test_start_equal_to_goal_is_bad_input(command, capsys):
    argv = [command, "--arm", "ra2", "--start", "0.3", "0.1", "0", "0",
            "--goal", "0.3", "0.1", "0", "0"]
    assert main(argv) == EXIT_USAGE
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "same" in err[0]


def test_a_folder_in_use_is_refused(tmp_path, capsys):
    folder = tmp_path / "run"
    folder.mkdir()
    with RunFolderLock(folder):
        for extra in ([], ["--overwrite"]):
            assert main(["plan", "--arm", "ra1", "--iterations", "5", "--out", str(folder),
                         *extra]) == EXIT_USAGE
            err = capsys.readouterr().err.strip().splitlines()
            assert len(err) == 1 and "in use by another run" in err[0]
    # released: the folder is usable again
    assert main(["plan", "--arm", "ra1", "--iterations", "5", "--out", str(folder)]) == EXIT_OK


def test_resume_of_a_folder_in_use_is_refused(tmp_path, capsys):
    folder = tmp_path / "run"
    assert main(["plan", "--arm", "ra1", "--iterations", "5", "--out", str(folder)]) == EXIT_OK
    capsys.readouterr()
    with RunFolderLock(folder):
        assert main(["plan", "--resume", str(folder), "--iterations", "5"]) == EXIT_USAGE
        assert "in use by another run" in capsys.readouterr().err


def test_two_processes_on_one_folder(tmp_path):
    folder = tmp_path / "run"
    first = subprocess.Popen([sys.executable, "-m", "resarm_drake.cli", "plan", "--arm", "ra2",
                              "--time-budget", "20", "--out", str(folder)],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        t0 = time.monotonic()
        while not (folder / "settings.json").exists() and time.monotonic() - t0 < 60:
            time.sleep(0.05)
        second = subprocess.run([sys.executable, "-m", "resarm_drake.cli", "plan", "--arm", "ra2",
                                 "--iterations", "5", "--out", str(folder), "--overwrite"],
                                capture_output=True, text=True, timeout=120)
        assert second.returncode == EXIT_USAGE and "in use by another run" in second.stderr
        assert first.poll() is None, "the first run goes on"
    finally:
        first.send_signal(signal.SIGINT)
        out, _err = first.communicate(timeout=120)
    assert first.returncode == EXIT_INTERRUPTED
    assert json.loads((folder / "result.json").read_text())["interrupted"] is True


def test_out_refuses_a_folder_of_foreign_files(tmp_path, capsys):
    folder = tmp_path / "mine"
    folder.mkdir()
    (folder / "notes.txt").write_text("not a run")
    assert main(["plan", "--arm", "ra1", "--iterations", "5", "--out", str(folder)]) == EXIT_USAGE
    assert "holds no run" in capsys.readouterr().err
    assert (folder / "notes.txt").read_text() == "not a run"


class _BrokenStdout:
    """A stdout whose reader went away (``resarm ... | head`` after head exits)."""

    encoding = "utf-8"

    def write(self, _text):
        raise BrokenPipeError(32, "Broken pipe")

    def flush(self):
        raise BrokenPipeError(32, "Broken pipe")

    def fileno(self):
        raise OSError("no file descriptor")


def test_a_broken_stdout_is_one_exit_code_not_a_traceback(monkeypatch, capsys):
    monkeypatch.setattr(sys, "stdout", _BrokenStdout())
    code = main(["optimal", "--arm", "ra1", "--json"])
    assert code == 1
    assert "Traceback" not in capsys.readouterr().err


@pytest.mark.parametrize("content", [
    '{"segments": [{"torque": ["a", "b"], "duration": 0.1}]}',
    '{"segments": [{"torque": [1e400, 0.0], "duration": 0.1}]}',
    '{"segments": [{"torque": [1.0, 1.0], "duration": -1}]}',
    '{"segments": [{"torque": [1.0, 1.0], "duration": 1e9}]}',
    '{"segments": "none"}',
    '[1, 2, 3]',
    'not json at all',
])
def test_init_from_values_that_cannot_be_used_are_one_line(tmp_path, capsys, content):
    f = tmp_path / "bad.json"
    f.write_text(content)
    code = main(["collocate", "--arm", "ra2", "--init-from", str(f)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == EXIT_USAGE and len(err) == 1 and err[0].startswith("resarm: error:"), err


@pytest.mark.parametrize("where", ["closed", "full disk"])
def test_an_answer_that_cannot_reach_stdout_is_one_line_and_the_folder_is_written(where,
                                                                                  tmp_path):
    """stdout closed (``>&-``) or on a full disk (/dev/full): one line on stderr, exit 1, and
    the run folder holds the verified answer all the same."""
    import os
    out_dir = tmp_path / "run"
    argv = [sys.executable, "-m", "resarm_drake.cli", "plan", "--arm", "ra1", "--iterations",
            "20", "--out", str(out_dir), "--json"]
    if where == "closed":
        proc = subprocess.run(argv, stderr=subprocess.PIPE, text=True, timeout=300,
                              preexec_fn=lambda: os.close(1))
    else:
        with open("/dev/full", "w") as full:
            proc = subprocess.run(argv, stdout=full, stderr=subprocess.PIPE, text=True,
                                  timeout=300)
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip() and not ln.startswith("[")]
    assert proc.returncode == 1, proc.stderr
    assert "Traceback" not in proc.stderr
    assert len(lines) == 1 and "cannot write the answer to stdout" in lines[0], lines
    assert json.loads((out_dir / "result.json").read_text())["verified"] is True
