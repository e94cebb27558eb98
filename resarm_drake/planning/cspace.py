"""The configuration-space map of a two-dof scene: free, blocked and boundary cells, their
connected components, a certificate that no motion exists, and the distinct routes.

The joint-limit rectangle of (q1, q2) is cut into a grid of cells.  At each
cell's centre the closed-form capsule clearance of
``FastCollisionChecker`` is evaluated.  The
clearance is Lipschitz in q: when joint k turns by dq_k, no point of the arm
moves farther than ``sum_k R_k |dq_k|`` with ``R_k`` the summed lengths of the
links beyond joint k (chords are shorter than arcs), and a distance to a fixed
set changes at most by the distance the moving set travels.  So every
configuration of a cell with half-widths ``h`` has a clearance within
``B = sum_k R_k h_k`` of its centre's:

* ``FREE``:     centre clearance > B   (every configuration of the cell is free),
* ``BLOCKED``:  centre clearance < -B  (every configuration collides),
* ``BOUNDARY``: otherwise.

A continuous motion passes from cell to cell through shared edges or corners,
and never through a blocked cell: when the start and the goal lie in
different 8-connected components of the cells that are not blocked, no motion
at all (whatever its speeds or torques) connects them.  That is the
certificate of ``CSpaceMap.certificate``; the grid is refined until it is
given, the two are joined by free cells (certainly connected), or the finest
grid is reached.  The blocked cells bordering the start's component (the wall)
are re-checked with Drake's geometry (``DrakeCollisionChecker``).

Routes (``CSpaceMap.routes``): the distinct ways around the C-space
obstacles (the connected regions of cells whose centre collides).  For an
island that touches neither the lower nor the upper q2 border, a route passes
it above or below; blocking the grid column below it (to pass above) or above
it (to pass below) and running Dijkstra's shortest path for each choice gives
one route per combination, deduplicated by which side of each island it passed.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np

from ..collision import SAFETY_MARGIN, FastCollisionChecker, Obstacle
from ..errors import ParameterError

FREE, BOUNDARY, BLOCKED = 1, 0, -1
#: Cells per joint of the first grid, and of the finest one the certificate refines to.
RESOLUTION = 256
MAX_RESOLUTION = 1024
#: At most this many islands (the largest) are told apart by routes: 3**k copies of the grid.
MAX_ISLANDS = 4
#: At most this many routes are returned (the shortest).
MAX_ROUTES = 6
#: Largest search graph of the routes (cells x 3**islands); a finer map is coarsened to fit.
ROUTE_NODES = 1_500_000
#: Routes keep this clearance [m] as a soft margin: each step costs (1 + CLEARANCE_WEIGHT /
#: clearance) times its length, so a route runs down the middle of a passage.
CLEARANCE_WEIGHT = 0.01

_EIGHT = np.ones((3, 3), dtype=bool)


def lipschitz_radii(arm) -> np.ndarray:
    """Per joint k: the largest distance of a point of the arm from joint k [m] (the summed
    lengths of the links from k on), the clearance's Lipschitz constant in q_k."""
    lengths = np.array([link.length for link in arm.params.links], dtype=float)
    return np.cumsum(lengths[::-1])[::-1]


@dataclass
class Route:
    """One way from start to goal through the map: configurations, length and sides."""

    q: np.ndarray  # (m, 2) cell centres from the start to the goal configuration
    length: float  # [rad] along q
    cost: float  # Dijkstra's cost (length weighted by clearance)
    sides: tuple  # per island: "above" / "below" / "-" (not passed)
    min_clearance_m: float  # smallest centre clearance along the route

    def to_json(self, decimate: int = 8) -> dict:
        q = self.q[::max(1, decimate)]
        if len(q) == 0 or not np.array_equal(q[-1], self.q[-1]):
            q = np.vstack([q, self.q[-1:]])
        return {"length_rad": self.length, "sides": list(self.sides),
                "min_clearance_m": self.min_clearance_m, "q": np.round(q, 6).tolist()}


@dataclass
class CSpaceMap:
    """Cells of the joint-limit rectangle, classified against the obstacles (module docstring)."""

    lower: np.ndarray  # (2,) joint lower limits [rad]
    upper: np.ndarray
    clearance: np.ndarray  # (n1, n2) capsule clearance at the cell centres [m]
    bound: float  # B [m]: the clearance anywhere in a cell is within B of its centre's
    obstacles: list = field(default_factory=list)
    margin: float = SAFETY_MARGIN
    arm: object = field(default=None, repr=False)
    _labels: np.ndarray | None = field(default=None, repr=False)

    @property
    def shape(self) -> tuple:
        return self.clearance.shape

    @property
    def cell(self) -> np.ndarray:
        return (self.upper - self.lower) / np.array(self.shape)

    @property
    def classes(self) -> np.ndarray:
        c = np.full(self.shape, BOUNDARY, dtype=np.int8)
        c[self.clearance > self.bound] = FREE
        c[self.clearance < -self.bound] = BLOCKED
        return c

    def centres(self, axis: int) -> np.ndarray:
        n = self.shape[axis]
        return self.lower[axis] + (np.arange(n) + 0.5) * self.cell[axis]

    def cell_of(self, q) -> tuple:
        """The (i, j) index of the cell holding configuration q (clipped to the grid)."""
        q = np.asarray(q, dtype=float)[:2]
        idx = np.floor((q - self.lower) / self.cell).astype(int)
        return tuple(int(v) for v in np.clip(idx, 0, np.array(self.shape) - 1))

    def may_be_free(self, Q) -> np.ndarray:
        """For each configuration (rows of Q): False where its cell is surely blocked."""
        Q = np.atleast_2d(np.asarray(Q, dtype=float))[:, :2]
        idx = np.floor((Q - self.lower) / self.cell).astype(int)
        inside = np.all((idx >= 0) & (idx < np.array(self.shape)), axis=1)
        idx = np.clip(idx, 0, np.array(self.shape) - 1)
        return inside & (self.clearance[idx[:, 0], idx[:, 1]] >= -self.bound)

    @property
    def labels(self) -> np.ndarray:
        """8-connected components of the cells that are not blocked (0: blocked)."""
        if self._labels is None:
            from scipy.ndimage import label
            self._labels, _n = label(self.classes != BLOCKED, structure=_EIGHT)
        return self._labels

    def free_connected(self, start, goal) -> bool:
        """True when free cells alone join the start's cell to the goal's (a motion exists
        in configuration space)."""
        from scipy.ndimage import label
        free = self.classes == FREE
        a, b = self.cell_of(start), self.cell_of(goal)
        free[a] = free[b] = True  # the start and goal configurations are free themselves
        lab, _n = label(free, structure=_EIGHT)
        return bool(lab[a] != 0 and lab[a] == lab[b])

    # ------------------------------------------------------------ certificate
    def certificate(self, start, goal, arm=None) -> dict | None:
        """The proof that no motion joins start and goal, or None where it cannot be given.

        With ``arm``, every wall cell (a blocked cell bordering the start's component) is
        re-checked with Drake's geometry: its centre's signed distance must lie below -B too.
        """
        lab = self.labels
        a, b = self.cell_of(start), self.cell_of(goal)
        la, lb = int(lab[a]), int(lab[b])
        if la == lb or la == 0 or lb == 0:
            return None
        from scipy.ndimage import binary_dilation
        wall = binary_dilation(lab == la, structure=_EIGHT) & (lab == 0)
        cert = {
            "reason": "start and goal lie in different connected components of the "
                      "configurations that are not surely in collision",
            "grid": list(self.shape), "lower": self.lower.tolist(), "upper": self.upper.tolist(),
            "cell_rad": self.cell.tolist(), "bound_m": self.bound,
            "lipschitz_m_per_rad": None if arm is None else lipschitz_radii(arm).tolist(),
            "margin_m": self.margin,
            "start_cell": list(a), "goal_cell": list(b),
            "start_component": {"label": la, "cells": int(np.sum(lab == la))},
            "goal_component": {"label": lb, "cells": int(np.sum(lab == lb))},
            "wall_cells": int(wall.sum()),
            "wall_max_clearance_m": float(self.clearance[wall].max()) if wall.any() else None,
        }
        if arm is not None:
            cert["drake_check"] = self._drake_wall_check(arm, wall)
            if not cert["drake_check"]["agrees"]:
                return None
        return cert

    def _drake_wall_check(self, arm, wall) -> dict:
        """Drake's signed distance at every wall cell's centre, to the obstacle that the closed
        form finds nearest there (one obstacle closer than -B blocks the whole cell)."""
        from ..collision import DrakeCollisionChecker
        drake = DrakeCollisionChecker(arm, self.obstacles, self.margin)
        cells = np.argwhere(wall)
        Q = np.column_stack([self.centres(0)[cells[:, 0]], self.centres(1)[cells[:, 1]]])
        per_obstacle = np.column_stack([
            FastCollisionChecker(arm, [o], self.margin).clearance(Q) for o in self.obstacles])
        nearest = np.argmin(per_obstacle, axis=1)
        worst = -math.inf
        for q, j in zip(Q, nearest):
            worst = max(worst, drake.obstacle_distance(q, int(j)))
        agrees = bool(worst < -self.bound) if len(cells) else True
        return {"cells": int(len(cells)), "max_signed_distance_m": worst, "agrees": agrees}

    # ------------------------------------------------------------------ routes
    def routes(self, start, goal, max_islands: int = MAX_ISLANDS,
               max_routes: int = MAX_ROUTES) -> list:
        """The shortest route of each way around the C-space obstacles, shortest first.

        One Dijkstra search over (cell, h): h counts, per island, the net crossings of the
        grid line below it (its H-signature, Bhattacharya et al. 2012), each in -1..1; each h
        that reaches the goal's cell is one homotopy class of routes.
        """
        from scipy.ndimage import label
        passable = self.clearance > 0.0
        a, b = self.cell_of(start), self.cell_of(goal)
        passable[a] = passable[b] = True
        islands, n = label(~passable, structure=_EIGHT)
        n2 = self.shape[1]
        rays = []  # (size, column, top): the line left of `column`, below row `top`
        for k in range(1, n + 1):
            cells = np.argwhere(islands == k)
            if cells[:, 1].min() == 0 or cells[:, 1].max() == n2 - 1:
                continue  # touches a q2 border: one way round only
            col = _ray_column(cells, a, b)
            if col is not None:
                rays.append((len(cells), col, int(cells[cells[:, 0] == col, 1].min())))
        rays = sorted(rays, reverse=True)[:max_islands]
        if self.arm is not None and passable.size * 3 ** len(rays) > ROUTE_NODES \
                and self.shape[0] > 64:
            coarse = build_map(self.arm, self.obstacles, self.margin, self.shape[0] // 2)
            return coarse.routes(start, goal, max_islands, max_routes)
        found = _signature_search(self, passable, a, b, [(c, t) for _s, c, t in rays])
        routes = []
        for h, (cells, cost) in found.items():
            q = np.column_stack([self.centres(0)[cells[:, 0]], self.centres(1)[cells[:, 1]]])
            q[0], q[-1] = np.asarray(start)[:2], np.asarray(goal)[:2]
            length = float(np.sum(np.linalg.norm(np.diff(q, axis=0), axis=1)))
            clear = float(self.clearance[cells[1:-1, 0], cells[1:-1, 1]].min()) \
                if len(cells) > 2 else math.inf
            sides = tuple({1: "below+", -1: "below-", 0: "above"}[v] for v in h)
            routes.append(Route(q, length, cost, sides, clear))
        return _distinct(sorted(routes, key=lambda r: r.cost))[:max_routes]


#: Two routes closer than this everywhere [rad] (resampled by arc length) are one: a route
#: that touches a ray's tip can come out with two signatures.
SAME_ROUTE = 0.05


def _resampled(q, m: int = 64) -> np.ndarray:
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(q, axis=0), axis=1))]
    t = np.linspace(0.0, s[-1], m)
    return np.column_stack([np.interp(t, s, q[:, i]) for i in range(q.shape[1])])


def _distinct(routes) -> list:
    """The routes with each geometric duplicate of a shorter one dropped."""
    kept = []
    for r in routes:
        rs = _resampled(r.q)
        if all(np.max(np.linalg.norm(rs - _resampled(k.q), axis=1)) > SAME_ROUTE for k in kept):
            kept.append(r)
    return kept


def _ray_column(cells, a, b):
    """A column of an island that holds neither the start's nor the goal's cell."""
    for col in np.unique(cells[:, 0]):
        if col not in (a[0], b[0]):
            return int(col)
    return None


def _grid_edges(m, passable):
    """Directed 8-neighbour edges between passable cells: (index grid, cells, src, dst,
    weights), the step length weighted by the clearance (``CLEARANCE_WEIGHT``)."""
    n1, n2 = m.shape
    idx = -np.ones(m.shape, dtype=np.int64)
    cells = np.argwhere(passable)
    idx[passable] = np.arange(len(cells))
    w = m.cell
    weight = 1.0 + CLEARANCE_WEIGHT / np.maximum(m.clearance, 1e-3)
    src, dst, val = [], [], []
    for di, dj in ((1, 0), (0, 1), (1, 1), (1, -1)):
        i0, i1 = max(0, -di), n1 - max(0, di)
        j0, j1 = max(0, -dj), n2 - max(0, dj)
        s = idx[i0:i1, j0:j1]
        d = idx[i0 + di:i1 + di, j0 + dj:j1 + dj]
        ok = (s >= 0) & (d >= 0)
        ws = 0.5 * (weight[i0:i1, j0:j1] + weight[i0 + di:i1 + di, j0 + dj:j1 + dj])[ok]
        ws = ws * math.hypot(di * w[0], dj * w[1])
        src += [s[ok], d[ok]]
        dst += [d[ok], s[ok]]
        val += [ws, ws]
    return idx, cells, np.concatenate(src), np.concatenate(dst), np.concatenate(val)


def _signature_search(m, passable, a, b, rays) -> dict:
    """Shortest path from cell a to cell b per H-signature h: {h: (cells (m, 2), cost)}."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra
    idx, cells, src, dst, val = _grid_edges(m, passable)
    k = len(rays)
    # each directed edge's change of h: +1 crossing a ray's line rightwards, -1 leftwards
    D = np.zeros((len(src), k), dtype=np.int64)
    ci, cj = cells[src], cells[dst]
    for r, (col, top) in enumerate(rays):
        cross = ((ci[:, 0] < col) != (cj[:, 0] < col)) & (ci[:, 1] + cj[:, 1] < 2 * top)
        D[cross, r] = np.where(cj[cross, 0] >= col, 1, -1)
    combos = list(itertools.product((-1, 0, 1), repeat=k))
    H = np.array(combos, dtype=np.int64).reshape(len(combos), k)
    powers = 3 ** np.arange(k)[::-1]

    def code(h):
        return (h + 1) @ powers

    nh = len(H)
    rows, cols, vals = [], [], []
    for c in range(nh):
        h2 = H[c][None, :] + D
        ok = np.all(np.abs(h2) <= 1, axis=1)
        rows.append(src[ok] * nh + c)
        cols.append(dst[ok] * nh + code(h2[ok]))
        vals.append(val[ok])
    size = len(cells) * nh
    g = coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                   shape=(size, size)).tocsr()
    origin = idx[a] * nh + code(np.zeros(k, dtype=np.int64))
    dist, pred = dijkstra(g, indices=origin, return_predecessors=True)
    found = {}
    for c in range(nh):
        node = idx[b] * nh + c
        if not np.isfinite(dist[node]):
            continue
        chain = [node]
        while chain[-1] != origin:
            chain.append(pred[chain[-1]])
        found[tuple(int(v) for v in H[c])] = (cells[np.array(chain[::-1]) // nh],
                                               float(dist[node]))
    return found


def build_map(arm, obstacles, margin: float = SAFETY_MARGIN,
              resolution: int = RESOLUTION) -> CSpaceMap:
    """The map of a two-dof arm's joint-limit rectangle on a ``resolution`` x ``resolution``
    grid (the capsule clearance at every cell centre)."""
    if arm.ndof != 2:
        raise ParameterError(f"the configuration-space map is for two-dof arms, not {arm.name}")
    obstacles = [o if isinstance(o, Obstacle) else Obstacle(*o) for o in obstacles]
    lower, upper = np.asarray(arm.joint_lower, float), np.asarray(arm.joint_upper, float)
    cell = (upper - lower) / resolution
    q1 = lower[0] + (np.arange(resolution) + 0.5) * cell[0]
    q2 = lower[1] + (np.arange(resolution) + 0.5) * cell[1]
    Q = np.column_stack([np.repeat(q1, resolution), np.tile(q2, resolution)])
    clear = FastCollisionChecker(arm, obstacles, margin).clearance(Q).reshape(resolution,
                                                                             resolution)
    bound = float(lipschitz_radii(arm) @ (0.5 * cell))
    return CSpaceMap(lower, upper, clear, bound, obstacles, margin, arm)


def map_and_certificate(scene, resolution: int = RESOLUTION,
                        max_resolution: int = MAX_RESOLUTION, budget=None):
    """The map of ``scene`` (a ``resarm_drake.scene.Scene``: its arm, obstacles and margin),
    refined (doubling the grid) until it certifies that no motion joins its start and goal,
    or its free cells join them, or ``max_resolution`` is reached (or ``budget``, a
    ``resarm_drake.scene.Budget``, has passed its deadline).

    Returns (map, certificate or None).
    """
    n = resolution
    while True:
        m = build_map(scene.arm, scene.obstacles, scene.margin, n)
        cert = m.certificate(scene.start, scene.goal, scene.arm)
        if cert is not None or m.free_connected(scene.start, scene.goal) or 2 * n > max_resolution:
            return m, cert
        if budget is not None and budget.left() < 0.0:
            return m, None
        n *= 2


__all__ = ["BLOCKED", "BOUNDARY", "FREE", "CSpaceMap", "Route", "build_map",
           "lipschitz_radii", "map_and_certificate"]
