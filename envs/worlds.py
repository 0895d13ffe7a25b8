"""Planar worlds for the nonholonomic unicycle: a bounded rectangle with polygon obstacles.

A :class:`World` is the geometry every NHUnicycle model stands on: the bounds
``(xmin, ymin, xmax, ymax)`` (which act as walls) and a list of simple polygon
obstacles, convex or not, given as vertex sequences. On construction the polygons are
validated (finite, at least three vertices, simple, positive area), oriented
counter-clockwise, split into convex pieces (for the Cspace transform of
``envs.cspace``, which needs convex operands), and their edges are cached as arrays (for
the lidar and the grid clearance queries).

``WORLDS`` maps a name to a factory ``f(np_random) -> World``. The named layouts are fixed
(10 m x 10 m); only ``"random"`` draws new obstacles from ``np_random`` on every call.
``make_world(spec, np_random)`` accepts a name, a ``World`` or a ``World.to_dict()`` dict.

``clearance_grid``, ``free_mask`` and ``connected`` are the grid queries the env and the
potential field use: clearance of grid nodes to the obstacles and the bounds, and a
conservative flood-fill connectivity test for a disk robot.
"""

from __future__ import annotations

import math
import os
from typing import Any, Callable, Iterable, Sequence

import numpy as np
import shapely
from scipy import ndimage
from shapely.geometry import MultiPolygon, Polygon
from shapely.geometry.polygon import orient

from .geometry import convex_decomposition, validate_polygon

__all__ = [
    "World",
    "WORLDS",
    "make_world",
    "validate_polygon",
    "convex_decomposition",
    "clearance_grid",
    "free_mask",
    "connected",
]

# numba, when installed, compiles the models' small hot loops (clearance grids here; the
# collision checks and the lidar in envs.unicycle); without it the numpy/shapely
# reference implementations run. Results agree (tests compare both paths).
# ENVS_NO_NUMBA=1 forces the reference path (to test it, or where numba misbehaves).
try:  # pragma: no cover - whichever the installation has
    if os.environ.get("ENVS_NO_NUMBA"):
        raise ImportError("ENVS_NO_NUMBA is set")
    import numba as _numba

    _njit = _numba.njit(cache=True, nogil=True)
    HAVE_NUMBA = True
except ImportError:  # pragma: no cover
    HAVE_NUMBA = False

    def _njit(f):
        return f


class World:
    """A rectangle ``bounds = (xmin, ymin, xmax, ymax)`` (walls) with simple polygon obstacles.

    Attributes: ``bounds`` (tuple of 4 floats), ``obstacles`` (list of CCW (k, 2) arrays),
    ``convex_pieces`` (CCW convex (k, 2) arrays covering the obstacles), ``polygons``
    (shapely Polygons), ``union`` (their shapely union), ``width``, ``height``, ``name``,
    ``edges`` ((m, 2, 2) array: every obstacle edge and the four bound walls, the
    segments a lidar ray can hit).
    """

    def __init__(self, bounds: Sequence[float] = (0.0, 0.0, 10.0, 10.0),
                 obstacles: Iterable[Any] = (), name: str | None = None):
        try:
            b = tuple(float(x) for x in bounds)
        except (TypeError, ValueError):
            raise ValueError(f"bounds: expected (xmin, ymin, xmax, ymax), got {bounds!r}") from None
        if len(b) != 4 or not all(np.isfinite(b)):
            raise ValueError(f"bounds: expected 4 finite numbers (xmin, ymin, xmax, ymax), got {bounds!r}")
        if not (b[2] > b[0] and b[3] > b[1]):
            raise ValueError(f"bounds: need xmax > xmin and ymax > ymin, got {b}")
        if isinstance(obstacles, np.ndarray) and obstacles.ndim == 2:
            raise ValueError("obstacles: expected a list of vertex sequences, got a single polygon")
        self.bounds: tuple[float, float, float, float] = b
        self.name = name
        self.obstacles: list[np.ndarray] = [
            validate_polygon(o, f"obstacles[{i}]") for i, o in enumerate(obstacles)
        ]
        self.polygons: list[Polygon] = [Polygon(o) for o in self.obstacles]
        self.union = shapely.union_all(self.polygons) if self.polygons else MultiPolygon()
        shapely.prepare(self.union)
        self.convex_pieces: list[np.ndarray] = [
            piece for o in self.obstacles for piece in convex_decomposition(o)
        ]
        xmin, ymin, xmax, ymax = b
        corners = np.array([[xmin, ymin], [xmax, ymin], [xmax, ymax], [xmin, ymax]])
        segs = [np.stack([corners, np.roll(corners, -1, axis=0)], axis=1)]
        segs += [np.stack([o, np.roll(o, -1, axis=0)], axis=1) for o in self.obstacles]
        self.edges: np.ndarray = np.concatenate(segs, axis=0)

    @property
    def width(self) -> float:
        return self.bounds[2] - self.bounds[0]

    @property
    def height(self) -> float:
        return self.bounds[3] - self.bounds[1]

    def in_bounds(self, x: float, y: float) -> bool:
        xmin, ymin, xmax, ymax = self.bounds
        return bool(xmin <= x <= xmax and ymin <= y <= ymax)

    def to_dict(self) -> dict:
        return {
            "bounds": list(self.bounds),
            "obstacles": [o.tolist() for o in self.obstacles],
            "name": self.name,
        }

    @classmethod
    def from_dict(cls, d: dict) -> "World":
        if not isinstance(d, dict) or "bounds" not in d:
            raise ValueError(f"world: a world dict needs a 'bounds' key, got {d!r}")
        unknown = set(d) - {"bounds", "obstacles", "name"}
        if unknown:
            raise ValueError(f"world: unknown world dict keys {sorted(unknown)}")
        return cls(d["bounds"], d.get("obstacles", ()), d.get("name"))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, World):
            return NotImplemented
        return self.bounds == other.bounds and len(self.obstacles) == len(other.obstacles) and all(
            a.shape == b.shape and np.array_equal(a, b) for a, b in zip(self.obstacles, other.obstacles)
        )

    __hash__ = None  # type: ignore[assignment]  # mutable arrays inside

    def __getstate__(self) -> dict:
        return self.to_dict()

    def __setstate__(self, state: dict) -> None:
        self.__init__(state["bounds"], state["obstacles"], state["name"])

    def __repr__(self) -> str:
        return f"World(name={self.name!r}, bounds={self.bounds}, obstacles={len(self.obstacles)})"


# ----------------------------------------------------------------------------- layouts

def _rect(x0: float, y0: float, x1: float, y1: float) -> list[tuple[float, float]]:
    return [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]


def _empty(np_random=None) -> World:
    return World((0.0, 0.0, 10.0, 10.0), [], name="empty")


def _corridor(np_random=None) -> World:
    # An S-shaped corridor: two walls leave a 2.5 m gap on alternate sides.
    return World((0.0, 0.0, 10.0, 10.0),
                 [_rect(0.0, 3.0, 7.5, 3.6), _rect(2.5, 6.4, 10.0, 7.0)], name="corridor")


def _maze_walls(n: int, seed: int) -> list[tuple[str, int, int, int]]:
    """Interior walls of a perfect n x n maze (depth-first carving), merged into runs.

    Returns ("h", y, x0, x1) / ("v", x, y0, y1) in cell units. Legacy ``RandomState``:
    its stream is frozen by numpy's compatibility policy, so the layout never changes.
    """
    rs = np.random.RandomState(seed)
    # open_h[x, y]: no wall between cell (x, y-1) and (x, y); open_v[x, y]: between (x-1, y) and (x, y)
    open_h = np.zeros((n, n + 1), bool)
    open_v = np.zeros((n + 1, n), bool)
    seen = np.zeros((n, n), bool)
    stack = [(0, 0)]
    seen[0, 0] = True
    while stack:
        x, y = stack[-1]
        nbrs = [(x + dx, y + dy) for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1))
                if 0 <= x + dx < n and 0 <= y + dy < n and not seen[x + dx, y + dy]]
        if not nbrs:
            stack.pop()
            continue
        nx_, ny_ = nbrs[rs.randint(len(nbrs))]
        if nx_ != x:
            open_v[max(x, nx_), y] = True
        else:
            open_h[x, max(y, ny_)] = True
        seen[nx_, ny_] = True
        stack.append((nx_, ny_))
    walls = []
    for y in range(1, n):  # horizontal runs
        x = 0
        while x < n:
            if open_h[x, y]:
                x += 1
                continue
            x0 = x
            while x < n and not open_h[x, y]:
                x += 1
            walls.append(("h", y, x0, x))
    for x in range(1, n):  # vertical runs
        y = 0
        while y < n:
            if open_v[x, y]:
                y += 1
                continue
            y0 = y
            while y < n and not open_v[x, y]:
                y += 1
            walls.append(("v", x, y0, y))
    return walls


def _maze(np_random=None) -> World:
    # 5 x 5 cells of 2 m; walls 0.2 m thick, extended by half a thickness to close joints.
    cell, half = 2.0, 0.1
    obstacles = []
    size = 5 * cell
    for kind, c, a, b in _maze_walls(5, seed=7):
        lo, hi = max(a * cell - half, 0.0), min(b * cell + half, size)  # no overhang past the walls
        if kind == "h":
            obstacles.append(_rect(lo, c * cell - half, hi, c * cell + half))
        else:
            obstacles.append(_rect(c * cell - half, lo, c * cell + half, hi))
    return World((0.0, 0.0, 10.0, 10.0), obstacles, name="maze")


def _bugtrap(np_random=None) -> World:
    # One non-convex U-shaped obstacle open to +y: the classic local-minimum trap.
    u = [(3.0, 3.0), (7.0, 3.0), (7.0, 7.5), (6.4, 7.5), (6.4, 3.6), (3.6, 3.6), (3.6, 7.5), (3.0, 7.5)]
    return World((0.0, 0.0, 10.0, 10.0), [u], name="bugtrap")


def _regular_polygon(cx, cy, r, k, phase):
    a = phase + 2 * np.pi * np.arange(k) / k
    return np.stack([cx + r * np.cos(a), cy + r * np.sin(a)], axis=1)


def _forest(np_random=None) -> World:
    # Legacy RandomState: its stream is frozen by numpy's compatibility policy, so the
    # layout is the same on every numpy version.
    rs = np.random.RandomState(2024)
    centres: list[np.ndarray] = []
    obstacles = []
    for _ in range(2000):  # random sequential addition, 20 trees at most
        if len(centres) == 20:
            break
        c = rs.uniform(0.8, 9.2, size=2)
        if all(np.hypot(*(c - d)) >= 1.5 for d in centres):
            centres.append(c)
            obstacles.append(_regular_polygon(c[0], c[1], rs.uniform(0.25, 0.5),
                                              rs.randint(3, 7), rs.uniform(0, 2 * np.pi)))
    return World((0.0, 0.0, 10.0, 10.0), obstacles, name="forest")


def _random(np_random=None) -> World:
    rng = np_random if np_random is not None else np.random.default_rng()
    n = int(rng.integers(5, 11))
    obstacles = []
    for _ in range(n):
        c = rng.uniform(1.0, 9.0, size=2)
        if rng.random() < 0.5:
            w, h = rng.uniform(0.4, 2.5), rng.uniform(0.3, 1.2)
            ang = rng.uniform(0, np.pi)
            local = np.array([[-w, -h], [w, -h], [w, h], [-w, h]]) / 2
            rot = np.array([[np.cos(ang), -np.sin(ang)], [np.sin(ang), np.cos(ang)]])
            obstacles.append(c + local @ rot.T)
        else:
            obstacles.append(_regular_polygon(c[0], c[1], rng.uniform(0.3, 0.9),
                                              int(rng.integers(3, 8)), rng.uniform(0, 2 * np.pi)))
    return World((0.0, 0.0, 10.0, 10.0), obstacles, name="random")


WORLDS: dict[str, Callable[[Any], World]] = {
    "empty": _empty,
    "corridor": _corridor,
    "maze": _maze,
    "bugtrap": _bugtrap,
    "forest": _forest,
    "random": _random,
}


def make_world(spec: Any, np_random=None) -> World:
    """A :class:`World` from a name in ``WORLDS``, a ``World``, or a ``World.to_dict()`` dict."""
    if isinstance(spec, World):
        return spec
    if isinstance(spec, str):
        if spec not in WORLDS:
            raise ValueError(f"world: unknown world name {spec!r}; known: {sorted(WORLDS)}")
        return WORLDS[spec](np_random)
    if isinstance(spec, dict):
        return World.from_dict(spec)
    raise ValueError(f"world: expected a name, a World or a dict, got {type(spec).__name__}")


# ----------------------------------------------------------------------------- grid queries

def grid_axes(world: World, resolution: float) -> tuple[np.ndarray, np.ndarray]:
    """Node coordinates (xs, ys) of the grid covering ``world.bounds`` with spacing ``resolution``."""
    if not (np.isfinite(resolution) and resolution > 0):
        raise ValueError(f"resolution: must be a positive finite number, got {resolution!r}")
    xmin, ymin, xmax, ymax = world.bounds
    nx = int(np.floor(world.width / resolution + 1e-9)) + 1
    ny = int(np.floor(world.height / resolution + 1e-9)) + 1
    return xmin + resolution * np.arange(nx), ymin + resolution * np.arange(ny)


def clearance(world: World, points: np.ndarray) -> np.ndarray:
    """Distance from each point to the nearest obstacle or bound wall; 0 inside either.

    Points outside the bounds get 0 too. Shapely's vectorised ``distance`` on the
    prepared obstacle union (exact).
    """
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    xmin, ymin, xmax, ymax = world.bounds
    d = np.minimum.reduce([p[:, 0] - xmin, xmax - p[:, 0], p[:, 1] - ymin, ymax - p[:, 1]])
    d = np.maximum(d, 0.0)
    if world.polygons:
        if HAVE_NUMBA and len(p) > 64:
            # distance to the nearest obstacle edge, zeroed inside (shapely's prepared
            # point-in-polygon test); about 20x faster than shapely.distance on a grid
            e = world.edges[4:]
            seg = np.ascontiguousarray(np.stack([e[:, 0, 0], e[:, 0, 1], e[:, 1, 0] - e[:, 0, 0],
                                                 e[:, 1, 1] - e[:, 0, 1]]))
            de = _edge_distance_kernel(np.ascontiguousarray(p[:, 0]), np.ascontiguousarray(p[:, 1]), seg)
            de[shapely.contains_xy(world.union, p[:, 0], p[:, 1])] = 0.0
            d = np.minimum(d, de)
        else:
            d = np.minimum(d, shapely.distance(world.union, shapely.points(p)))
    return d


@_njit
def _edge_distance_kernel(px, py, seg):
    """Distance from each point to the nearest of the segments seg = (ax, ay, ex, ey) rows."""
    n = px.shape[0]
    m = seg.shape[1]
    out = np.empty(n)
    for i in range(n):
        best = np.inf
        for j in range(m):
            ax, ay, ex, ey = seg[0, j], seg[1, j], seg[2, j], seg[3, j]
            e2 = ex * ex + ey * ey
            t = ((px[i] - ax) * ex + (py[i] - ay) * ey) / e2 if e2 > 0 else 0.0
            t = min(max(t, 0.0), 1.0)
            dx = px[i] - ax - t * ex
            dy = py[i] - ay - t * ey
            best = min(best, dx * dx + dy * dy)
        out[i] = math.sqrt(best)
    return out


def clearance_grid(world: World, resolution: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(xs, ys, C) with ``C[iy, ix]`` the clearance of node ``(xs[ix], ys[iy])``.

    Cached on the world per resolution (read-only arrays): the grid costs tens of ms and
    the env, the potential field and the connectivity test all ask for it.
    """
    key = float(resolution)
    cache = world.__dict__.setdefault("_clearance_cache", {})
    if key not in cache:
        xs, ys = grid_axes(world, resolution)
        gx, gy = np.meshgrid(xs, ys)
        c = clearance(world, np.stack([gx.ravel(), gy.ravel()], axis=1)).reshape(gy.shape)
        for arr in (xs, ys, c):
            arr.flags.writeable = False
        cache[key] = (xs, ys, c)
    return cache[key]


def free_mask(world: World, radius: float, resolution: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(xs, ys, M) with ``M[iy, ix]`` true where a disk of ``radius`` at the node is free."""
    if not (np.isfinite(radius) and radius >= 0):
        raise ValueError(f"radius: must be a non-negative finite number, got {radius!r}")
    xs, ys, c = clearance_grid(world, resolution)
    return xs, ys, c > radius


def connected(world: World, radius: float, a_xy: Sequence[float], b_xy: Sequence[float],
              resolution: float = 0.1) -> bool:
    """Conservative test that a disk of ``radius`` can move from ``a_xy`` to ``b_xy``.

    True guarantees a collision-free path (False may be a passage narrower than the grid
    resolves). Nodes count as free when their clearance exceeds ``radius + resolution/2``:
    then the disk is free on every segment between 4-adjacent free nodes (clearance is
    1-Lipschitz and each point of such a segment is within ``resolution/2`` of an end).
    Each end point is joined to its nearest node ``n`` when ``C(n) - |p - n| > radius``
    (then every point of the segment ``p -> n`` has clearance above the radius), and the
    two nodes must lie in the same 4-connected component. All from the world's cached
    clearance grid: no geometry queries.
    """
    if not (np.isfinite(radius) and radius >= 0):
        raise ValueError(f"radius: must be a non-negative finite number, got {radius!r}")
    ax, ay = (float(v) for v in list(a_xy)[:2])
    bx, by = (float(v) for v in list(b_xy)[:2])
    if not math.isfinite(ax + ay + bx + by):
        raise ValueError("a_xy/b_xy: points must be finite")
    key = (float(radius), float(resolution))
    cache = world.__dict__.setdefault("_label_cache", {})
    if key not in cache:
        xs, ys, clear = clearance_grid(world, resolution)
        cache[key] = (clear, ndimage.label(clear > radius + resolution / 2)[0])  # 4-connectivity
    clear, labels = cache[key]
    xmin, ymin = world.bounds[:2]
    ny, nx = labels.shape

    def label(x, y):
        fx, fy = (x - xmin) / resolution, (y - ymin) / resolution
        ix, iy = int(round(fx)), int(round(fy))
        if not (0 <= ix < nx and 0 <= iy < ny):
            return 0
        if clear[iy, ix] - resolution * math.hypot(fx - ix, fy - iy) <= radius:
            return 0
        return int(labels[iy, ix])

    la, lb = label(ax, ay), label(bx, by)
    return bool(la != 0 and la == lb)
