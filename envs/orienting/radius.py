"""Radius and diameter functions of a planar part: the potentials of pushing and squeezing.

Mason, *Mechanics of Manipulation*; Goldberg 1993, "Orienting polygonal parts without
sensors". With the part's centre of mass ``com`` and its convex hull (a pusher only ever
touches the hull):

- radius function ``r(phi) = max_v (v - com) . (cos phi, sin phi)`` over hull vertices ``v``:
  the distance from the com to the supporting line whose outward normal is ``phi``;
- diameter function ``d(phi) = r(phi) + r(phi + pi)``: the width between parallel jaws.

Both are exact, not sampled: ``r`` (and ``d``) is a piecewise sinusoid ``w_k . u(phi)`` with
breakpoints at hull-edge normals, so its minima are edge normals whose foot from the com lies
inside the edge and its maxima are vertex directions inside their normal cones, both in
closed form (``PiecewiseSinusoid.extrema``). ``envs.orienting.transfer`` builds the push and squeeze
functions from these extrema.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from envs.common.angles import TWO_PI, wrap_2pi, wrap_2pi_kernel
from envs.common.geometry import convex_hull_cycle
from envs.common.jit import njit
from envs.orienting.parts import validate_part

__all__ = ["PiecewiseSinusoid", "radius_function", "diameter_function"]

# Relative tolerance of the extremum classification: far below any physically meaningful
# angle, far above floating-point noise of cos/sin vertex coordinates.
_EXTREMUM_TOL = 1e-12


@dataclass(frozen=True, eq=False)
class PiecewiseSinusoid:
    """``f(phi) = w_k . (cos phi, sin phi)`` for ``phi`` in ``[b_k, b_{k+1})``, 2*pi-periodic.

    ``breaks`` sorted in ``[0, 2*pi)``; ``weights[k]`` is the vector of the piece starting
    at ``breaks[k]``. Calling it evaluates ``f`` (vectorised over ``phi``).
    """

    breaks: np.ndarray
    weights: np.ndarray

    def __call__(self, phi):
        phi = np.asarray(phi, dtype=float)
        p = np.mod(phi, TWO_PI)
        k = np.searchsorted(self.breaks, p, side="right") - 1  # -1 wraps to the last piece
        w = self.weights[k]
        return w[..., 0] * np.cos(phi) + w[..., 1] * np.sin(phi)

    def on_grid(self, n: int) -> np.ndarray:
        """``self(2*pi*arange(n)/n)``, the same floats, from the grid's cosines and sines kept
        per ``n`` and a compiled look-up (``envs.orienting.part_model.PartModel.build``'s
        observation half: numpy's calls were a twentieth of a random part's model in the vector
        env's pool, ``benchmarks/bench_vector.py``, random parts)."""
        grid = _GRIDS.get(n)
        if grid is None:
            phi = TWO_PI * np.arange(n) / n
            grid = (np.mod(phi, TWO_PI), np.cos(phi), np.sin(phi))
            for a in grid:
                a.flags.writeable = False
            _GRIDS[n] = grid
        return _on_grid(self.breaks, self.weights, *grid)

    def extrema(self):
        """Exact (minima, maxima) in ``[0, 2*pi)``, each sorted.

        ``f`` is a support function (of the hull, or of the difference body for ``d``), so its
        derivative only jumps upward at breakpoints: breakpoints can be minima, never maxima,
        and a maximum is the peak ``angle(w_k)`` of a piece, which lies inside that piece
        exactly when the derivative is positive at its start and negative at its end.
        """
        b = self.breaks
        w = self.weights
        # compiled, the floats of the numpy expressions this replaced but numpy's arctan2 (numpy's
        # float64 sine and cosine are the C library's, as numba's are; its arctan2 is not)
        minima, wy, wx = _extremum_masks(b, w, _EXTREMUM_TOL)
        return minima, _wrapped_sorted(np.arctan2(wy, wx))


@njit
def _extremum_masks(b, w, rel):
    """``extrema``' classification: ``(minima, wy, wx)``, the breaks where the derivative jumps
    from below ``-tol`` to above ``tol`` (sorted) and the weights' columns (of ``w``'s rows) of
    the pieces rising at their start and falling at their end, from the breaks' sines and
    cosines (``np.sin(b)``, ``np.cos(b)``'s floats; piece ``k`` ends at ``b[k + 1]``,
    cyclically). The derivative of ``w . u(phi)`` is ``-w_x sin(phi) + w_y cos(phi)``, the
    operations of the numpy expressions this replaced (a fifth of a random part's model in the
    vector env's pool, ``benchmarks/bench_vector.py``, random parts)."""
    n = b.shape[0]
    sb, cb = np.sin(b), np.cos(b)
    scale2 = 0.0
    for k in range(n):
        scale2 = max(scale2, w[k, 0] * w[k, 0] + w[k, 1] * w[k, 1])
    tol = rel * np.sqrt(scale2)
    is_min = np.zeros(n, np.bool_)
    peak = np.zeros(n, np.bool_)
    count = n_peaks = 0
    for k in range(n):
        p, q = (k - 1) % n, (k + 1) % n
        d_right = -w[k, 0] * sb[k] + w[k, 1] * cb[k]  # at the start of piece k, from piece k
        d_left = -w[p, 0] * sb[k] + w[p, 1] * cb[k]  # at b_k, from piece k-1
        d_end = -w[k, 0] * sb[q] + w[k, 1] * cb[q]  # at the end of piece k, from piece k
        is_min[k] = d_left < -tol and d_right > tol
        peak[k] = d_right > tol and d_end < -tol
        count += is_min[k]
        n_peaks += peak[k]
    minima = np.empty(count)
    wy, wx = np.empty(n_peaks), np.empty(n_peaks)
    i = j = 0
    for k in range(n):
        if is_min[k]:
            minima[i] = b[k]
            i += 1
        if peak[k]:
            wy[j], wx[j] = w[k, 1], w[k, 0]
            j += 1
    return np.sort(minima), wy, wx


@njit
def _wrapped_sorted(a):
    """``np.sort(wrap_2pi(a))`` of a float array."""
    out = np.empty(a.shape[0])
    for i in range(a.shape[0]):
        out[i] = wrap_2pi_kernel(a[i])
    return np.sort(out)


# n -> (the grid's angles reduced as __call__ reduces them, their cosines, their sines)
_GRIDS: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}


@njit
def _on_grid(breaks, weights, p, c, s):
    # __call__'s piece (searchsorted right, less one; -1 the last piece) and w . (cos, sin)
    out = np.empty(p.shape[0])
    for i in range(p.shape[0]):
        k = np.searchsorted(breaks, p[i], side="right") - 1
        if k < 0:
            k = breaks.shape[0] - 1
        out[i] = weights[k, 0] * c[i] + weights[k, 1] * s[i]
    return out


def _radius_of_hull(hull: np.ndarray, com: np.ndarray) -> PiecewiseSinusoid:
    """r(phi) for the hull's vertices (CCW) relative to the com: vertex i supports its normal
    cone, which runs from the normal of edge (i-1, i) to the normal of edge (i, i+1)."""
    # numpy's expressions' floats, numpy's arctan2 on the edges' columns as they had them
    # (benchmarks/bench_vector.py, random parts: a sixth of a random part's model)
    nxt, edge = _hull_edges(hull, com)  # edge i: v_i -> v_{i+1}
    # The piece starting at the normal of edge i (outward for CCW) is supported by vertex i+1.
    return PiecewiseSinusoid(*_pieces(np.arctan2(edge[:, 1], edge[:, 0]), nxt))


@njit
def _hull_edges(hull, com):
    """``(nxt, edge)``: ``rel = hull - com`` shifted by one vertex, and ``nxt - rel``."""
    n = hull.shape[0]
    nxt = np.empty((n, 2))
    edge = np.empty((n, 2))
    for i in range(n):
        j = (i + 1) % n
        x0, y0 = hull[i, 0] - com[0], hull[i, 1] - com[1]
        x1, y1 = hull[j, 0] - com[0], hull[j, 1] - com[1]
        nxt[i, 0], nxt[i, 1] = x1, y1
        edge[i, 0], edge[i, 1] = x1 - x0, y1 - y0
    return nxt, edge


@njit
def _pieces(angle, nxt):
    """The breaks ``wrap_2pi(angle - pi / 2)`` sorted and the rows of ``nxt`` in their order."""
    n = angle.shape[0]
    normal = np.empty(n)
    for i in range(n):
        normal[i] = wrap_2pi_kernel(angle[i] - np.pi / 2)
    order = np.argsort(normal)
    weights = np.empty((n, 2))
    for i in range(n):
        weights[i, 0], weights[i, 1] = nxt[order[i], 0], nxt[order[i], 1]
    return normal[order], weights


def _diameter_of(r: PiecewiseSinusoid) -> PiecewiseSinusoid:
    """d(phi) = r(phi) + r(phi + pi): breakpoints of both terms, weights w(phi) - w(phi + pi)."""
    breaks = np.sort(np.concatenate([r.breaks, wrap_2pi(r.breaks - np.pi)]))
    # parallel edges give (numerically) shared breakpoints: merge them
    keep = np.append(True, np.diff(breaks) > _EXTREMUM_TOL * TWO_PI)
    breaks = breaks[keep]
    if len(breaks) > 1 and breaks[0] + TWO_PI - breaks[-1] <= _EXTREMUM_TOL * TWO_PI:
        breaks = breaks[:-1]
    # Evaluate the supporting vertex of each piece at its midpoint (robust to shared breaks).
    mids = breaks + np.diff(np.append(breaks, breaks[0] + TWO_PI)) / 2.0

    def support(phi):
        k = np.searchsorted(r.breaks, np.mod(phi, TWO_PI), side="right") - 1
        return r.weights[k]

    weights = support(mids) - support(mids + np.pi)
    return PiecewiseSinusoid(breaks, weights)


def radius_function(vertices, com=None, *, checked: bool = False) -> PiecewiseSinusoid:
    """``r(phi)``: distance from the com to the supporting line with outward normal ``phi``.

    Returns a callable vectorised over ``phi`` (numpy arrays in, arrays out). The part is
    checked by ``validate_part`` (``ValueError`` naming ``vertices`` or ``com``), unless
    ``checked=True``: the caller guarantees that ``(vertices, com)`` are ``validate_part``'s
    outputs (float arrays, CCW, the com given), as ``resolve_part`` returns them or
    ``random_part`` draws them (with ``part_centroid``); they are then used as they are, so
    a part is validated once however many functions are built from it.
    """
    if checked:
        if com is None:
            raise ValueError("com: checked=True takes the com validate_part returned, got None")
        v, c = vertices, com
    else:
        v, c = validate_part(vertices, com)
    return _radius_of_hull(convex_hull_cycle(v), c)  # convex_hull's cycle: the same pieces


def diameter_function(vertices, com=None, *, checked: bool = False) -> PiecewiseSinusoid:
    """``d(phi) = r(phi) + r(phi + pi)``: the part's width between parallel jaws at ``phi``
    (``checked`` as ``radius_function``'s)."""
    return _diameter_of(radius_function(vertices, com, checked=checked))
