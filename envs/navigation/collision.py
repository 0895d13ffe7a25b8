"""Continuous collision checks of a unicycle footprint in a world, and the one pose check.

``CollisionChecker`` answers "is this pose / this motion free?" continuously: a motion
collides if the footprint touches an obstacle or leaves the bounds anywhere along it. It
is built on the Cspace transform of ``envs.navigation.cspace`` in its half-plane (separating-axis)
form, so it is exact for poses and for straight motions and conservative (never
optimistic) along arcs:

- The motion is cut into ``n`` sub-steps. Along a sub-step every footprint point moves on
  a circular arc about the instantaneous centre of rotation; the arc lies within its
  sagitta ``rho (1 - cos(a / 2))`` of its chord (``rho`` = the point's distance to the
  centre, ``a`` = the turn of the sub-step). Hence the swept footprint is contained in
  the convex hull of the footprint at the two ends of the sub-step, grown by the largest
  sagitta ``delta``; ``n`` is chosen so that ``delta <= margin`` (default 1 cm). For a
  straight motion ``delta = 0`` and the test is exact: a step through a thin wall collides.
- The grown hull is tested against every nearby convex obstacle piece with separating
  axes (the pieces' facet normals, the footprint's normals at both ends and the
  directions normal to each vertex's chord, each read both ways). A separation
  ``> delta`` along any axis proves the motion free; any set of axes gives a valid proof.
  For a pose or a straight motion the axes include all the hull's facet normals, so the
  test is exact (separating axis theorem); along arcs it may refuse a motion that clears
  an obstacle by a hair.
- The bounds are half-planes: every hull vertex must stay more than ``delta`` inside.
- A disk footprint uses exact segment-to-polygon distances of the centre's chord instead.

It is the planners' inner loop and the env's step, so a single call first tries a
shortcut through the world's clearance grid (``envs.navigation.clearance``: a lower bound on the
clearance of the reference point beyond the footprint's reach proves freedom), then runs
the test as compiled loops with early exits (``envs.common.jit``). The tests check the kernels
against a numpy reference (``tests/reference_kernels.py``) and against brute force.

:func:`check_pose` is the one refusal of a bad pose argument, shared by the env's reset
options and the planners' start and goal.

>>> from envs.navigation.worlds import make_world
>>> cc = CollisionChecker(make_world("empty"))
>>> cc.pose_free((5.0, 5.0, 0.0)), cc.pose_free((0.1, 5.0, 0.0))
(True, False)
>>> cc.motion_free((9.5, 5.0, 0.0), 2.0, 0.0, 0.2)  # drives into the wall at x = 10
False
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from envs.common.angles import wrap_pi_float
from envs.common.checks import check_positive
from envs.common.jit import njit
from envs.navigation.clearance import clearance_grid, clearance_grid_upto
from envs.navigation.cspace import edge_normals
from envs.navigation.footprint import Footprint
from envs.navigation.kinematics import arc_poses
from envs.navigation.worlds import World

__all__ = [
    "CollisionChecker",
    "collision_checker",
    "check_pose",
    "CLEARANCE_RES",
    "sweep_substeps",
    "swept_free",
    "swept_motion_free",
]

#: Resolution (m) of the clearance grid behind the quick proofs of freedom.
CLEARANCE_RES = 0.1
#: How far (m) beyond the footprint's circumscribed radius the quick proofs read the clearance
#: from a capped grid (``clearance_grid_upto``): a motion of up to 0.25 m a step (the env's
#: 2 m/s for 0.1 s is 0.2 m); a longer one reads the exact grid.
QUICK_REACH = 0.35


def _pad(arrays: list[np.ndarray], k: int) -> np.ndarray:
    """Stack (k_i, ...) arrays into (n, k, ...) by repeating each one's last row (harmless for min/max)."""
    return np.stack([np.concatenate([a, np.repeat(a[-1:], k - len(a), axis=0)]) for a in arrays])


@njit
def _piece_tables_kernel(v, counts, kb):
    # _piece_tables' arrays in one compiled pass; ok False on a zero-length edge
    P = counts.shape[0]
    bv = np.empty((P, kb, 2))
    bn = np.empty((P, kb, 2))
    bh = np.empty((P, kb))
    bbox = np.empty((P, 4))
    ok = True
    first = 0
    for p in range(P):
        k = counts[p]
        x0 = y0 = np.inf
        x1 = y1 = -np.inf
        for j in range(kb):
            i = first + min(j, k - 1)  # the last row repeated
            nxt = first + (i - first + 1) % k
            nx_, ny_ = v[nxt, 1] - v[i, 1], -(v[nxt, 0] - v[i, 0])
            length = math.sqrt(nx_ * nx_ + ny_ * ny_)
            if length > 0.0:
                bn[p, j, 0], bn[p, j, 1] = nx_ / length, ny_ / length
            else:
                ok = False
                bn[p, j, 0] = bn[p, j, 1] = 0.0
            bv[p, j, 0], bv[p, j, 1] = v[i, 0], v[i, 1]
            bh[p, j] = bn[p, j, 0] * v[i, 0] + bn[p, j, 1] * v[i, 1]
            x0, x1 = min(x0, v[i, 0]), max(x1, v[i, 0])
            y0, y1 = min(y0, v[i, 1]), max(y1, v[i, 1])
        bbox[p, 0], bbox[p, 1], bbox[p, 2], bbox[p, 3] = x0, y0, x1, y1
        first += k
    return bv, bn, bh, bbox, ok


def _piece_tables(pieces: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(bv, bn, bh, bbox, bk)`` of the world's convex pieces for the compiled checks: the
    vertices ``_pad(pieces, kb)`` and outward normals ``_pad([edge_normals(p) ...], kb)`` (P, kb,
    2), each normal's support ``bh = bn . bv`` (P, kb), the pieces' boxes (P, 4) and their
    vertex counts. The same floats as those numpy expressions (tested; ``edge_normals``'
    arithmetic), in one compiled pass: the numpy version took 0.1-0.2 ms of a random world's
    reset (``benchmarks/bench_nh_unicycle.py``)."""
    counts = np.array([len(p) for p in pieces], dtype=np.int64)
    kb = int(counts.max())
    bv, bn, bh, bbox, ok = _piece_tables_kernel(np.concatenate(pieces), counts, kb)
    if not ok:  # a zero-length edge: edge_normals' neighbour rule, piece by piece
        bn = _pad([edge_normals(p) for p in pieces], kb)
        bh = np.einsum("pkd,pkd->pk", bn, bv)
    return bv, bn, bh, bbox, counts


_FOOTPRINT_ARRAYS: dict = {}


def _footprint_arrays(fp: Footprint) -> tuple[np.ndarray, np.ndarray]:
    """A polygon footprint's padded pieces and normals, kept per footprint: the same for every
    world's checker (0.1 ms of each random world's reset, ``benchmarks/bench_nh_unicycle.py``)."""
    out = _FOOTPRINT_ARRAYS.get(fp.key)
    if out is None:
        fps = fp.convex_pieces
        ka = max(len(p) for p in fps)
        out = _pad(fps, ka), _pad([edge_normals(p) for p in fps], ka)
        for arr in out:  # shared by every checker
            arr.flags.writeable = False
        if len(_FOOTPRINT_ARRAYS) >= 64:  # a few footprints in practice; never many kept
            _FOOTPRINT_ARRAYS.clear()
        _FOOTPRINT_ARRAYS[fp.key] = out
    return out


class CollisionChecker:
    """Continuous collision checks of a footprint in a world (see the module docstring).

    ``pose_free(pose)``, ``motion_free(pose, v, omega, dt)`` and their batched forms
    ``poses_free(poses)``, ``motions_free(poses, v, omega, dt)`` (poses (N, 3), one
    control for all). Touching counts as collision. ``margin`` is the largest growth of
    the footprint accepted along arcs (the sub-step count adapts to keep under it).
    Attributes: ``world``, ``footprint``, ``margin``, ``bounds``, ``R`` (the footprint's
    circumscribed radius), ``grid`` (the world's :class:`~envs.navigation.clearance.ClearanceGrid`).
    """

    def __init__(self, world: World, footprint: Any = None, margin: float = 0.01):
        if not isinstance(world, World):
            raise ValueError(f"world: expected a World, got {type(world).__name__}")
        self.world = world
        self.footprint = Footprint.from_spec(footprint)
        self.margin = check_positive(margin, "margin")
        self.bounds = world.bounds
        self.R = self.footprint.circumscribed_radius
        pieces = world.convex_pieces
        self.n_pieces = len(pieces)
        if pieces:
            # (P, KB, 2) vertices, outward normals; supports h_B(n) at own normals; boxes; counts
            self._bv, self._bn, self._bh, self._bbox, self._bk = _piece_tables(pieces)
        else:  # typed empty arrays for the compiled kernels
            self._bv = self._bn = np.zeros((0, 1, 2))
            self._bh = np.zeros((0, 1))
            self._bbox = np.zeros((0, 4))
            self._bk = np.zeros(0, dtype=np.int64)
        self._bounds_arr = np.array(self.bounds, dtype=float)
        self._start = np.zeros((1, 3))  # motion_free's start pose, refilled in place (cheaper than a new array)
        if not self.footprint.is_disk:
            self._av, self._an = _footprint_arrays(self.footprint)  # (F, KA, 2) body frame, normals
        # the quick proofs' grid, at the first proof: exact up to R + QUICK_REACH (or the exact grid
        # where the world keeps it: a planner's), which decides "lower bound > t" as the exact grid
        # does for every t below _quick_limit; the exact grid only when asked for (a random
        # world's reset built the exact one in 0.45 ms, the capped one in 0.2 ms:
        # benchmarks/bench_nh_unicycle.py)
        self._quick, self._quick_limit = None, -math.inf
        self._grid = None

    @property
    def grid(self):
        """The world's exact :class:`~envs.navigation.clearance.ClearanceGrid` at ``CLEARANCE_RES``
        (built on first use)."""
        if self._grid is None:
            self._grid = clearance_grid(self.world, CLEARANCE_RES)
        return self._grid

    def clearance_exceeds(self, x: float, y: float, level: float) -> bool:
        """True when the clearance grid proves the clearance at ``(x, y)`` above ``level``
        (its lower bound there: the nearest node's value minus the distance to it), as the
        exact grid's ``lower_bound(x, y) > level``: the quick test of ``pose_free`` and
        ``motion_free``."""
        if level < self._quick_limit:
            return self._quick.lower_bound(x, y) > level
        if self._quick is None:
            self._quick = clearance_grid_upto(self.world, CLEARANCE_RES, self.R + QUICK_REACH)
            self._quick_limit = self._quick.cap - CLEARANCE_RES
            return self.clearance_exceeds(x, y, level)
        return self.grid.lower_bound(x, y) > level

    # ------------------------------------------------------------------ public API
    def pose_free(self, pose: Any) -> bool:
        """True when the footprint at ``pose`` touches no obstacle and is strictly inside the bounds."""
        x, y, th = float(pose[0]), float(pose[1]), float(pose[2])
        if not math.isfinite(x + y + th):
            return False
        if self.clearance_exceeds(x, y, self.R + 1e-9):
            return True
        return bool(self._free(np.array([[[x, y, th]]]), 0.0)[0])

    def motion_free(self, pose: Any, v: float, omega: float, dt: float) -> bool:
        """True when holding ``(v, omega)`` for ``dt`` from ``pose`` never touches an obstacle or a wall."""
        x, y, th = float(pose[0]), float(pose[1]), float(pose[2])
        v, omega, dt = float(v), float(omega), float(dt)
        if not math.isfinite(x + y + th + v + omega + dt) or dt < 0:  # one NaN or inf makes the sum so
            return False
        # every footprint point stays within R + |v| dt of (x, y) (a rotation keeps it within R
        # of the reference point's path): free if the grid bound on the clearance says so
        if self.clearance_exceeds(x, y, self.R + abs(v) * dt + 1e-9):
            return True
        n, delta = self._substeps(v, omega, dt)
        p0 = self._start
        p0[0, 0], p0[0, 1], p0[0, 2] = x, y, th
        return bool(self._free(arc_poses(p0, v, omega, dt, n), delta)[0])

    def poses_free(self, poses: Any) -> np.ndarray:
        """Batched ``pose_free`` over poses (N, 3); returns a bool array (N,)."""
        p = np.asarray(poses, dtype=float).reshape(-1, 3)
        ok = np.all(np.isfinite(p), axis=1)
        return self._free(p[:, None, :], 0.0) & ok

    def motions_free(self, poses: Any, v: float, omega: float, dt: float) -> np.ndarray:
        """Batched ``motion_free`` for poses (N, 3) under one control; returns bool (N,)."""
        p = np.asarray(poses, dtype=float).reshape(-1, 3)
        v, omega, dt = float(v), float(omega), float(dt)
        if not all(math.isfinite(f) for f in (v, omega, dt)) or dt < 0:
            return np.zeros(len(p), bool)
        n, delta = self._substeps(v, omega, dt)
        ok = np.all(np.isfinite(p), axis=1)
        return self._free(arc_poses(np.ascontiguousarray(p), v, omega, dt, n), delta) & ok

    def sweep_margin(self, v: float, omega: float, dt: float) -> tuple[int, float]:
        """(sub-steps, growth delta in m) that ``motion_free`` uses for this control."""
        return self._substeps(float(v), float(omega), float(dt))

    # ------------------------------------------------------------------ internals
    def _substeps(self, v: float, omega: float, dt: float) -> tuple[int, float]:
        return sweep_substeps(v, omega, dt, self.R, self.footprint.is_disk, self.margin)

    def _free(self, poses: np.ndarray, delta: float) -> np.ndarray:
        """poses (N, J+1, 3) along each motion; True where the swept footprint grown by delta is free."""
        return swept_free(np.ascontiguousarray(poses, dtype=np.float64), float(delta), *self.kernel_tables())

    def kernel_tables(self) -> tuple:
        """``(disk_radius, av, an, bv, bn, bh, bk, bbox, bounds)``: the arrays :func:`swept_free`
        takes (``disk_radius`` 0 for a polygon footprint), for callers that batch many checks."""
        if self.footprint.is_disk:
            empty = np.zeros((0, 1, 2))
            return (
                self.footprint.radius,
                empty,
                empty,
                self._bv,
                self._bn,
                self._bh,
                self._bk,
                self._bbox,
                self._bounds_arr,
            )
        return (0.0, self._av, self._an, self._bv, self._bn, self._bh, self._bk, self._bbox, self._bounds_arr)


@njit
def _sagitta(v, omega, dt, n, R, is_disk):
    a = abs(omega) * dt / n
    if a < 1e-12:
        return 0.0
    s = 1.0 - math.cos(a / 2)  # sagitta of a unit-radius arc of turn a
    # rho <= |v| / |omega| + R for every footprint point (or |v|/|omega| for a disk's centre)
    return (abs(v) * dt / n) * s / a + (0.0 if is_disk else R * s)


@njit
def sweep_substeps(v, omega, dt, R, is_disk, margin):
    """(sub-steps n, growth delta) of a held control: the fewest sub-steps whose largest
    sagitta (see the module docstring) is at most ``margin``."""
    # the sagitta bounds an arc's distance to its chord only for turns up to pi
    n = max(
        1, math.ceil(math.sqrt(_sagitta(v, omega, dt, 1, R, is_disk) / margin)), math.ceil(abs(omega) * dt / math.pi)
    )
    while _sagitta(v, omega, dt, n, R, is_disk) > margin:
        n += 1
    return n, _sagitta(v, omega, dt, n, R, is_disk)


@njit
def swept_free(poses, delta, disk_radius, av, an, bv, bn, bh, bk, bbox, bounds):
    """poses (N, J+1, 3) along each motion; True where the footprint swept along it and grown
    by ``delta`` is free (a disk of ``disk_radius`` if positive, else the pieces ``av, an``)."""
    if disk_radius > 0.0:
        return _free_disk_kernel(poses, disk_radius + delta, bv, bn, bh, bk, bbox, bounds)
    return _free_polygon_kernel(poses, delta, av, an, bv, bn, bh, bbox, bounds)


@njit
def swept_motion_free(poses, i, J1, delta, disk_radius, av, an, bv, bn, bh, bk, bbox, bounds, W, U, S, axes):
    """``swept_free(poses, ...)[i]`` for the first ``J1`` poses of motion ``i``, in the caller's scratch
    (``W``, ``U`` (>= J1, F, KA, 2), ``S`` (2 KA, 2), ``axes`` (3 KA, 2); unread for a disk): the same
    answer without the arrays ``swept_free`` allocates, for a caller checking one motion at a time
    (the vector env's step: six arrays for each env the clearance grid does not clear)."""
    if disk_radius > 0.0:
        return _disk_motion_free(poses, i, J1, disk_radius + delta, bv, bn, bh, bk, bbox, bounds)
    return _polygon_motion_free(poses, i, J1, delta, av, an, bv, bn, bh, bbox, bounds, W, U, S, axes)


def collision_checker(world: World, footprint: Any = None) -> CollisionChecker:
    """The world's shared :class:`CollisionChecker` for ``footprint`` (cached on the world)."""
    fp = Footprint.from_spec(footprint)
    return world.cached(("collision_checker", fp.key), lambda: CollisionChecker(world, fp))


def check_pose(value: Any, name: str, checker: CollisionChecker, need_heading: bool = True) -> np.ndarray:
    """``value`` as a float (3,) pose with theta wrapped to (-pi, pi], or ``ValueError`` naming ``name``.

    Refused: not 3 numbers (2 allowed without ``need_heading``: the heading is then 0),
    NaN or infinite, outside the checker's world bounds, or a footprint that touches an
    obstacle or a wall there.
    """
    try:
        p = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError, OverflowError):
        raise ValueError(f"{name}: expected (x, y, theta), got {value!r}") from None
    if p.shape == (2,) and not need_heading:
        p = np.append(p, 0.0)
    if p.shape != (3,):
        raise ValueError(f"{name}: expected (x, y, theta), got {value!r}")
    if not np.all(np.isfinite(p)):
        raise ValueError(f"{name}: must be finite, got {p.tolist()}")
    world = checker.world
    if not world.in_bounds(p[0], p[1]):
        raise ValueError(f"{name}: {p[:2].tolist()} is outside the bounds {world.bounds}")
    p[2] = wrap_pi_float(float(p[2]))
    if not checker.pose_free(p):
        raise ValueError(f"{name}: the footprint at {p.tolist()} is in collision")
    return p


# ----------------------------------------------------------------------------- compiled kernels
# The env's step checks one motion against a few dozen pieces: arrays so small that a
# vectorised numpy version's per-call overhead dominated (about 0.11x CartPole-v1's
# steps/s, see benchmarks/bench_nh_unicycle.py), so these are plain loops with early exits.


@njit
def _polygon_motion_free(poses, i, J1, delta, av, an, bv, bn, bh, bbox, bounds, W, U, S, axes):
    """Whether motion ``i`` (its first ``J1`` poses of ``poses``) is free: one motion of
    :func:`_free_polygon_kernel`, in the caller's scratch ``W``, ``U`` (>= J1, F, KA, 2), ``S`` (2 KA, 2)
    and ``axes`` (3 KA, 2)."""
    F, KA = av.shape[0], av.shape[1]
    P, KB = bv.shape[0], bv.shape[1]
    xmin, ymin, xmax, ymax = bounds[0], bounds[1], bounds[2], bounds[3]
    ok = True
    for j in range(J1):
        c = math.cos(poses[i, j, 2])
        s = math.sin(poses[i, j, 2])
        for f in range(F):
            for k in range(KA):
                wx = poses[i, j, 0] + c * av[f, k, 0] - s * av[f, k, 1]
                wy = poses[i, j, 1] + s * av[f, k, 0] + c * av[f, k, 1]
                W[j, f, k, 0] = wx
                W[j, f, k, 1] = wy
                U[j, f, k, 0] = c * an[f, k, 0] - s * an[f, k, 1]
                U[j, f, k, 1] = s * an[f, k, 0] + c * an[f, k, 1]
                if wx - delta <= xmin or wx + delta >= xmax or wy - delta <= ymin or wy + delta >= ymax:
                    ok = False
    if not ok:
        return False
    nsub = J1 - 1 if J1 > 1 else 1
    for j in range(nsub):
        j2 = j + 1 if J1 > 1 else j
        for f in range(F):
            sx0 = sy0 = np.inf
            sx1 = sy1 = -np.inf
            for k in range(KA):
                S[k, 0] = W[j, f, k, 0]
                S[k, 1] = W[j, f, k, 1]
                S[KA + k, 0] = W[j2, f, k, 0]
                S[KA + k, 1] = W[j2, f, k, 1]
            for k in range(2 * KA):
                sx0 = min(sx0, S[k, 0])
                sx1 = max(sx1, S[k, 0])
                sy0 = min(sy0, S[k, 1])
                sy1 = max(sy1, S[k, 1])
            nax = 0
            for k in range(KA):
                axes[nax, 0] = U[j, f, k, 0]
                axes[nax, 1] = U[j, f, k, 1]
                nax += 1
                if j2 != j:
                    axes[nax, 0] = U[j2, f, k, 0]
                    axes[nax, 1] = U[j2, f, k, 1]
                    nax += 1
                    cx = W[j2, f, k, 0] - W[j, f, k, 0]
                    cy = W[j2, f, k, 1] - W[j, f, k, 1]
                    L = math.hypot(cx, cy)
                    if L > 1e-12:
                        axes[nax, 0] = cy / L
                        axes[nax, 1] = -cx / L
                        nax += 1
            for p in range(P):
                if (
                    bbox[p, 0] > sx1 + delta
                    or bbox[p, 2] < sx0 - delta
                    or bbox[p, 1] > sy1 + delta
                    or bbox[p, 3] < sy0 - delta
                ):
                    continue
                sep = -np.inf
                for q in range(KB):  # the piece's facet normals
                    m = np.inf
                    for k in range(2 * KA):
                        m = min(m, bn[p, q, 0] * S[k, 0] + bn[p, q, 1] * S[k, 1])
                    sep = max(sep, m - bh[p, q])
                    if sep > delta:
                        break
                if sep <= delta:
                    for a in range(nax):  # the swept footprint's axes, whichever side the piece is on
                        s0 = np.inf
                        s1 = -np.inf
                        for k in range(2 * KA):
                            d = axes[a, 0] * S[k, 0] + axes[a, 1] * S[k, 1]
                            s0 = min(s0, d)
                            s1 = max(s1, d)
                        b0 = np.inf
                        b1 = -np.inf
                        for q in range(KB):
                            d = axes[a, 0] * bv[p, q, 0] + axes[a, 1] * bv[p, q, 1]
                            b0 = min(b0, d)
                            b1 = max(b1, d)
                        sep = max(sep, s0 - b1, b0 - s1)
                        if sep > delta:
                            break
                if sep <= delta:
                    ok = False
                    break
            if not ok:
                break
        if not ok:
            break
    return ok


@njit
def _free_polygon_kernel(poses, delta, av, an, bv, bn, bh, bbox, bounds):
    """poses (N, J1, 3); footprint pieces av/an (F, KA, 2); obstacle pieces bv/bn (P, KB, 2), bh (P, KB)."""
    N, J1 = poses.shape[0], poses.shape[1]
    F, KA = av.shape[0], av.shape[1]
    out = np.ones(N, dtype=np.bool_)
    W = np.empty((J1, F, KA, 2))
    U = np.empty((J1, F, KA, 2))
    S = np.empty((2 * KA, 2))
    axes = np.empty((3 * KA, 2))
    for i in range(N):
        out[i] = _polygon_motion_free(poses, i, J1, delta, av, an, bv, bn, bh, bbox, bounds, W, U, S, axes)
    return out


@njit
def _pt_seg_d2(px, py, ax, ay, ex, ey):
    e2 = ex * ex + ey * ey
    t = 0.0
    if e2 > 0.0:
        t = ((px - ax) * ex + (py - ay) * ey) / e2
        t = min(max(t, 0.0), 1.0)
    dx = px - ax - t * ex
    dy = py - ay - t * ey
    return dx * dx + dy * dy


@njit
def _disk_motion_free(poses, i, J1, r, bv, bn, bh, bk, bbox, bounds):
    """Whether motion ``i`` (its first ``J1`` poses of ``poses``) is free: one motion of :func:`_free_disk_kernel`."""
    P = bv.shape[0]
    ok = True
    for j in range(J1):
        x, y = poses[i, j, 0], poses[i, j, 1]
        if x - r <= bounds[0] or x + r >= bounds[2] or y - r <= bounds[1] or y + r >= bounds[3]:
            ok = False
    nsub = J1 - 1 if J1 > 1 else 1
    for j in range(nsub):
        if not ok:
            break
        j2 = j + 1 if J1 > 1 else j
        ax, ay = poses[i, j, 0], poses[i, j, 1]
        bx, by = poses[i, j2, 0], poses[i, j2, 1]
        sx, sy = bx - ax, by - ay
        for p in range(P):
            if (
                bbox[p, 0] > max(ax, bx) + r
                or bbox[p, 2] < min(ax, bx) - r
                or bbox[p, 1] > max(ay, by) + r
                or bbox[p, 3] < min(ay, by) - r
            ):
                continue
            inside = True
            for q in range(bk[p]):
                if bn[p, q, 0] * ax + bn[p, q, 1] * ay - bh[p, q] > 0.0:
                    inside = False
                    break
            if inside:
                ok = False
                break
            d2 = np.inf
            n = bk[p]
            for q in range(n):
                vx, vy = bv[p, q, 0], bv[p, q, 1]
                ex, ey = bv[p, (q + 1) % n, 0] - vx, bv[p, (q + 1) % n, 1] - vy
                o1 = ex * (ay - vy) - ey * (ax - vx)
                o2 = ex * (by - vy) - ey * (bx - vx)
                o3 = sx * (vy - ay) - sy * (vx - ax)
                o4 = sx * (vy + ey - ay) - sy * (vx + ex - ax)
                if o1 * o2 <= 0.0 and o3 * o4 <= 0.0 and (sx != 0.0 or sy != 0.0):
                    d2 = 0.0
                    break
                d2 = min(
                    d2,
                    _pt_seg_d2(ax, ay, vx, vy, ex, ey),
                    _pt_seg_d2(bx, by, vx, vy, ex, ey),
                    _pt_seg_d2(vx, vy, ax, ay, sx, sy),
                )
            if d2 <= r * r:
                ok = False
                break
    return ok


@njit
def _free_disk_kernel(poses, r, bv, bn, bh, bk, bbox, bounds):
    """poses (N, J1, 3); the disk's centre chords against obstacle pieces (bk real vertex counts)."""
    N, J1 = poses.shape[0], poses.shape[1]
    out = np.ones(N, dtype=np.bool_)
    for i in range(N):
        out[i] = _disk_motion_free(poses, i, J1, r, bv, bn, bh, bk, bbox, bounds)
    return out
