"""A library of named planar parts and a generator of random simple polygons.

Every part is an ``(n, 2)`` array of vertices in the part frame (CCW), in the conventions of
``envs.orienting``. The named parts are the lecture's and Goldberg's usual examples; their
optimal push-plan lengths (Goldberg's algorithm) are: square 1, rectangle 2, triangle 1,
right-triangle 3.
"""

from __future__ import annotations

import numpy as np


def _regular(n: int, radius: float = 1.0, phase: float = 0.0) -> np.ndarray:
    a = phase + 2.0 * np.pi * np.arange(n) / n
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
    "T": np.array([[-0.15, -0.6], [0.15, -0.6], [0.15, 0.3], [0.6, 0.3], [0.6, 0.6], [-0.6, 0.6],
                   [-0.6, 0.3], [-0.15, 0.3]]),
}


def random_part(np_random: np.random.Generator, n_vertices: int | None = None,
                min_vertices: int = 3, max_vertices: int = 10) -> np.ndarray:
    """A random simple polygon (CCW) drawn from ``np_random``.

    A star-shaped polygon about the origin: sorted random angles with every gap below pi
    (so the origin sees every edge and the polygon is simple) and radii in [0.4, 1.0].
    About half the draws are convex (the convex hull of the same points would be): those
    are kept as drawn, so both convex and non-convex parts appear.
    """
    if n_vertices is None:
        n_vertices = int(np_random.integers(min_vertices, max_vertices + 1))
    if n_vertices < 3:
        raise ValueError(f"n_vertices must be >= 3, got {n_vertices}")
    while True:
        gaps = np_random.uniform(0.3, 1.0, size=n_vertices)
        gaps = gaps / gaps.sum() * 2.0 * np.pi
        if gaps.max() >= 0.9 * np.pi or gaps.min() < 0.05:
            continue
        angles = np_random.uniform(0.0, 2.0 * np.pi) + np.cumsum(gaps)
        radii = np_random.uniform(0.4, 1.0, size=n_vertices)
        v = np.column_stack([radii * np.cos(angles), radii * np.sin(angles)])
        # reject slivers: a part must be a solid, pushable body
        x, y = v[:, 0], v[:, 1]
        area = 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
        if area > 0.25:
            return v
