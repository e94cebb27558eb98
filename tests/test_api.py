"""The Python planning API and the CLI are one: same seed and iteration count, same answer."""

import json
import subprocess
import sys

import pytest

import resarm_drake as rd


@pytest.mark.parametrize("arm, extra", [("ra1", []), ("ra2", ["--neighbors", "10"])])
def test_plan_and_resarm_plan_give_the_same_result(arm, extra):
    kw = {"neighbors": 10} if extra else {}
    api = rd.plan(arm, iterations=25, seed=3, polish=False, **kw)
    p = subprocess.run([sys.executable, "-m", "resarm_drake", "plan", "--arm", arm,
                        "--iterations", "25", "--seed", "3", "--polish", "off", *extra, "--json"],
                       capture_output=True, text=True, timeout=600)
    assert p.returncode in (0, 1), p.stderr[-2000:]
    cli = json.loads(p.stdout)
    assert isinstance(api, rd.PlanResult) and api.status.value == cli["status"]
    for key in ("duration", "segments", "iterations", "vertices", "steer_calls",
                "rewire_successes", "settings", "start", "goal"):
        assert api[key] == cli[key], key
    assert [h[1:] for h in api["history"]] == [h[1:] for h in cli["history"]]  # not the times
    if api.success:  # the typed view agrees with the JSON
        assert api.duration == cli["duration"]
        assert [d for _t, d in api.segments] == [s["duration"] for s in cli["segments"]]


def test_segments_json_round_trips_through_init_from(tmp_path):
    """resarm optimal --json's segments start resarm collocate --init-from: the collocation's
    initial trajectory is that re-simulated path (same duration), and it converges."""
    p = subprocess.run([sys.executable, "-m", "resarm_drake", "optimal", "--arm", "ra2",
                        "--json"], capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr[-2000:]
    opt = json.loads(p.stdout)
    saved = tmp_path / "optimal.json"
    saved.write_text(p.stdout)
    from resarm_drake.controls import Controls
    segs = Controls.from_json(opt["segments"], 2)
    assert abs(segs.duration - opt["duration"]) < 1e-12
    q = subprocess.run([sys.executable, "-m", "resarm_drake", "collocate", "--arm", "ra2",
                        "--knots", "31", "--init-from", str(saved), "--json"],
                       capture_output=True, text=True, timeout=600)
    assert q.returncode == 0, q.stderr[-2000:]
    col = json.loads(q.stdout)
    assert col["init_from"] == str(saved) and col["success"]
    # the collocation is the bang-bang optimum within its smoothed-friction lead (< 1 %)
    assert abs(col["duration"] / opt["duration"] - 1) < 0.01


def test_the_class_source_map_timeline_and_tree_path_are_typed_fields():
    from resarm_drake.collision import Obstacle
    res = rd.plan("ra2", obstacles=[Obstacle(0.8, 0.0, 0.2)], iterations=60, seed=1,
                  polish=False)
    data = res.to_json()
    assert res.planned == data["planned"] and res.cspace == data["cspace"]
    assert set(res.cspace) >= {"grid", "routes"} and "routes" not in res.details
    for key, name in (("class", "motion_class"), ("source", "source"), ("timeline", "timeline")):
        assert getattr(res, name) == data.get(key) and key not in res.details, key
    assert res.success  # the tree's path around the one obstacle (no polish: no class of its own)
    assert res.motion_class is None and "class" not in res
    assert res.planned["class"].split()[0] in ("push", "pull")
    again = rd.PlanResult.from_json(json.loads(res.dumps()))
    assert again.to_json() == json.loads(res.dumps())
    assert (again.motion_class, again.source, again.cspace, again.planned) == \
        (res.motion_class, res.source, res.cspace, res.planned)


def test_a_plan_without_obstacles_has_no_map_and_says_so_by_key():
    res = rd.plan("ra1", iterations=20, seed=0, polish=False)
    assert res.cspace is None and "cspace" not in res and res.get("cspace") is None
    with pytest.raises(KeyError):
        res["cspace"]
    assert res.planned is not None and res["planned"] is res.planned


def test_each_class_says_how_many_polished_paths_and_seeds_it_got():
    res = rd.plan("ra2", obstacles=[(0.8, 0.0, 0.2)], seed=0, time_budget=20)
    classes = res["classes"]
    assert res.success and classes
    log = res["polish_log"]
    for c in classes:  # the counts are the polish log's, class by class
        mine = [e for e in log if e.get("class") == c["class"]]
        assert c["polished_paths"] == len(mine)
        assert c["seeds"] == sum(e["source"].startswith("collocation") for e in mine)
        assert 0 <= c["seeds"] <= c["polished_paths"]
    assert sum(c["polished_paths"] for c in classes) == sum(1 for e in log if e.get("class"))


def test_a_cold_kernel_cache_is_noticed_before_the_compile(tmp_path):
    """On a fresh install (no numba cache) a first run compiles for minutes beyond its
    budget: ``plan`` says so first.  An empty cache folder stands for the fresh install."""
    import os
    import subprocess
    import sys
    probe = ("import resarm_drake as rd\nfrom resarm_drake.api import _kernels_cached\n"
             "print(_kernels_cached(rd.load_arm('ra2')), _kernels_cached(rd.load_arm('ra1')))\n")
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    out = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True, text=True,
                         timeout=120)
    assert out.stdout.split() == ["False", "False"], out.stderr
