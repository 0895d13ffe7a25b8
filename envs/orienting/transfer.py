"""Push and squeeze functions of a planar part: monotone step functions on the circle.

Mason, *Mechanics of Manipulation*; Goldberg 1993. The potential (radius function ``r`` for a
square push, diameter function ``d`` for a squeeze, ``envs.orienting.radius``) has unstable maxima and
stable minima; every part-frame contact normal in ``[u_k, u_{k+1})`` (two consecutive maxima)
rotates to the minimum between them. The steps are half-open so that ``F`` is a
right-continuous monotone step function; the choice at the maxima themselves only matters on
a set of measure zero. A squeeze function has period ``pi`` at most.

The symmetry period is found from the extremum sets and then imposed exactly, so a regular
polygon keeps its symmetry. A push along world direction ``alpha`` leaves a part at world
orientation ``theta`` at ``theta' = alpha + pi - F(alpha + pi - theta)`` (``apply``).

An angled push, whose pusher moves at an angle ``psi`` from its normal (a fence over a belt, a
pusher sliding along the part), turns the contact force by ``beta = clamp(psi, -atan(mu),
atan(mu))`` (``contact_force_angle``; Lynch and Mason 1996, Peshkin and Sanderson 1988): its push
function ``F_beta`` (``push_function(vertices, com, beta)``) is the same construction from the
radius function's pieces turned by ``-beta``, ``F_0 = F``; ``push_functions`` gives several with
one period, so that a belief can pass between them.

``TransferFunction`` is what the belief (``envs.orienting.belief``) and the planners
(``envs.orienting.optimal_plans``, ``baselines.goldberg``) read: the steps of one period
(``step_starts``, ``step_values``), the stable points as plain floats (``stable_angles``), the
index of the step a contact normal falls in (``step_index``, ``step_indices``,
``next_indices``) and Goldberg's windows (``windows``).
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from envs.common.angles import TWO_PI, mod_2pi_kernel, wrap_2pi, wrap_2pi_float
from envs.common.jit import njit
from envs.orienting.radius import PiecewiseSinusoid, diameter_function, radius_function

__all__ = [
    "ORIENTATION_TOL",
    "WIDTH_MARGIN",
    "TransferFunction",
    "check_beta",
    "contact_force_angle",
    "push_function",
    "push_functions",
    "squeeze_function",
    "transfer_function",
    "predict_orientation",
]

#: Orientations equal within this (radians, modulo the period) are one orientation.
ORIENTATION_TOL = 1e-6
#: Image widths must be below a bound by this margin (radians): ties count as failures, so a
#: plan never depends on floating-point luck.
WIDTH_MARGIN = 1e-9
# Relative tolerance of the symmetry test (see _find_period).
_PERIOD_TOL = 1e-9


@dataclass(frozen=True, eq=False)
class TransferFunction:
    """A push (or squeeze) function: a monotone step function on the lifted line.

    ``F(phi) = step_values[i]`` for ``phi`` in ``[step_starts[i], step_starts[i+1])``, and
    ``F(phi + T) = F(phi) + T`` with ``T`` the symmetry period (so also for ``2*pi``).

    Attributes:
        stable: sorted stable orientations (minima of the potential) in ``[0, 2*pi)``.
        unstable: sorted unstable orientations (maxima) in ``[0, 2*pi)``.
        period: the symmetry period ``T = 2*pi/k`` (smallest with ``F(phi+T) == F(phi)+T``).
        potential: the function whose minima are stable (``r`` for push, ``d`` for squeeze).
        mode: ``"push"`` or ``"squeeze"``.
        step_starts: ``n + 1`` floats, the unstable points of one period lifted:
            ``step_starts[0]`` in ``[0, T)``, ``step_starts[n] = step_starts[0] + T``.
        step_values: ``n`` floats, the stable point of each of those steps.
        beta: the contact force's angle from the pusher's inward normal (0: a square push;
            see ``push_function``).
        radius: the radius function ``r`` the potential was turned from (None: the potential
            is ``r`` itself, or ``d`` for a squeeze); push functions of one part share it.
    """

    stable: np.ndarray
    unstable: np.ndarray
    period: float
    potential: Callable
    mode: str
    step_starts: tuple
    step_values: tuple
    beta: float = 0.0
    radius: Callable | None = None

    # Derived views, computed on first use. Plain-Python lists where scalar code reads them:
    # for the handful of extrema of a part, bisect on lists is several times faster than
    # numpy calls (benchmarks/bench_push_orient.py), and env.step is the RL hot path.

    @cached_property
    def stable_angles(self) -> tuple:
        """``stable`` as a tuple of floats, for scalar loops."""
        return tuple(float(x) for x in self.stable)

    @cached_property
    def _full_turn(self):
        # step i over the full turn is [unstable[i], unstable[i+1]); its stable point is
        # stable[(i + c) % M], c = 1 when the first stable point precedes the first unstable
        c = 1 if self.stable[0] < self.unstable[0] else 0
        ufull = [float(x) for x in self.unstable] + [float(self.unstable[0]) + TWO_PI]
        return ufull, len(self.stable), c

    @cached_property
    def _arrays(self):
        return np.asarray(self.step_starts), np.asarray(self.step_values)

    @cached_property
    def _lifted3(self):
        """Steps lifted over three periods, for Goldberg's window search (``lifted_steps``), and
        the starts as a list."""
        U, S = lifted_steps(np.asarray(self.step_starts), np.asarray(self.step_values), self.period)
        return U, S, U.tolist()

    @cached_property
    def classes_separated(self) -> bool:
        """Distinct stable classes are more than ``2 * ORIENTATION_TOL`` apart (modulo T): then
        "one orientation" is decided exactly by class indices, without the tolerance test."""
        s = self.step_values
        if len(s) < 2:
            return True
        # np.diff(np.append(s, s[0] + period)).min()'s floats over the tuple (a few points; read
        # for every random part's row in the vector env's tables, benchmarks/bench_vector.py)
        return min(b - a for a, b in zip(s, s[1:] + (s[0] + self.period,))) > 2 * ORIENTATION_TOL

    @property
    def n_per_period(self) -> int:
        """Stable orientations per symmetry period."""
        return len(self.step_values)

    def scalar(self, phi: float) -> float:
        """``F(phi)`` for one float (same values as ``__call__``)."""
        T = self.period
        u = self.step_starts
        q = math.floor((phi - u[0]) / T)
        p = phi - q * T
        k = bisect.bisect_right(u, p) - 1
        s = self.step_values
        k = 0 if k < 0 else (len(s) - 1 if k >= len(s) else k)
        return s[k] + q * T

    def __call__(self, phi):
        phi = np.asarray(phi, dtype=float)
        u, s = self._arrays
        T = self.period
        q = np.floor((phi - u[0]) / T)
        p = phi - q * T
        # p lies in [u_0, u_0 + T) up to rounding; the guards keep k a valid step index
        k = np.minimum(np.maximum(np.searchsorted(u, p, side="right") - 1, 0), len(s) - 1)
        return s[k] + q * T

    def step_index(self, phi: float) -> int:
        """Index into ``stable`` of the orientation the contact normal ``phi`` goes to."""
        uf, M, c = self._full_turn
        p = (phi - uf[0]) % TWO_PI + uf[0]
        i = bisect.bisect_right(uf, p) - 1
        i = 0 if i < 0 else (M - 1 if i >= M else i)
        return (i + c) % M

    def step_indices(self, phi) -> np.ndarray:
        """``step_index`` over an array of contact normals (same values)."""
        uf, M, c = self._full_turn
        p = np.mod(np.asarray(phi, dtype=float) - uf[0], TWO_PI) + uf[0]
        i = np.minimum(np.maximum(np.searchsorted(uf, p, side="right") - 1, 0), M - 1)
        return (i + c) % M

    @cached_property
    def memo(self) -> dict:
        """Scratch space of ``envs.orienting.belief.Belief.push``: pushes already made from this function."""
        return {}

    @cached_property
    def _index_map(self) -> tuple:
        # bisect_right(uf, p) -> the stable index of that step: step_index's clamp and offset
        # folded into a table, so a push is a bisect and a lookup per possible orientation
        uf, M, c = self._full_turn
        return tuple((min(max(r - 1, 0), M - 1) + c) % M for r in range(len(uf) + 1))

    @cached_property
    def _one_class(self) -> dict:
        return {}

    def one_class(self, indices: tuple) -> bool:
        """All of ``indices`` (into ``stable``) in one class modulo the period (memoised: a
        part has few reachable index sets)."""
        memo = self._one_class
        try:
            out = memo.get(indices)
        except TypeError:  # a list: not memoised
            memo, out = None, None
        if out is None:
            n = len(self.step_values)
            out = len({j % n for j in indices}) == 1
            if memo is not None:
                if len(memo) >= 1 << 14:
                    memo.clear()
                memo[indices] = out
        return out

    def next_indices(self, shift: float, indices) -> tuple:
        """Sorted distinct ``step_index(shift + stable[j])`` for ``j`` in ``indices``.

        A part resting on stable orientation ``j`` after a push along ``alpha`` has contact
        normal ``shift + stable[j]`` for the next push along ``alpha + shift``: this is one push
        of a belief (``envs.orienting.belief.Belief.push``), the env's hot loop, so it is inlined here.
        """
        uf = self._full_turn[0]
        imap = self._index_map
        s = self.stable_angles
        u0 = uf[0]
        base = shift - u0
        right = bisect.bisect_right
        return tuple(sorted({imap[right(uf, (base + s[j]) % TWO_PI + u0)] for j in indices}))

    def windows(self, tau: float) -> list:
        """Goldberg's windows: for each step ``k`` of one period, ``(k, j, start, end)`` with
        ``(start, end) = (u_k, u_{j+1})`` the widest interval starting at ``u_k`` whose image is
        narrower than ``tau`` (``j`` the last index with ``s_j - s_k < tau - WIDTH_MARGIN``), on
        the lifted line.

        The search is ``window_ends``', which Goldberg's widths (``envs.orienting.optimal_plans``)
        run too."""
        _, S, U = self._lifted3
        ends = window_ends(S, len(self.step_values), tau - WIDTH_MARGIN).tolist()
        return [(k, j, U[k], U[j + 1]) for k, j in enumerate(ends)]

    @property
    def steps(self) -> np.ndarray:
        """``(m, 3)`` rows ``(u_k, u_{k+1}, s_k)`` over one full turn, lifted, u_0 in [0, T)."""
        reps = int(round(TWO_PI / self.period))
        u1, s1 = self._arrays
        u = np.concatenate([u1[:-1] + i * self.period for i in range(reps)] + [[u1[0] + TWO_PI]])
        s = np.concatenate([s1 + i * self.period for i in range(reps)])
        return np.column_stack([u[:-1], u[1:], s]) if len(s1) else np.zeros((0, 3))

    def apply(self, theta, alpha):
        """World orientation(s) after a push (squeeze) along ``alpha`` from ``theta``.

        ``theta' = alpha + pi - F(alpha + pi - theta)``, in ``[0, 2*pi)``.
        """
        if isinstance(theta, float) and isinstance(alpha, float):
            return wrap_2pi_float(alpha + math.pi - self.scalar(alpha + math.pi - theta))
        return wrap_2pi(alpha + np.pi - self(alpha + np.pi - np.asarray(theta, dtype=float)))


def _find_period(stable: np.ndarray, unstable: np.ndarray, base: int) -> int:
    """Largest k (a multiple of ``base``) such that both extremum sets are invariant under a
    rotation by 2*pi/k. The transfer function depends only on these sets, so this is the
    exact symmetry of F. k must divide the number of stable points (orbits have size k)."""
    return _period_kernel(stable, unstable, base, _PERIOD_TOL, -1)[0]


@njit
def _period_kernel(stable, unstable, base, tol, k_given):
    """``(k, u, s)``: ``k_given``, or where it is -1 ``_find_period``'s k; for ``k == 1`` the steps
    of ``_one_period(stable, unstable, len(stable), TWO_PI)``, else empty arrays."""
    k = _largest_symmetry(stable, unstable, base, tol) if k_given == -1 else k_given
    if k == 1:
        u, s = _one_period(stable, unstable, stable.shape[0], TWO_PI)
        return k, u, s
    return k, np.empty(0), np.empty(0)


@njit
def _largest_symmetry(stable, unstable, base, tol):
    # _find_period's search, compiled (the numpy expressions' floats, term by term: a handful of
    # points, where numpy's calls were a tenth of a random part's model in the vector env's
    # pool, benchmarks/bench_vector.py, random parts): the multiples k of base dividing m,
    # largest first; k == base is the answer whether or not the sets pass the test
    m = stable.shape[0]
    for k in range(m, base, -1):
        if k % base or m % k:
            continue
        T = TWO_PI / k
        # cheap rejection first: the first stable point's image must be a stable point
        gap = np.inf
        for x in stable:
            gap = min(gap, abs(mod_2pi_kernel(x - stable[0] - T + np.pi) - np.pi))
        if gap > tol:
            continue
        if _rotation_deviation(stable, T) <= tol and _rotation_deviation(unstable, T) <= tol:
            return k
    return base


@njit
def _rotation_deviation(pts, T):
    # np.abs(np.mod((pts + T)[:, None] - pts[None, :] + np.pi, TWO_PI) - np.pi).min(axis=1).max(initial=0.0):
    # the circular distance from each rotated point to its nearest original point, at most
    out = 0.0
    for i in range(pts.shape[0]):
        near = np.inf
        for j in range(pts.shape[0]):
            near = min(near, abs(mod_2pi_kernel(pts[i] + T - pts[j] + np.pi) - np.pi))
        out = max(out, near)
    return out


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
    return np.sort(wrap_2pi(np.concatenate([reps + i * T for i in range(k)])))


def _extrema(potential: PiecewiseSinusoid, beta: float):
    stable, unstable = potential.extrema()
    if len(stable) == 0 or len(stable) != len(unstable):
        if beta != 0.0:
            # a force turned far enough from every edge's foot: the part rolls along the pusher
            raise ValueError(
                f"beta: at beta = {beta!r} no edge of the part is stable against the pusher (the line "
                "of the contact force through the com meets no edge flush with it): the part keeps turning"
            )
        # Cannot happen for a com strictly inside the hull (r > 0 has a minimum and a
        # maximum and they alternate); guard against silent garbage.
        raise ValueError("part is degenerate: its potential has no isolated extrema")
    return stable, unstable


def _transfer(
    potential: PiecewiseSinusoid, mode: str, base: int, beta: float = 0.0, radius=None, k: int | None = None
) -> TransferFunction:
    """The step function of ``potential``'s extrema; ``k``: impose the period ``2*pi/k`` (the
    extremum sets must be invariant under it) instead of finding the largest."""
    stable, unstable = _extrema(potential, beta)
    # k (_find_period's unless given) and one period of steps [u_i, u_{i+1}) -> s_i, starting at
    # the first unstable point (< T): one compiled call where k == 1 (no symmetry to impose, a
    # random part's: benchmarks/bench_vector.py, random parts), else after _symmetrise
    k, u, s = _period_kernel(stable, unstable, base, _PERIOD_TOL, -1 if k is None else k)
    T = TWO_PI / k
    if k != 1:
        stable = _symmetrise(stable, k)
        unstable = _symmetrise(unstable, k)
        u, s = _one_period(stable, unstable, len(stable) // k, T)
    return TransferFunction(
        stable=stable,
        unstable=unstable,
        period=T,
        potential=potential,
        mode=mode,
        step_starts=tuple(u.tolist()),
        step_values=tuple(s.tolist()),
        beta=float(beta),
        radius=radius,
    )


@njit
def _one_period(stable, unstable, n, T):
    """``u = np.append(unstable[:n], unstable[0] + T)`` and ``s``, the stable point after each
    ``u_i`` of ``stable`` and ``stable + TWO_PI`` (searchsorted's right side on that sorted
    array: the first greater)."""
    u = np.empty(n + 1)
    u[:n] = unstable[:n]
    u[n] = unstable[0] + T
    m = stable.shape[0]
    s = np.empty(n)
    for i in range(n):
        j = 0
        while j < 2 * m and (stable[j] if j < m else stable[j - m] + TWO_PI) <= u[i]:
            j += 1
        if j == 2 * m:
            raise IndexError("the stable point after an unstable point: none within a turn")
        s[i] = stable[j] if j < m else stable[j - m] + TWO_PI
    return u, s


@njit
def lifted_steps(u, s, T):
    """``(U, S)``: one period's step starts ``u`` (``n + 1``) and values ``s`` (``n``) lifted over three
    periods, ``U[i n + x] = u[x] + i T`` (and ``U[3 n] = u[0] + 3 T``), ``S[i n + x] = s[x] + i T``:
    the line Goldberg's windows are read on."""
    n = s.shape[0]
    U = np.empty(3 * n + 1)
    S = np.empty(3 * n)
    for i in range(3):
        for x in range(n):
            U[i * n + x] = u[x] + i * T
            S[i * n + x] = s[x] + i * T
    U[3 * n] = u[0] + 3 * T
    return U, S


@njit
def window_ends(S, n, bound):
    """For each step ``k < n`` of the lifted values ``S``: the last index ``j`` with ``S[j] < S[k] +
    bound`` (``bisect.bisect_left(S, S[k] + bound) - 1``), the end of its window (see
    ``TransferFunction.windows``). Compiled: Goldberg's widths run it once a width for every
    random part the vector env's pool draws (``benchmarks/bench_vector.py``, random parts)."""
    out = np.empty(n, np.int64)
    for k in range(n):
        key = S[k] + bound
        lo, hi = 0, S.shape[0]
        while lo < hi:
            mid = (lo + hi) // 2
            if S[mid] < key:
                lo = mid + 1
            else:
                hi = mid
        out[k] = lo - 1
    return out


def check_beta(beta) -> float:
    """``beta`` as a float in ``(-pi/2, pi/2)``, else ``ValueError`` naming it."""
    if isinstance(beta, bool):
        raise ValueError(f"beta: expected a number, got {beta!r}")
    try:
        b = float(beta)
    except (TypeError, ValueError, OverflowError):
        raise ValueError(f"beta: expected a number, got {beta!r}") from None
    if not (math.isfinite(b) and abs(b) < math.pi / 2):
        raise ValueError(f"beta: must be a finite angle with |beta| < pi/2 (radians), got {beta!r}")
    return b


def contact_force_angle(psi, mu) -> float:
    """``beta = clamp(psi, -atan(mu), atan(mu))``: the angle from a flat pusher's inward normal
    to its contact force when it moves at angle ``psi`` (CCW) from that normal with
    part-pusher friction ``mu`` (sticking for ``|psi| < atan(mu)``, sliding on the edge of the
    friction cone otherwise; Lynch and Mason 1996, Mason's voting theorem). ``ValueError``
    naming ``psi`` (finite, ``|psi| < pi/2``: the pusher must approach the part) or ``mu``
    (finite, >= 0).

    >>> round(math.degrees(contact_force_angle(math.radians(40), 0.3)), 3)
    16.699
    >>> contact_force_angle(-0.1, 0.3)
    -0.1
    """
    if isinstance(psi, bool):
        raise ValueError(f"psi: expected a number, got {psi!r}")
    try:
        p = float(psi)
    except (TypeError, ValueError, OverflowError):
        raise ValueError(f"psi: expected a number, got {psi!r}") from None
    if not (math.isfinite(p) and abs(p) < math.pi / 2):
        raise ValueError(f"psi: must be a finite angle with |psi| < pi/2 (radians), got {psi!r}")
    if isinstance(mu, bool):
        raise ValueError(f"mu: expected a number, got {mu!r}")
    try:
        m = float(mu)
    except (TypeError, ValueError, OverflowError):
        raise ValueError(f"mu: expected a number, got {mu!r}") from None
    if not (math.isfinite(m) and m >= 0.0):
        raise ValueError(f"mu: must be a non-negative finite number, got {mu!r}")
    phi = math.atan(m)
    return min(max(p, -phi), phi)


def _turned(r: PiecewiseSinusoid, beta: float) -> PiecewiseSinusoid:
    """``r_beta(phi) = (v(phi) - com) . u(phi + beta)``: ``r``'s pieces (same breaks) with their
    weights turned by ``-beta``."""
    c, s = math.cos(beta), math.sin(beta)
    w = r.weights
    return PiecewiseSinusoid(r.breaks, np.column_stack((c * w[:, 0] + s * w[:, 1], c * w[:, 1] - s * w[:, 0])))


def push_function(vertices, com=None, beta=0.0, *, checked: bool = False) -> TransferFunction:
    """The push function ``F_beta`` of a part: every contact-normal direction ``phi`` (part
    frame) to the stable edge normal it rotates to when the contact force is the pusher's
    inward normal turned by ``beta`` (CCW, radians, ``|beta| < pi/2``); ``beta = 0`` is the
    square push (Mason; Goldberg 1993), the same function as ever.

    The model (Mason's voting theorem; Lynch and Mason, "Stable pushing: mechanics,
    controllability, and planning", IJRR 15(6), 1996; Brost 1988; Peshkin and Sanderson 1988).
    A flat pusher moving at angle ``psi`` from its inward normal ``n`` with friction angle
    ``atan(mu)`` pushes with a force along ``n`` turned by ``beta = clamp(psi, -atan(mu),
    atan(mu))`` (``contact_force_angle``): the part sticks for ``|psi| < atan(mu)`` and slides
    along the pusher otherwise. Quasi-statically the part turns with the sense of the force's
    moment about the com. With the contact normal ``phi`` supported by hull vertex ``v``
    (``x = v - com``), the force's direction in the part frame is ``u(phi + pi + beta)`` and its
    moment is ``x cross u(phi + pi + beta) = d/dphi [x . u(phi + beta)]``, while a CCW turn of
    the part lowers ``phi``: ``phi`` runs down the potential

        ``r_beta(phi) = (v(phi) - com) . u(phi + beta)``

    (the radius function's pieces, their weights turned by ``-beta``; continuous only at
    ``beta = 0``, where it is ``r``). Its extrema come in closed form from the hull:

    - unstable: ``phi = angle(v - com) - beta`` where that lies inside ``v``'s normal cone
      (the force's line through the com passes through ``v``): the radius function's maxima
      shifted by ``-beta``;
    - stable: the normal ``n_k`` of an edge ``(v_k, v_k+1)`` with ``angle(v_k - com) < n_k + beta <
      angle(v_k+1 - com)``: the force's line through the com meets the edge, so it rests
      flush (at ``beta = 0``: the foot of the perpendicular from the com lies inside the edge).

    ``|beta| < pi/2`` keeps the sinusoids' troughs out of their pieces, so these are all the
    extrema (``PiecewiseSinusoid.extrema``) and they alternate. ``F_beta`` is piecewise constant
    in ``beta``: it changes where ``n_k + beta`` meets a vertex direction. A part whose edges
    all lose stability keeps turning (``ValueError`` naming ``beta``). Rotational symmetry
    survives any ``beta``, mirror symmetry does not: ``F_beta``'s period divides ``2*pi`` but
    may differ from ``F``'s (``push_functions`` imposes one on several).

    >>> from envs.orienting.parts import PARTS
    >>> F = push_function(PARTS["rectangle"], beta=math.atan(0.3))
    >>> [round(math.degrees(x), 3) for x in F.unstable]   # 26.565 deg vertex directions, less beta
    [9.866, 136.736, 189.866, 316.736]
    >>> push_function(PARTS["rectangle"], beta=1.0).n_per_period   # only the long edges still stable
    1
    """
    b = check_beta(beta)
    r = radius_function(vertices, com, checked=checked)
    if b == 0.0:
        return _transfer(r, "push", 1)
    return _transfer(_turned(r, b), "push", 1, b, r)


def push_functions(vertices, com=None, betas=(0.0,), *, checked: bool = False) -> tuple:
    """``push_function`` at each of ``betas``, with one common period: the largest ``2*pi/k``
    under which every one of them is invariant (the greatest common divisor of their ``k``), so
    that beliefs may pass from one to another (``envs.orienting.belief.Belief.push``). Equal
    betas give one object.

    >>> from envs.orienting.parts import PARTS
    >>> FL, FR = push_functions(PARTS["L"], betas=(0.3, -0.3))
    >>> FL.period == FR.period, FL.n_per_period, FR.n_per_period
    (True, 4, 4)
    """
    bs = [check_beta(b) for b in betas]
    if not bs:
        raise ValueError("betas: expected at least one angle")
    r = radius_function(vertices, com, checked=checked)
    one = {}
    for b in bs:
        if b not in one:
            one[b] = _transfer(r, "push", 1) if b == 0.0 else _transfer(_turned(r, b), "push", 1, b, r)
    ks = {b: int(round(TWO_PI / F.period)) for b, F in one.items()}
    k = math.gcd(*ks.values())
    for b in list(one):
        if ks[b] != k:  # a coincidental symmetry of one of them: keep what all share
            one[b] = _transfer(_turned(r, b) if b != 0.0 else r, "push", 1, b, r if b != 0.0 else None, k)
    return tuple(one[b] for b in bs)


def squeeze_function(vertices, com=None, *, checked: bool = False) -> TransferFunction:
    """The squeeze function: the same construction from the diameter function (period pi)."""
    return _transfer(diameter_function(vertices, com, checked=checked), "squeeze", 2)


def transfer_function(vertices, com=None, mode: str = "push", *, checked: bool = False) -> TransferFunction:
    """``push_function`` or ``squeeze_function`` by name (``checked``: see ``radius_function``)."""
    if isinstance(mode, str) and mode == "push":
        return push_function(vertices, com, checked=checked)
    if isinstance(mode, str) and mode == "squeeze":
        return squeeze_function(vertices, com, checked=checked)
    raise ValueError(f"mode must be 'push' or 'squeeze', got {mode!r}")


def predict_orientation(transfer: TransferFunction, theta, alpha):
    """``theta' = alpha + pi - F(alpha + pi - theta)`` in ``[0, 2*pi)``."""
    return transfer.apply(theta, alpha)
