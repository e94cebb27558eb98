"""Time budgets bound every phase of ``resarm plan``: 2, 5 and 20 s with 1, 5 and 100
obstacles (``studies/robustness.py`` records that each ends within its budget plus
SLACK_S, the issue's allowance for the process's start, Drake's import and the last
writes)."""

from __future__ import annotations

import json
import subprocess
import sys
import time

import numpy as np
import pytest

SLACK_S = 3.0


def _obstacles(count: int) -> list:
    """``count`` obstacles: the thesis's (0.8, 0, 0.2) in the way, the rest small ones on a
    seeded grid around the arm's reach that leave start and goal free."""
    out = [(0.8, 0.0, 0.2)]
    rng = np.random.default_rng(count)
    while len(out) < count:
        ang = rng.uniform(-np.pi, np.pi)
        rad = rng.uniform(0.9, 1.3) if abs(ang) < 2.0 else rng.uniform(0.15, 1.3)
        out.append((round(rad * np.cos(ang), 4), round(rad * np.sin(ang), 4), 0.02))
    return out


@pytest.mark.slow
@pytest.mark.parametrize("budget,count", [(b, c) for c in (1, 5, 100) for b in (2, 5, 20)]
                         + [(5, 300), (5, 1000)])
def test_a_budget_cuts_every_phase_and_still_answers(budget, count, tmp_path):
    """Every budget ends in an answer: strict JSON, a verified path or none, ``budget_cut``
    set where the budget cut a phase short, each step's wall time given.  How long each
    took is the record of ``studies/robustness.py`` (its ``budgets`` group: within the
    budget plus SLACK_S), not an assertion here: a test never times."""
    argv = [sys.executable, "-m", "resarm_drake.cli", "plan", "--arm", "ra2", "--json",
            "--time-budget", str(budget), "--out", str(tmp_path / "run")]
    for o in _obstacles(count):
        argv += ["--obstacle", *map(str, o)]
    p = subprocess.run(argv, capture_output=True, text=True, timeout=budget + 300)
    assert p.returncode in (0, 1), p.stderr[-2000:]
    out = json.loads(p.stdout)
    assert (p.returncode == 0) == (out["status"] == "success" and out["verified"] is True)
    assert set(out["step_wall_s"]) >= {"map", "seeds", "tree", "polish_classes", "report"}
    if out["status"] != "success":
        assert out["budget_cut"] is True  # the budget, not the search, ended it


def test_a_budget_counts_from_the_start_it_is_given():
    """``budget_start`` (what the command passes: its process's start) moves the deadline:
    a budget already spent at the call cuts every phase short and still answers."""
    import resarm_drake as rd
    res = rd.plan("ra2", obstacles=[(0.8, 0.0, 0.2)], seed=0, time_budget=4.0,
                  budget_start=time.perf_counter() - 4.0)
    assert res["budget_cut"] is True
    assert res["seed_wall_s"] < res["wall_s"]
    assert res.status.value in ("success", "no_solution")
    assert res.verified == (res.status.value == "success")
