"""The one problem every stage takes (Scene) and the run's time (Budget)."""

import math
import time

import numpy as np
import pytest

import resarm_drake as rd
from resarm_drake.collision import FastCollisionChecker, Obstacle
from resarm_drake.errors import ParameterError
from resarm_drake.scene import Budget, Scene


@pytest.fixture(scope="module")
def ra2():
    return rd.load_arm("ra2")


def test_obstacles_take_one_shape_whatever_they_came_as(ra2):
    s, g = ra2.default_start, ra2.default_goal
    shapes = [[(0.8, 0.0, 0.2)], [[0.8, 0.0, 0.2]], np.array([[0.8, 0.0, 0.2]]),
              [Obstacle(0.8, 0.0, 0.2)], Obstacle(0.8, 0.0, 0.2)]
    for given in shapes:
        scene = Scene(ra2, s, g, given)
        assert scene.obstacles == (Obstacle(0.8, 0.0, 0.2),), given
    with pytest.raises(ParameterError):
        Scene(ra2, s, g, [(0.8, 0.0)])


def test_the_scene_copies_its_states(ra2):
    start = np.array(ra2.default_start, dtype=float)
    scene = Scene(ra2, start, ra2.default_goal)
    start[0] = 0.0
    assert scene.start[0] == ra2.default_start[0]


def test_the_collision_checkers_are_built_once_and_agree_with_a_fresh_one(ra2):
    obstacles = [(0.8, 0.0, 0.2), (0.3, 0.5, 0.05)]
    scene = Scene(ra2, ra2.default_start, ra2.default_goal, obstacles)
    assert scene.checker is scene.checker
    rng = np.random.default_rng(0)
    Q = rng.uniform(ra2.joint_lower, ra2.joint_upper, (200, 2))
    fresh = FastCollisionChecker(ra2, obstacles, scene.margin).clearance(Q)
    assert np.array_equal(scene.checker.clearance(Q), fresh)


def test_the_scene_verifies_the_steering_answer_on_the_plant(ra2):
    scene = Scene(ra2, ra2.default_start, ra2.default_goal, [(0.2, 0.8, 0.1)])
    res = rd.make_steering(ra2)(scene.start, scene.goal)
    check = scene.check(res.segments, 1e-5)
    assert check.verified and check.collision_free and check.min_clearance_m > 0.0
    # the same motion through an obstacle in its way is refused
    blocked = Scene(ra2, scene.start, scene.goal, [(0.8, 0.0, 0.2)]).check(res.segments, 1e-5)
    assert not blocked.verified and not blocked.collision_free


def test_a_budget_without_seconds_never_passes():
    b = Budget()
    assert b.left() == math.inf and not b.passed() and not b.cut and b.end is None


def test_a_budget_counts_from_its_start_and_records_the_cut():
    t0 = time.perf_counter() - 2.0  # started counting two seconds ago
    b = Budget(1.5, t0)
    assert b.elapsed() >= 2.0 and b.left() <= -0.5
    assert b.passed() and b.cut
    later = Budget(60.0)
    assert 59.0 < later.left() <= 60.0 and not later.passed() and not later.cut


def test_a_scenario_s_scene_takes_the_arm_s_default_states_it_leaves_open(ra2):
    sc = rd.Scenario("ra2", obstacles=[(0.8, 0.0, 0.2)])
    scene = sc.scene(ra2)
    assert np.array_equal(scene.start, ra2.default_start)
    assert np.array_equal(scene.goal, ra2.default_goal)
    assert scene.obstacles == (Obstacle(0.8, 0.0, 0.2),)
