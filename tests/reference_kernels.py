"""numpy references of the models' compiled kernels, for the tests to compare against.

The product runs each kernel once, compiled (``envs.common.jit``); these are independent
vectorised formulations of the same arithmetic (rays x edges arrays, padded piece
arrays), so that a slip in a loop shows up as a disagreement.
"""

import math

import numpy as np


def arc_poses(p0, v, omega, dt, n):
    """(N, n + 1, 3) poses at t = i dt / n along the arc (theta unwrapped)."""
    t = dt * np.arange(n + 1) / n
    a = omega * t
    chord = v * t * np.sinc(a / (2 * np.pi))
    th = p0[:, None, 2]
    mid = th + a / 2
    return np.stack(
        [p0[:, None, 0] + chord * np.cos(mid), p0[:, None, 1] + chord * np.sin(mid), th + a + 0 * mid], axis=-1
    )


def free(cc, poses, delta):
    """``CollisionChecker._free`` by numpy: poses (N, J+1, 3) along each motion."""
    return _free_disk(cc, poses, delta) if cc.footprint.is_disk else _free_polygon(cc, poses, delta)


def _near_pieces(cc, pts_min, pts_max, reach):
    if cc.n_pieces == 0:
        return np.zeros(0, dtype=np.intp)
    b = cc._bbox
    m = (
        (b[:, 0] <= pts_max[0] + reach)
        & (b[:, 2] >= pts_min[0] - reach)
        & (b[:, 1] <= pts_max[1] + reach)
        & (b[:, 3] >= pts_min[1] - reach)
    )
    return np.flatnonzero(m)


def _free_polygon(cc, poses: np.ndarray, delta: float) -> np.ndarray:
    c, s = np.cos(poses[..., 2]), np.sin(poses[..., 2])  # (N, J1)
    av = cc._av  # (F, KA, 2)
    cN, sN = c[:, :, None, None], s[:, :, None, None]
    wx = poses[..., 0][:, :, None, None] + cN * av[..., 0] - sN * av[..., 1]  # (N, J1, F, KA)
    wy = poses[..., 1][:, :, None, None] + sN * av[..., 0] + cN * av[..., 1]
    xmin, ymin, xmax, ymax = cc.bounds
    free = (
        (wx.min(axis=(1, 2, 3)) - delta > xmin)
        & (wx.max(axis=(1, 2, 3)) + delta < xmax)
        & (wy.min(axis=(1, 2, 3)) - delta > ymin)
        & (wy.max(axis=(1, 2, 3)) + delta < ymax)
    )
    if cc.n_pieces == 0 or not free.any():
        return free
    near = _near_pieces(cc, np.array([wx.min(), wy.min()]), np.array([wx.max(), wy.max()]), delta)
    if near.size == 0:
        return free
    W = np.stack([wx, wy], axis=-1)  # (N, J1, F, KA, 2)
    if W.shape[1] > 1:  # sub-step j sweeps the hull of the footprints at poses j and j+1
        S = np.concatenate([W[:, :-1], W[:, 1:]], axis=3)  # (N, J, F, 2KA, 2)
        chords = W[:, 1:] - W[:, :-1]  # (N, J, F, KA, 2)
        bridge = np.stack([chords[..., 1], -chords[..., 0]], axis=-1)
        bridge /= np.maximum(
            np.linalg.norm(bridge, axis=-1, keepdims=True), 1e-12
        )  # zero chords stay zero: harmless axes
        an = cc._an
        n0 = np.stack(
            [cN[:, :-1] * an[..., 0] - sN[:, :-1] * an[..., 1], sN[:, :-1] * an[..., 0] + cN[:, :-1] * an[..., 1]],
            axis=-1,
        )
        n1 = np.stack(
            [cN[:, 1:] * an[..., 0] - sN[:, 1:] * an[..., 1], sN[:, 1:] * an[..., 0] + cN[:, 1:] * an[..., 1]], axis=-1
        )
        U = np.concatenate([n0, n1, bridge], axis=3)  # (N, J, F, KU, 2)
    else:  # a single pose: the footprint's own normals are its separating axes
        S = W
        an = cc._an
        U = np.stack([cN * an[..., 0] - sN * an[..., 1], sN * an[..., 0] + cN * an[..., 1]], axis=-1)
    bv, bn, bh = cc._bv[near], cc._bn[near], cc._bh[near]  # (P, KB, 2), (P, KB)
    # axes of the obstacle pieces: min over the swept points of n.s minus h_B(n)
    g1 = np.einsum("njfsd,pkd->njfpks", S, bn).min(axis=-1) - bh  # (N, J, F, P, KB)
    g1 = g1.max(axis=-1)  # (N, J, F, P)
    # axes of the swept footprint, both ways: the gap between the projections of the
    # swept points and of the piece's vertices, whichever side the piece is on
    ps = np.einsum("njfsd,njfud->njfsu", S, U)  # (N, J, F, 2KA, KU)
    pb = np.einsum("pkd,njfud->njfpku", bv, U)  # (N, J, F, P, KB, KU)
    g2 = np.maximum(
        ps.min(axis=3)[:, :, :, None, :] - pb.max(axis=4), pb.min(axis=4) - ps.max(axis=3)[:, :, :, None, :]
    ).max(axis=-1)  # (N, J, F, P)
    sep = np.maximum(g1, g2).min(axis=(1, 2, 3))
    return free & (sep > delta)


def _free_disk(cc, poses: np.ndarray, delta: float) -> np.ndarray:
    r = cc.footprint.radius + delta
    px, py = poses[..., 0], poses[..., 1]  # (N, J1)
    xmin, ymin, xmax, ymax = cc.bounds
    free = (px.min(1) - r > xmin) & (px.max(1) + r < xmax) & (py.min(1) - r > ymin) & (py.max(1) + r < ymax)
    if cc.n_pieces == 0 or not free.any():
        return free
    near = _near_pieces(cc, np.array([px.min(), py.min()]), np.array([px.max(), py.max()]), r)
    if near.size == 0:
        return free
    bv, bn, bh = cc._bv[near], cc._bn[near], cc._bh[near]
    be = np.roll(bv, -1, axis=1) - bv  # edges (padding: zero-length)
    be2 = np.maximum(np.einsum("pkd,pkd->pk", be, be), 1e-300)
    P0 = poses[..., :2]  # (N, J1, 2)
    if P0.shape[1] > 1:
        A, B = P0[:, :-1], P0[:, 1:]  # chords (N, J, 2)
    else:
        A = B = P0
    d = _segment_polygon_distance(A, B, bv, bn, bh, be, be2)  # (N, J, P)
    return free & (d.min(axis=(1, 2)) > r)


def _point_segment_dist2(px, py, ax, ay, ex, ey, e2):
    t = np.clip(((px - ax) * ex + (py - ay) * ey) / e2, 0.0, 1.0)
    dx, dy = px - ax - t * ex, py - ay - t * ey
    return dx * dx + dy * dy


def _segment_polygon_distance(A, B, bv, bn, bh, be, be2):
    """Exact distance between segments [A, B] (N, J, 2) and convex polygons (P, KB); 0 when they meet."""
    ax, ay = A[..., 0][..., None, None], A[..., 1][..., None, None]  # (N, J, 1, 1)
    bx, by = B[..., 0][..., None, None], B[..., 1][..., None, None]
    vx, vy, ex, ey = bv[..., 0], bv[..., 1], be[..., 0], be[..., 1]  # (P, KB)
    sx, sy = bx - ax, by - ay
    s2 = np.maximum(sx * sx + sy * sy, 1e-300)
    d2 = np.minimum.reduce(
        [
            _point_segment_dist2(ax, ay, vx, vy, ex, ey, be2),  # segment ends to edges
            _point_segment_dist2(bx, by, vx, vy, ex, ey, be2),
            _point_segment_dist2(vx, vy, ax, ay, sx, sy, s2),  # polygon vertices to the segment
        ]
    ).min(axis=-1)  # (N, J, P)
    # proper crossings of the segment with an edge
    o1 = ex * (ay - vy) - ey * (ax - vx)
    o2 = ex * (by - vy) - ey * (bx - vx)
    o3 = sx * (vy - ay) - sy * (vx - ax)
    o4 = sx * (vy + ey - ay) - sy * (vx + ex - ax)
    cross = ((o1 * o2 <= 0) & (o3 * o4 <= 0) & (be2 > 1e-200) & (s2 > 1e-200)).any(axis=-1)
    inside = ((bn[..., 0] * ax + bn[..., 1] * ay - bh) <= 0).all(axis=-1)  # end A inside the piece
    return np.where(cross | inside, 0.0, np.sqrt(d2))


def lidar(world, x, y, th, n_rays, max_range):
    """``envs.navigation.lidar.lidar`` over rays x edges arrays."""
    e = world.edges
    a = e[:, 0]
    d = e[:, 1] - e[:, 0]
    nT = np.stack([d[:, 1], -d[:, 0]], axis=1).T  # n_j = (e_y, -e_x), |n_j| = |e_j|
    an = np.einsum("md,dm->m", a, nT)
    jaT = np.stack([-a[:, 1], a[:, 0]], axis=1).T  # J a_j (J = rotation by +90 degrees)
    phi = 2 * np.pi * np.arange(n_rays) / n_rays
    rays = np.stack([np.cos(phi), np.sin(phi)], axis=1)
    c, s = math.cos(th), math.sin(th)
    r = rays @ np.array([[c, s], [-s, c]])  # world-frame ray directions (K, 2)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / (r @ nT)  # 1 / (r . n)   (K, M)
        t = (an - (x * nT[0] + y * nT[1])) * inv  # ((a - p) . n) / (r . n)
        u = (r @ (jaT - np.array([[-y], [x]]))) * inv  # (r . J(a - p)) / (r . n)
    t[(u < 0) | (u > 1) | ~(t >= 0)] = np.inf  # ~(t >= 0) also drops NaN (parallel rays)
    return np.minimum(t.min(axis=1), max_range)


def observation(env, x, y, th, gx, gy, gth):
    """``NHUnicycleEnv``'s observation, term by term."""
    out = np.empty(env.n_rays + 5, dtype=np.float32)
    out[: env.n_rays] = lidar(env.world, x, y, th, env.n_rays, env.max_range) / env.max_range
    dx, dy = gx - x, gy - y
    d = math.hypot(dx, dy)
    b = math.atan2(dy, dx) - th if d > 0 else 0.0
    he = gth - th
    diag = math.hypot(env.world.width, env.world.height)
    out[env.n_rays :] = (min(d / diag, 1.0), math.cos(b), math.sin(b), math.cos(he), math.sin(he))
    return out


def field_at(f, x, y):
    """``DistanceField.at``: bilinear, or the best reached corner plus the distance to it."""
    xmin, ymin, xmax, ymax = f.bounds
    if not (xmin <= x <= xmax and ymin <= y <= ymax):
        return math.inf
    g = f.grid
    ny, nx = g.shape
    fx = (x - f.origin[0]) / f.resolution
    fy = (y - f.origin[1]) / f.resolution
    ix = min(max(int(fx), 0), nx - 2) if nx > 1 else 0
    iy = min(max(int(fy), 0), ny - 2) if ny > 1 else 0
    tx, ty = fx - ix, fy - iy
    ix1, iy1 = min(ix + 1, nx - 1), min(iy + 1, ny - 1)
    d = [g[iy, ix], g[iy, ix1], g[iy1, ix], g[iy1, ix1]]
    if all(v < math.inf for v in d):
        return float((d[0] * (1 - tx) + d[1] * tx) * (1 - ty) + (d[2] * (1 - tx) + d[3] * tx) * ty)
    corners = ((0, 0), (1, 0), (0, 1), (1, 1))
    return min(
        (float(v) + f.resolution * math.hypot(tx - cx, ty - cy) for v, (cx, cy) in zip(d, corners) if v < math.inf),
        default=math.inf,
    )


def draw_pairs(world, checker, starts, goals, rng):
    """``envs.vector.nh_start_goal.draw_pairs`` by numpy, as it was written before its compiled
    rounds: every round's candidates labelled and footprint-tested together
    (``rng.uniform``, ``checker.poses_free``), the picks by argmax."""
    from envs.navigation.clearance import component_labels
    from envs.navigation.nh_unicycle import CONNECT_RES, MIN_GOAL_DISTANCE

    m = len(starts)
    S = np.array([np.zeros(3) if s is None else s for s in starts], dtype=float).reshape(m, 3)
    G = np.array([np.zeros(3) if g is None else g for g in goals], dtype=float).reshape(m, 3)
    have_s = np.array([s is not None for s in starts], dtype=bool)
    have_g = np.array([g is not None for g in goals], dtype=bool)
    R, grid = checker.R, checker.grid
    labels = component_labels(world, R, CONNECT_RES)

    def label(p):
        fx, fy = (p[..., 0] - grid.x0) / grid.res, (p[..., 1] - grid.y0) / grid.res
        ix = np.clip((fx + 0.5).astype(np.int64), 0, grid.nx - 1)
        iy = np.clip((fy + 0.5).astype(np.int64), 0, grid.ny - 1)
        lb = grid.values[iy, ix] - np.hypot(fx - ix, fy - iy) * grid.res
        return np.where((fx >= -0.5) & (fy >= -0.5) & (lb > R), labels[iy, ix], 0), lb

    drawn, tries = np.zeros(m, dtype=bool), np.zeros(m, dtype=np.int64)
    xmin, ymin, xmax, ymax = world.bounds
    for _ in range(200):
        todo = np.flatnonzero(~(have_s & have_g))
        if todo.size == 0:
            return S, G
        k = 32
        cand = rng.uniform((xmin, ymin, -math.pi), (xmax, ymax, math.pi), size=(todo.size, k, 3))
        lab, lb = label(cand)
        good = lb > R + CONNECT_RES / 2
        flat = good.reshape(-1)
        flat[flat] = checker.poses_free(cand.reshape(-1, 3)[flat])
        first = np.argmax(good, axis=1)
        new = ~have_s[todo] & ~have_g[todo] & good.any(axis=1)
        fresh = todo[new]
        S[fresh], have_s[fresh], drawn[fresh], tries[fresh] = cand[new, first[new]], True, True, -1
        part = np.flatnonzero(have_s[todo] != have_g[todo])
        if part.size:
            rows = todo[part]
            fixed = np.where(have_s[rows, None], S[rows], G[rows])
            flab, _ = label(fixed)
            c = cand[part]
            ok = (
                good[part]
                & (lab[part] == flab[:, None])
                & (flab[:, None] > 0)
                & (np.hypot(c[..., 0] - fixed[:, None, 0], c[..., 1] - fixed[:, None, 1]) >= MIN_GOAL_DISTANCE)
            )
            ok &= ~new[part, None] | (np.arange(k) > first[part, None])
            hit = ok.any(axis=1)
            p = c[np.arange(len(part)), np.argmax(ok, axis=1)]
            for have, arr, sel in ((have_g, G, have_s[rows] & hit), (have_s, S, have_g[rows] & hit)):
                arr[rows[sel]] = p[sel]
                have[rows[sel]] = True
            tries[rows] += 1
            stuck = rows[~hit & drawn[rows] & (tries[rows] >= 3)]
            have_s[stuck] = drawn[stuck] = False
    raise ValueError("no pair")


def random_convex(rng, lo, hi):
    """``envs.navigation.worlds._random_convex`` by numpy, as it was first written: the centre by
    ``rng.uniform(lo, hi, size=2)``, then a rotated rectangle by a matrix product or a regular
    polygon from an angle array."""
    c = rng.uniform(lo, hi, size=2)
    if rng.random() < 0.5:
        w, h = rng.uniform(0.4, 2.5), rng.uniform(0.3, 1.2)
        ang = rng.uniform(0, np.pi)
        local = np.array([[-w, -h], [w, -h], [w, h], [-w, h]]) / 2
        rot = np.array([[np.cos(ang), -np.sin(ang)], [np.sin(ang), np.cos(ang)]])
        return c + local @ rot.T
    r, k, phase = rng.uniform(0.3, 0.9), int(rng.integers(3, 8)), rng.uniform(0, 2 * np.pi)
    a = phase + 2 * np.pi * np.arange(k) / k
    return np.stack([c[0] + r * np.cos(a), c[1] + r * np.sin(a)], axis=1)


def piece_tables(pieces):
    """``envs.navigation.collision._piece_tables`` by numpy: padded vertices and ``edge_normals``,
    their supports by ``einsum``, the boxes by min and max."""
    from envs.navigation.cspace import edge_normals

    kb = max(len(p) for p in pieces)

    def pad(arrays):
        return np.stack([np.concatenate([a, np.repeat(a[-1:], kb - len(a), axis=0)]) for a in arrays])

    bv, bn = pad(pieces), pad([edge_normals(p) for p in pieces])
    bh = np.einsum("pkd,pkd->pk", bn, bv)
    bbox = np.stack([bv[..., 0].min(1), bv[..., 1].min(1), bv[..., 0].max(1), bv[..., 1].max(1)], axis=1)
    return bv, bn, bh, bbox, np.array([len(p) for p in pieces])


def lidar_tables(world, n_rays):
    """``envs.navigation.lidar.lidar_tables`` by numpy: the edges' starts and vectors, each ring's
    box by min and max over its edges, the ray directions."""
    e = world.edges
    d = e[:, 1] - e[:, 0]
    starts = np.cumsum([0, 4] + [len(o) for o in world.obstacles]).astype(np.int64)
    ring = np.repeat(np.arange(len(starts) - 1), np.diff(starts))
    boxes = np.array(
        [
            [e[a:b, :, 0].min(), e[a:b, :, 1].min(), e[a:b, :, 0].max(), e[a:b, :, 1].max()]
            for a, b in zip(starts[:-1], starts[1:])
        ]
    )
    seg = np.concatenate([np.stack([e[:, 0, 0], e[:, 0, 1], d[:, 0], d[:, 1]]), boxes[ring].T])
    phi = 2 * np.pi * np.arange(n_rays) / n_rays
    return seg, np.stack([np.cos(phi), np.sin(phi)]), starts
