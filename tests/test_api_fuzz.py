"""Every bad argument of the public API raises a ResarmError subclass (never a bare
ValueError, TypeError or RuntimeError, never a silent acceptance): states of the wrong
shape, dtype (complex, boolean, strings), not finite, or out of range; bad obstacles,
segments and settings."""

from __future__ import annotations

import numpy as np
import pytest

import resarm_drake as rd
from resarm_drake.errors import ResarmError

BAD_STATES = {
    "short": [0.1, 0.2],
    "long": [0.1, 0.2, 0.0, 0.0, 0.0],
    "nan": [float("nan"), 0.0, 0.0, 0.0],
    "inf": [0.0, float("inf"), 0.0, 0.0],
    "complex": np.array([0.1 + 1j, 0.0, 0.0, 0.0]),
    "boolean": np.array([True, False, False, False]),
    "strings": ["a", "b", "c", "d"],
    "nested": [[0.1, 0.2], [0.0, 0.0]],
    "beyond the joint limits": [3.0, 0.0, 0.0, 0.0],
    "beyond the speed bounds": [0.0, 0.0, 1e6, 0.0],
    "none inside": [None, 0.0, 0.0, 0.0],
    "a dict": {"q1": 0.1},
}


@pytest.fixture(scope="module")
def arm2():
    return rd.load_arm("ra2")


@pytest.fixture(scope="module")
def steer2(arm2):
    return rd.make_steering(arm2, "bang-bang")


@pytest.mark.parametrize("name", sorted(BAD_STATES))
def test_steering_rejects_a_bad_state(steer2, arm2, name):
    with pytest.raises(ResarmError):
        steer2(BAD_STATES[name], arm2.default_goal)
    with pytest.raises(ResarmError):
        steer2(arm2.default_start, BAD_STATES[name])


@pytest.mark.parametrize("name", sorted(BAD_STATES))
def test_plan_rejects_a_bad_state(name):
    with pytest.raises(ResarmError):
        rd.plan("ra2", start=BAD_STATES[name], iterations=1)


@pytest.mark.parametrize("name", sorted(BAD_STATES))
def test_collocate_rejects_a_bad_state(arm2, name):
    with pytest.raises(ResarmError):
        rd.collocate(arm2, BAD_STATES[name], arm2.default_goal, max_iterations=1)


@pytest.mark.parametrize("name", sorted(BAD_STATES))
def test_polish_rejects_a_bad_state(arm2, steer2, name):
    segs = steer2(arm2.default_start, arm2.default_goal).segments
    with pytest.raises(ResarmError):
        rd.polish(arm2, BAD_STATES[name], arm2.default_goal, segs)


BAD_OBSTACLES = {"two numbers": [(0.8, 0.0)], "nan": [(0.8, float("nan"), 0.1)],
                 "negative radius": [(0.8, 0.0, -0.1)], "strings": [("a", "b", "c")],
                 "complex": [(0.8 + 1j, 0.0, 0.1)], "boolean": [(True, 0.0, 0.1)],
                 "not a list": 5, "covers the start": [(0.5, -0.5, 0.3)]}


@pytest.mark.parametrize("name", sorted(BAD_OBSTACLES))
def test_plan_rejects_bad_obstacles(name):
    with pytest.raises(ResarmError):
        rd.plan("ra2", obstacles=BAD_OBSTACLES[name], iterations=1)


BAD_SEGMENTS = {"empty": [], "negative duration": [(np.array([1.0, 1.0]), -0.1)],
                "nan duration": [(np.array([1.0, 1.0]), float("nan"))],
                "one torque": [(np.array([1.0]), 0.1)],
                "nan torque": [(np.array([float("nan"), 1.0]), 0.1)],
                "complex torque": [(np.array([1.0 + 1j, 1.0]), 0.1)],
                "a string": "segments"}


@pytest.mark.parametrize("name", sorted(BAD_SEGMENTS))
def test_polish_rejects_bad_segments(arm2, name):
    with pytest.raises(ResarmError):
        rd.polish(arm2, arm2.default_start, arm2.default_goal, BAD_SEGMENTS[name])


BAD_SETTINGS = {"iterations": [-1, 2.5, "ten", float("nan"), True],
                "time_budget": [-1.0, float("inf"), "soon", 0.0],
                "neighbors": [0, -3, 1.5], "goal_bias": [1.5, -0.1, float("nan")],
                "seed": [-1, 0.5, "x"], "propagate": [2.0, -1.0, float("nan")],
                "metric": ["manhattan", 3], "variant": ["fast"], "unknown_setting": [1]}


@pytest.mark.parametrize("key,value", [(k, v) for k, vs in BAD_SETTINGS.items() for v in vs],
                         ids=lambda x: repr(x))
def test_plan_rejects_a_bad_setting(key, value):
    with pytest.raises(ResarmError):
        rd.plan("ra2", **{key: value})


@pytest.mark.parametrize("name", [None, 3, "ra3", ""])
def test_load_arm_rejects_a_bad_name(name):
    with pytest.raises(ResarmError):
        rd.load_arm(name)


@pytest.mark.parametrize("name", [3, "nope", ""])
def test_make_steering_rejects_a_bad_name(arm2, name):
    with pytest.raises(ResarmError):
        rd.make_steering(arm2, name)
