"""The closed-form collision check agrees with Drake's SceneGraph queries."""

import numpy as np
import pytest

from resarm_drake.collision import DrakeCollisionChecker, FastCollisionChecker, Obstacle
from resarm_drake.errors import ParameterError

#: Drake's capsule-cylinder signed distance (FCL's GJK; not one of SceneGraph's
#: exact closed-form pairs) lands above the exact distance by up to 7.0 mm when
#: the shapes are apart (measured on these 10 000 configurations: 7.0 mm within
#: 1 cm of contact, 1.8 mm beyond 5 cm); penetration depths agree to 1e-6, and
#: it never lands below the exact distance, so the closed form is conservative.
SEPARATED_TOL = 1e-2
PENETRATION_TOL = 1e-5


def test_fast_check_agrees_with_drake_on_10000_configurations(arms):
    arm = arms["ra2"]
    rng = np.random.default_rng(7)
    n_total, n_collide = 0, 0
    for _ in range(20):  # 20 obstacle sets x 500 configurations
        obstacles = [Obstacle(*rng.uniform([-0.2, -0.9], [0.9, 0.9]), rng.uniform(0.0, 0.3))
                     for _ in range(rng.integers(1, 4))]
        drake = DrakeCollisionChecker(arm, obstacles)
        fast = FastCollisionChecker(arm, obstacles)
        Q = rng.uniform(arm.joint_lower, arm.joint_upper, (500, 2))
        d_fast = fast.clearance(Q)
        d_drake = np.array([drake.distance(q) for q in Q])
        assert np.all(d_drake >= d_fast - 1e-9)  # the fast check never calls a colliding state free
        apart = d_drake > 0
        assert np.all(np.abs(d_drake - d_fast)[apart] <= SEPARATED_TOL)
        assert np.all(np.abs(d_drake - d_fast)[~apart] <= PENETRATION_TOL)
        clear = np.abs(d_fast) > PENETRATION_TOL
        assert np.array_equal((d_drake < 0)[clear], (d_fast < 0)[clear])
        n_total += len(Q)
        n_collide += int((d_drake < 0).sum())
    assert n_total == 10_000 and 500 < n_collide < 9500  # both outcomes well represented


def test_margin_and_known_configurations(arms):
    arm = arms["ra2"]
    fast = FastCollisionChecker(arm, [(0.8, 0.0, 0.2)])
    # stretched straight ahead: the tip at (0.8, 0) is inside the obstacle
    assert fast.in_collision([0.0, 0.0])
    # at the default start the arm points away (theta1 = -0.88): clear by far
    assert not fast.in_collision([-0.88, 0.0])
    # the 0.05 m margin: a tip 0.22 m from the centre is free without it, not with it
    q = [0.0, 0.0]
    f0 = FastCollisionChecker(arm, [(0.8 + 0.22, 0.0, 0.2)], margin=0.0)
    f5 = FastCollisionChecker(arm, [(0.8 + 0.22, 0.0, 0.2)])
    assert not f0.in_collision(q) and f5.in_collision(q)


def test_bad_obstacles_raise():
    with pytest.raises(ParameterError):
        Obstacle(0.8, 0.0, -0.1)
    with pytest.raises(ParameterError):
        Obstacle(float("nan"), 0.0, 0.1)


def test_collocation_obstacle_constraints_are_conservative(arms):
    """The knot constraints of the collocation hold exactly where the closed form finds the arm
    clear (the capsules' axes against the grown obstacles); exact gradient."""
    from resarm_drake.collocation import obstacle_clearance

    arm = arms["ra2"]
    rng = np.random.default_rng(4)
    obstacles = [Obstacle(0.8, 0.0, 0.2), Obstacle(0.3, -0.5, 0.1)]
    fast = FastCollisionChecker(arm, obstacles)
    Q = rng.uniform(arm.joint_lower, arm.joint_upper, size=(3000, 2))
    clear = fast.clearance(Q)
    held = np.array([np.all(obstacle_clearance(arm, q, obstacles)[0] >= 0.0) for q in Q])
    assert np.all(clear[held] >= 0.0)  # constraints hold -> no collision
    np.testing.assert_array_equal(held, clear >= 0.0)  # and they give up nothing
    assert held.any() and (~held).any()
    for q in Q[:20]:  # the Jacobian against central differences (step 1e-6: error ~1e-9)
        _g, J = obstacle_clearance(arm, q, obstacles)
        fd = np.column_stack([(obstacle_clearance(arm, q + e, obstacles)[0]
                               - obstacle_clearance(arm, q - e, obstacles)[0]) / 2e-6
                              for e in np.eye(2) * 1e-6])
        np.testing.assert_allclose(J, fd, atol=1e-7)


def test_collocation_around_an_obstacle(arms):
    """Minimum-time collocation keeps the obstacle clear and is slower than without it."""
    import resarm_drake as rd
    from resarm_drake.collocation import collocate

    arm = arms["ra2"]
    obstacle = Obstacle(0.9, 0.0, 0.23)  # the unobstructed optimum cuts ~6 mm into its margin
    free = rd.make_steering(arm, "bang-bang")(arm.default_start, arm.default_goal)
    fast = FastCollisionChecker(arm, [obstacle])
    assert not fast.states_free(free.states)
    res = collocate(arm, arm.default_start, arm.default_goal, initial=free, knots=41,
                    obstacles=[obstacle])
    assert res.success, res.solver_status
    assert res.duration > free.duration
    assert np.all(fast.clearance(res.states) >= 0.0)  # at the knots, exactly
    # between knots the trajectory is not constrained: a straight chord of the largest point
    # travel l between knots would dip at most l^2 / (8 rho) into the grown obstacle
    pts = np.array([arm.link_points(x[:2]) for x in res.states])
    travel = np.max(np.linalg.norm(np.diff(pts, axis=0), axis=2))
    rho = obstacle.r + 0.05
    assert res.min_clearance_m >= -travel ** 2 / (8 * rho)
