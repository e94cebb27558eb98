"""Save and restore an RRT* tree, so that an interrupted run keeps its result and can grow on."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

TREE_FILE = "tree.npz"
STATE_FILE = "planner_state.json"


def save_tree(planner, folder) -> None:
    """Write the tree (npz) and the planner's counters, history and RNG state (JSON) atomically."""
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
    tmp = folder / (TREE_FILE + ".tmp.npz")
    np.savez(tmp, states=planner.states, parent=np.asarray(planner.parent, dtype=np.int64),
             cost=np.asarray(planner.cost), edge_ptr=np.asarray(ptr, dtype=np.int64),
             edge_torques=np.asarray(torques, dtype=float).reshape(-1, nu),
             edge_durations=np.asarray(durations, dtype=float))
    os.replace(tmp, folder / TREE_FILE)
    state = {
        "iteration": planner.iteration, "goal_vertices": [int(g) for g in planner.goal_vertices],
        "history": planner.history, "counters": planner.counters,
        "wall_s": planner.wall_offset, "rng": planner.rng.bit_generator.state,
    }
    tmpj = folder / (STATE_FILE + ".tmp")
    tmpj.write_text(json.dumps(state, default=_jsonable))
    os.replace(tmpj, folder / STATE_FILE)


def load_tree(planner, folder) -> None:
    """Restore a tree saved by :func:`save_tree` into a freshly built planner."""
    folder = Path(folder)
    data = np.load(folder / TREE_FILE)
    state = json.loads((folder / STATE_FILE).read_text())
    X = data["states"]
    if X.shape[1] != planner.start.size or not np.allclose(X[0], planner.start):
        raise ValueError("the saved tree has another start state or state size")
    planner._X = np.vstack([X, np.zeros((max(1024, X.shape[0]), X.shape[1]))])
    planner.n = X.shape[0]
    planner.parent = [int(p) for p in data["parent"]]
    planner.cost = [float(c) for c in data["cost"]]
    ptr, tq, du = data["edge_ptr"], data["edge_torques"], data["edge_durations"]
    planner.edges = [None] + [(tq[ptr[i]:ptr[i + 1]].copy(), du[ptr[i]:ptr[i + 1]].copy())
                              for i in range(1, planner.n)]
    planner.children = [set() for _ in range(planner.n)]
    for v, p in enumerate(planner.parent):
        if p >= 0:
            planner.children[p].add(v)
    planner.goal_vertices = list(state["goal_vertices"])
    planner.iteration = int(state["iteration"])
    planner.history = [list(h) for h in state["history"]]
    planner.counters.update(state["counters"])
    planner.wall_offset = float(state["wall_s"])
    planner.rng.bit_generator.state = state["rng"]


def _jsonable(o):
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (np.floating,)):
        return float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(type(o))
