"""Shared fixtures: the arm models are built once per session (building a plant takes ~0.1 s)."""

import os
import sys

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")
sys.path.insert(0, os.path.dirname(__file__))  # for tests/reference.py

import resarm_drake as rd  # noqa: E402


def pytest_xdist_auto_num_workers(config):
    """``-n auto`` (the default options): a worker per core, at most four; none when the
    slow tests are selected.  Those time their own budgets, signal subprocesses at chosen
    moments and start Dask clusters of their own, so they keep the machine to themselves
    (and most of their time is a few long fixtures that a second worker would not share)."""
    from _pytest.mark.expression import Expression
    expr = config.option.markexpr
    if expr and Expression.compile(expr).evaluate(lambda name: name == "slow"):
        return 0
    return min(4, os.cpu_count() or 1)


@pytest.fixture(scope="session")
def arms():
    return {name: rd.load_arm(name) for name in ("linear1", "ra1", "ra2")}


@pytest.fixture
def rng():
    return np.random.default_rng(20121214)


def random_states(arm, rng, n):
    """States uniform in the joint limits x velocity bounds, shape (n, 2 ndof)."""
    lo = np.r_[arm.joint_lower, arm.velocity_lower]
    hi = np.r_[arm.joint_upper, arm.velocity_upper]
    return rng.uniform(lo, hi, size=(n, lo.size))
