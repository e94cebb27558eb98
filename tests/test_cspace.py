"""The configuration-space map: its cells against Drake's geometry, the certificate that no
motion exists (never on a connected scene, always behind a wall), the routes, and the
planner's use of them."""

import dataclasses
import json

import numpy as np
import pytest

import resarm_drake as rd
from resarm_drake.cli import main
from resarm_drake.collision import DrakeCollisionChecker, FastCollisionChecker, Obstacle
from resarm_drake.planning.cspace import (BLOCKED, FREE, build_map, lipschitz_radii,
                                          map_and_certificate)
from resarm_drake.scene import Scene

#: Two obstacles in front of the arm whose C-space regions leave one winding channel.
CHANNEL = [(0.6, 0.25, 0.1), (0.6, -0.25, 0.1)]
#: Two obstacles beside link 1's way through q1 = 0: every motion from q1 < 0 to q1 > 0
#: sweeps link 1 through them.
WALL = [(0.3, 0.1, 0.1), (0.3, -0.1, 0.1)]


@pytest.fixture(scope="module")
def arm():
    return rd.load_arm("ra2")


def test_the_lipschitz_radii_are_the_link_lengths_beyond_each_joint(arm):
    L = [link.length for link in arm.params.links]
    assert lipschitz_radii(arm).tolist() == pytest.approx([L[0] + L[1], L[1]])


def test_the_bound_holds_inside_cells(arm):
    # the clearance anywhere in a cell lies within the bound of its centre's: checked at
    # random points of random cells with the closed form
    rng = np.random.default_rng(3)
    m = build_map(arm, CHANNEL, resolution=64)
    fc = FastCollisionChecker(arm, [Obstacle(*o) for o in CHANNEL])
    i = rng.integers(0, 64, 400)
    j = rng.integers(0, 64, 400)
    centre = np.column_stack([m.centres(0)[i], m.centres(1)[j]])
    q = centre + (rng.uniform(-0.5, 0.5, (400, 2)) * m.cell)
    assert np.all(np.abs(fc.clearance(q) - m.clearance[i, j]) <= m.bound)


def test_the_map_agrees_with_drakes_geometry_at_random_configurations(arm):
    rng = np.random.default_rng(7)
    obstacles = [(0.5, 0.3, 0.08), (0.7, -0.1, 0.1), (0.2, -0.5, 0.1)]
    m = build_map(arm, obstacles, resolution=128)
    drake = DrakeCollisionChecker(arm, obstacles)
    cls = m.classes
    q = rng.uniform(arm.joint_lower, arm.joint_upper, (300, 2))
    seen = set()
    for x in q:
        c = cls[m.cell_of(x)]
        d = drake.distance(x)
        if c == FREE:
            assert d > 0.0, x
        elif c == BLOCKED:
            assert d < 0.0, x
        seen.add(int(c))
    assert {FREE, BLOCKED} <= seen  # both kinds were met


@pytest.mark.parametrize("seed", range(4))
def test_no_certificate_for_a_scene_with_a_known_passage(arm, seed):
    # random obstacles kept only where the straight line in C-space from start to goal stays
    # clear by more than twice the map's bound: a motion exists, so no certificate may come
    rng = np.random.default_rng(seed)
    start, goal = arm.default_start, arm.default_goal
    line = np.linspace(start[:2], goal[:2], 2000)
    bound = build_map(arm, [], resolution=256).bound
    obstacles = []
    while len(obstacles) < 4:
        o = (rng.uniform(-0.2, 0.9), rng.uniform(-0.8, 0.8), rng.uniform(0.03, 0.15))
        fc = FastCollisionChecker(arm, [Obstacle(*p) for p in obstacles + [o]])
        if fc.clearance(line).min() > 2 * bound:
            obstacles.append(o)
    m, cert = map_and_certificate(Scene(arm, start, goal, obstacles))
    assert cert is None
    assert m.free_connected(start, goal)
    assert m.routes(start, goal), "a connected scene has a route"


@pytest.mark.parametrize("seed", range(3))
def test_a_wall_of_obstacles_is_certified(arm, seed):
    # a chain of obstacles across link 1's way at q1 = 0 (x in [0.2, 0.44], y near 0),
    # jittered by the seed: start (q1 < 0) and goal (q1 > 0) are separated
    rng = np.random.default_rng(seed)
    xs = np.arange(0.2, 0.45, 0.08)
    obstacles = [(x, rng.uniform(-0.02, 0.02), 0.05) for x in xs]
    m, cert = map_and_certificate(Scene(arm, arm.default_start, arm.default_goal, obstacles))
    assert cert is not None
    assert cert["start_component"]["label"] != cert["goal_component"]["label"]
    assert cert["drake_check"]["agrees"] and cert["drake_check"]["cells"] == cert["wall_cells"]
    assert cert["drake_check"]["max_signed_distance_m"] < -cert["bound_m"]


def test_routes_tell_the_sides_of_one_obstacle_apart(arm):
    m = build_map(arm, [(0.8, 0.0, 0.2)])
    routes = m.routes(arm.default_start, arm.default_goal)
    assert len({r.sides for r in routes}) == len(routes) >= 2
    fc = FastCollisionChecker(arm, [Obstacle(0.8, 0.0, 0.2)])
    for r in routes:  # every route runs through cells whose centre is free
        assert np.all(fc.clearance(r.q[1:-1]) > 0.0)
        assert np.allclose(r.q[0], arm.default_start[:2]) and np.allclose(r.q[-1],
                                                                           arm.default_goal[:2])


def test_resarm_plan_answers_infeasible_at_once_with_its_certificate(tmp_path, capsys):
    argv = ["plan", "--arm", "ra2", "--json", "--out", str(tmp_path / "run")]
    for o in WALL:
        argv += ["--obstacle", *map(str, o)]
    assert main(argv) == 1
    out = json.loads(capsys.readouterr().out)
    assert out["status"] == "infeasible" and out["verified"] is False
    assert out["certificate"]["drake_check"]["agrees"]
    assert out["wall_s"] < 30.0  # not the budget (60 s): the map answers
    assert (tmp_path / "run" / "cspace.png").stat().st_size > 0
    saved = json.loads((tmp_path / "run" / "result.json").read_text())
    assert saved["certificate"] == out["certificate"]


def test_the_text_answer_of_an_infeasible_scene_is_one_line(capsys):
    argv = ["plan", "--arm", "ra2"]
    for o in WALL:
        argv += ["--obstacle", *map(str, o)]
    assert main(argv) == 1
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 1 and "infeasible" in lines[0] and "no motion exists" in lines[0]


@pytest.mark.slow
def test_a_channel_scene_plans_through_a_route_seed_and_verifies(arm):
    from resarm_drake.steering.verify import check_segments
    res = rd.plan("ra2", obstacles=CHANNEL, seed=0, time_budget=60)
    assert res.success
    # a route seed was polished and verified on the way (the tree may improve on it later)
    assert any(src.startswith("collocation (route") for _t, _d, src in res["timeline"])
    # re-verified here, independently of the run: the plant and Drake's geometry, at the
    # goal tolerance the run states for its answer (the polish's)
    v = check_segments(arm, res.start, res.goal, res.segments, res["tolerance"],
                       obstacles=[Obstacle(*o) for o in CHANNEL])
    assert v.verified and v.min_clearance_m >= 0.0


def _channel_route(arm):
    obstacles = [Obstacle(*o) for o in CHANNEL]
    m = build_map(arm, obstacles)
    routes = m.routes(arm.default_start, arm.default_goal)
    assert routes
    return obstacles, routes[0].q


def test_a_route_seed_is_collocated_again_at_more_knots(arm):
    from resarm_drake.planning.classes import MAX_SNAPPED_SEGMENTS
    from resarm_drake.planning.seeds import REFINE_KNOTS, SeedJobs
    obstacles, route = _channel_route(arm)
    runner = SeedJobs(Scene(arm, arm.default_start, arm.default_goal, obstacles))
    fine = runner.run({"route": route, "knots": 41, "refine": True, "label": "refined"})
    first = runner.run({"route": route, "knots": 41, "label": "first"})
    assert fine["success"] and fine["knots"] == REFINE_KNOTS and fine["init"] == "refined route"
    assert 0 < fine["snapped_segments"] <= MAX_SNAPPED_SEGMENTS and fine["label"] == "refined"
    assert first["success"] and first["knots"] == 41 and first["init"] == "route"
    # the first collocation was computed once, for both
    assert first["wall_s"] < fine["wall_s"]


def test_each_pass_of_the_seed_jobs_comes_as_it_is_then_refined():
    from resarm_drake.planning.seeds import LINEAR_LABEL, ROUTE_KNOTS, seed_jobs

    class Route:
        q, sides = np.zeros((2, 2)), ("above",)

    jobs = seed_jobs([Route(), Route()])
    assert [(j.get("knots"), bool(j.get("refine"))) for j in jobs[:4]] == [
        (ROUTE_KNOTS[0], False), (ROUTE_KNOTS[0], False), (ROUTE_KNOTS[0], True),
        (ROUTE_KNOTS[0], True)]
    assert len(jobs) == 4 * len(ROUTE_KNOTS) + 2 and jobs[-2] == {"label": LINEAR_LABEL}
    assert jobs[-1]["refine"]


def test_a_refine_job_without_a_usable_first_collocation_gives_the_first(arm, monkeypatch):
    from resarm_drake.planning import seeds
    obstacles, route = _channel_route(arm)
    real = seeds.first_collocation

    def failed(*args, **kw):
        col, near = real(*args, **kw)
        return dataclasses.replace(col, success=False), near

    monkeypatch.setattr(seeds, "first_collocation", failed)
    fine = seeds.SeedJobs(Scene(arm, arm.default_start, arm.default_goal, obstacles)).run(
        {"route": route, "knots": 41, "refine": True, "label": "refined"})
    assert not fine["success"] and fine["init"] == "route" and fine["segments"] == []


@pytest.mark.slow  # 10-18 s: the default suite stays within minutes
@pytest.mark.parametrize("gap_m, where", [(0.002, 0.5), (1e-4, 0.5), (8e-4, 0.5),
                                          (0.0025, 0.55)])
def test_the_certified_clearance_bounds_the_clearance_between_samples(arm, gap_m, where):
    # a path that grazes the grown obstacle between its 1 ms samples: the certified bound
    # lies below the exact clearance of a 10x finer (0.1 ms) re-simulation of the same
    # controls, and the sampled clearance above it
    from resarm_drake.arms.simulate import resimulate
    from resarm_drake.collision import FastCollisionChecker
    from resarm_drake.steering.verify import certified_clearance
    res = rd.make_steering(arm, "bang-bang")(arm.default_start, arm.default_goal)
    sim = resimulate(arm, arm.default_start, res.segments, max_step=1e-3)
    fine = resimulate(arm, arm.default_start, res.segments, max_step=1e-4)
    ee = np.cumsum(fine.states[:, :2], axis=1)
    # an obstacle placed beside the tip at a share ``where`` of the motion, so that the
    # free optimum passes within 0.7-2.7 mm of the grown obstacle (the tip's offset gap_m
    # and the link's capsule radius)
    tip = np.column_stack([0.4 * np.cos(ee[:, 0]) + 0.4 * np.cos(ee[:, 1]),
                           0.4 * np.sin(ee[:, 0]) + 0.4 * np.sin(ee[:, 1])])
    k = int(where * len(tip))
    normal = np.array([tip[k, 0], tip[k, 1]]) / np.linalg.norm(tip[k])
    obstacle = Obstacle(*(tip[k] + normal * (0.05 + 0.05 + 0.001 + gap_m)), 0.05)
    truth = float(FastCollisionChecker(arm, [obstacle]).clearance(fine.states).min())
    sampled, certified = certified_clearance(arm, sim, res.segments, [obstacle])
    assert 0.0 < truth < 3e-3  # a close pass, clear
    assert certified <= truth + 1e-9 <= sampled + 1e-9
    # and it is not vacuous: within the refinement's slack (REFINE_SLACK) of the truth
    assert certified > truth - 2.5e-4 - 1e-9


def test_drake_can_only_lower_the_clearance(arm):
    """The reported clearance is the smaller of the closed form and Drake's, state by state:
    never above the exact one."""
    from resarm_drake.arms.simulate import resimulate
    from resarm_drake.collision import FastCollisionChecker
    from resarm_drake.steering.verify import certified_clearance
    res = rd.make_steering(arm, "bang-bang")(arm.default_start, arm.default_goal)
    sim = resimulate(arm, arm.default_start, res.segments, max_step=1e-2)
    obstacle = Obstacle(0.9, 0.0, 0.2)
    exact = float(FastCollisionChecker(arm, [obstacle]).clearance(sim.states).min())
    drake = min(DrakeCollisionChecker(arm, [obstacle]).distance(x[:2]) for x in sim.states)
    sampled, certified = certified_clearance(arm, sim, res.segments, [obstacle])
    assert sampled == min(exact, drake) and certified <= sampled


def test_a_separated_scene_is_certified_before_any_steering_kernel_loads(tmp_path):
    """Issue 49 item 9: the map and its certificate need no compiled steering (a fresh
    install compiles it for a minute or more): ``resarm plan`` on a separated scene imports
    neither the steering nor the two-dof integrator."""
    probe = (
        "import sys\n"
        "from resarm_drake.cli import main\n"
        f"code = main(['plan', '--arm', 'ra2', '--out', {str(tmp_path / 'run')!r}, '--json'"
        + "".join(f", '--obstacle', '{o[0]}', '{o[1]}', '{o[2]}'" for o in WALL) + "])\n"
        "loaded = [m for m in ('resarm_drake.steering', 'resarm_drake.arms.fast.two_dof',"
        " 'resarm_drake.polish') if m in sys.modules]\n"
        "print('LOADED', code, loaded)\n")
    import subprocess
    import sys
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         timeout=300).stdout
    line = [ln for ln in out.splitlines() if ln.startswith("LOADED")][-1]
    assert line == "LOADED 1 []", line
    answer = json.loads((tmp_path / "run" / "result.json").read_text())
    assert answer["status"] == "infeasible" and answer["certificate"]["drake_check"]["agrees"]
