"""Radius, diameter, push and squeeze functions of a planar part: the models of sensorless orienting.

This module implements the lecture's parts-orienting mechanics (Mason, *Mechanics of
Manipulation*; Goldberg 1993, "Orienting polygonal parts without sensors") as pure
functions of the part's geometry.

Conventions (binding for the whole package):

- A part is a sequence of >= 3 ``(x, y)`` vertices in the part frame, either winding, forming
  a simple polygon of positive area with finite coordinates. Non-convex parts are allowed:
  a pusher only ever touches the convex hull. The centre of mass ``com`` defaults to the
  area centroid; a given ``com`` must lie strictly inside the convex hull.
- Radius function ``r(phi) = max_v (v - com) . (cos phi, sin phi)`` over hull vertices ``v``:
  the distance from the com to the supporting line whose outward normal is ``phi``.
  Diameter function ``d(phi) = r(phi) + r(phi + pi)``.
- Part orientation ``theta`` is the CCW rotation of the part frame in the world. A square push
  in world direction ``alpha`` (the direction the pusher moves) leaves the part at
  ``theta' = alpha + pi - F(alpha + pi - theta)``: ``alpha + pi - theta`` is the part-frame
  direction of the contact normal, and ``F`` the push function. A squeeze whose jaws close
  along ``alpha`` uses the same formula with the squeeze function.
- Push function: maxima of ``r`` are unstable, minima stable; every orientation in
  ``[u_k, u_{k+1})`` (two consecutive maxima) maps to the minimum between them. The steps are
  half-open so that ``F`` is a right-continuous monotone step function; the choice at the
  maxima themselves only matters on a set of measure zero. Squeeze function: the same from
  ``d`` (period ``pi``).

Everything is exact, not sampled: ``r`` (and ``d``) is a piecewise sinusoid ``w_k . u(phi)``
with breakpoints at hull-edge normals, so its minima are edge normals whose foot from the com
lies inside the edge and its maxima are vertex directions inside their normal cones, both in
closed form. The symmetry period is found from the extremum sets and then imposed exactly,
so a regular polygon keeps its symmetry.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np
import shapely
from shapely.geometry import Polygon

from envs.geometry import convex_hull, validate_polygon

TWO_PI = 2.0 * np.pi
#: Orientations equal within this (radians, modulo the period) are one orientation.
ORIENTATION_TOL = 1e-6
# Relative tolerance of the extremum classification and of the symmetry test: far below any
# physically meaningful angle, far above floating-point noise of cos/sin vertex coordinates.
_EXTREMUM_TOL = 1e-12
_PERIOD_TOL = 1e-9

__all__ = [
    "ORIENTATION_TOL",
    "TransferFunction",
    "Belief",
    "validate_part",
    "convex_hull",
    "radius_function",
    "diameter_function",
    "push_function",
    "squeeze_function",
    "transfer_function",
    "predict_orientation",
    "wrap_angle",
    "goldberg_widths",
]


def _wrap_scalar(a: float) -> float:
    out = a % TWO_PI
    return 0.0 if out >= TWO_PI else out


def wrap_angle(a):
    """Angle(s) reduced to ``[0, 2*pi)``."""
    out = np.mod(a, TWO_PI)
    # np.mod can return exactly 2*pi for tiny negative inputs.
    return np.where(out >= TWO_PI, 0.0, out) if np.ndim(out) else (0.0 if out >= TWO_PI else float(out))


# --------------------------------------------------------------------------- validation


def validate_part(vertices, com=None, name: str = "vertices"):
    """Check a part and return ``(vertices, com)`` as float arrays, vertices CCW.

    Raises ``ValueError`` naming ``name`` (or ``com``) for fewer than 3 vertices, NaN/inf,
    zero area or all collinear, self-intersection, or a com not strictly inside the hull.
    Repeated consecutive vertices (and a closing repeat of the first) are dropped.
    """
    v = validate_polygon(vertices, name)
    poly = Polygon(v)
    if com is None:
        return v, np.array(poly.centroid.coords[0], dtype=float)
    try:
        c = np.asarray(com, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(f"com must be an (x, y) pair, got {com!r}") from None
    if c.shape != (2,) or not np.all(np.isfinite(c)):
        raise ValueError(f"com must be a finite (x, y) pair, got {com!r}")
    hull = poly.convex_hull
    scale = float(np.max(np.ptp(v, axis=0)))
    point = shapely.Point(c)
    if not hull.contains(point) or hull.exterior.distance(point) <= 1e-12 * scale:
        raise ValueError(f"com {tuple(c)} must lie strictly inside the part's convex hull")
    return v, c


# --------------------------------------------------------------------------- piecewise sinusoids


@dataclass(frozen=True)
class _PiecewiseSinusoid:
    """``f(phi) = w_k . (cos phi, sin phi)`` for ``phi`` in ``[b_k, b_{k+1})``, 2*pi-periodic.

    ``breaks`` sorted in ``[0, 2*pi)``; ``weights[k]`` is the vector of the piece starting
    at ``breaks[k]``.
    """

    breaks: np.ndarray
    weights: np.ndarray

    def __call__(self, phi):
        phi = np.asarray(phi, dtype=float)
        p = np.mod(phi, TWO_PI)
        k = np.searchsorted(self.breaks, p, side="right") - 1  # -1 wraps to the last piece
        w = self.weights[k]
        return w[..., 0] * np.cos(phi) + w[..., 1] * np.sin(phi)

    def extrema(self):
        """Exact (minima, maxima) in ``[0, 2*pi)``.

        ``f`` is a support function (of the hull, or of the difference body for ``d``), so its
        derivative only jumps upward at breakpoints: breakpoints can be minima, never maxima,
        and a maximum is the peak ``angle(w_k)`` of a piece, which lies inside that piece
        exactly when the derivative is positive at its start and negative at its end.
        """
        b = self.breaks
        w = self.weights
        w_prev = np.concatenate((w[-1:], w[:-1]))
        b_next = np.concatenate((b[1:], b[:1]))
        # derivative of w . u(phi) is w . (-sin phi, cos phi)
        def deriv(ww, phi):
            return -ww[:, 0] * np.sin(phi) + ww[:, 1] * np.cos(phi)

        scale = np.sqrt((w * w).sum(axis=1).max())
        tol = _EXTREMUM_TOL * scale
        d_right = deriv(w, b)  # at the start of piece k, from piece k
        d_left = deriv(w_prev, b)  # at b_k, from piece k-1
        d_end = deriv(w, b_next)  # at the end of piece k, from piece k
        minima = b[(d_left < -tol) & (d_right > tol)]
        peak = (d_right > tol) & (d_end < -tol)
        maxima = wrap_angle(np.arctan2(w[peak, 1], w[peak, 0]))
        return np.sort(minima), np.sort(np.atleast_1d(maxima))


def _radius_sinusoid(hull_rel: np.ndarray) -> _PiecewiseSinusoid:
    """r(phi) for hull vertices relative to the com (CCW): vertex i supports its normal cone,
    which runs from the normal of edge (i-1, i) to the normal of edge (i, i+1)."""
    nxt = np.concatenate((hull_rel[1:], hull_rel[:1]))
    edge = nxt - hull_rel  # edge i: v_i -> v_{i+1}
    normal = wrap_angle(np.arctan2(edge[:, 1], edge[:, 0]) - np.pi / 2)  # outward for CCW
    # The piece starting at the normal of edge i is supported by vertex i+1.
    order = np.argsort(normal)
    return _PiecewiseSinusoid(normal[order], nxt[order])


def _diameter_sinusoid(r: _PiecewiseSinusoid) -> _PiecewiseSinusoid:
    """d(phi) = r(phi) + r(phi + pi): breakpoints of both terms, weights w(phi) - w(phi + pi)."""
    breaks = np.sort(np.concatenate([r.breaks, wrap_angle(r.breaks - np.pi)]))
    # parallel edges give (numerically) shared breakpoints: merge them
    keep = np.append(True, np.diff(breaks) > _EXTREMUM_TOL * TWO_PI)
    breaks = breaks[keep]
    if len(breaks) > 1 and breaks[0] + TWO_PI - breaks[-1] <= _EXTREMUM_TOL * TWO_PI:
        breaks = breaks[:-1]
    # Evaluate the supporting vertex of each piece at its midpoint (robust to shared breaks).
    mids = (breaks + np.diff(np.append(breaks, breaks[0] + TWO_PI)) / 2.0)
    def support(phi):
        k = np.searchsorted(r.breaks, np.mod(phi, TWO_PI), side="right") - 1
        return r.weights[k]
    weights = support(mids) - support(mids + np.pi)
    return _PiecewiseSinusoid(breaks, weights)


def _prepare(vertices, com):
    v, c = validate_part(vertices, com)
    return _radius_sinusoid(convex_hull(v) - c)


def radius_function(vertices, com=None) -> Callable:
    """``r(phi)``: distance from the com to the supporting line with outward normal ``phi``.

    Returns a callable vectorised over ``phi`` (numpy arrays in, arrays out).
    """
    return _prepare(vertices, com)


def diameter_function(vertices, com=None) -> Callable:
    """``d(phi) = r(phi) + r(phi + pi)``: the part's width between parallel jaws at ``phi``."""
    return _diameter_sinusoid(_prepare(vertices, com))


# --------------------------------------------------------------------------- transfer functions


@dataclass(frozen=True)
class TransferFunction:
    """A push (or squeeze) function: a monotone step function on the lifted line.

    ``F(phi) = stable_k`` for ``phi`` in ``[u_k, u_{k+1})`` and ``F(phi + 2*pi) = F(phi) + 2*pi``;
    with symmetry period ``T`` also ``F(phi + T) = F(phi) + T`` exactly.

    Attributes:
        stable: sorted stable orientations (minima of the potential) in ``[0, 2*pi)``.
        unstable: sorted unstable orientations (maxima) in ``[0, 2*pi)``.
        period: the symmetry period ``T = 2*pi/k`` (smallest with ``F(phi+T) == F(phi)+T``).
        potential: the function whose minima are stable (``r`` for push, ``d`` for squeeze).
        mode: ``"push"`` or ``"squeeze"``.
    """

    stable: np.ndarray
    unstable: np.ndarray
    period: float
    potential: Callable
    mode: str
    # one period's worth, lifted: steps [_u[i], _u[i+1]) map to _s[i]; _u[0] in [0, T)
    _u: np.ndarray
    _s: np.ndarray

    def __post_init__(self):
        # Plain-Python copies for scalar evaluation and for beliefs: for the handful of
        # extrema of a part, bisect on lists is several times faster than numpy calls
        # (benchmarks/bench_push_orient.py), and env.step is the RL hot path.
        M = len(self.stable)
        u0 = float(self.unstable[0])
        # step i over the full turn is [unstable[i], unstable[i+1]); its stable point is
        # stable[(i + c) % M], c = 1 when the first stable point precedes the first unstable
        c = 1 if self.stable[0] < self.unstable[0] else 0
        object.__setattr__(self, "_ulist", [float(x) for x in self._u])
        object.__setattr__(self, "_slist", [float(x) for x in self._s])
        object.__setattr__(self, "_ufull", [float(x) for x in self.unstable] + [u0 + TWO_PI])
        object.__setattr__(self, "_sfull", [float(x) for x in self.stable])
        object.__setattr__(self, "_step_offset", c)
        # steps lifted over three periods, for Goldberg's window search
        T = self.period
        object.__setattr__(self, "_U3list", [u + i * T for i in range(3) for u in self._ulist[:-1]]
                           + [self._ulist[0] + 3 * T])
        object.__setattr__(self, "_S3list", [s + i * T for i in range(3) for s in self._slist])
        # Are distinct stable classes always more than ORIENTATION_TOL apart (modulo T)? Then
        # "one orientation" is decided exactly by class indices, without the tolerance test.
        n = len(self._s)
        gaps = np.diff(np.append(self._s, self._s[0] + self.period)) if n > 1 else np.array([np.inf])
        object.__setattr__(self, "_classes_separated", bool(gaps.min() > 2 * ORIENTATION_TOL))

    @property
    def n_per_period(self) -> int:
        """Stable orientations per symmetry period."""
        return len(self._s)

    def scalar(self, phi: float) -> float:
        """``F(phi)`` for one float (same values as ``__call__``)."""
        T = self.period
        u = self._ulist
        q = math.floor((phi - u[0]) / T)
        p = phi - q * T
        k = bisect.bisect_right(u, p) - 1
        k = 0 if k < 0 else (len(self._slist) - 1 if k >= len(self._slist) else k)
        return self._slist[k] + q * T

    def step_index(self, phi: float) -> int:
        """Index into ``stable`` of the orientation the contact normal ``phi`` goes to."""
        uf = self._ufull
        p = (phi - uf[0]) % TWO_PI + uf[0]
        i = bisect.bisect_right(uf, p) - 1
        M = len(self._sfull)
        i = 0 if i < 0 else (M - 1 if i >= M else i)
        return (i + self._step_offset) % M

    def __call__(self, phi):
        phi = np.asarray(phi, dtype=float)
        T = self.period
        q = np.floor((phi - self._u[0]) / T)
        p = phi - q * T
        # floating guard: p must lie in [u0, u0 + T)
        # p lies in [u_0, u_0 + T) up to rounding; the guards keep k a valid step index
        k = np.minimum(np.maximum(np.searchsorted(self._u, p, side="right") - 1, 0), len(self._s) - 1)
        return self._s[k] + q * T

    @property
    def steps(self) -> np.ndarray:
        """``(m, 3)`` rows ``(u_k, u_{k+1}, s_k)`` over one full turn, lifted, u_0 in [0, T)."""
        reps = int(round(TWO_PI / self.period))
        m = len(self._s)
        u = np.concatenate([self._u[:-1] + i * self.period for i in range(reps)] + [[self._u[0] + TWO_PI]])
        s = np.concatenate([self._s + i * self.period for i in range(reps)])
        return np.column_stack([u[:-1], u[1:], s]) if m else np.zeros((0, 3))

    @property
    def step_widths(self) -> np.ndarray:
        """Widths of the steps over one period."""
        return np.diff(self._u)

    def apply(self, theta, alpha):
        """World orientation(s) after a push (squeeze) along ``alpha`` from ``theta``.

        ``theta' = alpha + pi - F(alpha + pi - theta)``, in ``[0, 2*pi)``.
        """
        if isinstance(theta, float) and isinstance(alpha, float):
            out = (alpha + math.pi - self.scalar(alpha + math.pi - theta)) % TWO_PI
            return 0.0 if out >= TWO_PI else out
        return wrap_angle(alpha + np.pi - self(alpha + np.pi - np.asarray(theta, dtype=float)))


def _find_period(stable: np.ndarray, unstable: np.ndarray, base: int) -> int:
    """Largest k (a multiple of ``base``) such that both extremum sets are invariant under a
    rotation by 2*pi/k. The transfer function depends only on these sets, so this is the
    exact symmetry of F. k must divide the number of stable points (orbits have size k)."""
    m = len(stable)
    for k in sorted((k for k in range(base, m + 1, base) if m % k == 0), reverse=True):
        T = TWO_PI / k
        # cheap rejection first: the first stable point's image must be a stable point
        gap = np.abs(np.mod(stable - stable[0] - T + np.pi, TWO_PI) - np.pi).min()
        if gap > _PERIOD_TOL:
            continue
        ok = True
        for pts in (stable, unstable):
            # circular distance from each rotated point to its nearest original point
            dev = np.abs(np.mod((pts + T)[:, None] - pts[None, :] + np.pi, TWO_PI) - np.pi)
            if dev.min(axis=1).max(initial=0.0) > _PERIOD_TOL:
                ok = False
                break
        if ok:
            return k
    return base


def _symmetrise(pts: np.ndarray, k: int) -> np.ndarray:
    """Make a set invariant under rotation by 2*pi/k exactly: each orbit is replaced by its
    mean representative plus multiples of the period (the set is already invariant within
    ``_PERIOD_TOL``, see ``_find_period``)."""
    if k == 1:
        return pts
    T = TWO_PI / k
    n = len(pts) // k
    reps = []
    for p in pts[:n]:
        members = p + np.arange(k) * T
        # deviation of the nearest actual point from each ideal orbit position
        dev = np.mod(pts[None, :] - members[:, None] + np.pi, TWO_PI) - np.pi
        nearest = dev[np.arange(k), np.argmin(np.abs(dev), axis=1)]
        reps.append(p + nearest.mean())
    reps = np.asarray(reps)
    return np.sort(wrap_angle(np.concatenate([reps + i * T for i in range(k)])))


def _transfer(potential: _PiecewiseSinusoid, mode: str, base: int) -> TransferFunction:
    stable, unstable = potential.extrema()
    if len(stable) == 0 or len(stable) != len(unstable):
        # Cannot happen for a com strictly inside the hull (r > 0 has a minimum and a
        # maximum and they alternate); guard against silent garbage.
        raise ValueError("part is degenerate: its potential has no isolated extrema")
    k = _find_period(stable, unstable, base)
    T = TWO_PI / k
    n = len(stable) // k  # extrema per period
    stable = _symmetrise(stable, k)
    unstable = _symmetrise(unstable, k)
    # One period of steps [u_i, u_{i+1}) -> s_i, starting at the first unstable point (< T).
    u = np.append(unstable[:n], unstable[0] + T)
    s_all = np.concatenate([stable, stable + TWO_PI])
    s = s_all[np.searchsorted(s_all, u[:-1], side="right")]  # the stable point after u_i
    return TransferFunction(stable=stable, unstable=unstable, period=T, potential=potential, mode=mode, _u=u, _s=s)


def push_function(vertices, com=None) -> TransferFunction:
    """The push function of a part: every contact-normal direction ``phi`` (part frame) to the
    stable edge normal it rotates to under a square push (Mason; Goldberg 1993)."""
    return _transfer(_prepare(vertices, com), "push", 1)


def squeeze_function(vertices, com=None) -> TransferFunction:
    """The squeeze function: the same construction from the diameter function (period pi)."""
    return _transfer(_diameter_sinusoid(_prepare(vertices, com)), "squeeze", 2)


def transfer_function(vertices, com=None, mode: str = "push") -> TransferFunction:
    """``push_function`` or ``squeeze_function`` by name."""
    if mode == "push":
        return push_function(vertices, com)
    if mode == "squeeze":
        return squeeze_function(vertices, com)
    raise ValueError(f"mode must be 'push' or 'squeeze', got {mode!r}")


def predict_orientation(transfer: TransferFunction, theta, alpha):
    """``theta' = alpha + pi - F(alpha + pi - theta)`` in ``[0, 2*pi)``."""
    return transfer.apply(theta, alpha)


# --------------------------------------------------------------------------- Goldberg's widths

# Image widths must be strictly below the bound; ties within this are treated as failures,
# so a plan never depends on floating-point luck.
_STRICT = 1e-9

def _windows(F: TransferFunction, tau: float) -> list:
    """For each step k of one period, the window ``(u_k, u_{j+1})``: the widest interval
    starting at ``u_k`` whose image is narrower than ``tau`` (``j`` the last index with
    ``s_j - s_k < tau``), as ``(k, j, start, end)`` on the lifted line.

    Plain Python over lists: a part has a handful of stable points, and bisect on lists is
    several times faster than numpy calls at that size (``benchmarks/bench_push_orient.py``
    times ``plan``)."""
    U, S = F._U3list, F._S3list
    bound = tau - _STRICT
    out = []
    for k in range(len(F._slist)):
        j = bisect.bisect_left(S, S[k] + bound) - 1
        out.append((k, j, U[k], U[j + 1]))
    return out


def goldberg_widths(F: TransferFunction) -> np.ndarray:
    """Goldberg (1993): the widths ``Theta_1 .. Theta_n``, ``n`` the shortest plan's length.

    ``Theta_1`` is the widest step; ``Theta_{i+1}`` the widest interval whose image is narrower
    than ``Theta_i``; the sequence ends once an interval of a whole period qualifies. The plan
    itself is built in ``baselines.goldberg``.
    """
    u = F._ulist
    n = len(F._slist)
    widths = [max(b - a for a, b in zip(u, u[1:]))]
    if n == 1:  # one stable orientation per period: a single push orients the part
        return np.array(widths)
    while True:
        wins = _windows(F, widths[-1])
        widths.append(max(end - start for _, _, start, end in wins))
        if any(j - k >= n - 1 for k, j, _, _ in wins):
            # some window holds a whole period: the first push, from the whole circle, lands
            # in an interval narrower than the previous width (the loop's exit, Theta >= T)
            return np.array(widths)
        if widths[-1] <= widths[-2] + _STRICT:
            raise RuntimeError("Goldberg's iteration made no progress (degenerate push function)")
        if len(widths) > 4 * n + 2:
            raise RuntimeError("Goldberg's iteration did not terminate")


# --------------------------------------------------------------------------- beliefs


@dataclass(frozen=True)
class Belief:
    """The possibilistic belief: the set of world orientations still possible.

    Before the first push it is the whole circle (``is_full``); afterwards it is finite. A push
    along ``alpha`` leaves the part on one of its stable edges, at world orientation
    ``alpha + pi - s_j`` for a stable orientation ``s_j`` of the transfer function, so the
    belief is stored exactly as the last push direction ``alpha`` and the indices ``j`` into
    ``transfer.stable``: no rounding accumulates over a plan. ``orientations`` is the sorted
    array in ``[0, 2*pi)``. Success: every possible orientation equal modulo the period within
    ``ORIENTATION_TOL``.
    """

    transfer: TransferFunction
    alpha: float = 0.0
    indices: tuple | None = None

    @classmethod
    def full(cls, transfer: TransferFunction) -> "Belief":
        """The whole circle: nothing is known yet."""
        return cls(transfer, 0.0, None)

    @property
    def period(self) -> float:
        return self.transfer.period

    @property
    def is_full(self) -> bool:
        return self.indices is None

    @property
    def orientations(self) -> np.ndarray | None:
        """Sorted possible world orientations in ``[0, 2*pi)``, or None for the whole circle."""
        if self.indices is None:
            return None
        a = self.alpha + math.pi
        s = self.transfer._sfull
        out = sorted([(a - s[j]) % TWO_PI for j in self.indices])
        if out[-1] >= TWO_PI:  # float % can round a tiny negative up to 2*pi
            out = sorted(x if x < TWO_PI else 0.0 for x in out)
        return np.array(out)

    def push(self, transfer: TransferFunction, alpha: float) -> "Belief":
        """The belief after a push (squeeze) along world direction ``alpha``."""
        if transfer is not self.transfer and not np.array_equal(transfer.stable, self.transfer.stable):
            raise ValueError("transfer must be the function this belief was made with")
        alpha = float(alpha)
        F = self.transfer
        if self.indices is None:
            # every contact normal occurs, so every stable orientation is possible
            return Belief(F, alpha, tuple(range(len(F._sfull))))
        # theta_j = alpha0 + pi - s_j, so the contact normal is alpha + pi - theta_j
        # contact normal of orientation j: d + s_j; its step, as in TransferFunction.step_index
        # (inlined: this is env.step's hot loop)
        uf, s, M, c = F._ufull, F._sfull, len(F._sfull), F._step_offset
        u0 = uf[0]
        base = alpha - self.alpha - u0
        right = bisect.bisect_right
        new = set()
        for j in self.indices:
            i = right(uf, (base + s[j]) % TWO_PI + u0) - 1
            new.add((min(max(i, 0), M - 1) + c) % M)
        return Belief(F, alpha, tuple(sorted(new)))

    def _class_values(self) -> list:
        """Sorted orientations modulo the period, one per stable class, before merging."""
        n = self.transfer.n_per_period
        T = self.period
        a = self.alpha + math.pi
        s = self.transfer._sfull
        return sorted(((a - s[j]) % T) for j in {j % n for j in self.indices})

    def classes(self) -> np.ndarray:
        """Distinct orientations modulo the period, sorted in ``[0, period)``."""
        if self.indices is None:
            raise ValueError("the whole circle has no finite set of classes")
        p = self._class_values()
        T = self.period
        # orientations closer than the tolerance are one orientation
        out = [p[0]]
        for x in p[1:]:
            if x - out[-1] > ORIENTATION_TOL:
                out.append(x)
        if len(out) > 1 and out[0] + T - out[-1] <= ORIENTATION_TOL:
            out.pop()
        return np.array(out)

    def interval_hull(self) -> tuple[float, float]:
        """Goldberg's conservative ``p(Theta)``: the shortest arc ``(start, width)`` holding every
        possible orientation, modulo the period. The whole circle gives ``(0, period)``."""
        if self.indices is None:
            return 0.0, self.period
        c = self.classes()
        if len(c) == 1:
            return float(c[0]), 0.0
        gaps = np.empty(len(c))
        np.subtract(c[1:], c[:-1], out=gaps[:-1])
        gaps[-1] = c[0] + self.period - c[-1]
        i = int(gaps.argmax())  # the largest gap is outside the hull
        start = c[(i + 1) % len(c)]
        return float(start), float(self.period - gaps[i])

    def is_oriented(self) -> bool:
        """Every possible orientation is the same modulo the period (within the tolerance)."""
        if self.indices is None:
            return False
        n = self.transfer.n_per_period
        first = self.indices[0] % n
        if all(j % n == first for j in self.indices):
            return True
        if self.transfer._classes_separated:
            return False
        # distinct classes can still be one orientation within the tolerance: then the gaps
        # between them leave a single gap of nearly a whole period
        p = self._class_values()
        return p[-1] - p[0] <= ORIENTATION_TOL or any(
            b - a >= self.period - ORIENTATION_TOL for a, b in zip(p, p[1:] + [p[0] + self.period])
        )

    def mask(self, n_bins: int, out: np.ndarray | None = None) -> np.ndarray:
        """An ``n_bins`` mask of world orientations: bin b covers ``[2*pi*b/n, 2*pi*(b+1)/n)``.

        Written into ``out[:n_bins]`` when given (the env's observation buffer)."""
        m = np.zeros(n_bins, dtype=np.float32) if out is None else out
        if self.indices is None:
            m[:n_bins] = 1.0
            return m
        m[:n_bins] = 0.0
        s = self.transfer._sfull
        scale = n_bins / TWO_PI
        a = self.alpha + math.pi
        for j in self.indices:
            m[int(((a - s[j]) % TWO_PI) * scale) % n_bins] = 1.0
        return m
