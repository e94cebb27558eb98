"""Study sweeps on Dask: a LocalCluster runs the jobs and returns them in order."""

from resarm_drake.planning.jobs import best_at, time_to
from resarm_drake.sweep import run_sweep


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
