"""Save and restore an RRT* tree, so that an interrupted run keeps its result and can grow on.

A checkpoint is one file, ``checkpoint.npz``: the tree's arrays plus a
``meta`` JSON text holding the format version, the problem (arm, start, goal,
obstacles), the planner configuration and the planner's counters, history and
RNG state.  It is written to a temporary file, fsynced and renamed over the
previous one (``resarm_drake.files.atomic_write_bytes``), so a run killed
at any moment leaves the previous checkpoint or the new one, never a mix of
two.  ``check_checkpoint`` reads it once and checks the version, that the
checkpoint belongs to the run (same problem and configuration) and that its
arrays fit together, raising ``CheckpointError`` otherwise;
``restore_tree`` puts the checked data into a planner.
"""

from __future__ import annotations

import io
import json
import zipfile
from pathlib import Path

import numpy as np

from ..errors import ResarmError
from ..files import atomic_write_bytes, jsonable

CHECKPOINT_FILE = "checkpoint.npz"
#: The best verified path of a run so far, written whenever it improves (a run killed
#: before its end resumes from it as well as from the tree's checkpoint).
BEST_FILE = "best.json"
#: Format of ``checkpoint.npz`` (1 was tree.npz + planner_state.json, not atomic as a set).
CHECKPOINT_VERSION = 2
_ARRAYS = ("states", "parent", "cost", "edge_ptr", "edge_torques", "edge_durations")


class CheckpointError(ResarmError, ValueError):
    """A checkpoint file is missing parts, truncated, of another version or of another run."""


def save_tree(planner, folder, problem: dict | None = None, config: dict | None = None) -> None:
    """Write the tree and the planner's state as one atomically replaced file."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    n = planner.n
    ptr, torques, durations = [0], [], []
    for e in planner.edges[:n]:
        if e is not None:
            t, d = e
            torques.extend(np.atleast_2d(t).reshape(len(d), -1))
            durations.extend(d)
        ptr.append(len(durations))
    nu = planner.start.size // 2
    meta = {
        "version": CHECKPOINT_VERSION, "problem": problem, "config": config,
        "iteration": planner.iteration, "goal_vertices": [int(g) for g in planner.goal_vertices],
        "history": planner.history, "counters": planner.counters,
        "wall_s": planner.wall_offset, "rng": planner.rng.bit_generator.state,
    }
    buf = io.BytesIO()
    np.savez(buf, states=planner.states, parent=np.asarray(planner.parent, dtype=np.int64),
             cost=np.asarray(planner.cost, dtype=float),
             edge_ptr=np.asarray(ptr, dtype=np.int64),
             edge_torques=np.asarray(torques, dtype=float).reshape(-1, nu),
             edge_durations=np.asarray(durations, dtype=float),
             meta=np.array(json.dumps(jsonable(meta))))
    atomic_write_bytes(folder / CHECKPOINT_FILE, buf.getvalue())


def read_checkpoint(folder) -> tuple[dict, dict]:
    """(arrays, meta) of ``folder/checkpoint.npz``; CheckpointError when it is not one."""
    path = Path(folder) / CHECKPOINT_FILE
    try:
        with np.load(path, allow_pickle=False) as data:
            missing = [k for k in _ARRAYS + ("meta",) if k not in data.files]
            if missing:
                raise CheckpointError(f"{path}: not a checkpoint (missing {', '.join(missing)})")
            arrays = {k: data[k] for k in _ARRAYS}
            meta = json.loads(str(data["meta"]))
    except CheckpointError:
        raise
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, KeyError, TypeError) as exc:
        raise CheckpointError(f"{path}: unreadable or truncated checkpoint "
                              f"({type(exc).__name__})") from None
    if not isinstance(meta, dict) or meta.get("version") != CHECKPOINT_VERSION:
        got = meta.get("version") if isinstance(meta, dict) else None
        raise CheckpointError(f"{path}: checkpoint format {got!r}, this version reads "
                              f"{CHECKPOINT_VERSION}")
    return arrays, meta


def check_checkpoint(folder, problem: dict | None = None, config: dict | None = None):
    """(arrays, meta) of the folder's checkpoint, refused (CheckpointError) when it is not one
    of this format or belongs to another problem or configuration; None when there is none."""
    if not (Path(folder) / CHECKPOINT_FILE).exists():
        return None
    arrays, meta = read_checkpoint(folder)
    _check_owner(folder, meta, problem, config)
    _check_arrays(arrays, meta, len(problem["start"]) if problem else None,
                  problem["start"] if problem else None)
    return arrays, meta


def restore_tree(planner, checkpoint) -> None:
    """Put a checkpoint checked by ``check_checkpoint`` into a freshly built planner."""
    arrays, meta = checkpoint
    try:
        _restore(planner, arrays, meta)
    except CheckpointError:
        raise
    except (ValueError, KeyError, TypeError, IndexError) as exc:
        raise CheckpointError(f"{CHECKPOINT_FILE}: inconsistent checkpoint "
                              f"({type(exc).__name__}: {exc})") from None


def _check_owner(folder, meta, problem, config):
    path = Path(folder) / CHECKPOINT_FILE
    if problem is not None and meta.get("problem") != jsonable(problem):
        raise CheckpointError(f"{path}: the checkpoint is of another problem "
                              f"(arm {(meta.get('problem') or {}).get('arm')!r}) than the run's "
                              "settings.json")
    if config is not None and _without_budget(meta.get("config")) != _without_budget(config):
        raise CheckpointError(f"{path}: the checkpoint was grown with other settings than the "
                              "run's settings.json")


def _without_budget(config):
    """A configuration without its budget (a resumed run may get a new one) and without
    ``batch`` (how the connection attempts are screened, not which tree grows)."""
    if not isinstance(config, dict):
        return config
    return {k: v for k, v in jsonable(config).items()
            if k not in ("iterations", "time_budget", "batch")}


def _check_arrays(arrays, meta, nx=None, start=None):
    """CheckpointError unless the tree's arrays and the meta fit together."""
    path = CHECKPOINT_FILE
    try:
        X = np.asarray(arrays["states"], dtype=float)
        parent, cost = arrays["parent"], arrays["cost"]
        ptr, tq, du = arrays["edge_ptr"], arrays["edge_torques"], arrays["edge_durations"]
        goal_vertices = [int(g) for g in meta["goal_vertices"]]
        int(meta["iteration"]), float(meta["wall_s"]), dict(meta["counters"]), dict(meta["rng"])
        [list(h) for h in meta["history"]]
    except (ValueError, KeyError, TypeError) as exc:
        raise CheckpointError(f"{path}: inconsistent checkpoint ({type(exc).__name__})") from None
    nx = X.shape[1] if nx is None and X.ndim == 2 else nx
    if X.ndim != 2 or X.shape[1] != nx or X.shape[0] < 1 \
            or (start is not None and not np.allclose(X[0], start)):
        raise CheckpointError(f"{path}: the saved tree has another start state or state size")
    n = X.shape[0]
    nu = nx // 2
    if parent.shape != (n,) or cost.shape != (n,) or ptr.shape != (n + 1,) \
            or tq.ndim != 2 or tq.shape[1] != nu or du.shape != (tq.shape[0],) \
            or ptr[0] != 0 or np.any(np.diff(ptr) < 0) or ptr[-1] != du.size \
            or np.any(parent[1:] < 0) or np.any(parent >= n) \
            or not np.all(np.isfinite(X)) or not np.all(np.isfinite(du)) \
            or not np.all(np.isfinite(tq)):
        raise CheckpointError(f"{path}: the tree's arrays do not fit together")
    if any(not 0 <= g < n for g in goal_vertices):
        raise CheckpointError(f"{path}: goal vertices outside the tree")


def _restore(planner, arrays, meta):
    X = np.asarray(arrays["states"], dtype=float)
    n = X.shape[0]
    parent, cost = arrays["parent"], arrays["cost"]
    ptr, tq, du = arrays["edge_ptr"], arrays["edge_torques"], arrays["edge_durations"]
    goal_vertices = [int(g) for g in meta["goal_vertices"]]
    planner._X = np.vstack([X, np.zeros((max(1024, n), X.shape[1]))])
    planner.n = n
    planner.parent = [int(p) for p in parent]
    planner.cost = [float(c) for c in cost]
    planner.edges = [None] + [(tq[ptr[i]:ptr[i + 1]].copy(), du[ptr[i]:ptr[i + 1]].copy())
                              for i in range(1, n)]
    planner.children = [set() for _ in range(n)]
    for v, p in enumerate(planner.parent):
        if p >= 0:
            planner.children[p].add(v)
    planner.goal_vertices = goal_vertices
    planner.iteration = int(meta["iteration"])
    planner.history = [list(h) for h in meta["history"]]
    planner.counters.update(meta["counters"])
    planner.wall_offset = float(meta["wall_s"])
    planner.rng.bit_generator.state = meta["rng"]
