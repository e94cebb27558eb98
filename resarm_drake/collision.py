"""Collision checking against round obstacles (thesis 6.4), through Drake's geometry.

An obstacle is a vertical cylinder of radius r centred at (x, y) in the base
frame (x to the front, y to the right), grown by the safety margin of thesis
6.4.4 (0.05 m): a configuration collides when any link's collision geometry
from the URDF comes closer than ``r + margin`` to the centre.  Self-collision
is the joint limits.

* ``DrakeCollisionChecker`` is the reference: the MultibodyPlant and
  SceneGraph of the URDF (the links' capsules) plus one anchored cylinder per
  obstacle, queried with ``QueryObject.ComputeSignedDistancePairClosestPoints``
  for every (link, obstacle) pair.
* ``FastCollisionChecker`` is the hot-loop version: the same capsules in
  closed form (segment-to-point distance, thesis Fig. 6.8), compiled with
  numba, vectorized over many states.  ``tests/test_collision.py`` checks
  that both agree on 10 000 random configurations and obstacles.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from .errors import ParameterError

#: Safety margin around every obstacle [m] (thesis 6.4.4).
SAFETY_MARGIN = 0.05
#: Height of the obstacle cylinders in the Drake model [m] (the arm moves in z = 0).
CYLINDER_LENGTH = 1.0
#: Largest |x|, |y| and r of an obstacle [m]: the arm reaches about 0.6 m; beyond this the
#: geometry is meaningless and the compiled distance's squares overflow.
MAX_OBSTACLE_EXTENT = 100.0


@dataclass(frozen=True)
class Obstacle:
    """A round obstacle: centre (x, y) [m] in the base frame and radius r [m]."""

    x: float
    y: float
    r: float

    def __post_init__(self):
        for name in ("x", "y", "r"):
            v = getattr(self, name)
            if isinstance(v, bool):
                raise ParameterError(f"obstacle {name} must be a number, got {v!r}")
            try:
                object.__setattr__(self, name, float(v))
            except (TypeError, ValueError):
                raise ParameterError(f"obstacle {name} must be a number, got {v!r}") from None
        if not (math.isfinite(self.x) and math.isfinite(self.y) and math.isfinite(self.r)):
            raise ParameterError(f"obstacle values must be finite, got {self}")
        if self.r < 0:
            raise ParameterError(f"obstacle radius must be >= 0, got {self.r}")
        if max(abs(self.x), abs(self.y), self.r) > MAX_OBSTACLE_EXTENT:
            raise ParameterError(f"obstacle {self.x:g} {self.y:g} {self.r:g}: centre and radius "
                                 f"must lie within {MAX_OBSTACLE_EXTENT:g} m (the arm reaches "
                                 "less than 1 m)")


def capsules(params):
    """Per link: (capsule radius, start and end of its axis along the link's x) [m]
    (``link_capsules``)."""
    from .arms.params import link_capsules
    return link_capsules(params)


def as_obstacles(obstacles) -> list:
    """Obstacles in their one shape, a list of ``Obstacle``, from None, Obstacles,
    (x, y, r) triples or an (m, 3) array; a ParameterError for anything else."""
    if obstacles is None:
        return []
    if isinstance(obstacles, Obstacle):
        return [obstacles]
    if isinstance(obstacles, np.ndarray):
        if obstacles.size == 0:
            return []
        if obstacles.ndim != 2 or obstacles.shape[1] != 3:
            raise ParameterError(f"obstacles: an (m, 3) array of x, y, r [m], got shape "
                                 f"{obstacles.shape}")
        obstacles = obstacles.tolist()
    if isinstance(obstacles, (str, bytes, dict)):
        raise ParameterError(f"obstacles: a list of (x, y, r) [m], got {obstacles!r}")
    try:
        items = list(obstacles)
    except TypeError:
        raise ParameterError(f"obstacles: a list of (x, y, r) [m], got {obstacles!r}") from None
    out = []
    for o in items:
        if isinstance(o, Obstacle):
            out.append(o)
            continue
        if isinstance(o, np.ndarray):
            o = o.tolist()
        if not isinstance(o, (list, tuple)) or len(o) != 3:
            raise ParameterError(f"obstacles: a list of (x, y, r) [m], got {obstacles!r}")
        out.append(Obstacle(*o))
    return out


def endpoint_conflict(arm, obstacles, start, goal):
    """A message if the start or goal configuration collides with an obstacle, else None."""
    fc = FastCollisionChecker(arm, obstacles)
    for what, x in (("start", start), ("goal", goal)):
        if fc.in_collision(np.asarray(x, dtype=float)[:arm.ndof]):
            return (f"the {what} state collides with an obstacle (radius + {fc.margin} m "
                    "safety margin)")
    return None


class DrakeCollisionChecker:
    """Signed distances between the URDF's link geometry and the obstacles, by SceneGraph."""

    def __init__(self, arm, obstacles, margin: float = SAFETY_MARGIN):
        from pydrake.geometry import (Cylinder, GeometryInstance, MakePhongIllustrationProperties,
                                      ProximityProperties)
        from pydrake.math import RigidTransform
        from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
        from pydrake.systems.framework import DiagramBuilder

        from .arms.model import add_arm_to_plant

        self.arm = arm
        self.obstacles = [o if isinstance(o, Obstacle) else Obstacle(*o) for o in obstacles]
        self.margin = float(margin)
        builder = DiagramBuilder()
        plant, sg = AddMultibodyPlantSceneGraph(builder, 0.0)
        add_arm_to_plant(plant, arm.params)
        self.obstacle_ids = []
        for i, o in enumerate(self.obstacles):
            inst = GeometryInstance(RigidTransform([o.x, o.y, 0.0]),
                                    Cylinder(o.r + self.margin, CYLINDER_LENGTH), f"obstacle{i}")
            inst.set_proximity_properties(ProximityProperties())
            inst.set_illustration_properties(MakePhongIllustrationProperties([0.8, 0.2, 0.2, 1.0]))
            self.obstacle_ids.append(sg.RegisterAnchoredGeometry(plant.get_source_id(), inst))
        self.link_ids = []
        for k in range(arm.ndof):
            body = plant.GetBodyByName(f"link{k + 1}")
            self.link_ids.extend(plant.GetCollisionGeometriesForBody(body))
        self._link_set, self._obstacle_set = set(self.link_ids), set(self.obstacle_ids)
        self.diagram = builder.Build()
        self.plant, self.scene_graph = plant, sg
        self._ctx = self.diagram.CreateDefaultContext()
        self._pctx = plant.GetMyMutableContextFromRoot(self._ctx)
        self._sgctx = sg.GetMyContextFromRoot(self._ctx)

    def distance(self, q, max_distance: float = math.inf) -> float:
        """Smallest signed distance [m] between a link and a grown obstacle (inf if none).

        With a finite ``max_distance`` only pairs nearer than it count (inf when none is):
        Drake's broad phase then skips the far obstacles, which a scene of hundreds needs."""
        self.plant.SetPositions(self._pctx, np.asarray(q, dtype=float))
        query = self.scene_graph.get_query_output_port().Eval(self._sgctx)
        best = math.inf
        if math.isfinite(max_distance):
            links, obstacles = self._link_set, self._obstacle_set
            for pair in query.ComputeSignedDistancePairwiseClosestPoints(max(0.0, max_distance)):
                a, b = pair.id_A, pair.id_B
                if (a in links and b in obstacles) or (b in links and a in obstacles):
                    best = min(best, pair.distance)
            return best
        for a in self.link_ids:
            for b in self.obstacle_ids:
                best = min(best, query.ComputeSignedDistancePairClosestPoints(a, b).distance)
        return best

    def in_collision(self, q) -> bool:
        return self.distance(q) < 0.0

    def obstacle_distance(self, q, j: int) -> float:
        """Smallest signed distance [m] between a link and grown obstacle ``j`` alone."""
        self.plant.SetPositions(self._pctx, np.asarray(q, dtype=float))
        query = self.scene_graph.get_query_output_port().Eval(self._sgctx)
        b = self.obstacle_ids[j]
        return min(query.ComputeSignedDistancePairClosestPoints(a, b).distance
                   for a in self.link_ids)


@njit(cache=True)
def _min_clearance(Q, link_len, cap_r, obs, out):
    """Clearance [m] of each configuration (rows of Q) to the grown obstacles (rows x, y, R,
    lb), exact.  Obstacles come sorted by ``lb``, a lower bound on their clearance from any
    configuration (``FastCollisionChecker.__init__``): once it reaches the smallest
    clearance found, no obstacle left can be nearer, and the loop ends (a broad phase that
    keeps a scene of many obstacles, most out of reach, fast)."""
    n = Q.shape[0]
    nl = link_len.shape[0]
    ax_ = np.empty(nl)
    ay_ = np.empty(nl)
    dx = np.empty(nl)
    dy = np.empty(nl)
    for i in range(n):
        bx, by, ang = 0.0, 0.0, 0.0
        for k in range(nl):
            ang += Q[i, k]
            c, s = math.cos(ang), math.sin(ang)
            ax_[k], ay_[k] = bx + cap_r[k] * c, by + cap_r[k] * s  # capsule axis start
            ex, ey = bx + (link_len[k] - cap_r[k]) * c, by + (link_len[k] - cap_r[k]) * s
            dx[k], dy[k] = ex - ax_[k], ey - ay_[k]
            bx, by = bx + link_len[k] * c, by + link_len[k] * s
        best = 1e300
        for j in range(obs.shape[0]):
            if obs[j, 3] >= best:
                break
            for k in range(nl):
                dd = dx[k] * dx[k] + dy[k] * dy[k]
                px, py = obs[j, 0] - ax_[k], obs[j, 1] - ay_[k]
                t = (px * dx[k] + py * dy[k]) / dd if dd > 0 else 0.0  # eq. 6.16
                t = min(1.0, max(0.0, t))
                qx, qy = px - t * dx[k], py - t * dy[k]
                d = math.sqrt(qx * qx + qy * qy) - obs[j, 2] - cap_r[k]
                if d < best:
                    best = d
        out[i] = best
    return out


class FastCollisionChecker:
    """Closed-form clearance of the link capsules to the grown obstacles (numba, vectorized)."""

    def __init__(self, arm, obstacles, margin: float = SAFETY_MARGIN):
        self.arm = arm
        self.obstacles = [o if isinstance(o, Obstacle) else Obstacle(*o) for o in obstacles]
        self.margin = float(margin)
        caps = capsules(arm.params)
        self._len = np.array([link.length for link in arm.params.links])
        self._cap = np.array([c[0] for c in caps])
        # each obstacle's lower bound on its clearance from any configuration: every point of
        # the capsules' axes lies within the arm's reach of the base
        reach = float(np.sum(self._len))
        rows = [[o.x, o.y, o.r + self.margin,
                 math.hypot(o.x, o.y) - (o.r + self.margin) - reach - float(np.max(self._cap))]
                for o in self.obstacles]
        self._obs = np.array(sorted(rows, key=lambda r: r[3])).reshape(-1, 4)

    def clearance(self, Q) -> np.ndarray:
        """Signed clearance [m] of each configuration (rows of Q, shape (m, ndof))."""
        Q = np.ascontiguousarray(np.atleast_2d(np.asarray(Q, dtype=float))[:, :self.arm.ndof])
        out = np.empty(Q.shape[0])
        if not self.obstacles:
            out[:] = np.inf
            return out
        return _min_clearance(Q, self._len, self._cap, self._obs, out)

    def distance(self, q) -> float:
        return float(self.clearance(np.asarray(q, dtype=float)[None, :])[0])

    def in_collision(self, q) -> bool:
        return self.distance(q) < 0.0

    def states_free(self, states) -> bool:
        """True when no state (rows [q, v]) is in collision."""
        return bool(len(states) == 0 or np.all(self.clearance(states) >= 0.0))


#: Up to this many obstacles a program (a seed's collocation, a polish) keeps all clear; of
#: more, the near ones (``near_obstacles``).
MAX_PROGRAM_OBSTACLES = 8
#: An obstacle is near a path when its clearance along it is below this [m].
NEAR_M = 0.15


def near_obstacles(arm, obstacles, states, within: float = NEAR_M,
                   keep_all: int = MAX_PROGRAM_OBSTACLES) -> list:
    """The obstacles an optimization along ``states`` (rows [q, ...]) keeps clear: all of
    ``keep_all`` or fewer, and of more those within ``within`` [m] of the arm somewhere
    along it.  A far obstacle cannot bind a local program (each costs a constraint per
    link, point and knot or segment); the verification that follows sees every one."""
    obstacles = list(obstacles)
    if len(obstacles) <= keep_all:
        return obstacles
    q = np.asarray(states)[:, :arm.ndof]
    return [o for o in obstacles
            if FastCollisionChecker(arm, [o]).clearance(q).min() < within]
