"""The unicycle robot: footprint, exact arc kinematics, continuous collision checks and lidar.

State ``(x, y, theta)``: the reference point (axle centre) and the heading. Controls
``(v, omega)``: forward speed and turn rate, held for ``dt``; the motion is the exact
circular arc of radius ``v / omega`` (a straight segment when ``omega = 0``).

``CollisionChecker`` answers "is this pose / this motion free?" continuously: a motion
collides if the footprint touches an obstacle or leaves the bounds anywhere along it. It
is built on the Cspace transform of ``envs.cspace`` in its half-plane (separating-axis)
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
shortcut through the world's cached clearance grid (clearance is 1-Lipschitz, so a node's
clearance minus the distance to it bounds the clearance at any point), then runs the test
as compiled loops with early exits (numba, see the end of this module) or, without numba,
as vectorised numpy over small padded arrays with a bounding-box prefilter on the pieces.
The numpy code is the reference; the tests check that both give the same answers.

``lidar(world, pose, n_rays, max_range)``: exact ray/segment intersections.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from shapely.geometry import Point, Polygon

from .cspace import edge_normals
from .checks import check_positive as _positive
from .geometry import convex_decomposition, validate_polygon
from .worlds import World, clearance_grid

__all__ = [
    "DEFAULT_FOOTPRINT",
    "ACTIONS",
    "Footprint",
    "action_velocities",
    "wrap_angle",
    "integrate",
    "integrate_pose",
    "CollisionChecker",
    "lidar",
]

#: Default footprint: a 0.4 m (along x, forward) x 0.3 m rectangle centred on the axle.
DEFAULT_FOOTPRINT = np.array([[-0.2, -0.15], [0.2, -0.15], [0.2, 0.15], [-0.2, 0.15]])

#: Discrete actions, numbered exactly: 0 fwd (v = +speed), 1 rev (v = -speed),
#: 2 ccw (omega = +turn_rate), 3 cw (omega = -turn_rate).
ACTIONS = ("fwd", "rev", "ccw", "cw")


class Footprint:
    """The robot's shape in the body frame (origin = reference point, x forward).

    Either a disk (``radius``) or a simple polygon (``vertices``). Attributes: ``radius``
    (None for a polygon), ``vertices`` ((k, 2) CCW, None for a disk), ``convex_pieces``
    (convex split of the polygon), ``inscribed_radius`` (largest disk about the reference
    point inside the footprint; 0 if the point is outside; the radius for a disk),
    ``circumscribed_radius`` (largest distance of the footprint from the reference point).
    """

    def __init__(self, radius: float | None = None, vertices: Any = None):
        if (radius is None) == (vertices is None):
            raise ValueError("footprint: give exactly one of a radius or polygon vertices")
        if radius is not None:
            self.radius: float | None = _positive(radius, "footprint radius")
            self.vertices: np.ndarray | None = None
            self.convex_pieces: list[np.ndarray] = []
            self.inscribed_radius = self.circumscribed_radius = self.radius
        else:
            self.radius = None
            self.vertices = validate_polygon(vertices, "footprint")
            self.convex_pieces = convex_decomposition(self.vertices)
            poly = Polygon(self.vertices)
            origin = Point(0.0, 0.0)
            self.inscribed_radius = float(poly.exterior.distance(origin)) if poly.contains(origin) else 0.0
            self.circumscribed_radius = float(np.linalg.norm(self.vertices, axis=1).max())

    @classmethod
    def from_spec(cls, spec: Any = None) -> "Footprint":
        """A footprint from a float (disk radius), a vertex sequence, a Footprint, or None (default)."""
        if isinstance(spec, Footprint):
            return spec
        if spec is None:
            return cls(vertices=DEFAULT_FOOTPRINT)
        if isinstance(spec, (int, float, np.integer, np.floating)) and not isinstance(spec, bool):
            return cls(radius=float(spec))
        if isinstance(spec, (str, bytes, bool)):
            raise ValueError(f"footprint: expected a radius or polygon vertices, got {spec!r}")
        return cls(vertices=spec)

    @property
    def is_disk(self) -> bool:
        return self.radius is not None

    def to_spec(self) -> float | list:
        return self.radius if self.is_disk else self.vertices.tolist()

    def polygon_at(self, pose: Any, quad_segs: int = 16):
        """The footprint at ``pose`` as a shapely geometry (a disk is a buffered point)."""
        x, y, th = (float(p) for p in pose)
        if self.is_disk:
            return Point(x, y).buffer(self.radius, quad_segs=quad_segs)
        c, s = math.cos(th), math.sin(th)
        v = self.vertices
        return Polygon(np.stack([x + c * v[:, 0] - s * v[:, 1], y + s * v[:, 0] + c * v[:, 1]], axis=1))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Footprint):
            return NotImplemented
        if self.is_disk or other.is_disk:
            return self.radius == other.radius
        return self.vertices.shape == other.vertices.shape and np.array_equal(self.vertices, other.vertices)

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return f"Footprint(radius={self.radius})" if self.is_disk else f"Footprint(vertices={self.vertices.tolist()})"


def action_velocities(action: int, speed: float, turn_rate: float) -> tuple[float, float]:
    """(v, omega) of a discrete action: 0 fwd, 1 rev, 2 ccw, 3 cw."""
    a = int(action)
    if a == 0:
        return float(speed), 0.0
    if a == 1:
        return -float(speed), 0.0
    if a == 2:
        return 0.0, float(turn_rate)
    if a == 3:
        return 0.0, -float(turn_rate)
    raise ValueError(f"action: must be 0 (fwd), 1 (rev), 2 (ccw) or 3 (cw), got {action!r}")


def wrap_angle(theta):
    """Wrap angles to (-pi, pi]."""
    w = np.pi - np.mod(np.pi - np.asarray(theta, dtype=float), 2 * np.pi)
    return float(w) if np.ndim(w) == 0 else w


def _wrap(t: float) -> float:
    w = math.pi - math.fmod(math.pi - t, 2 * math.pi)
    return w - 2 * math.pi if w > math.pi else (w + 2 * math.pi if w <= -math.pi else w)


def integrate_pose(x: float, y: float, theta: float, v: float, omega: float, dt: float) -> tuple[float, float, float]:
    """Scalar ``integrate`` on plain floats (the env's step path, where numpy's overhead dominates)."""
    a = float(omega) * float(dt)
    h = a / 2
    chord = float(v) * float(dt) * (math.sin(h) / h if abs(h) > 1e-9 else 1.0 - h * h / 6)
    th = float(theta)
    return (float(x) + chord * math.cos(th + h), float(y) + chord * math.sin(th + h), _wrap(th + a))


def integrate(pose: Any, v, omega, dt) -> np.ndarray:
    """The pose after holding ``(v, omega)`` for ``dt`` from ``pose``, exactly along the arc.

    The chord of an arc of turn ``a = omega dt`` has length ``v dt sinc(a / 2)`` and the
    direction ``theta + a / 2``, a form that stays exact as ``omega -> 0``. Vectorised:
    ``pose`` (..., 3) broadcasts with ``v``, ``omega``, ``dt``. Theta is wrapped to (-pi, pi].
    """
    p = np.asarray(pose, dtype=float)
    if p.shape == (3,) and np.ndim(v) == 0 and np.ndim(omega) == 0 and np.ndim(dt) == 0:
        return np.array(integrate_pose(p[0], p[1], p[2], v, omega, dt))
    x, y, th = p[..., 0], p[..., 1], p[..., 2]
    a = np.asarray(omega, dtype=float) * dt
    chord = np.asarray(v, dtype=float) * dt * np.sinc(a / (2 * np.pi))  # np.sinc(x) = sin(pi x)/(pi x)
    mid = th + a / 2
    out = np.stack(np.broadcast_arrays(x + chord * np.cos(mid), y + chord * np.sin(mid), wrap_angle(th + a)), axis=-1)
    return out


def _pad(arrays: list[np.ndarray], k: int) -> np.ndarray:
    """Stack (k_i, ...) arrays into (n, k, ...) by repeating each one's last row (harmless for min/max)."""
    return np.stack([np.concatenate([a, np.repeat(a[-1:], k - len(a), axis=0)]) for a in arrays])


class CollisionChecker:
    """Continuous collision checks of a footprint in a world (see the module docstring).

    ``pose_free(pose)``, ``motion_free(pose, v, omega, dt)`` and their batched forms
    ``poses_free(poses)``, ``motions_free(poses, v, omega, dt)`` (poses (N, 3), one
    control for all). Touching counts as collision. ``margin`` is the largest growth of
    the footprint accepted along arcs (the sub-step count adapts to keep under it).
    """

    def __init__(self, world: World, footprint: Any = None, margin: float = 0.01):
        if not isinstance(world, World):
            raise ValueError(f"world: expected a World, got {type(world).__name__}")
        self.world = world
        self.footprint = Footprint.from_spec(footprint)
        self.margin = _positive(margin, "margin")
        self.bounds = world.bounds
        self.R = self.footprint.circumscribed_radius
        pieces = world.convex_pieces
        self.n_pieces = len(pieces)
        if pieces:
            kb = max(len(p) for p in pieces)
            self._bv = _pad(pieces, kb)                                   # (P, KB, 2) vertices
            self._bn = _pad([edge_normals(p) for p in pieces], kb)        # (P, KB, 2) outward normals
            self._bh = np.einsum("pkd,pkd->pk", self._bn, self._bv)       # support h_B(n) at own normals
            self._be = np.roll(self._bv, -1, axis=1) - self._bv           # edges (padding gives zero-length ones)
            self._be2 = np.maximum(np.einsum("pkd,pkd->pk", self._be, self._be), 1e-300)
            self._bbox = np.stack([self._bv[..., 0].min(1), self._bv[..., 1].min(1),
                                   self._bv[..., 0].max(1), self._bv[..., 1].max(1)], axis=1)
            self._bk = np.array([len(p) for p in pieces], dtype=np.int64)
        else:  # typed empty arrays for the compiled kernels
            self._bv = self._bn = np.zeros((0, 1, 2))
            self._bh = np.zeros((0, 1))
            self._bbox = np.zeros((0, 4))
            self._bk = np.zeros(0, dtype=np.int64)
        self._bounds_arr = np.array(self.bounds, dtype=float)
        if not self.footprint.is_disk:
            fps = self.footprint.convex_pieces
            ka = max(len(p) for p in fps)
            self._av = _pad(fps, ka)                                      # (F, KA, 2) body frame
            self._an = _pad([edge_normals(p) for p in fps], ka)           # (F, KA, 2)
        # the clearance grid gives a cheap proof of freedom far from everything
        self._cres = 0.1
        self._cxs, self._cys, self._cgrid = clearance_grid(world, self._cres)
        self._cnx, self._cny = len(self._cxs), len(self._cys)
        self._cgrid_rows = self._cgrid.tolist()  # list indexing beats numpy scalar indexing

    # ------------------------------------------------------------------ public API
    def pose_free(self, pose: Any) -> bool:
        """True when the footprint at ``pose`` touches no obstacle and is strictly inside the bounds."""
        x, y, th = float(pose[0]), float(pose[1]), float(pose[2])
        if not math.isfinite(x + y + th):
            return False
        if self._clear_by_grid(x, y, self.R):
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
        # (inlined clearance_bound: this is the env's step path)
        fx, fy = (x - self.bounds[0]) / self._cres, (y - self.bounds[1]) / self._cres
        ix, iy = int(round(fx)), int(round(fy))
        if 0 <= ix < self._cnx and 0 <= iy < self._cny and (
                self._cgrid_rows[iy][ix] - math.hypot(fx - ix, fy - iy) * self._cres > self.R + abs(v) * dt + 1e-9):
            return True
        n, delta = self._substeps(v, omega, dt)
        if HAVE_NUMBA:
            poses = _arc_poses_kernel(x, y, th, v, omega, dt, n)
        else:
            poses = self._arc_poses(np.array([[x, y, th]]), v, omega, dt, n)
        return bool(self._free(poses, delta)[0])

    def poses_free(self, poses: Any) -> np.ndarray:
        """Batched ``pose_free`` over poses (N, 3); returns a bool array (N,)."""
        p = np.asarray(poses, dtype=float).reshape(-1, 3)
        out = np.zeros(len(p), bool)
        ok = np.all(np.isfinite(p), axis=1)
        for s in range(0, len(p), 512):
            sl = slice(s, s + 512)
            out[sl] = self._free(p[sl][:, None, :], 0.0)
        return out & ok

    def motions_free(self, poses: Any, v: float, omega: float, dt: float) -> np.ndarray:
        """Batched ``motion_free`` for poses (N, 3) under one control; returns bool (N,)."""
        p = np.asarray(poses, dtype=float).reshape(-1, 3)
        v, omega, dt = float(v), float(omega), float(dt)
        if not all(math.isfinite(f) for f in (v, omega, dt)) or dt < 0:
            return np.zeros(len(p), bool)
        n, delta = self._substeps(v, omega, dt)
        out = np.zeros(len(p), bool)
        ok = np.all(np.isfinite(p), axis=1)
        for s in range(0, len(p), 256):
            sl = slice(s, s + 256)
            out[sl] = self._free(self._arc_poses(p[sl], v, omega, dt, n), delta)
        return out & ok

    def sweep_margin(self, v: float, omega: float, dt: float) -> tuple[int, float]:
        """(sub-steps, growth delta in m) that ``motion_free`` uses for this control."""
        return self._substeps(float(v), float(omega), float(dt))

    # ------------------------------------------------------------------ internals
    def clearance_bound(self, x: float, y: float) -> float:
        """A lower bound on the clearance of the point (x, y), from the cached 0.1 m grid.

        Clearance is 1-Lipschitz, so the nearest node's clearance minus the distance to
        it bounds it from below; 0 outside the grid.
        """
        fx, fy = (x - self.bounds[0]) / self._cres, (y - self.bounds[1]) / self._cres
        ix, iy = int(round(fx)), int(round(fy))
        if not (0 <= ix < len(self._cxs) and 0 <= iy < len(self._cys)):
            return 0.0
        return float(self._cgrid[iy, ix]) - math.hypot(fx - ix, fy - iy) * self._cres

    def _clear_by_grid(self, x: float, y: float, reach: float) -> bool:
        return self.clearance_bound(x, y) > reach + 1e-9

    def _substeps(self, v: float, omega: float, dt: float) -> tuple[int, float]:
        def sag(n: int) -> float:
            a = abs(omega) * dt / n
            if a < 1e-12:
                return 0.0
            s = 1.0 - math.cos(a / 2)  # sagitta of a unit-radius arc of turn a
            # rho <= |v| / |omega| + R for every footprint point (or |v|/|omega| for a disk's centre)
            return (abs(v) * dt / n) * s / a + (0.0 if self.footprint.is_disk else self.R * s)

        n = max(1, math.ceil(math.sqrt(sag(1) / self.margin)))  # sagitta ~ 1 / n^2
        while sag(n) > self.margin:
            n += 1
        return n, sag(n)

    @staticmethod
    def _arc_poses(p0: np.ndarray, v: float, omega: float, dt: float, n: int) -> np.ndarray:
        """(N, n + 1, 3) poses at t = i dt / n along the arc (theta unwrapped)."""
        t = dt * np.arange(n + 1) / n
        a = omega * t
        chord = v * t * np.sinc(a / (2 * np.pi))
        th = p0[:, None, 2]
        mid = th + a / 2
        return np.stack([p0[:, None, 0] + chord * np.cos(mid), p0[:, None, 1] + chord * np.sin(mid),
                         th + a + 0 * mid], axis=-1)

    def _free(self, poses: np.ndarray, delta: float) -> np.ndarray:
        """poses (N, J+1, 3) along each motion; True where the swept footprint grown by delta is free."""
        if HAVE_NUMBA:
            poses = np.ascontiguousarray(poses, dtype=np.float64)
            if self.footprint.is_disk:
                return _free_disk_kernel(poses, self.footprint.radius + delta, self._bv, self._bn, self._bh,
                                         self._bk, self._bbox, self._bounds_arr)
            return _free_polygon_kernel(poses, float(delta), self._av, self._an, self._bv, self._bn, self._bh,
                                        self._bbox, self._bounds_arr)
        return self._free_numpy(poses, delta)

    def _free_numpy(self, poses: np.ndarray, delta: float) -> np.ndarray:
        """The numpy reference of ``_free`` (and the fallback without numba)."""
        if self.footprint.is_disk:
            return self._free_disk(poses, delta)
        return self._free_polygon(poses, delta)

    def _near_pieces(self, pts_min: np.ndarray, pts_max: np.ndarray, reach: float) -> np.ndarray:
        if self.n_pieces == 0:
            return np.zeros(0, dtype=np.intp)
        b = self._bbox
        m = ((b[:, 0] <= pts_max[0] + reach) & (b[:, 2] >= pts_min[0] - reach)
             & (b[:, 1] <= pts_max[1] + reach) & (b[:, 3] >= pts_min[1] - reach))
        return np.flatnonzero(m)

    def _free_polygon(self, poses: np.ndarray, delta: float) -> np.ndarray:
        c, s = np.cos(poses[..., 2]), np.sin(poses[..., 2])                      # (N, J1)
        av = self._av                                                            # (F, KA, 2)
        cN, sN = c[:, :, None, None], s[:, :, None, None]
        wx = poses[..., 0][:, :, None, None] + cN * av[..., 0] - sN * av[..., 1]  # (N, J1, F, KA)
        wy = poses[..., 1][:, :, None, None] + sN * av[..., 0] + cN * av[..., 1]
        xmin, ymin, xmax, ymax = self.bounds
        free = ((wx.min(axis=(1, 2, 3)) - delta > xmin) & (wx.max(axis=(1, 2, 3)) + delta < xmax)
                & (wy.min(axis=(1, 2, 3)) - delta > ymin) & (wy.max(axis=(1, 2, 3)) + delta < ymax))
        if self.n_pieces == 0 or not free.any():
            return free
        near = self._near_pieces(np.array([wx.min(), wy.min()]), np.array([wx.max(), wy.max()]), delta)
        if near.size == 0:
            return free
        W = np.stack([wx, wy], axis=-1)                                          # (N, J1, F, KA, 2)
        if W.shape[1] > 1:  # sub-step j sweeps the hull of the footprints at poses j and j+1
            S = np.concatenate([W[:, :-1], W[:, 1:]], axis=3)                    # (N, J, F, 2KA, 2)
            chords = W[:, 1:] - W[:, :-1]                                        # (N, J, F, KA, 2)
            bridge = np.stack([chords[..., 1], -chords[..., 0]], axis=-1)
            bridge /= np.maximum(np.linalg.norm(bridge, axis=-1, keepdims=True), 1e-12)  # zero chords stay zero: harmless axes
            an = self._an
            n0 = np.stack([cN[:, :-1] * an[..., 0] - sN[:, :-1] * an[..., 1],
                           sN[:, :-1] * an[..., 0] + cN[:, :-1] * an[..., 1]], axis=-1)
            n1 = np.stack([cN[:, 1:] * an[..., 0] - sN[:, 1:] * an[..., 1],
                           sN[:, 1:] * an[..., 0] + cN[:, 1:] * an[..., 1]], axis=-1)
            U = np.concatenate([n0, n1, bridge], axis=3)                         # (N, J, F, KU, 2)
        else:  # a single pose: the footprint's own normals are its separating axes
            S = W
            an = self._an
            U = np.stack([cN * an[..., 0] - sN * an[..., 1], sN * an[..., 0] + cN * an[..., 1]], axis=-1)
        bv, bn, bh = self._bv[near], self._bn[near], self._bh[near]              # (P, KB, 2), (P, KB)
        # axes of the obstacle pieces: min over the swept points of n.s minus h_B(n)
        g1 = np.einsum("njfsd,pkd->njfpks", S, bn).min(axis=-1) - bh             # (N, J, F, P, KB)
        g1 = g1.max(axis=-1)                                                     # (N, J, F, P)
        # axes of the swept footprint, both ways: the gap between the projections of the
        # swept points and of the piece's vertices, whichever side the piece is on
        ps = np.einsum("njfsd,njfud->njfsu", S, U)                              # (N, J, F, 2KA, KU)
        pb = np.einsum("pkd,njfud->njfpku", bv, U)                              # (N, J, F, P, KB, KU)
        g2 = np.maximum(ps.min(axis=3)[:, :, :, None, :] - pb.max(axis=4),
                        pb.min(axis=4) - ps.max(axis=3)[:, :, :, None, :]).max(axis=-1)  # (N, J, F, P)
        sep = np.maximum(g1, g2).min(axis=(1, 2, 3))
        return free & (sep > delta)

    def _free_disk(self, poses: np.ndarray, delta: float) -> np.ndarray:
        r = self.footprint.radius + delta
        px, py = poses[..., 0], poses[..., 1]                                    # (N, J1)
        xmin, ymin, xmax, ymax = self.bounds
        free = ((px.min(1) - r > xmin) & (px.max(1) + r < xmax) & (py.min(1) - r > ymin) & (py.max(1) + r < ymax))
        if self.n_pieces == 0 or not free.any():
            return free
        near = self._near_pieces(np.array([px.min(), py.min()]), np.array([px.max(), py.max()]), r)
        if near.size == 0:
            return free
        bv, bn, bh, be, be2 = self._bv[near], self._bn[near], self._bh[near], self._be[near], self._be2[near]
        P0 = poses[..., :2]                                                      # (N, J1, 2)
        if P0.shape[1] > 1:
            A, B = P0[:, :-1], P0[:, 1:]                                         # chords (N, J, 2)
        else:
            A = B = P0
        d = _segment_polygon_distance(A, B, bv, bn, bh, be, be2)                 # (N, J, P)
        return free & (d.min(axis=(1, 2)) > r)


def _point_segment_dist2(px, py, ax, ay, ex, ey, e2):
    t = np.clip(((px - ax) * ex + (py - ay) * ey) / e2, 0.0, 1.0)
    dx, dy = px - ax - t * ex, py - ay - t * ey
    return dx * dx + dy * dy


def _segment_polygon_distance(A, B, bv, bn, bh, be, be2):
    """Exact distance between segments [A, B] (N, J, 2) and convex polygons (P, KB); 0 when they meet."""
    ax, ay = A[..., 0][..., None, None], A[..., 1][..., None, None]              # (N, J, 1, 1)
    bx, by = B[..., 0][..., None, None], B[..., 1][..., None, None]
    vx, vy, ex, ey = bv[..., 0], bv[..., 1], be[..., 0], be[..., 1]              # (P, KB)
    sx, sy = bx - ax, by - ay
    s2 = np.maximum(sx * sx + sy * sy, 1e-300)
    d2 = np.minimum.reduce([
        _point_segment_dist2(ax, ay, vx, vy, ex, ey, be2),                       # segment ends to edges
        _point_segment_dist2(bx, by, vx, vy, ex, ey, be2),
        _point_segment_dist2(vx, vy, ax, ay, sx, sy, s2),                        # polygon vertices to the segment
    ]).min(axis=-1)                                                              # (N, J, P)
    # proper crossings of the segment with an edge
    o1 = ex * (ay - vy) - ey * (ax - vx)
    o2 = ex * (by - vy) - ey * (bx - vx)
    o3 = sx * (vy - ay) - sy * (vx - ax)
    o4 = sx * (vy + ey - ay) - sy * (vx + ex - ax)
    cross = ((o1 * o2 <= 0) & (o3 * o4 <= 0) & (be2 > 1e-200) & (s2 > 1e-200)).any(axis=-1)
    inside = ((bn[..., 0] * ax + bn[..., 1] * ay - bh) <= 0).all(axis=-1)       # end A inside the piece
    return np.where(cross | inside, 0.0, np.sqrt(d2))


# ----------------------------------------------------------------------------- lidar

def _lidar_cache(world: World, n_rays: int):
    cache = world.__dict__.setdefault("_lidar_cache", {})
    if n_rays not in cache:
        e = world.edges
        a = e[:, 0]
        d = e[:, 1] - e[:, 0]
        normals = np.stack([d[:, 1], -d[:, 0]], axis=1)      # n_j = (e_y, -e_x), |n_j| = |e_j|
        ja = np.stack([-a[:, 1], a[:, 0]], axis=1)           # J a_j (J = rotation by +90 degrees)
        phi = 2 * np.pi * np.arange(n_rays) / n_rays
        rays = np.stack([np.cos(phi), np.sin(phi)], axis=1)  # body-frame ray directions (K, 2)
        cache[n_rays] = (np.ascontiguousarray(normals.T), np.einsum("md,md->m", a, normals),
                         np.ascontiguousarray(ja.T), rays)
    return cache[n_rays]


def lidar(world: World, pose: Any, n_rays: int = 32, max_range: float = 4.0) -> np.ndarray:
    """Ranges (n_rays,) from the reference point to the nearest obstacle edge or wall.

    Ray ``k`` points at ``theta + 2 pi k / n_rays``; ranges are capped at ``max_range``.
    Exact ray/segment intersection: ``p + t r = a + u e`` gives, with ``n = (e_y, -e_x)``
    and ``J`` the quarter turn, ``t = (a - p).n / r.n`` and ``u = r.J(a - p) / r.n``; a hit
    needs ``t >= 0`` and ``0 <= u <= 1``. The per-world edge arrays are cached; the env's
    step runs this every time, so it is compiled when numba is installed (the numpy
    reference ``_lidar_numpy`` computes the same over rays x edges arrays).
    """
    x, y, th = float(pose[0]), float(pose[1]), float(pose[2])
    if HAVE_NUMBA:
        seg, rays, starts = _lidar_cache_nb(world, int(n_rays))
        return _lidar_kernel(x, y, th, seg, rays, float(max_range), starts)
    return _lidar_numpy(world, x, y, th, int(n_rays), float(max_range))


def _lidar_cache_nb(world: World, n_rays: int):
    cache = world.__dict__.setdefault("_lidar_cache_nb", {})
    if n_rays not in cache:
        e = world.edges
        d = e[:, 1] - e[:, 0]
        phi = 2 * np.pi * np.arange(n_rays) / n_rays
        # packed into few arrays: numba's dispatch cost grows with the number of arguments
        starts = np.cumsum([0, 4] + [len(o) for o in world.obstacles]).astype(np.int64)
        cache[n_rays] = (np.ascontiguousarray(np.stack([e[:, 0, 0], e[:, 0, 1], d[:, 0], d[:, 1]])),
                         np.ascontiguousarray(np.stack([np.cos(phi), np.sin(phi)])), starts)
    return cache[n_rays]


def _lidar_numpy(world: World, x: float, y: float, th: float, n_rays: int, max_range: float) -> np.ndarray:
    """The numpy reference of ``lidar`` (and the fallback without numba)."""
    nT, an, jaT, rays = _lidar_cache(world, int(n_rays))
    c, s = math.cos(th), math.sin(th)
    r = rays @ np.array([[c, s], [-s, c]])              # world-frame ray directions (K, 2)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / (r @ nT)                            # 1 / (r . n)   (K, M)
        t = (an - (x * nT[0] + y * nT[1])) * inv        # ((a - p) . n) / (r . n)
        u = (r @ (jaT - np.array([[-y], [x]]))) * inv    # (r . J(a - p)) / (r . n)
    t[(u < 0) | (u > 1) | ~(t >= 0)] = np.inf           # ~(t >= 0) also drops NaN (parallel rays)
    out = t.min(axis=1)
    return np.minimum(out, max_range, out=out)


# ----------------------------------------------------------------------------- compiled kernels
# The env's step checks one motion and casts 32 rays against a few dozen edges: arrays so
# small that numpy's per-call overhead (~20 calls per check) dominates. The benchmark
# (benchmarks/bench_nh_unicycle.py) measured the numpy-only step at about 0.11x
# CartPole-v1's steps/s, against a goal of 0.5x, so the same arithmetic is also compiled
# with numba as plain loops (with early exits). The numpy versions above stay the
# reference and the fallback when numba is not installed; the tests check that both agree.

from .worlds import HAVE_NUMBA, _njit  # noqa: E402  (numba is optional; see envs.worlds)


@_njit
def _lidar_kernel(x, y, th, seg, rays, max_range, starts):
    """seg (4, M): edge starts and vectors; edges starts[i]:starts[i+1] close polygon i
    (the bound walls come first, as polygon 0)."""
    ax, ay, ex, ey = seg[0], seg[1], seg[2], seg[3]
    cphi, sphi = rays[0], rays[1]
    K = cphi.shape[0]
    M = ax.shape[0]
    # per-edge work once: cross(a - p, e), and culling of the edges no ray can hit first:
    # those beyond max_range, and obstacle edges facing away from p (a ray from outside a
    # closed polygon meets a facing edge first) unless p is inside that obstacle
    tn = np.empty(M)
    keep = np.empty(M, dtype=np.int64)
    nk = 0
    r2 = max_range * max_range
    for o in range(starts.shape[0] - 1):
        inside = o == 0  # the bounds: p is inside, every wall edge faces it
        if o > 0:
            for j in range(starts[o], starts[o + 1]):  # crossing-number point-in-polygon
                y0, y1 = ay[j], ay[j] + ey[j]
                if (y0 > y) != (y1 > y):
                    if x < ax[j] + (y - y0) * ex[j] / ey[j]:
                        inside = not inside
        for j in range(starts[o], starts[o + 1]):
            wx = ax[j] - x
            wy = ay[j] - y
            c = wx * ey[j] - wy * ex[j]  # = -(p - a) . n, n = (e_y, -e_x) the outward normal
            if not inside and c >= 0.0:
                continue
            e2 = ex[j] * ex[j] + ey[j] * ey[j]
            t = -(wx * ex[j] + wy * ey[j]) / e2 if e2 > 0.0 else 0.0
            t = min(max(t, 0.0), 1.0)
            dx = wx + t * ex[j]
            dy = wy + t * ey[j]
            if dx * dx + dy * dy > r2:
                continue
            tn[nk] = c
            keep[nk] = j
            nk += 1
    out = np.empty(K)
    c = math.cos(th)
    s = math.sin(th)
    for k in range(K):
        rx = c * cphi[k] - s * sphi[k]
        ry = s * cphi[k] + c * sphi[k]
        best = max_range
        for i in range(nk):
            j = keep[i]
            denom = rx * ey[j] - ry * ex[j]
            if denom == 0.0:
                continue
            t = tn[i] / denom
            if t < 0.0 or t >= best:
                continue
            u = ((ax[j] - x) * ry - (ay[j] - y) * rx) / denom
            if u >= 0.0 and u <= 1.0:
                best = t
        out[k] = best
    return out


@_njit
def _free_polygon_kernel(poses, delta, av, an, bv, bn, bh, bbox, bounds):
    """poses (N, J1, 3); footprint pieces av/an (F, KA, 2); obstacle pieces bv/bn (P, KB, 2), bh (P, KB)."""
    N, J1 = poses.shape[0], poses.shape[1]
    F, KA = av.shape[0], av.shape[1]
    P, KB = bv.shape[0], bv.shape[1]
    xmin, ymin, xmax, ymax = bounds[0], bounds[1], bounds[2], bounds[3]
    out = np.ones(N, dtype=np.bool_)
    W = np.empty((J1, F, KA, 2))
    U = np.empty((J1, F, KA, 2))
    S = np.empty((2 * KA, 2))
    axes = np.empty((3 * KA, 2))
    for i in range(N):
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
            out[i] = False
            continue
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
                    if (bbox[p, 0] > sx1 + delta or bbox[p, 2] < sx0 - delta
                            or bbox[p, 1] > sy1 + delta or bbox[p, 3] < sy0 - delta):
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
        out[i] = ok
    return out


@_njit
def _arc_poses_kernel(x, y, th, v, omega, dt, n):
    """(1, n + 1, 3) poses along one arc (compiled ``CollisionChecker._arc_poses``)."""
    out = np.empty((1, n + 1, 3))
    for i in range(n + 1):
        t = dt * i / n
        a = omega * t
        h = a / 2
        chord = v * t * (math.sin(h) / h if abs(h) > 1e-9 else 1.0 - h * h / 6)
        out[0, i, 0] = x + chord * math.cos(th + h)
        out[0, i, 1] = y + chord * math.sin(th + h)
        out[0, i, 2] = th + a
    return out


@_njit
def _pt_seg_d2(px, py, ax, ay, ex, ey):
    e2 = ex * ex + ey * ey
    t = 0.0
    if e2 > 0.0:
        t = ((px - ax) * ex + (py - ay) * ey) / e2
        t = min(max(t, 0.0), 1.0)
    dx = px - ax - t * ex
    dy = py - ay - t * ey
    return dx * dx + dy * dy


@_njit
def _free_disk_kernel(poses, r, bv, bn, bh, bk, bbox, bounds):
    """poses (N, J1, 3); the disk's centre chords against obstacle pieces (bk real vertex counts)."""
    N, J1 = poses.shape[0], poses.shape[1]
    P = bv.shape[0]
    out = np.ones(N, dtype=np.bool_)
    for i in range(N):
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
                if (bbox[p, 0] > max(ax, bx) + r or bbox[p, 2] < min(ax, bx) - r
                        or bbox[p, 1] > max(ay, by) + r or bbox[p, 3] < min(ay, by) - r):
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
                    d2 = min(d2, _pt_seg_d2(ax, ay, vx, vy, ex, ey), _pt_seg_d2(bx, by, vx, vy, ex, ey),
                             _pt_seg_d2(vx, vy, ax, ay, sx, sy))
                if d2 <= r * r:
                    ok = False
                    break
        out[i] = ok
    return out
