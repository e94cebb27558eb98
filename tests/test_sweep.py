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
