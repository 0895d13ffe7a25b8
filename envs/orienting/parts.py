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
    while True:
        gaps = np_random.uniform(0.3, 1.0, size=n_vertices)
        gaps = gaps / gaps.sum() * TWO_PI
        if gaps.max() >= 0.9 * np.pi or gaps.min() < 0.05:
            continue
        angles = np_random.uniform(0.0, TWO_PI) + gaps.cumsum()
        radii = np_random.uniform(0.4, 1.0, size=n_vertices)
        x, y = radii * np.cos(angles), radii * np.sin(angles)
        # reject slivers: a part must be a solid, pushable body (the shoelace over x, y and
        # their shift by one vertex; slices, not np.roll, which took a tenth of a random
        # part's model in the vector env's pool: benchmarks/bench_vector.py, random parts)
        x1, y1 = np.concatenate((x[1:], x[:1])), np.concatenate((y[1:], y[:1]))
        area = 0.5 * float((x * y1 - x1 * y).sum())
        if area > 0.25:
            v = np.empty((n_vertices, 2))  # np.column_stack([x, y]), without its checks
            v[:, 0], v[:, 1] = x, y
            return v


def add_part_argument(parser: argparse.ArgumentParser, default: str) -> None:
    """``--part NAME``: a part of ``PARTS`` (checked by ``named_part``)."""
    parser.add_argument("--part", default=default, help=f"one of {sorted(PARTS)}")


def named_part(parser: argparse.ArgumentParser, name: str):
    """The vertices of the named part, or the parser's usage error ``unknown part``."""
    if name not in PARTS:
        parser.error(f"unknown part {name!r}; choose from {sorted(PARTS)}")
    return PARTS[name]
