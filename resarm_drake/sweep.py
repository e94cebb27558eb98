"""Independent jobs (seeds x settings of a study) on Dask: a LocalCluster, or a cluster's scheduler.

``run_sweep(fn, jobs)`` runs ``fn(*job)`` for every job and returns the
results in the order of ``jobs``.  With no scheduler address it starts a
``distributed.LocalCluster`` of one single-threaded worker process per core
(``workers``); with ``scheduler="tcp://host:8786"`` the jobs go to that
cluster (its workers need this package installed).  Each worker runs the
compiled kernels single-threaded (``numba.set_num_threads(1)``) so that the
workers do not oversubscribe the cores.  ``on_result(i, result)`` is called
as each job finishes (progress output, saving partial results).
"""

from __future__ import annotations

import os


def _call(fn, job, numba_threads):
    import numba
    numba.set_num_threads(min(numba_threads, numba.config.NUMBA_NUM_THREADS))
    return fn(*job)


def run_sweep(fn, jobs, scheduler: str | None = None, workers: int | None = None,
              numba_threads: int = 1, on_result=None):
    """Run ``fn(*job)`` for each job on Dask; results in job order."""
    from distributed import Client, LocalCluster, as_completed

    import warnings

    jobs = list(jobs)
    cluster = None
    # a second LocalCluster on this machine moves to free ports and says so; not an error
    warnings.filterwarnings("ignore", message=".*Port .* is already in use.*")
    warnings.filterwarnings("ignore", message=".*already have a cluster running.*")
    if scheduler:
        client = Client(scheduler)
    else:
        import dask
        n = workers or os.cpu_count() or 1
        # non-daemonic workers, so that a job may start a process of its own (plan()'s
        # collocation seed runs in a second process while its planner runs)
        dask.config.set({"distributed.worker.daemon": False})
        cluster = LocalCluster(n_workers=min(n, max(1, len(jobs))), threads_per_worker=1,
                               processes=True, dashboard_address=None, silence_logs=40)
        client = Client(cluster)
    try:
        futures = [client.submit(_call, fn, job, numba_threads, pure=False) for job in jobs]
        index = {f.key: i for i, f in enumerate(futures)}
        results = [None] * len(jobs)
        for fut in as_completed(futures):
            i = index[fut.key]
            results[i] = fut.result()
            if on_result is not None:
                on_result(i, results[i])
        return results
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
