"""Benchmark runs in OMPL's benchmark log format, for ``ompl_benchmark_statistics.py`` and
Planner Arena.

One log file is one experiment (one problem): a header (library and
version, experiment name, host, date, setup, random seed, time limit, memory
limit, runs per planner, total time, the ``status`` enum), then per planner
its run properties and one line per run, and its progress properties (time,
best cost) with one line of samples per run.  The grammar is the one OMPL's
``Benchmark::saveResultsToStream`` writes and its statistics script reads
(run values separated by ``"; "``, progress samples ``"t,c,"`` separated by
``";"``, each planner closed by a ``.`` line); ``read_benchmark_log``
reads it back by the same rules.

Run properties written: ``time REAL`` (wall time of the run [s]), ``solved
BOOLEAN``, ``best cost REAL`` (the best verified duration [s]), ``graph
states INTEGER`` (tree vertices), ``iterations INTEGER`` and ``status
ENUM``; progress: ``time REAL`` and ``best cost REAL`` at each improvement.
"""

from __future__ import annotations

import datetime
import math
import socket

from .errors import ParameterError
from .files import atomic_write_text

#: OMPL's planner status enum, in its order (the log's ``status`` values index it).
STATUS_ENUM = ("Unknown status", "Invalid start", "Invalid goal", "Unrecognized goal type",
               "Timeout", "Approximate solution", "Exact solution", "Crash", "Abort",
               "Infeasible")
EXACT, TIMEOUT = STATUS_ENUM.index("Exact solution"), STATUS_ENUM.index("Timeout")
RUN_PROPERTIES = (("time", "REAL"), ("solved", "BOOLEAN"), ("best cost", "REAL"),
                  ("graph states", "INTEGER"), ("iterations", "INTEGER"), ("status", "ENUM"))
PROGRESS_PROPERTIES = (("time", "REAL"), ("best cost", "REAL"))


def _value(v) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return ""  # OMPL's script reads an empty value as NULL
    if isinstance(v, bool):
        return "1" if v else "0"
    return repr(float(v)) if isinstance(v, float) else str(v)


def benchmark_log_text(experiment: str, planners: dict, time_limit: float, seed: int = 0,
                       setup: str = "", total_time: float | None = None,
                       memory_limit: float = 0.0, version: str | None = None) -> str:
    """The log text of one experiment.

    ``planners``: planner name -> list of runs, each a dict with ``time``,
    ``solved``, ``best_cost`` (None when unsolved), ``graph_states``,
    ``iterations`` and ``progress`` ([(time, best cost), ...]).
    """
    from . import __version__
    runs_per = {len(r) for r in planners.values()}
    lines = [f"resarm_drake version {version or __version__}",
             f"Experiment {experiment.replace(' ', '_')}",
             f"Running on {socket.gethostname()}",
             f"Starting at {datetime.datetime.now().strftime('%Y-%m-%d %H:%M:%S')}",
             "<<<|", *setup.splitlines(), "|>>>",
             f"{int(seed)} is the random seed",
             f"{float(time_limit)!r} seconds per run",
             f"{float(memory_limit)!r} MB per run",
             f"{runs_per.pop() if len(runs_per) == 1 else -1} runs per planner",
             f"{float(total_time if total_time is not None else sum(r['time'] for rs in planners.values() for r in rs))!r}"
             " seconds spent to collect the data",
             "1 enum types",
             "status|" + "|".join(STATUS_ENUM),
             f"{len(planners)} planners"]
    for name, runs in planners.items():
        lines += [name.replace(" ", "_"), "0 common properties",
                  f"{len(RUN_PROPERTIES)} properties for each run"]
        lines += [f"{p} {t}" for p, t in RUN_PROPERTIES]
        lines.append(f"{len(runs)} runs")
        for r in runs:
            solved = bool(r["solved"])
            vals = [r["time"], solved, r.get("best_cost") if solved else None,
                    r.get("graph_states"), r.get("iterations"), EXACT if solved else TIMEOUT]
            lines.append("".join(f"{_value(v)}; " for v in vals))
        lines.append(f"{len(PROGRESS_PROPERTIES)} progress properties for each run")
        lines += [f"{p} {t}" for p, t in PROGRESS_PROPERTIES]
        lines.append(f"{len(runs)} runs")
        for r in runs:
            lines.append("".join(f"{_value(float(t))},{_value(float(c))},;"
                                 for t, c in r.get("progress") or []))
        lines.append(".")
    return "\n".join(lines) + "\n"


def write_benchmark_log(path, experiment: str, planners: dict, time_limit: float, **kw) -> None:
    """Write ``benchmark_log_text`` to ``path`` (atomically)."""
    atomic_write_text(path, benchmark_log_text(experiment, planners, time_limit, **kw))


def read_benchmark_log(path) -> dict:
    """Parse a log by the rules of OMPL's statistics script: {experiment, version, seed,
    time_limit, planners: {name: {"runs": [dict], "progress": [[dict]]}}}; ParameterError
    for a file that is not such a log."""
    try:
        return _read_log(path)
    except (StopIteration, ValueError, IndexError) as exc:
        if isinstance(exc, ParameterError):
            raise
        raise ParameterError(f"{path}: not an OMPL benchmark log ({type(exc).__name__}: "
                             f"{exc})") from None


def _read_log(path) -> dict:
    with open(path) as f:
        lines = f.read().split("\n")
    it = iter(lines)
    first = next(it).split()
    out = {"version": " ".join([first[0], first[-1]]) if len(first) > 1 and first[1] == "version"
           else "OMPL 0.0.0"}
    exp = next(it).split()
    if exp[0] != "Experiment":
        raise ParameterError("no experiment line")
    out["experiment"] = exp[-1]
    if not next(it).startswith("Running"):
        raise ParameterError("no host line")
    if not next(it).startswith("Starting"):
        raise ParameterError("no date line")
    if next(it) != "<<<|":
        raise ParameterError("no setup block")
    setup = []
    for line in it:
        if line.startswith("|>>>"):
            break
        setup.append(line)
    out["setup"] = "\n".join(setup)
    out["seed"] = int(next(it).split()[0])
    out["time_limit"] = float(next(it).split()[0])
    out["memory_limit"] = float(next(it).split()[0])
    out["runs_per_planner"] = int(next(it).split()[0])
    out["total_time"] = float(next(it).split()[0])
    n_enum = int(next(it).split()[0])
    out["enums"] = [next(it).split("|") for _ in range(n_enum)]
    planners = {}
    for _ in range(int(next(it).split()[0])):
        name = next(it)
        for _c in range(int(next(it).split()[0])):
            next(it)
        props = ["_".join(next(it).split()[:-1]) for _p in range(int(next(it).split()[0]))]
        runs = []
        for _r in range(int(next(it).split()[0])):
            vals = next(it).split("; ")[:-1]
            runs.append({p: (None if v == "" else float(v)) for p, v in zip(props, vals)})
        progress = []
        line = next(it).strip()
        if line != ".":
            pprops = ["_".join(next(it).split()[:-1]) for _p in range(int(line.split()[0]))]
            for _r in range(int(next(it).split()[0])):
                series = next(it).split(";")[:-1]
                progress.append([dict(zip(pprops, (float(x) for x in s.split(",")[:-1])))
                                 for s in series])
            if next(it).strip() != ".":
                raise ParameterError(f"planner {name}: no closing '.'")
        planners[name] = {"runs": runs, "progress": progress}
    out["planners"] = planners
    return out


__all__ = ["STATUS_ENUM", "benchmark_log_text", "read_benchmark_log", "write_benchmark_log"]
