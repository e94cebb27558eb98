"""Independent jobs (seeds x settings of a study) on Dask: a LocalCluster, or a cluster's scheduler.

``run_sweep(fn, jobs)`` runs ``fn(*job)`` for every job and returns the
results in the order of ``jobs``.  With no scheduler address it starts a
``distributed.LocalCluster`` of one single-threaded worker process per core
(``workers``); with ``scheduler="tcp://host:8786"`` the jobs go to that
cluster (its workers need this package installed).  Each worker runs the
compiled kernels single-threaded (``numba.set_num_threads(1)``) so that the
workers do not oversubscribe the cores.  ``on_result(i, result)`` is called
as each job finishes (progress output, saving partial results).

A job that fails does not end the sweep: its place in the returned list
holds a ``JobFailure`` (the error, one line), ``on_failure(i, failure)``
is called, and every other job runs to its end.  A job whose worker process
died (killed, out of memory; jobs queued on that worker die with it) is run
again after the others, alone, up to ``worker_retries`` times, before it
counts as failed: run alone, a job that kills its worker takes no other job
with it.  ``successes`` and
``failures`` split a returned list; ``failure_report`` prints the
failures at the end of a study.

Ctrl-C during a sweep stops it without a traceback from any process: the
local workers ignore SIGINT (they are stopped with the cluster), and
``run_sweep`` raises ``SweepInterrupted``, a ``KeyboardInterrupt``
that carries the results of the jobs that had finished (an
``Unfinished`` in the place of each other one), so that a study can
still report them and then exit with 130.  With ``stoppable=True`` the jobs
are asked to stop first: a job that polls ``stop_requested`` (a planning
run passes it as ``should_stop``) ends early and returns what it has, which
counts as finished; jobs not yet started do not start; a second Ctrl-C, or
``stop_grace_s`` without an answer, drops the jobs still running.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
import time
import uuid
from dataclasses import dataclass

#: The exit status of a study stopped by Ctrl-C (128 + SIGINT, as a shell reports it).
INTERRUPTED_EXIT = 130
#: Seconds between two looks of ``stop_requested`` at the scheduler's stop event.
STOP_POLL_S = 0.5
#: Seconds a stoppable sweep waits, after Ctrl-C, for its running jobs to return.
STOP_GRACE_S = 300.0


@dataclass(frozen=True)
class JobFailure:
    """A sweep job that raised (or whose worker died more than the retries allow)."""

    index: int
    job: tuple
    error: str  # "ExceptionType: message", one line

    def __str__(self):
        return f"job {self.index}: {self.error}"


@dataclass(frozen=True)
class Unfinished:
    """The place of a job that an interrupted sweep did not finish."""

    index: int

    def __str__(self):
        return f"job {self.index}: not finished (interrupted)"


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C during ``run_sweep``, after its workers were stopped.

    ``results`` is the list ``run_sweep`` would have returned, with an
    ``Unfinished`` in the place of every job that had not finished;
    ``stopped_early``: the indices of the jobs that returned early when asked to
    stop (``stoppable=True``).
    """

    def __init__(self, results, stopped_early=()):
        super().__init__("sweep interrupted")
        self.results = list(results)
        self.stopped_early = sorted(stopped_early)

    @property
    def finished(self) -> int:
        return sum(not isinstance(r, Unfinished) for r in self.results)

    def summary(self, saved_in: str | None = None) -> str:
        """One line for the user: how many jobs finished, and where they were saved."""
        n, done = len(self.results), self.finished
        if done == 0:
            return f"interrupted before any of the {n} jobs had finished: nothing to report"
        k = len(self.stopped_early)
        early = (f", {k} of them stopped early with {'its result' if k == 1 else 'their results'}"
                 " so far" if k else "")
        where = f"; the finished ones are saved in {saved_in}" if saved_in else ""
        lost = n - done
        left = f"; {lost} unfinished job{'s' if lost != 1 else ''} left out" if lost else ""
        return f"interrupted: {done} of {n} jobs had finished{early}{where}{left}"


def successes(results) -> list:
    """The results of the jobs that finished, in job order (not failures, nor the jobs an
    interrupted sweep did not finish)."""
    return [r for r in results if is_result(r)]


def is_result(r) -> bool:
    """Whether an entry of a returned list is a job's result (not a failure, not unfinished)."""
    return not isinstance(r, (JobFailure, Unfinished))


def failures(results) -> list:
    """The ``JobFailure`` entries of a returned list."""
    return [r for r in results if isinstance(r, JobFailure)]


def failure_report(results, file=None) -> int:
    """Print one line per failed job (to stderr by default); the number of failures."""
    import sys
    failed = failures(results)
    out = file or sys.stderr
    if failed:
        print(f"# {len(failed)} of {len(results)} jobs failed (the others' results are kept):",
              file=out)
        for f in failed:
            print(f"#   {f}", file=out)
    return len(failed)


#: The stop event of the sweep whose job this worker process runs (one job at a time).
_STOP = {"name": None, "checked": 0.0, "set": False}


class _NotStarted(Exception):
    """A job of an interrupted sweep that had not started: it does not start."""


def stop_requested() -> bool:
    """Inside a job of ``run_sweep(..., stoppable=True)``: whether the sweep was interrupted
    (Ctrl-C); it asks the scheduler at most every ``STOP_POLL_S`` s.  False elsewhere.

    A long job passes it on as its stop test, e.g. ``plan(scenario, should_stop=stop_requested)``,
    so that an interrupted study keeps what its running jobs had.
    """
    if _STOP["name"] is None:
        return False
    now = time.monotonic()
    if not _STOP["set"] and now - _STOP["checked"] >= STOP_POLL_S:
        _STOP["checked"] = now
        _STOP["set"] = _stop_event_is_set(_STOP["name"])
    return _STOP["set"]


def _stop_event_is_set(name) -> bool:
    from distributed import Event
    try:
        return bool(Event(name).is_set())
    except Exception:  # noqa: BLE001 - no scheduler to ask: the job goes on
        return False


def _call(fn, job, numba_threads, stop_name=None):
    import numba
    numba.set_num_threads(min(numba_threads, numba.config.NUMBA_NUM_THREADS))
    if stop_name is not None and _stop_event_is_set(stop_name):
        raise _NotStarted()
    _STOP.update(name=stop_name, checked=time.monotonic(), set=False)
    try:
        return fn(*job)
    finally:
        _STOP.update(name=None, set=False)


def run_study_sweep(fn, jobs, *args, **kwargs):
    """``run_sweep`` for a study that reports what it has after a Ctrl-C:
    ``(results, stopped)``, where ``stopped`` is the ``SweepInterrupted`` (whose results
    these are) or None.  The study ends with ``end_study``."""
    try:
        return run_sweep(fn, jobs, *args, **kwargs), None
    except SweepInterrupted as stop:
        return stop.results, stop


def stopped_early_note(result: dict, wall_s: float | None = None) -> str:
    """The mark of a job result that a stoppable sweep's Ctrl-C ended early (its
    ``interrupted`` key): " [stopped early by Ctrl-C after N s]", or "" for the others."""
    if not result.get("interrupted"):
        return ""
    return f" [stopped early by Ctrl-C{'' if wall_s is None else f' after {wall_s:.0f} s'}]"


def end_study(stopped, failed: int = 0, saved_in: str | None = None) -> None:
    """How a study ends once it has reported what it has: after Ctrl-C (``stopped``, the
    ``SweepInterrupted`` it caught) its one summary line on stderr and exit status
    ``INTERRUPTED_EXIT``; with ``failed`` jobs exit status 1; else it returns."""
    if stopped is not None:
        print(stopped.summary(saved_in), file=sys.stderr)
        raise SystemExit(INTERRUPTED_EXIT)
    if failed:
        raise SystemExit(1)


def _one_line(exc) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def run_sweep(fn, jobs, scheduler: str | None = None, workers: int | None = None,
              numba_threads: int = 1, on_result=None, on_failure=None,
              worker_retries: int = 1, stoppable: bool = False,
              stop_grace_s: float = STOP_GRACE_S):
    """Run ``fn(*job)`` for each job on Dask; results (or JobFailure) in job order.

    ``stoppable``: the jobs poll ``stop_requested``; on Ctrl-C they are asked to stop
    and their results are waited for (up to ``stop_grace_s``, or a second Ctrl-C) before
    ``SweepInterrupted`` is raised.
    """
    import warnings

    try:
        import dask
        from distributed import Client, LocalCluster, as_completed
    except ImportError:
        from .errors import ParameterError
        raise ParameterError("the sweeps need Dask's distributed: pip install "
                             "'resarm_drake[sweep]'") from None

    jobs = list(jobs)
    cluster = None
    # a second LocalCluster on this machine moves to free ports and says so; not an error
    warnings.filterwarnings("ignore", message=".*Port .* is already in use.*")
    warnings.filterwarnings("ignore", message=".*already have a cluster running.*")
    # a job whose worker dies fails at once (KilledWorker) and is retried below, alone
    dask.config.set({"distributed.scheduler.allowed-failures": 0})
    if scheduler:
        client = Client(scheduler)
    else:
        n = workers or os.cpu_count() or 1
        # non-daemonic workers, so that a job may start a process of its own (plan()'s
        # collocation seed runs in a second process while its planner runs)
        dask.config.set({"distributed.worker.daemon": False})
        # the worker processes start with SIGINT ignored (an ignored signal stays ignored in a
        # new process), so that a Ctrl-C on the terminal's process group reaches this process
        # alone: it stops the workers below, without a traceback from each of them
        with _sigint_ignored():
            cluster = LocalCluster(n_workers=min(n, max(1, len(jobs))), threads_per_worker=1,
                                   processes=True, dashboard_address=None, silence_logs=50)
        client = Client(cluster)
    results = [Unfinished(i) for i in range(len(jobs))]
    interrupted = False
    stop_name = f"resarm-sweep-stop-{uuid.uuid4().hex}" if stoppable else None
    submitted = {}  # job index -> its latest future
    try:
        from distributed import KilledWorker
        futures = [client.submit(_call, fn, job, numba_threads, stop_name, pure=False)
                   for job in jobs]
        submitted.update(enumerate(futures))
        index = {f.key: i for i, f in enumerate(futures)}
        died = []

        def settle(i, fut, last_try):
            try:
                results[i] = fut.result()
            except _NotStarted:
                return  # an interrupted sweep's job that had not started: Unfinished
            except KilledWorker as exc:
                if not last_try:
                    died.append(i)
                    return
                results[i] = JobFailure(i, tuple(jobs[i]), _one_line(exc))
            except Exception as exc:  # noqa: BLE001 - any job error is recorded, not raised
                results[i] = JobFailure(i, tuple(jobs[i]), _one_line(exc))
            if isinstance(results[i], JobFailure):
                if on_failure is not None:
                    on_failure(i, results[i])
            elif on_result is not None:
                on_result(i, results[i])

        for fut in as_completed(futures):
            settle(index[fut.key], fut, worker_retries <= 0)
        for attempt in range(1, int(worker_retries) + 1):
            again, died = died, []
            for i in again:  # one at a time: a job that kills its worker takes no other along
                fut = client.submit(_call, fn, jobs[i], numba_threads, stop_name, pure=False)
                submitted[i] = fut
                try:
                    fut.result()
                except Exception:  # noqa: BLE001 - settled below
                    pass
                settle(i, fut, attempt == worker_retries)
        return results
    except KeyboardInterrupt:
        interrupted = True
        early = []
        if stoppable:
            early = _stop_jobs(client, stop_name, submitted, results, settle, stop_grace_s)
        raise SweepInterrupted(results, early) from None
    finally:
        # after a Ctrl-C, a second one does not cut the shutdown of the workers short
        with _sigint_ignored(interrupted):
            client.close()
            if cluster is not None:
                cluster.close()


def _stop_jobs(client, stop_name, submitted, results, settle, grace_s):
    """Ask the running jobs of an interrupted sweep to stop and settle what they return;
    the indices of the jobs that returned.  A second Ctrl-C or ``grace_s`` ends the wait."""
    from distributed import Event, as_completed

    waiting = {f: i for i, f in submitted.items() if isinstance(results[i], Unfinished)}
    if not waiting:
        return []
    print(f"interrupted: asking the running jobs to stop and return what they have (up to "
          f"{grace_s:.0f} s; Ctrl-C again drops them)", file=sys.stderr, flush=True)
    early = []
    try:
        Event(stop_name, client=client).set()
        for fut in as_completed(list(waiting), timeout=grace_s):
            i = waiting[fut]
            settle(i, fut, True)
            if is_result(results[i]):
                early.append(i)
    except KeyboardInterrupt:
        pass
    except Exception:  # noqa: BLE001 - the grace period ran out (TimeoutError) or the cluster
        pass           # went away: what settled is kept, the rest stays unfinished
    return early


class _sigint_ignored:
    """SIGINT ignored within the block (main thread only; a no-op elsewhere or when off)."""

    def __init__(self, on: bool = True):
        self.on = on and threading.current_thread() is threading.main_thread()

    def __enter__(self):
        if self.on:
            self.previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
        return self

    def __exit__(self, *exc):
        if self.on:
            signal.signal(signal.SIGINT, self.previous)
        return False
