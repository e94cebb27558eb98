"""Study sweeps on Dask: a LocalCluster runs the jobs and returns them in order."""

from resarm_drake.planning.jobs import best_at, time_to
from resarm_drake.sweep import run_sweep

import pytest as _pytest

pytestmark = _pytest.mark.slow  # Dask clusters


def test_history_helpers():
    h = [[0.5, 10, 0.9], [2.0, 50, 0.6], [9.0, 300, 0.55]]
    assert best_at(h, 1.0) == 0.9 and best_at(h, 10.0) == 0.55 and best_at(h, 0.1) is None
    assert time_to(h, 0.6) == 2.0 and time_to(h, 0.5) is None


def test_run_sweep_on_a_local_cluster():
    h = [[0.5, 10, 0.9], [2.0, 50, 0.6]]
    seen = []
    out = run_sweep(best_at, [(h, 1.0), (h, 5.0), (h, 0.1)], workers=2,
                    on_result=lambda i, r: seen.append(i))
    assert out == [0.9, 0.6, None]
    assert sorted(seen) == [0, 1, 2]


def _fails_on(x, bad, die):
    import os
    if x == die:
        os._exit(3)  # the worker process dies: retried once on a fresh worker, then a failure
    if x == bad:
        raise ValueError(f"job {x} is bad")
    return 10 * x


def test_run_sweep_keeps_the_other_results_when_a_job_fails():
    from resarm_drake.sweep import JobFailure, failures, successes
    failed = []
    out = run_sweep(_fails_on, [(x, 2, 4) for x in range(6)], workers=2,
                    on_failure=lambda i, f: failed.append(i))
    assert successes(out) == [0, 10, 30, 50]
    assert [out[i] for i in (0, 1, 3, 5)] == [0, 10, 30, 50]
    bad, died = out[2], out[4]
    assert isinstance(bad, JobFailure) and bad.index == 2 and "ValueError: job 2 is bad" in bad.error
    assert isinstance(died, JobFailure) and died.index == 4 and "KilledWorker" in died.error
    assert sorted(failed) == [2, 4] and failures(out) == [bad, died]


def _ctrl_c_after_two_jobs(tmp_path, script_text, settle_s):
    """Run a sweep script in a session of its own; once it reports two jobs done, wait
    ``settle_s`` and send SIGINT to its whole process group, as a terminal's Ctrl-C does.
    Returns (exit status, stdout, stderr)."""
    import os
    import signal
    import subprocess
    import sys
    import time

    script = tmp_path / "sweep_then_ctrl_c.py"
    script.write_text(script_text)
    proc = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        done = [proc.stdout.readline() for _ in range(2)]
        assert all(line.startswith("done") for line in done), done
        time.sleep(settle_s)
        os.killpg(proc.pid, signal.SIGINT)
        out, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    return proc.returncode, "".join(done) + out, err


_INTERRUPTED_SCRIPT = '''
import time
from resarm_drake.sweep import SweepInterrupted, end_study, run_sweep, successes

def job(i):
    end = time.time() + (0.1 if i < 2 else 120.0)
    while time.time() < end:  # busy, as a planning run is
        sum(range(1000))
    return 10 * i

if __name__ == "__main__":  # the spawned workers import this file too
    try:
        run_sweep(job, [(i,) for i in range(3)], workers=2,
                  on_result=lambda i, r: print("done", i, flush=True))
    except SweepInterrupted as stop:
        print("kept", successes(stop.results), flush=True)
        end_study(stop, 0, "LOG")
'''


def test_ctrl_c_stops_a_sweep_without_traceback_and_keeps_the_finished_jobs(tmp_path):
    """Ctrl-C on the terminal reaches the whole process group (the Dask workers too): the
    sweep stops, the workers do not print tracebacks (an idle one did, before they ignored
    SIGINT), and the finished jobs come back."""
    # after the two short jobs, one worker runs the long job and the other one idles
    rc, out, err = _ctrl_c_after_two_jobs(tmp_path, _INTERRUPTED_SCRIPT, 1.0)
    assert rc == 130, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    assert "kept [0, 10]" in out
    assert "interrupted: 2 of 3 jobs had finished; the finished ones are saved in LOG" in err


_STOPPABLE_SCRIPT = '''
import time
from resarm_drake.sweep import SweepInterrupted, end_study, run_sweep, stop_requested, successes

def job(i):
    if i < 2:
        return 10 * i
    end = time.time() + 120.0
    while time.time() < end:  # a long run that polls the stop test, as a planning run does
        if stop_requested():
            return f"stopped {i}"
        sum(range(1000))
    return 10 * i

if __name__ == "__main__":
    try:
        run_sweep(job, [(i,) for i in range(5)], workers=2, stoppable=True,
                  on_result=lambda i, r: print("done", i, flush=True))
    except SweepInterrupted as stop:
        print("kept", successes(stop.results), stop.stopped_early, flush=True)
        end_study(stop, 0, "LOG")
'''


def test_ctrl_c_asks_a_stoppable_sweep_for_what_its_running_jobs_have(tmp_path):
    """With ``stoppable=True`` the running jobs see :func:`stop_requested` and return early,
    their results are kept (and reported to ``on_result``), and the job not yet started does
    not start."""
    # after jobs 0 and 1, jobs 2 and 3 run on the two workers and job 4 waits
    rc, out, err = _ctrl_c_after_two_jobs(tmp_path, _STOPPABLE_SCRIPT, 1.5)
    assert rc == 130, err
    assert "Traceback" not in err, err
    assert "done 2" in out and "done 3" in out and "done 4" not in out
    assert "kept [0, 10, 'stopped 2', 'stopped 3'] [2, 3]" in out
    assert ("interrupted: 4 of 5 jobs had finished, 2 of them stopped early with their results "
            "so far; the finished ones are saved in LOG; 1 unfinished job left out") in err


def test_a_study_log_record_after_a_partial_line_starts_a_line_of_its_own(tmp_path):
    """A study killed while appending leaves a partial last line; the next record (a resumed
    study's) must not be glued to it, or both would be lost to a reader of the log."""
    import json

    from resarm_drake.files import append_jsonl
    log = tmp_path / "study.jsonl"
    append_jsonl(log, {"run": 1})
    with log.open("a") as f:
        f.write('{"run": 2, "be')  # killed here
    append_jsonl(log, {"run": 3})
    lines = log.read_text().split("\n")
    assert lines[-1] == ""  # every record ends its line
    assert [json.loads(x) for x in (lines[0], lines[2])] == [{"run": 1}, {"run": 3}]
    assert lines[1] == '{"run": 2, "be'
