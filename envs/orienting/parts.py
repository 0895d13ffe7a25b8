"""Planar parts: what a valid part is, a library of named parts, and random simple polygons.

Every part is an ``(n, 2)`` array of vertices in the part frame (CCW), in the conventions of
``envs.orienting``. The named parts are the lecture's and Goldberg's usual examples; their
optimal push-plan lengths (Goldberg's algorithm) are: square 1, rectangle 2, triangle 1,
right-triangle 3.
"""

from __future__ import annotations

import argparse

import numpy as np
import shapely
from shapely.geometry import Polygon

from envs.common.angles import TWO_PI
from envs.common.geometry import validate_polygon
from envs.common.jit import njit

__all__ = ["PARTS", "validate_part", "part_centroid", "random_part", "add_part_argument", "named_part"]


def _regular(n: int, radius: float = 1.0, phase: float = 0.0) -> np.ndarray:
    a = phase + TWO_PI * np.arange(n) / n
    return np.column_stack([radius * np.cos(a), radius * np.sin(a)])


#: Named parts: vertex arrays in the part frame, CCW, roughly unit size.
PARTS: dict[str, np.ndarray] = {
    "square": np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]),
    "rectangle": np.array([[-1.0, -0.5], [1.0, -0.5], [1.0, 0.5], [-1.0, 0.5]]),  # 2:1
    "triangle": _regular(3, radius=0.6, phase=np.pi / 2),  # equilateral
    "right-triangle": np.array([[0.0, 0.0], [0.3, 0.0], [0.0, 0.4]]) * 3.0,  # 3-4-5
    "pentagon": np.array([[0.0, -0.6], [0.7, -0.3], [0.55, 0.45], [-0.2, 0.65], [-0.65, 0.0]]),  # irregular
    "hexagon": _regular(6, radius=0.6),  # regular
    "L": np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.35], [0.35, 0.35], [0.35, 1.4], [0.0, 1.4]]) - [0.4, 0.6],
    "T": np.array(
        [[-0.15, -0.6], [0.15, -0.6], [0.15, 0.3], [0.6, 0.3], [0.6, 0.6], [-0.6, 0.6], [-0.6, 0.3], [-0.15, 0.3]]
    ),
}


def validate_part(vertices, com=None, name: str = "vertices"):
    """Check a part and return ``(vertices, com)`` as float arrays, vertices CCW.

    Raises ``ValueError`` naming ``name`` (or ``com``) for fewer than 3 vertices, NaN/inf,
    zero area or all collinear, self-intersection, a com that is not one finite ``(x, y)``
    pair, or a com not strictly inside the hull. Repeated consecutive vertices (and a closing
    repeat of the first) are dropped. The com defaults to the polygon's centroid
    (``part_centroid``).
    """
    v = validate_polygon(vertices, name)
    poly = Polygon(v)
    if com is None:
        return v, part_centroid(v)
    try:
        c = np.asarray(com, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"com must be an (x, y) pair, got {com!r}") from None
    # the shape is checked as given: [[x, y]] is a slip, not a point
    if c.shape != (2,) or not np.all(np.isfinite(c)):
        raise ValueError(f"com must be a finite (x, y) pair, got {com!r}")
    hull = poly.convex_hull
    scale = float(np.max(np.ptp(v, axis=0)))
    point = shapely.Point(c)
    if not hull.contains(point) or hull.exterior.distance(point) <= 1e-12 * scale:
        raise ValueError(f"com {tuple(c)} must lie strictly inside the part's convex hull")
    return v, c


@njit
def _centroid_kernel(v):
    # GEOS's Centroid of a polygon's shell, operation for operation: the triangles from the
    # ring's first point, each weighted by twice its signed area (their common sign cancels)
    n = v.shape[0]
    x0, y0 = v[0, 0], v[0, 1]
    cx = cy = area2 = 0.0
    for i in range(n):
        x1, y1 = v[i, 0], v[i, 1]
        x2, y2 = v[(i + 1) % n, 0], v[(i + 1) % n, 1]
        a2 = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
        cx += a2 * (x0 + x1 + x2)
        cy += a2 * (y0 + y1 + y2)
        area2 += a2
    out = np.empty(2)
    out[0], out[1] = cx / 3 / area2, cy / 3 / area2
    return out


def part_centroid(vertices: np.ndarray) -> np.ndarray:
    """The centroid of a valid polygon (``validate_part``'s vertices, a float ``(n, 2)``
    array), as ``validate_part`` takes it for the com: the floats of GEOS's
    (``shapely.centroid``; tested), compiled, where shapely's round trip was a twentieth of a
    random part's model in the vector env's pool (``benchmarks/bench_vector.py``, random
    parts). Nothing is checked."""
    return _centroid_kernel(vertices)


def random_part(
    np_random: np.random.Generator, n_vertices: int | None = None, min_vertices: int = 3, max_vertices: int = 10
) -> np.ndarray:
    """A random simple polygon (CCW) drawn from ``np_random``.

    A star-shaped polygon about the origin: sorted random angles with every gap below pi
    (so the origin sees every edge and the polygon is simple) and radii in [0.4, 1.0].
    About half the draws are convex (the convex hull of the same points would be): those
    are kept as drawn, so both convex and non-convex parts appear.

    Valid by construction: the gaps are at least 0.05 rad and the radii at least 0.4 (no
    repeated vertices), the angles increase (CCW), the polygon is star-shaped about the
    origin (simple) and its area exceeds 0.25. So ``validate_part(v)`` is
    ``(v, part_centroid(v))`` with the same floats (tested), and the model builders may take
    ``(v, part_centroid(v))`` with ``checked=True`` (``radius_function``), unchecked.
    """
    if n_vertices is None:
        n_vertices = int(np_random.integers(min_vertices, max_vertices + 1))
    if n_vertices < 3:
        raise ValueError(f"n_vertices must be >= 3, got {n_vertices}")
    # compiled between the draws (a fifth of a random part's model in the vector env's pool was
    # about twenty small numpy calls: benchmarks/bench_vector.py, random parts), the floats and
    # draws of the numpy expressions they replaced:
    #   gaps = np_random.uniform(0.3, 1.0, size=n); gaps = gaps / gaps.sum() * TWO_PI
    #   rejected when gaps.max() >= 0.9 * np.pi or gaps.min() < 0.05, else
    #   angles = np_random.uniform(0.0, TWO_PI) + gaps.cumsum()
    #   radii = np_random.uniform(0.4, 1.0, size=n); x, y = radii * np.cos(angles), radii * np.sin(angles)
    #   area = 0.5 * float((x * y1 - x1 * y).sum())  (x1, y1: shifted by one vertex)
    # uniform(lo, hi) is lo + (hi - lo) * random(), one double each, as numpy's Generator draws it;
    # numpy's sum is pairwise (_pairwise_sum), its float64 sine and cosine are the C library's,
    # as numba's are (the same floats: tests/test_orienting.py)
    while True:
        cum = _gap_angles(np_random.random(n_vertices))
        if cum is None:  # a gap of at least 0.9 pi or below 0.05 rad
            continue
        v, area = _star_vertices(np_random.random(n_vertices + 1), cum)
        if area > 0.25:  # not a sliver: a solid, pushable body
            return v


@njit
def _pairwise_sum(a):
    # np.add.reduce's floats over a contiguous float64 array: numpy's pairwise_sum from the
    # identity 0.0, a block of up to 128 items summed by _block, a longer run as the sum of its
    # halves (cut at a multiple of 8), here without recursion (numba caches no recursive kernel)
    n = a.shape[0]
    if n <= 128:
        return 0.0 + _block(a, 0, n)
    los, ns, stage, left = np.empty(64, np.int64), np.empty(64, np.int64), np.empty(64, np.int64), np.empty(64)
    top, out = 0, 0.0
    los[0], ns[0], stage[0] = 0, n, 0
    while top >= 0:  # the halving tree depth first, each run's halves added once both are summed
        lo, m = los[top], ns[top]
        if m <= 128:
            out = _block(a, lo, m)
            top -= 1
            continue
        half = m // 2
        half -= half % 8
        if stage[top] == 0:
            stage[top] = 1
            top += 1
            los[top], ns[top], stage[top] = lo, half, 0
        elif stage[top] == 1:
            left[top], stage[top] = out, 2
            top += 1
            los[top], ns[top], stage[top] = lo + half, m - half, 0
        else:
            out = left[top] + out
            top -= 1
    return 0.0 + out


@njit
def _block(a, lo, n):
    # numpy's pairwise_sum of n <= 128 items from a[lo]: a plain loop below 8, else eight
    # accumulators, their sum in pairs, then the rest
    if n < 8:
        res = 0.0
        for i in range(lo, lo + n):
            res += a[i]
        return res
    r = a[lo : lo + 8].copy()
    i = 8
    while i < n - n % 8:
        for j in range(8):
            r[j] += a[lo + i + j]
        i += 8
    res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
    while i < n:
        res += a[lo + i]
        i += 1
    return res


@njit
def _gap_angles(u):
    """The gaps ``uniform(0.3, 1.0)`` of the doubles ``u``, normalised to a turn, cumulated; None
    where a normalised gap is at least ``0.9 * pi`` or below 0.05."""
    n = u.shape[0]
    gaps = np.empty(n)
    for i in range(n):
        gaps[i] = 0.3 + (1.0 - 0.3) * u[i]
    total = _pairwise_sum(gaps)
    out = np.empty(n)
    acc = 0.0
    for i in range(n):
        g = gaps[i] / total * TWO_PI
        if g >= 0.9 * np.pi or g < 0.05:
            return None
        acc = g if i == 0 else acc + g
        out[i] = acc
    return out


@njit
def _star_vertices(u, cum):
    """The vertices at angles ``uniform(0, TWO_PI) + cum`` and radii ``uniform(0.4, 1.0)`` (the
    doubles ``u``: the start, then one per vertex), and their shoelace area."""
    n = cum.shape[0]
    start = 0.0 + (TWO_PI - 0.0) * u[0]
    v = np.empty((n, 2))
    for i in range(n):
        r = 0.4 + (1.0 - 0.4) * u[i + 1]
        a = start + cum[i]
        v[i, 0], v[i, 1] = r * np.cos(a), r * np.sin(a)
    terms = np.empty(n)
    for i in range(n):
        j = (i + 1) % n
        terms[i] = v[i, 0] * v[j, 1] - v[j, 0] * v[i, 1]
    return v, 0.5 * _pairwise_sum(terms)


def add_part_argument(parser: argparse.ArgumentParser, default: str) -> None:
    """``--part NAME``: a part of ``PARTS`` (checked by ``named_part``)."""
    parser.add_argument("--part", default=default, help=f"one of {sorted(PARTS)}")


def named_part(parser: argparse.ArgumentParser, name: str):
    """The vertices of the named part, or the parser's usage error ``unknown part``."""
    if name not in PARTS:
        parser.error(f"unknown part {name!r}; choose from {sorted(PARTS)}")
    return PARTS[name]
