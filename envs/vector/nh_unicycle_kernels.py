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
from envs.navigation.collision import sweep_substeps, swept_free
from envs.navigation.distance_field import field_at_kernel
from envs.navigation.kinematics import arc_end, arc_poses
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
    field,
    fn,
    fpar,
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
    """New episodes of envs ``rows`` from starts ``S`` and goals ``G`` (their fields already written,
    ``ny`` x ``nx``, parameters ``fpar_w``): the counters cleared, the potential at each start and
    whether it already lies within the goal's tolerance (``NHUnicycleEnv.reset``'s arithmetic)."""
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
    apart (the kernel releases the GIL); the scratch (a start pose, the lidar's buffers) is the
    block's, allocated once."""
    p0 = np.empty((1, 3))
    scratch = (np.empty(rays.shape[1]), np.empty((4, rays.shape[1])), np.empty((4, 8)))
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
            prev[i, :] = 0.0
            prev[i, mode] = 1.0
        if last_mode[i] >= 0 and mode != last_mode[i]:
            switches[i] += 1
        last_mode[i] = mode
        steps[i] += 1
        terms[i, 0], terms[i, 1], terms[i, 2], terms[i, 3] = 0.0, -weights[1], 0.0, 0.0
        x, y, th = pose[i, 0], pose[i, 1], pose[i, 2]
        w = wid[i]
        # CollisionChecker.motion_free: the clearance-grid proof first, then the sweep
        fx, fy = (x - gpar[w, 0]) / gpar[w, 2], (y - gpar[w, 1]) / gpar[w, 2]
        ix, iy = int(fx + 0.5), int(fy + 0.5)
        lb = -np.inf
        if not (fx < -0.5 or fy < -0.5 or ix >= gn[w, 0] or iy >= gn[w, 1]):
            lb = grid[w, iy, ix] - math.hypot(fx - ix, fy - iy) * gpar[w, 2]
        free = lb > R + abs(v) * dt + 1e-9
        if not free:
            n, delta = sweep_substeps(v, om, dt, R, is_disk, margin)
            p0[0, 0], p0[0, 1], p0[0, 2] = x, y, th
            free = swept_free(
                arc_poses(p0, v, om, dt, n), delta, disk_r, av, an, bv[w], bn[w], bh[w], bk[w], bbox[w], bounds[w]
            )[0]
        collision[i] = not free
        if not free:
            terms[i, 3] = -weights[3]
        else:
            x, y, th = arc_end(x, y, th, v, om, dt)
            th = wrap_pi_kernel(th)
            pose[i, 0], pose[i, 1], pose[i, 2] = x, y, th
            path[i] += abs(v) * dt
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
