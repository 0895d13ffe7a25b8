"""Planar polygon geometry shared by every model: validation, convex hulls, convex pieces.

The bottom layer of the package (geometry -> models -> envs -> baselines): parts
(``envs.orienting``), obstacles and footprints (``envs.navigation.worlds``, ``envs.navigation.cspace``,
``envs.unicycle``) and the physics bodies (``envs.orienting.push_physics``) all go through these few
functions, built on shapely/GEOS, so that "a valid polygon" means the same everywhere.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.geometry.polygon import orient

from envs.common.jit import njit

__all__ = ["validate_polygon", "convex_hull", "convex_hull_cycle", "convex_decomposition", "is_convex_polygon"]

# Relative tolerances: a part may be millimetres or kilometres across.
_REL_AREA = 1e-12
_REL_LENGTH = 1e-12


def validate_polygon(vertices: Any, name: str = "polygon") -> np.ndarray:
    """Return ``vertices`` as a CCW ``(k, 2)`` float array, or raise ``ValueError`` naming ``name``.

    A valid polygon has at least three finite vertices, is simple (does not intersect itself)
    and has positive area; either winding is accepted. Repeated consecutive vertices (and a
    closing copy of the first) are dropped: their zero-length edges would have no normal.
    """
    try:
        v = np.asarray(vertices, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: vertices must be a sequence of (x, y) pairs ({exc})") from None
    if v.ndim != 2 or v.shape[1] != 2:
        raise ValueError(f"{name}: vertices must have shape (k, 2), got {v.shape}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{name}: vertices must be finite, got NaN or infinite coordinates")
    if len(v) > 1:
        scale = max(float(np.abs(v).max()), 1e-300)
        dv = np.diff(v, axis=0, prepend=v[-1:])  # v[i] - v[i-1], cyclically
        keep = np.hypot(dv[:, 0], dv[:, 1]) > _REL_LENGTH * scale
        v = v[keep] if keep.any() else v[:1]
    if len(v) < 3:
        raise ValueError(f"{name}: a polygon needs at least 3 distinct vertices, got {len(v)}")
    d = v - v[0]
    far = d[int(np.argmax(d[:, 0] ** 2 + d[:, 1] ** 2))]
    extent2 = float(far @ far)
    # all vertices on the line through v[0] and the farthest vertex: collinear
    if extent2 == 0.0 or np.abs(d[:, 0] * far[1] - d[:, 1] * far[0]).max() <= _REL_LENGTH * extent2:
        raise ValueError(f"{name}: polygon is degenerate: zero area (its vertices are collinear)")
    poly = Polygon(v)
    if not poly.is_valid:
        reason = shapely.is_valid_reason(poly)
        raise ValueError(f"{name}: polygon is not simple: it self-intersects ({reason})")
    x, y = v[:, 0], v[:, 1]
    area2 = float(x[:-1] @ y[1:] - x[1:] @ y[:-1] + x[-1] * y[0] - x[0] * y[-1])  # shoelace, signed
    if abs(area2) <= 2.0 * _REL_AREA * extent2:
        raise ValueError(f"{name}: polygon is degenerate: zero area ({abs(area2) / 2:g})")
    return v.copy() if area2 > 0 else v[::-1].copy()


def convex_hull(points: Any) -> np.ndarray:
    """CCW ``(k, 2)`` vertices of the convex hull of a point set, without collinear or
    repeated vertices (a zero-width normal cone or a zero-length edge has no meaning for the
    support function and the Cspace transform)."""
    hull = shapely.convex_hull(shapely.multipoints(np.asarray(points, dtype=float).reshape(-1, 2)))
    if hull.geom_type != "Polygon":
        raise ValueError("points: the convex hull is degenerate (the points are collinear)")
    h = np.asarray(orient(hull, 1.0).exterior.coords, dtype=float)  # closed ring
    e = np.diff(np.concatenate((h[-2:-1], h)), axis=0)  # e[i] = h[i] - h[i-1]
    e_prev, e_next = e[:-1], e[1:]
    cross = e_prev[:, 0] * e_next[:, 1] - e_prev[:, 1] * e_next[:, 0]
    scale = np.hypot(e_prev[:, 0], e_prev[:, 1]) * np.hypot(e_next[:, 0], e_next[:, 1])
    return h[:-1][cross > _REL_LENGTH * scale]


@njit
def _turn(p, a, b, c):
    return (p[b, 0] - p[a, 0]) * (p[c, 1] - p[a, 1]) - (p[b, 1] - p[a, 1]) * (p[c, 0] - p[a, 0])


@njit
def _hull_cycle_kernel(p, rel):
    # Andrew's monotone chain (CCW, from the least (x, y); a point on a hull edge is dropped),
    # then convex_hull's own filter of the vertices whose turn is below rel of their edges
    n = p.shape[0]
    n_lower = 0
    order = np.argsort(p[:, 0], kind="mergesort")  # then by y among equal x: insertion sort
    for i in range(1, n):
        j = i
        while j > 0 and p[order[j - 1], 0] == p[order[j], 0] and p[order[j - 1], 1] > p[order[j], 1]:
            order[j - 1], order[j] = order[j], order[j - 1]
            j -= 1
    h = np.empty(2 * n + 1, np.int64)
    k = 0
    for jj in range(2 * n - 1):  # the lower chain left to right, then the upper one back
        i = order[jj] if jj < n else order[2 * n - 2 - jj]
        floor = 2 if jj < n else n_lower + 1
        while k >= floor and _turn(p, h[k - 2], h[k - 1], i) <= 0.0:
            k -= 1
        h[k] = i
        k += 1
        if jj == n - 1:
            n_lower = k
    k -= 1  # the last point is the first
    m = k
    keep = np.zeros(m, np.bool_)
    count = 0
    for i in range(m):
        a, b, c = h[(i - 1) % m], h[i], h[(i + 1) % m]
        ex0, ey0 = p[b, 0] - p[a, 0], p[b, 1] - p[a, 1]
        ex1, ey1 = p[c, 0] - p[b, 0], p[c, 1] - p[b, 1]
        cross = ex0 * ey1 - ey0 * ex1
        keep[i] = cross > rel * (np.hypot(ex0, ey0) * np.hypot(ex1, ey1))
        count += keep[i]
    out = np.empty((count, 2))
    j = 0
    for i in range(m):
        if keep[i]:
            out[j, 0], out[j, 1] = p[h[i], 0], p[h[i], 1]
            j += 1
    return out


def convex_hull_cycle(points: np.ndarray) -> np.ndarray:
    """``convex_hull(points)`` of a float ``(n, 2)`` array, compiled: the same vertices in the
    same cyclic order, starting from the least ``(x, y)`` rather than where GEOS starts (tested).
    Every function of the hull's edges in turn is the same (``envs.orienting.radius``); the
    shapely round trip was a tenth of a random part's model in the vector env's pool
    (``benchmarks/bench_vector.py``, random parts). ``ValueError`` as ``convex_hull``'s when
    the points are collinear."""
    h = _hull_cycle_kernel(np.ascontiguousarray(points, dtype=float).reshape(-1, 2), _REL_LENGTH)
    if len(h) < 3:
        raise ValueError("points: the convex hull is degenerate (the points are collinear)")
    return h


def is_convex_polygon(poly: Polygon) -> bool:
    """True when the shapely polygon equals its convex hull (up to rounding)."""
    return poly.convex_hull.area - poly.area <= 1e-9 * max(poly.area, 1e-300)


def convex_decomposition(vertices: Any) -> list[np.ndarray]:
    """Split a simple polygon into convex pieces (CCW ``(k, 2)`` arrays) covering it exactly.

    Constrained Delaunay triangulation (shapely/GEOS), then Hertel-Mehlhorn merging of
    neighbouring pieces while their union stays convex: convex input returns itself, an L or
    U shape a handful of pieces (at most 4x the optimum), not many triangles.
    """
    poly = orient(Polygon(vertices), 1.0)
    if is_convex_polygon(poly):
        return [np.asarray(poly.exterior.coords, dtype=float)[:-1]]
    pieces = [orient(t, 1.0) for t in shapely.constrained_delaunay_triangles(poly).geoms if t.area > 1e-14 * poly.area]
    merged = True
    while merged:
        merged = False
        for i in range(len(pieces)):
            for j in range(i + 1, len(pieces)):
                if pieces[i].intersection(pieces[j]).length <= 1e-9:  # a point or nothing shared
                    continue
                union = pieces[i].union(pieces[j])
                if isinstance(union, Polygon) and is_convex_polygon(union):
                    pieces[i] = orient(shapely.simplify(union, 0.0), 1.0)
                    del pieces[j]
                    merged = True
                    break
            if merged:
                break
    return [np.asarray(p.exterior.coords, dtype=float)[:-1] for p in pieces]
