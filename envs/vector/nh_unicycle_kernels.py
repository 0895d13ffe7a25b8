"""Compiled kernels of the native ``NHUnicycle-v0`` vector env (``envs.vector.nh_unicycle``).

A step of a block of envs (``step_kernel``), their observations (``observe_kernel``) and the
state of new episodes (``start_state``): the single env's arithmetic, statement for statement,
on rows of the env's arrays, so that the vector env's floats equal the single env's bit for
bit (``tests/test_vector_nh_unicycle.py``). The kernels release the GIL; each env writes only
its own rows, so blocks of envs may run on separate threads.
"""

from __future__ import annotations

import math

import numpy as np

from envs.common.angles import wrap_pi_kernel
from envs.common.jit import njit
from envs.navigation.collision import sweep_substeps, swept_motion_free
from envs.navigation.distance_field import corner_field_at_kernel, field_at_kernel
from envs.navigation.kinematics import arc_end, arc_poses_into
from envs.navigation.lidar import lidar_union_kernel
from envs.navigation.observations import observation_from_ranges

__all__ = ["step_kernel", "observe_kernel", "start_state"]


@njit
def _at_goal(x, y, th, goal, i, tol):
    """``NHUnicycleEnv._at_goal`` for env ``i`` at ``(x, y, th)``; ``tol``: the env's ``_tol``."""
    dx, dy = goal[i, 0] - x, goal[i, 1] - y
    if dx * dx + dy * dy > tol[2]:
        return False
    return tol[1] < 0.0 or abs(wrap_pi_kernel(goal[i, 2] - th)) <= tol[1]


@njit
def start_state(
    rows,
    S,
    G,
    ny,
    nx,
    fpar_w,
    use_rows,
    rows_w,
    slots_w,
    w_w,
    field,
    fn,
    fpar,
    row_field,
    cslot,
    cw,
    pose,
    goal,
    start,
    tol,
    phi,
    success,
    last_mode,
    path,
    switches,
    steps,
    terms,
    collision,
    prev,
):
    """New episodes of envs ``rows`` from starts ``S`` and goals ``G`` (their fields ``ny`` x ``nx``,
    parameters ``fpar_w``, already written into ``field``, or with ``use_rows`` read from the world's
    kept rows ``rows_w`` through the goals' row slots ``slots_w`` and corner weights ``w_w``,
    ``envs.navigation.distance_field.goal_corner_rows``): the counters cleared, the potential at each
    start and whether it already lies within the goal's tolerance (``NHUnicycleEnv.reset``'s arithmetic)."""
    for m in range(rows.shape[0]):
        i = rows[m]
        pose[i, :] = S[m]
        start[i, :] = S[m]
        goal[i, :] = G[m]
        fn[i, 0], fn[i, 1] = ny, nx
        fpar[i, :] = fpar_w
        last_mode[i], path[i], switches[i], steps[i], collision[i] = -1, 0.0, 0, 0, False
        terms[i, :] = 0.0
        prev[i, :] = 0.0
        row_field[i] = use_rows
        if use_rows:
            cslot[i, :] = slots_w[m]
            cw[i, :] = w_w[m]
            phi[i] = corner_field_at_kernel(rows_w, cslot, cw, i, fpar, ny, nx, pose[i, 0], pose[i, 1])
        else:
            phi[i] = field_at_kernel(field[i, :ny, :nx], fpar_w, pose[i, 0], pose[i, 1])
        success[i] = _at_goal(pose[i, 0], pose[i, 1], pose[i, 2], goal, i, tol)


@njit
def step_kernel(
    lo,
    hi,
    reward,
    done,
    act,
    mask,
    continuous,
    controls,
    speed,
    turn_rate,
    dt,
    margin,
    R,
    is_disk,
    weights,
    tol,
    pose,
    goal,
    phi,
    last_mode,
    path,
    switches,
    steps,
    wid,
    terms,
    success,
    collision,
    prev,
    grid,
    gpar,
    gn,
    disk_r,
    av,
    an,
    bv,
    bn,
    bh,
    bk,
    bbox,
    bounds,
    field,
    fpar,
    fn,
    row_field,
    row_tab,
    cslot,
    cw,
    want_obs,
    obs,
    seg,
    rays,
    max_range,
    starts,
    diag,
    cells,
):
    """One step of envs ``lo:hi`` where ``mask`` (into ``reward``, ``done``); the single env's step,
    statement for statement. Each env touches only its own rows, so blocks of envs may run
    apart (the kernel releases the GIL); the scratch (the sweep's poses and work, the lidar's
    buffers) is the block's, allocated once, and a world's collision tables are taken from the
    stacked ones only where the world changes from one env to the next (six arrays were
    allocated and six views taken for each env the clearance grid did not clear, a fifth of
    them at 1024 envs on the maze: a few per cent of the kernel's time on
    ``benchmarks.bench_vector_nh``'s step). An env with ``row_field`` reads its field from the kept
    rows ``row_tab`` (its row slots ``cslot``, corner weights ``cw``; ``corner_field_at_kernel``),
    the others from ``field``; a turn on the spot reads neither (see below)."""
    F, KA = av.shape[0], av.shape[1]
    J = 2  # the sweep's poses: grown where a motion needs more sub-steps
    path_poses, W, U = np.empty((1, J, 3)), np.empty((J, F, KA, 2)), np.empty((J, F, KA, 2))
    S, axes = np.empty((2 * KA, 2)), np.empty((3 * KA, 2))
    scratch = (np.empty(rays.shape[1]), np.empty((4, rays.shape[1])), np.empty((4, 8)))
    wc = 0
    bvw, bnw, bhw, bkw, bboxw, boundsw = bv[0], bn[0], bh[0], bk[0], bbox[0], bounds[0]
    for i in range(lo, hi):
        if not mask[i]:
            continue
        if continuous:
            a0, a1 = float(act[i, 0]), float(act[i, 1])
            v, om = a0 * speed, a1 * turn_rate
            mode = 3 * (int(a0 > 1e-3) - int(a0 < -1e-3) + 1) + (int(a1 > 1e-3) - int(a1 < -1e-3) + 1)
            prev[i, 0], prev[i, 1] = v / speed, om / turn_rate
        else:
            mode = int(act[i, 0])
            v, om = controls[mode, 0], controls[mode, 1]
            for k in range(prev.shape[1]):
                prev[i, k] = 0.0
            prev[i, mode] = 1.0
        if last_mode[i] >= 0 and mode != last_mode[i]:
            switches[i] += 1
        last_mode[i] = mode
        steps[i] += 1
        terms[i, 0], terms[i, 1], terms[i, 2], terms[i, 3] = 0.0, -weights[1], 0.0, 0.0
        x, y, th = pose[i, 0], pose[i, 1], pose[i, 2]
        w = wid[i]
        if w != wc:
            wc = w
            bvw, bnw, bhw, bkw, bboxw, boundsw = bv[w], bn[w], bh[w], bk[w], bbox[w], bounds[w]
        # CollisionChecker.motion_free: the clearance-grid proof first, then the sweep
        fx, fy = (x - gpar[w, 0]) / gpar[w, 2], (y - gpar[w, 1]) / gpar[w, 2]
        ix, iy = int(fx + 0.5), int(fy + 0.5)
        lb = -np.inf
        if not (fx < -0.5 or fy < -0.5 or ix >= gn[w, 0] or iy >= gn[w, 1]):
            lb = grid[w, iy, ix] - math.hypot(fx - ix, fy - iy) * gpar[w, 2]
        free = lb > R + abs(v) * dt + 1e-9
        if not free:
            n, delta = sweep_substeps(v, om, dt, R, is_disk, margin)
            if n + 1 > J:
                J = n + 1
                path_poses, W, U = np.empty((1, J, 3)), np.empty((J, F, KA, 2)), np.empty((J, F, KA, 2))
            arc_poses_into(path_poses, 0, x, y, th, v, om, dt, n)
            free = swept_motion_free(
                path_poses, 0, n + 1, delta, disk_r, av, an, bvw, bnw, bhw, bkw, bboxw, boundsw, W, U, S, axes
            )
        collision[i] = not free
        if not free:
            terms[i, 3] = -weights[3]
        else:
            x1, y1, th = arc_end(x, y, th, v, om, dt)
            th = wrap_pi_kernel(th)
            pose[i, 0], pose[i, 1], pose[i, 2] = x1, y1, th
            path[i] += abs(v) * dt
            # where the point has not moved (a turn on the spot) the field there is the potential
            # held, phi[i] being the field at the pose throughout (the same float: the same
            # arithmetic on the same x and y; half the look-ups under random actions)
            f = phi[i]
            if x1 != x or y1 != y:
                x, y = x1, y1
                if row_field[i]:
                    f = corner_field_at_kernel(row_tab, cslot, cw, i, fpar, fn[i, 0], fn[i, 1], x, y)
                else:
                    f = field_at_kernel(field[i, : fn[i, 0], : fn[i, 1]], fpar[i], x, y)
            if f < np.inf and phi[i] < np.inf:
                terms[i, 0] = weights[0] * (phi[i] - f)
            phi[i] = f
        ok = free and _at_goal(x, y, th, goal, i, tol)
        success[i] = ok
        if ok:
            terms[i, 2] = weights[2]
        reward[i] = terms[i, 1] + terms[i, 3] + terms[i, 0] + terms[i, 2]
        done[i] = ok or not free
        if want_obs:
            _observe_one(i, w, x, y, th, goal, obs, seg, rays, max_range, starts, diag, cells, scratch)


@njit
def _observe_one(i, w, x, y, th, goal, obs, seg, rays, max_range, starts, diag, cells, scratch):
    """The single env's observation (``vector_observation_kernel``) of env ``i``, its lidar from the
    cell tables (``envs.navigation.lidar.lidar_union_kernel``: the same ranges to the bit), written into
    ``obs[i]`` through the caller's ``scratch`` (ranges, the rays' work, hits)."""
    ok, cpar, offsets, entries, lbs, uoff, uent = cells
    ranges = lidar_union_kernel(
        x,
        y,
        th,
        w,
        seg,
        rays,
        max_range,
        starts,
        ok,
        cpar,
        offsets,
        entries,
        lbs,
        uoff,
        uent,
        scratch[0],
        scratch[1],
        scratch[2],
    )
    observation_from_ranges(ranges, x, y, th, goal[i, 0], goal[i, 1], goal[i, 2], max_range, diag[w], obs[i])


@njit
def observe_kernel(idx, pose, goal, wid, obs, seg, rays, max_range, starts, diag, cells):
    scratch = (np.empty(rays.shape[1]), np.empty((4, rays.shape[1])), np.empty((4, 8)))
    for i in idx:
        _observe_one(
            i, wid[i], pose[i, 0], pose[i, 1], pose[i, 2], goal, obs, seg, rays, max_range, starts, diag, cells, scratch
        )
