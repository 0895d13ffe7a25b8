"""Shared pieces of the NHUnicycle planners: the plan result type, argument checks, geometry caches.

- :class:`PlanResult`: what ``baselines.nhp.plan`` and ``baselines.bfp.plan`` return.
- :func:`check_pose`: the planners' refusal of a bad start or goal (``ValueError`` naming it).
- :func:`geometry`: per (world, footprint) objects that several plans in one world share
  (the models' ``CollisionChecker``, the world's clearance grid, a disk cover of the
  footprint for cheap conservative proofs that a motion is free, planner tables), cached
  so that re-planning in the same world does not rebuild them.
"""

from __future__ import annotations

import math
import time
import weakref
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely
from shapely.geometry import Polygon

from envs.checks import check_positive
from envs.unicycle import CollisionChecker, Footprint
from envs.worlds import World, clearance_grid

__all__ = ["PlanResult", "check_pose", "check_positive", "plan_cost", "geometry", "Geometry"]

#: Resolution (m) of the clearance grid behind the conservative motion proofs.
CLEARANCE_RES = 0.1


@dataclass
class PlanResult:
    """A planner's answer.

    Attributes:
        success: the plan reaches the goal region.
        actions: (k,) int array in the env's numbering (0 fwd, 1 rev, 2 ccw, 3 cw); empty on
            failure (BFP: empty when its cell path is not a unicycle action sequence).
        poses: (k + 1, 3) poses ``(x, y, theta)`` from the start, one per action.
        cost: seconds: ``dt`` per step plus ``switch_penalty`` per action change
            (``inf`` on failure).
        expansions: search nodes expanded.
        time_s: wall-clock planning time.
        reason: why it failed ("" on success).
    """

    success: bool
    actions: np.ndarray
    poses: np.ndarray
    cost: float
    expansions: int
    time_s: float
    reason: str = ""
    info: dict = field(default_factory=dict, repr=False)

    def __post_init__(self):
        self.actions = np.asarray(self.actions, dtype=np.int64).reshape(-1)
        self.poses = np.asarray(self.poses, dtype=float).reshape(-1, 3)

    @property
    def path_length(self) -> float:
        """Length (m) travelled by the reference point."""
        if len(self.poses) < 2:
            return 0.0
        return float(np.linalg.norm(np.diff(self.poses[:, :2], axis=0), axis=1).sum())

    @property
    def switches(self) -> int:
        """Number of action changes."""
        return int(np.count_nonzero(np.diff(self.actions))) if len(self.actions) > 1 else 0


def plan_cost(actions, dt: float, switch_penalty: float) -> float:
    """The planners' cost of an action sequence: ``dt`` per step + ``switch_penalty`` per change."""
    a = np.asarray(actions).reshape(-1)
    switches = int(np.count_nonzero(np.diff(a))) if len(a) > 1 else 0
    return float(len(a) * dt + switches * switch_penalty)


def budget_exhausted(expansions: int, max_expansions: int, time_limit: float | None, t0: float) -> str | None:
    """Why a best-first search must stop now (its reason), or None: the expansion budget, or
    the wall-clock limit (read every 256 expansions, so the clock stays off the hot path)."""
    if expansions >= max_expansions:
        return f"max_expansions={max_expansions} reached"
    if time_limit is not None and (expansions & 255) == 0 and time.perf_counter() - t0 > time_limit:
        return f"time_limit={time_limit} s reached"
    return None


def check_pose(value: Any, name: str, world: World, checker: CollisionChecker,
               need_heading: bool = True) -> np.ndarray:
    """``value`` as a float (3,) pose, or ``ValueError`` naming ``name``.

    Refused: not 3 numbers (2 allowed without ``need_heading``: the heading is then 0),
    NaN or infinite, outside the world bounds, or a footprint that touches an obstacle or
    a wall there.
    """
    try:
        p = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected (x, y, theta), got {value!r}") from None
    if p.shape == (2,) and not need_heading:
        p = np.append(p, 0.0)
    if p.shape != (3,):
        raise ValueError(f"{name}: expected (x, y, theta), got {value!r}")
    if not np.all(np.isfinite(p)):
        raise ValueError(f"{name}: must be finite, got {p.tolist()}")
    if not world.in_bounds(p[0], p[1]):
        raise ValueError(f"{name}: {p[:2].tolist()} is out of the world bounds {world.bounds}")
    if not checker.pose_free(p):
        raise ValueError(f"{name}: the footprint at {p.tolist()} is in collision")
    return p


def _disk_cover(fp: Footprint, max_disks: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """Body-frame disks (centres (k, 2), radii (k,)) whose union contains the footprint.

    The polygon is cut into ``k`` slabs across its x extent; a slab's piece lies in the
    disk about its bounding-box centre through its farthest vertex (a disk is convex and
    holds every vertex, hence the piece). ``k`` is chosen to minimise the largest radius.
    """
    if fp.is_disk:
        return np.zeros((1, 2)), np.array([fp.radius])
    poly = Polygon(fp.vertices)
    xmin, ymin, xmax, ymax = poly.bounds
    best = None
    for k in range(1, max_disks + 1):
        edges = np.linspace(xmin, xmax, k + 1)
        centres, radii = [], []
        for a, b in zip(edges[:-1], edges[1:]):
            piece = shapely.clip_by_rect(poly, a, ymin, b, ymax)
            if piece.is_empty:
                continue
            px0, py0, px1, py1 = piece.bounds
            c = np.array([(px0 + px1) / 2, (py0 + py1) / 2])
            pts = np.concatenate([np.asarray(g.exterior.coords) for g in getattr(piece, "geoms", [piece])
                                  if g.geom_type == "Polygon"])
            centres.append(c)
            radii.append(float(np.linalg.norm(pts - c, axis=1).max()) + 1e-12)
        if best is None or max(radii) < best[1].max() - 1e-6:
            best = (np.array(centres), np.array(radii))
    return best


class Geometry:
    """Per (world, footprint) objects shared by all plans in that world (see :func:`geometry`).

    Attributes: ``world``, ``footprint`` (Footprint), ``checker`` (the models'
    ``CollisionChecker``), ``clearance`` (list of rows: clearance of grid nodes spaced
    ``res``, from ``envs.worlds.clearance_grid``), ``res``, ``nx``, ``ny``, ``disk_centres``
    and ``disk_radius`` (a disk cover of the footprint; one radius, the largest), ``cache``
    (goal-independent tables the planners build once per world).
    """

    def __init__(self, world: World, footprint: Footprint):
        self.world = world
        self.footprint = footprint
        self.checker = CollisionChecker(world, footprint)
        self.res = CLEARANCE_RES
        xs, ys, c = clearance_grid(world, self.res)
        self.nx, self.ny = len(xs), len(ys)
        self.clearance_array = c
        self.clearance = c.tolist()  # python lists: the search indexes them one value at a time
        centres, radii = _disk_cover(footprint)
        self.disk_centres = [tuple(map(float, cc)) for cc in centres]
        self.disk_radius = float(radii.max())
        self.disk_reach = max(math.hypot(*cc) for cc in self.disk_centres)
        #: goal-independent planner tables (e.g. NHP's lattice graph), keyed by their parameters
        self.cache: dict = {}

    def clearance_lb(self, x: float, y: float) -> float:
        """A lower bound on the clearance at (x, y): nearest node's minus the distance to it."""
        xmin, ymin = self.world.bounds[0], self.world.bounds[1]
        fx, fy = (x - xmin) / self.res, (y - ymin) / self.res
        ix, iy = int(fx + 0.5), int(fy + 0.5)
        if not (0 <= ix < self.nx and 0 <= iy < self.ny) or fx < -0.5 or fy < -0.5:
            return -math.inf
        return self.clearance[iy][ix] - math.hypot(fx - ix, fy - iy) * self.res


_CACHE: "list[tuple[weakref.ref, Any, Geometry]]" = []
_CACHE_SIZE = 8


def geometry(world: World, footprint: Any) -> Geometry:
    """The cached :class:`Geometry` of ``world`` and ``footprint`` (built on first use).

    Keyed on the world object's identity (worlds are not hashable) and the footprint's
    spec; the most recent ``_CACHE_SIZE`` pairs are kept.
    """
    if not isinstance(world, World):
        raise ValueError(f"world: expected an envs.worlds.World, got {type(world).__name__}")
    fp = Footprint.from_spec(footprint)
    spec = fp.to_spec()
    for i, (ref, key, geo) in enumerate(_CACHE):
        if ref() is world and key == spec:
            _CACHE.append(_CACHE.pop(i))
            return geo
    geo = Geometry(world, fp)
    _CACHE.append((weakref.ref(world), spec, geo))
    del _CACHE[:-_CACHE_SIZE]
    return geo
