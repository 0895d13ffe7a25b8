"""Planar worlds for the nonholonomic unicycle: a bounded rectangle with polygon obstacles.

A :class:`World` is the geometry every NHUnicycle model stands on: the bounds
``(xmin, ymin, xmax, ymax)`` (which act as walls) and a list of simple polygon
obstacles, convex or not, given as vertex sequences. On construction the polygons are
validated (finite, at least three vertices, simple, positive area), oriented
counter-clockwise, split into convex pieces (for the Cspace transform of
``envs.navigation.cspace``, which needs convex operands), and their edges are cached as arrays (for
the lidar and the grid clearance queries).

``WORLDS`` maps a name to a factory ``f(np_random) -> World``. The named layouts are fixed
(10 m x 10 m); only ``"random"`` draws new obstacles from ``np_random`` on every call.
``make_world(spec, np_random)`` accepts a name, a ``World`` or a ``World.to_dict()`` dict.
Two seeded families stand apart: ``s_corridor_world`` (S-shaped corridors) and
``square_world`` (a square of any side with random convex obstacles at a constant density,
for planners on growing worlds).

Everything derived from a world's geometry (clearance grids, lidar tables, shaping
graphs, collision checkers, planner tables) is built once and kept in the world's one
cache, :meth:`World.cached`; the grid queries are in ``envs.navigation.clearance``.

>>> w = make_world("maze")
>>> w.name, len(w.obstacles) > 0, w.bounds
('maze', True, (0.0, 0.0, 10.0, 10.0))
"""

from __future__ import annotations

import math
from collections.abc import Callable, Hashable, Iterable, Sequence
from typing import Any, TypeVar

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon

from envs.common.geometry import convex_decomposition, validate_polygon

__all__ = [
    "World",
    "WORLDS",
    "make_world",
    "s_corridor_world",
    "square_world",
    "square_corners",
    "is_shared_layout",
    "SQUARE_DENSITY",
    "validate_polygon",
    "convex_decomposition",
]

T = TypeVar("T")


class World:
    """A rectangle ``bounds = (xmin, ymin, xmax, ymax)`` (walls) with simple polygon obstacles.

    Attributes: ``bounds`` (tuple of 4 floats), ``obstacles`` (list of CCW (k, 2) arrays),
    ``convex_pieces`` (CCW convex (k, 2) arrays covering the obstacles), ``polygons``
    (shapely Polygons), ``union`` (their shapely union), ``width``, ``height``, ``name``,
    ``edges`` ((m, 2, 2) array: every obstacle edge and the four bound walls, the
    segments a lidar ray can hit).
    """

    def __init__(
        self, bounds: Sequence[float] = (0.0, 0.0, 10.0, 10.0), obstacles: Iterable[Any] = (), name: str | None = None
    ):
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
        self.obstacles: list[np.ndarray] = []
        self.convex_pieces: list[np.ndarray] = []
        for i, o in enumerate(obstacles):
            v = _strictly_convex(o)
            if v is None:  # anything else: validated and split by the geometry layer
                v = validate_polygon(o, f"obstacles[{i}]")
                self.convex_pieces += convex_decomposition(v)
            else:  # what validate_polygon and convex_decomposition return for it (tested)
                self.convex_pieces.append(v.copy())
            self.obstacles.append(v)
        self._finish()

    @classmethod
    def _of_convex(cls, bounds: tuple[float, float, float, float], obstacles: list[np.ndarray], name: str) -> World:
        """The ``World(bounds, obstacles, name)`` of obstacles known to be CCW strictly convex
        float arrays that ``_strictly_convex`` accepts, built without checking them again: the
        random families' draws (``_random_convex``, tested), whose check took a quarter of a
        random world's construction (``benchmarks/bench_nh_unicycle.py``'s random-world resets)."""
        self = cls.__new__(cls)
        self.bounds, self.name = bounds, name
        self.obstacles = obstacles
        self.convex_pieces = [o.copy() for o in obstacles]
        self._finish()
        return self

    def _finish(self) -> None:
        # shapely's polygons and their union on first use: most worlds drawn at a reset never
        # need them, and building them took 1 ms of a random world's reset
        # (benchmarks/bench_nh_unicycle.py)
        self._polygons: list[Polygon] | None = None
        self._union = None
        xmin, ymin, xmax, ymax = self.bounds
        corners = np.array([[xmin, ymin], [xmax, ymin], [xmax, ymax], [xmin, ymax]])
        # each ring's edges v[i] -> v[i + 1], the walls' first: one gather for all rings
        rings = [corners, *self.obstacles]
        counts = np.array([len(r) for r in rings])
        first = np.repeat(np.cumsum(counts) - counts, counts)
        v = np.concatenate(rings)
        nxt = first + (np.arange(len(v)) - first + 1) % np.repeat(counts, counts)
        self.edges: np.ndarray = np.stack([v, v[nxt]], axis=1)
        self._cache: dict = {}

    def cached(self, key: Hashable, factory: Callable[[], T]) -> T:
        """The value stored under ``key``, built by ``factory()`` on first use.

        The one cache for data derived from this world's geometry (a world never changes
        after construction, so nothing goes stale). Keys are tuples whose first item names
        the kind of data (``("clearance", 0.1)``, ``("lidar", 32)``); the cache lives and
        dies with the world and is not pickled.
        """
        try:
            return self._cache[key]
        except KeyError:
            value = self._cache[key] = factory()
            return value

    @property
    def polygons(self) -> list[Polygon]:
        """The obstacles as shapely Polygons."""
        if self._polygons is None:
            self._polygons = [Polygon(o) for o in self.obstacles]
        return self._polygons

    @property
    def union(self):
        """The shapely union of the obstacles (prepared for point queries)."""
        if self._union is None:
            union = shapely.union_all(self.polygons) if self.obstacles else MultiPolygon()
            shapely.prepare(union)
            self._union = union
        return self._union

    def kept(self, key: Hashable, default: Any = None) -> Any:
        """The value stored under ``key`` by :meth:`cached`, or ``default`` (nothing is built)."""
        return self._cache.get(key, default)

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
    def from_dict(cls, d: dict) -> World:
        if not isinstance(d, dict) or "bounds" not in d:
            raise ValueError(f"world: a world dict needs a 'bounds' key, got {d!r}")
        unknown = set(d) - {"bounds", "obstacles", "name"}
        if unknown:
            raise ValueError(f"world: unknown world dict keys {sorted(unknown)}")
        return cls(d["bounds"], d.get("obstacles", ()), d.get("name"))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, World):
            return NotImplemented
        return (
            self.bounds == other.bounds
            and len(self.obstacles) == len(other.obstacles)
            and all(a.shape == b.shape and np.array_equal(a, b) for a, b in zip(self.obstacles, other.obstacles))
        )

    __hash__ = None  # type: ignore[assignment]  # mutable arrays inside

    def __getstate__(self) -> dict:
        return self.to_dict()

    def __setstate__(self, state: dict) -> None:
        self.__init__(state["bounds"], state["obstacles"], state["name"])

    def __repr__(self) -> str:
        return f"World(name={self.name!r}, bounds={self.bounds}, obstacles={len(self.obstacles)})"


def _strictly_convex(vertices: Any) -> np.ndarray | None:
    """``validate_polygon(vertices)`` for a plainly valid strictly convex polygon (a CCW copy of
    its vertices), found without shapely; None for anything else, which the caller validates.

    Every vertex distinct from the next by far more than validate_polygon's tolerance, every
    turn the same way by far more than rounding, the turns adding up to one full turn: the
    polygon is convex and simple, its own only convex piece, and no tolerance decides
    anything. The random worlds' obstacles all are; validating them through shapely took
    1.5 ms of a random world's reset (``benchmarks/bench_nh_unicycle.py``).
    """
    if not isinstance(vertices, np.ndarray) or vertices.ndim != 2 or vertices.shape[1] != 2 or len(vertices) < 3:
        return None
    if vertices.dtype != np.float64 or not np.isfinite(vertices).all():
        return None
    pts = vertices.tolist()
    k = len(pts)
    scale = max(max(abs(x), abs(y)) for x, y in pts)
    edges = [(pts[(i + 1) % k][0] - x, pts[(i + 1) % k][1] - y) for i, (x, y) in enumerate(pts)]
    lengths = [math.hypot(ex, ey) for ex, ey in edges]
    if min(lengths) <= 1e-9 * scale:
        return None
    turn, sign = 0.0, 0
    (ex, ey), le = edges[-1], lengths[-1]
    for (fx, fy), lf in zip(edges, lengths):
        cross = ex * fy - ey * fx
        s = 1 if cross > 1e-9 * le * lf else (-1 if cross < -1e-9 * le * lf else 0)
        if s == 0 or (sign and s != sign):
            return None
        sign = s
        turn += math.atan2(cross, ex * fx + ey * fy)
        ex, ey, le = fx, fy, lf
    x0, y0 = pts[0]
    area2 = sum(x * (y + ey) - (x + ex) * y for (x, y), (ex, ey) in zip(pts, edges))  # the shoelace
    extent2 = max((x - x0) ** 2 + (y - y0) ** 2 for x, y in pts)
    if abs(abs(turn) - 2 * math.pi) > 1e-6 or abs(area2) <= 1e-6 * extent2:
        return None
    return vertices.copy() if sign > 0 else vertices[::-1].copy()


# ----------------------------------------------------------------------------- layouts


def _rect(x0: float, y0: float, x1: float, y1: float) -> list[tuple[float, float]]:
    return [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]


def _empty(np_random=None) -> World:
    return World((0.0, 0.0, 10.0, 10.0), [], name="empty")


def _corridor(np_random=None) -> World:
    # An S-shaped corridor: two walls leave a 2.5 m gap on alternate sides.
    return World((0.0, 0.0, 10.0, 10.0), [_rect(0.0, 3.0, 7.5, 3.6), _rect(2.5, 6.4, 10.0, 7.0)], name="corridor")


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
        nbrs = [
            (x + dx, y + dy)
            for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1))
            if 0 <= x + dx < n and 0 <= y + dy < n and not seen[x + dx, y + dy]
        ]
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
            obstacles.append(
                _regular_polygon(c[0], c[1], rs.uniform(0.25, 0.5), rs.randint(3, 7), rs.uniform(0, 2 * np.pi))
            )
    return World((0.0, 0.0, 10.0, 10.0), obstacles, name="forest")


def _random_convex(rng, lo: float, hi: float) -> np.ndarray:
    """One obstacle of the "random" family, centred uniformly in ``[lo, hi]^2``: a rotated
    rectangle (w 0.4-2.5 m, h 0.3-1.2 m) or a regular 3- to 7-gon of radius 0.3-0.9 m, CCW.

    The numbers and the floats of ``c = rng.uniform(lo, hi, size=2)``, then ``c + local @ rot.T``
    of the half-extents rotated by ``rng.uniform(0, pi)`` or ``_regular_polygon(*c,
    rng.uniform(0.3, 0.9), rng.integers(3, 8), rng.uniform(0, 2 pi))`` (tested against that
    formulation): uniform draws as numpy computes them (``low + (high - low) * rng.random()``)
    and the vertices in scalar floats, because numpy's calls on two-to-eight-element arrays
    took most of a random world's construction (``benchmarks/bench_nh_unicycle.py``).
    """
    u = rng.random(3).tolist()
    span = hi - lo
    cx, cy = lo + span * u[0], lo + span * u[1]
    if u[2] < 0.5:
        a, b, t = rng.random(3).tolist()
        hw, hh = (0.4 + (2.5 - 0.4) * a) / 2, (0.3 + (1.2 - 0.3) * b) / 2
        ang = math.pi * t
        ca, sa = math.cos(ang), math.sin(ang)
        # c + local @ rot.T, row by row: x' = lx ca - ly sa, y' = lx sa + ly ca
        local = np.array([[-hw, -hh], [hw, -hh], [hw, hh], [-hw, hh]])
        return np.array([cx, cy]) + local @ np.array([[ca, sa], [-sa, ca]])
    r = 0.3 + (0.9 - 0.3) * rng.random()
    k = int(rng.integers(3, 8))
    phase = 2 * math.pi * rng.random()
    step = 2 * math.pi
    pts = []
    for i in range(k):
        ai = phase + step * i / k
        pts.append((cx + r * math.cos(ai), cy + r * math.sin(ai)))
    return np.array(pts)


def _random(np_random=None) -> World:
    rng = np_random if np_random is not None else np.random.default_rng()
    n = int(rng.integers(5, 11))
    obstacles = [_random_convex(rng, 1.0, 9.0) for _ in range(n)]
    return World._of_convex((0.0, 0.0, 10.0, 10.0), obstacles, name="random")


#: Obstacles per square metre of :func:`square_world` (about 7% of the area covered).
SQUARE_DENSITY = 0.07
# square_world keeps every obstacle vertex this far (m) from the two corner poses' positions
_SQUARE_CLEAR = 1.0


def square_corners(side: float) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """The start and goal poses of a :func:`square_world` of ``side`` m: 1 m in from opposite
    corners, both heading along +x."""
    side = float(side)
    return (1.0, 1.0, 0.0), (side - 1.0, side - 1.0, 0.0)


def square_world(side: float, seed=None, density: float = SQUARE_DENSITY) -> World:
    """A square world of ``side`` m with ``round(density * side**2)`` random convex obstacles.

    The obstacles are the "random" world's (rotated rectangles up to 2.5 m x 1.2 m and
    regular 3- to 7-gons of radius 0.3-0.9 m), centred uniformly at least 1 m inside the
    bounds, so that their density (and the free space's texture) stays the same whatever the
    side; one that would come within 1 m of either pose of :func:`square_corners` is drawn
    again, so a planner's query between the opposite corners always starts and ends in the
    open. Obstacles may overlap; nothing guarantees a path between the corners (at the
    default density the free space is one region in practice). Seeded:
    ``np.random.default_rng(seed)``. The NHP benchmark's family of growing worlds
    (``python -m benchmarks.bench_nhp --sizes 10,20,40,80``); not in ``WORLDS``.
    """
    side = float(side)
    if not (np.isfinite(side) and side >= 4.0):
        raise ValueError(f"side: expected a finite number >= 4 (m), got {side!r}")
    if not (np.isfinite(density) and density >= 0.0):
        raise ValueError(f"density: expected a finite number >= 0, got {density!r}")
    rng = np.random.default_rng(seed)
    corners = np.array([p[:2] for p in square_corners(side)])
    obstacles = []
    for _ in range(int(round(density * side * side))):
        while True:
            o = _random_convex(rng, 1.0, side - 1.0)
            if np.hypot(*(o[:, None, :] - corners[None]).transpose(2, 0, 1)).min() > _SQUARE_CLEAR:
                break
        obstacles.append(o)
    return World._of_convex((0.0, 0.0, side, side), obstacles, name="square")


def s_corridor_world(seed=None, gap: float = 1.5, n_walls: int = 3) -> World:
    """A random S-shaped corridor (10 m x 10 m): ``n_walls`` rectangular walls across it,
    each leaving a ``gap`` m opening on alternate sides (the NHP benchmark's family).

    From ``np.random.default_rng(seed)``: each wall's position (evenly spaced, +-0.3 m) and
    thickness (0.2-0.5 m), which side the first opening is on, and whether the walls run
    across x or across y. A robot starting in a corner winds through every opening.
    Not in ``WORLDS``: a family, not one layout.
    """
    rng = np.random.default_rng(seed)
    first = int(rng.integers(2))
    walls = []
    for i in range(n_walls):
        c = 10.0 * (i + 1) / (n_walls + 1) + rng.uniform(-0.3, 0.3)
        t = rng.uniform(0.2, 0.5)
        a, b = (0.0, 10.0 - gap) if (i + first) % 2 == 0 else (gap, 10.0)
        walls.append(_rect(a, c - t / 2, b, c + t / 2))
    if rng.random() < 0.5:  # walls across y instead: mirror in the diagonal (reversed to stay CCW)
        walls = [[(y, x) for x, y in w][::-1] for w in walls]
    return World((0.0, 0.0, 10.0, 10.0), walls, name="s_corridor")


WORLDS: dict[str, Callable[[Any], World]] = {
    "empty": _empty,
    "corridor": _corridor,
    "maze": _maze,
    "bugtrap": _bugtrap,
    "forest": _forest,
    "random": _random,
}


_NAMED: dict[str, World] = {}


def is_shared_layout(world: World) -> bool:
    """True for the one ``World`` a named fixed layout has per process (``make_world(name)``): its
    cached tables serve every env on it, so filling them whole pays off."""
    return world.name is not None and _NAMED.get(world.name) is world


def make_world(spec: Any, np_random=None) -> World:
    """A :class:`World` from a name in ``WORLDS``, a ``World``, or a ``World.to_dict()`` dict."""
    if isinstance(spec, World):
        return spec
    if isinstance(spec, str):
        if spec not in WORLDS:
            raise ValueError(f"world: unknown world name {spec!r}; known: {sorted(WORLDS)}")
        if spec == "random":
            return WORLDS[spec](np_random)
        # a named layout is fixed: one World per process, so every env shares its cached tables
        # (clearance grid, collision checker, lidar tables, distance rows)
        if spec not in _NAMED:
            _NAMED[spec] = WORLDS[spec](np_random)
        return _NAMED[spec]
    if isinstance(spec, dict):
        try:
            return World.from_dict(spec)
        except ValueError as exc:  # name the argument, whichever field of the dict was bad
            msg = str(exc)
            raise ValueError(msg if msg.startswith("world") else f"world: {msg}") from None
    raise ValueError(f"world: expected a name, a World or a dict, got {type(spec).__name__}")
