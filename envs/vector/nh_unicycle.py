"""NHUnicycle-v0 as a native vector env: every env's state in arrays, one compiled step for all.

``gym.make_vec("envs:NHUnicycle-v0", num_envs=64, world="maze")`` builds
:class:`NHUnicycleVectorEnv` (the registration's ``vector_entry_point``).
"""

from __future__ import annotations

import inspect
import math
from typing import Any

import numpy as np
from gymnasium.spaces import MultiDiscrete
from gymnasium.vector.utils import batch_space

from envs.common.checks import check_int
from envs.navigation.collision import check_pose, collision_checker
from envs.navigation.distance_field import (
    DistanceField,
    field_shape,
    goal_corner_rows,
    precompute_distance_rows,
    write_distance_fields,
)
from envs.navigation.kinematics import action_masks_after, action_velocities
from envs.navigation.lidar import lidar_cell_tables, lidar_cell_unions, lidar_tables
from envs.navigation.nh_unicycle import FIELD_RES, REWARD_TERMS, NHUnicycleEnv
from envs.navigation.observations import DictObservation
from envs.navigation.worlds import World, is_shared_layout, make_world
from envs.vector.base import ArrayVectorEnv
from envs.vector.nh_start_goal import draw_pairs
from envs.vector.nh_unicycle_kernels import observe_kernel, start_state, step_kernel

__all__ = ["NHUnicycleVectorEnv"]

_PRECOMPUTE_ENVS = 128


def _stack(arrays: list[np.ndarray], fill: float) -> np.ndarray:
    """Arrays of one rank padded with ``fill`` to a common shape and stacked."""
    shape = np.max([a.shape for a in arrays], axis=0)
    out = np.full((len(arrays), *shape), fill, dtype=np.result_type(*arrays))
    for k, a in enumerate(arrays):
        out[(k, *map(slice, a.shape))] = a
    return out


def _pad_rows(a: np.ndarray, k: int, axis: int) -> np.ndarray:
    """Repeat the last entry along ``axis`` up to length ``k`` (harmless for the kernels' min/max)."""
    if a.shape[axis] == 0 or a.shape[axis] >= k:
        return a
    last = np.take(a, [-1], axis=axis)
    return np.concatenate([a, np.repeat(last, k - a.shape[axis], axis=axis)], axis=axis)


class NHUnicycleVectorEnv(ArrayVectorEnv):
    """``num_envs`` copies of ``NHUnicycle-v0`` stepped together (same dynamics, same arguments).

    ## Description
    The single env (``envs.navigation.nh_unicycle.NHUnicycleEnv``, the reference) with the state of
    every env in arrays: poses, goals, distance fields, episode counters. A step is one
    compiled loop over the envs (``envs.vector.nh_unicycle_kernels``, ``envs.common.jit``) calling the
    single env's own kernels: the clearance-grid proof and the sweep of ``envs.navigation.collision``
    (``sweep_substeps``, ``swept_free``), the exact arc of ``envs.navigation.kinematics``, the field look-up of
    ``envs.navigation.distance_field`` and the observation kernel of ``envs.navigation.observations``. From the
    same world, start, goal and actions it returns the single env's observations, rewards,
    flags and infos exactly (``tests/test_vector_nh_unicycle.py``). With 128 envs or more the lidar
    reads per-world cell tables (``envs.navigation.lidar.lidar_union_kernel``: each ray against the
    edges of its cell, the same ranges to the bit, ``tests/test_lidar_cells.py``).

    ## Spaces, rewards, episode end, info
    The single env's, batched (``batch_space``; ``info`` as ``SyncVectorEnv`` batches it, with
    ``"_key"`` masks). The time limit is the vector env's own ``max_episode_steps`` (``make_vec``
    passes the registration's 500). ``autoreset_mode``: ``"next_step"`` (default) or
    ``"same_step"`` (``envs.vector.base``), in ``metadata["autoreset_mode"]``.

    ## Resets
    ``reset(seed=..., options=...)`` takes the single env's keys ``"start"``, ``"goal"``
    and ``"world"``; each value is one value for every env or a sequence of ``num_envs``
    values (``{"start": (N, 3) array}``, ``{"world": ["maze", "forest", ...]}``). Starts and
    goals are drawn as the single env draws them (uniform over free poses with room for the
    circumscribed disk, goal >= 3 m away in the same conservative component), in batches of
    candidates tested together (``envs.vector.nh_start_goal``). A goal's field is the minimum over
    the cached grid distances from its cell's corners (the arithmetic of the single env's
    ``distance_fields``). For a named layout, and with 128 envs or more for any world, the rows
    of every node are computed at a world's first reset (about 0.4 s on a 10 m x 10 m world),
    since the goals of the first resets use most of them anyway; a goal then keeps only its
    four rows' slots, and the step reads the field's four corner values at the pose from them
    (``envs.navigation.distance_field.goal_corner_rows``, ``corner_field_at_kernel``: the same floats),
    in one world at a time (the first whose rows are kept; a world's 54 MB of rows are not
    copied). Otherwise (the dict observation, which shows the field; the other worlds) the
    field is written into the envs' table at the reset (``write_distance_fields``).

    ## Random worlds
    ``world="random"`` draws, at every ``reset(seed=...)`` (and the first reset), a pool of
    ``world_pool`` random worlds (default 16) from ``np_random``; each episode then runs in a
    pool world drawn uniformly from ``np_random``. A new random world costs about 10 ms plus
    its cached tables, so drawing one per episode would dominate the step; the pool keeps a
    reset cheap at the price of the distribution: episodes see ``world_pool`` worlds per seed
    instead of a new one each (raise ``world_pool`` for more variety; each pool world keeps
    up to ~54 MB of field rows on a 10 m x 10 m world).

    ## Rendering
    ``render_mode="rgb_array"``: ``render()`` returns a tuple of ``num_envs`` frames (the
    single env's picture of each env, without the trail); ``"human"`` is not offered.

    ## Arguments
    ``num_envs``, ``max_episode_steps`` (None: no limit), ``autoreset_mode``, ``world_pool``,
    ``num_threads`` (the step's compiled loop in that many blocks of envs, one per thread, the
    resets of the envs that ended at the last step on the last thread beside the others' blocks;
    None: ``envs.vector.base.default_threads``, the cores from 256 envs on: 1.2-1.8x the
    steps/s of one thread at 1024 envs on 2 cores, depending on their other load; the answers
    are the same for any number), and every argument of ``NHUnicycleEnv`` with its default.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}
    option_keys = ("start", "goal", "world")

    def __init__(
        self,
        num_envs: int = 1,
        max_episode_steps: int | None = 500,
        autoreset_mode: Any = "next_step",
        world_pool: int = 16,
        render_mode: str | None = None,
        num_threads: int | None = None,
        **env_kwargs,
    ):
        super().__init__(num_envs, max_episode_steps, autoreset_mode, num_threads)
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode: must be None or 'rgb_array', got {render_mode!r}")
        self.render_mode = render_mode
        # the single env checks every argument and holds the derived constants
        for name in ("mask_revisits", "mask_collisions"):  # masks of the single env's own checks
            if env_kwargs.get(name):
                raise ValueError(
                    f"{name}: single-env only; use gym.make_vec(..., vectorization_mode='sync') "
                    "or training.train --vec dummy"
                )
        self.env = NHUnicycleEnv(**env_kwargs)
        e = self.env
        self.world_pool = check_int(world_pool, "world_pool", minimum=1)
        self.single_observation_space, self.single_action_space = e.observation_space, e.action_space
        self.observation_space = batch_space(e.observation_space, self.num_envs)
        self.action_space = batch_space(e.action_space, self.num_envs)
        self.continuous = e.action_type == "continuous"
        sp = self.action_space  # what _check_actions' fast path assumes of the batched discrete space
        self._fast_actions = (
            not self.continuous
            and isinstance(sp, MultiDiscrete)
            and sp.dtype == np.int64
            and bool((sp.nvec == 4).all() and (sp.start == 0).all())
        )
        self._dict_obs = e.obs_type == "dict"
        self._controls = np.array([action_velocities(a, e.speed, e.turn_rate) for a in range(4)])
        self._weights = np.array([e.progress_reward, e.step_cost, e.goal_bonus, e.collision_penalty])
        # (position, heading or -1, position ** 2 by Python's pow: numba's x * x differs in the last bit)
        self._tol = np.array(
            [
                e.goal_tolerance[0],
                -1.0 if e.goal_tolerance[1] is None else e.goal_tolerance[1],
                e.goal_tolerance[0] ** 2,
            ]
        )
        checker = collision_checker(e.world, e.footprint)
        self._margin, self._R = checker.margin, checker.R
        self._field_radius = max(0.0, e.footprint.inscribed_radius - FIELD_RES * math.sqrt(2) - 1e-9)
        self._env_kwargs, self._renderer, self._reseeded = dict(env_kwargs), None, True
        self._slots: list[World] = []
        self._slot_cache: dict[int, tuple] = {}
        self._pool: list[int] = []
        n = self.num_envs
        self._random = np.full(n, isinstance(env_kwargs.get("world"), str) and env_kwargs["world"] == "random")
        self._wid = np.zeros(n, dtype=np.int64)
        if not self._random[0]:
            self._wid[:] = self._slot(e.world)
        self._pose, self._goal, self._start = np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3))
        self._phi, self._path = np.zeros(n), np.zeros(n)
        self._last_mode = np.full(n, -1, dtype=np.int64)
        self._switches, self._steps = np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64)
        self._terms = np.zeros((n, 4))
        self._success, self._collision = np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
        self._prev = np.zeros((n, 2 if self.continuous else 4), dtype=np.float32)
        self._field = np.zeros((n, 1, 1))
        self._fpar, self._fn = np.zeros((n, 7)), np.ones((n, 2), dtype=np.int64)
        # the envs whose field is read from the kept rows of world slot _row_slot (no field written)
        self._row_field = np.zeros(n, dtype=bool)
        self._cslot, self._cw = np.full((n, 4), -1, dtype=np.int64), np.full((n, 4), np.inf)
        self._row_slot, self._row_tab = -1, np.zeros((1, 1))
        self._obs = np.zeros((n, e.n_rays + 5), dtype=np.float32)
        # the single env's defaults for the arguments it keeps only inside its observation
        sig = {k: p.default for k, p in inspect.signature(NHUnicycleEnv).parameters.items()}
        self._obs_dict = (
            DictObservation(
                e.n_rays,
                e.max_range,
                env_kwargs.get("grid_size", sig["grid_size"]),
                env_kwargs.get("grid_resolution", sig["grid_resolution"]),
                e.action_type,
            )
            if self._dict_obs
            else None
        )

    # ------------------------------------------------------------------ worlds
    def _slot(self, world: World) -> int:
        """The index of ``world`` among the worlds the arrays hold (added, arrays rebuilt, if new).
        A named world is one shared object (``envs.navigation.worlds.make_world``), so it takes one slot."""
        for k, w in enumerate(self._slots):
            if w is world:
                return k
        self._slots.append(world)
        self._build_tables()
        return len(self._slots) - 1

    def _build_tables(self) -> None:
        e = self.env
        cks = [collision_checker(w, e.footprint) for w in self._slots]
        tabs = [c.kernel_tables() for c in cks]
        self._disk_r, self._av, self._an = tabs[0][:3]
        kb = max(t[3].shape[1] for t in tabs)
        culled = np.array([np.inf, np.inf, -np.inf, -np.inf])  # a padded piece: its box meets nothing
        self._bv = _stack([_pad_rows(t[3], kb, 1) for t in tabs], 0.0)
        self._bn = _stack([_pad_rows(t[4], kb, 1) for t in tabs], 0.0)
        self._bh = _stack([_pad_rows(t[5], kb, 1) for t in tabs], 0.0)
        self._bk = _stack([t[6] for t in tabs], 0).astype(np.int64)
        pmax = max(len(t[7]) for t in tabs)
        self._bbox = np.stack([np.concatenate([t[7], np.tile(culled, (pmax - len(t[7]), 1))]) for t in tabs])
        self._bounds = np.stack([t[8] for t in tabs])
        self._grid = _stack([c.grid.values for c in cks], -np.inf)
        self._gpar = np.array([[c.grid.x0, c.grid.y0, c.grid.res] for c in cks])
        self._gn = np.array([[c.grid.nx, c.grid.ny] for c in cks], dtype=np.int64)
        lt = [lidar_tables(w, e.n_rays) for w in self._slots]
        self._seg = _stack([t[0] for t in lt], 0.0)
        smax = max(len(t[2]) for t in lt)
        self._starts = np.stack([_pad_rows(t[2], smax, 0) for t in lt])  # empty rings past the last
        self._rays = lt[0][1]
        self._diag = np.array([math.hypot(w.width, w.height) for w in self._slots])
        self._cells = self._cell_tables()

    def _cell_tables(self) -> tuple:
        """The lidar's cell tables of every slot and their per-cell edge sets, stacked
        (``envs.navigation.lidar.lidar_cell_tables``, ``lidar_cell_unions``). Worth their build (about 40 ms
        on the maze) only with many envs; otherwise every cell is marked unclear, so that
        ``lidar_kernel`` answers."""
        if self.num_envs < _PRECOMPUTE_ENVS or self._dict_obs:
            blocked = (
                np.zeros((1, 1), dtype=bool),
                np.array([0.0, 0.0, 1.0, 1.0, 1.0, 1.0]),
                np.zeros(2, dtype=np.int32),
                np.zeros(1, dtype=np.int32),
                np.zeros(1, dtype=np.float32),
                np.zeros(2, dtype=np.int32),
                np.zeros(1, dtype=np.int32),
            )
            tabs = [blocked] * len(self._slots)
        else:
            r = self.env.max_range
            tabs = [lidar_cell_tables(w, r) + lidar_cell_unions(w, r) for w in self._slots]
        ok = _stack([t[0] for t in tabs], False)
        n = [max(len(t[k]) for t in tabs) for k in range(2, 7)]
        return (
            ok,
            np.stack([t[1] for t in tabs]),
            *(np.stack([_pad_rows(t[k], n[k - 2], 0) for t in tabs]) for k in range(2, 7)),
        )

    def env_world(self, i: int) -> World:
        """The world env ``i`` runs in this episode."""
        return self._slots[self._wid[i]]

    def _single_world(self, value: Any) -> bool:
        return isinstance(value, (str, dict, World))

    # ------------------------------------------------------------------ resets
    def _reset_envs(self, idx: np.ndarray, options: dict[str, list]) -> None:
        e = self.env
        if "world" in options:
            for i, spec in zip(idx, options["world"]):
                self._random[i] = isinstance(spec, str) and spec == "random"
                if not self._random[i]:
                    self._wid[i] = self._slot(make_world(spec, self.np_random))
        rnd = idx[self._random[idx]]
        if rnd.size:
            if not self._pool or self._reseeded:
                self._pool = [self._slot(make_world("random", self.np_random)) for _ in range(self.world_pool)]
            self._wid[rnd] = np.asarray(self._pool)[self.np_random.integers(len(self._pool), size=len(rnd))]
        self._reseeded = False
        need_head = e.goal_tolerance[1] is not None
        starts, goals = options.get("start"), options.get("goal")
        wids = self._wid[idx]
        groups = (
            [(0, np.arange(len(idx)))]
            if len(self._slots) == 1
            else [(w, np.flatnonzero(wids == w)) for w in np.unique(wids)]
        )
        for w, sel in groups:
            world = self._slots[w]
            checker, (ny, nx), fpar = self._slot_tables(w)
            rows = idx[sel]
            s = (
                [None] * len(sel)
                if starts is None
                else [
                    None if starts[k] is None else check_pose(starts[k], "options['start']", checker, True) for k in sel
                ]
            )
            g = (
                [None] * len(sel)
                if goals is None
                else [
                    None if goals[k] is None else check_pose(goals[k], "options['goal']", checker, need_head)
                    for k in sel
                ]
            )
            S, G = draw_pairs(world, checker, s, g, self.np_random)
            # a goal's field is read from the world's kept rows where it keeps them all (the
            # default observation; the dict one shows the field), in one world at a time (the
            # step takes one table of rows; a world is 54 MB of them), else written into the table
            self._row_field[rows] = False
            kept = None
            if not self._dict_obs and (w == self._row_slot or not self._row_field.any()):
                kept = goal_corner_rows(world, G[:, :2], self._field_radius, FIELD_RES)
            use_rows = kept is not None
            if not use_rows:
                if self._field.shape[1] < ny or self._field.shape[2] < nx:
                    grown = np.full(
                        (self.num_envs, max(ny, self._field.shape[1]), max(nx, self._field.shape[2])), np.inf
                    )
                    grown[:, : self._field.shape[1], : self._field.shape[2]] = self._field
                    self._field = grown
                write_distance_fields(self._field, rows, world, G[:, :2], self._field_radius, FIELD_RES)
                kept = (self._row_tab, np.zeros((0, 4), dtype=np.int64), np.zeros((0, 4)))
            else:  # a step on other threads holds the old table, read by none of its envs
                self._row_slot, self._row_tab = w, kept[0]
            start_state(
                rows,
                S,
                G,
                ny,
                nx,
                fpar,
                use_rows,
                *kept,
                self._field,
                self._fn,
                self._fpar,
                self._row_field,
                self._cslot,
                self._cw,
                self._pose,
                self._goal,
                self._start,
                self._tol,
                self._phi,
                self._success,
                self._last_mode,
                self._path,
                self._switches,
                self._steps,
                self._terms,
                self._collision,
                self._prev,
            )

    def _slot_tables(self, w: int) -> tuple:
        """(collision checker, field shape, field parameters) of slot ``w``, kept per slot (looked up
        at every reset they cost as much as the draws); with many envs, the first also computes the
        world's field rows."""
        if w not in self._slot_cache:
            world, e = self._slots[w], self.env
            # most goal cells' rows are needed within a few steps anyway; a named layout's are
            # shared with every env of the process (without rows a goal's field is one run over
            # its four corners, envs.navigation.distance_field._corner_lanes)
            if self.num_envs >= _PRECOMPUTE_ENVS or is_shared_layout(world):
                precompute_distance_rows(world, self._field_radius, FIELD_RES)
            self._slot_cache[w] = (
                collision_checker(world, e.footprint),
                field_shape(world, self._field_radius, FIELD_RES),
                np.array([*world.bounds[:2], FIELD_RES, *world.bounds], dtype=float),
            )
        return self._slot_cache[w]

    # ------------------------------------------------------------------ stepping
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Reset every env (see Resets); a seed also redraws the random-world pool."""
        self._reseeded = self._reseeded or seed is not None
        return super().reset(seed=seed, options=options)

    def _step_envs(self, actions: np.ndarray, mask: np.ndarray, before=None):
        """The step kernel over the envs where ``mask``; ``before``: ``run_blocks``' work on the last thread."""
        e = self.env
        n = self.num_envs
        act = np.ascontiguousarray(actions.reshape(n, -1))
        reward, done = np.zeros(n), np.zeros(n, dtype=bool)
        args = (
            reward,
            done,
            act,
            mask,
            self.continuous,
            self._controls,
            e.speed,
            e.turn_rate,
            e.dt,
            self._margin,
            self._R,
            e.footprint.is_disk,
            self._weights,
            self._tol,
            self._pose,
            self._goal,
            self._phi,
            self._last_mode,
            self._path,
            self._switches,
            self._steps,
            self._wid,
            self._terms,
            self._success,
            self._collision,
            self._prev,
            self._grid,
            self._gpar,
            self._gn,
            self._disk_r,
            self._av,
            self._an,
            self._bv,
            self._bn,
            self._bh,
            self._bk,
            self._bbox,
            self._bounds,
            self._field,
            self._fpar,
            self._fn,
            self._row_field,
            self._row_tab,
            self._cslot,
            self._cw,
            not self._dict_obs,
            self._obs,
            self._seg,
            self._rays,
            e.max_range,
            self._starts,
            self._diag,
            self._cells,
        )
        self.run_blocks(step_kernel, *args, before=before)
        return reward, done

    def _check_actions(self, actions: Any) -> np.ndarray:
        """The base's check; an int64 array of discrete actions is accepted on one pass over it (the
        base's ``MultiDiscrete.contains`` took about 19 us of a step at 1024 envs, this 4 us, on
        ``benchmarks.bench_vector_nh``'s sampled actions): the same arrays pass, as the same object,
        and the others go through the base's check."""
        if (
            self._fast_actions
            and type(actions) is np.ndarray
            and actions.dtype == np.int64
            and actions.shape == (self.num_envs,)
            and actions.view(np.uint64).max() < 4  # a negative action is a large unsigned one
        ):
            return actions
        return super()._check_actions(actions)

    def _step_and_reset(self, actions: np.ndarray, mask: np.ndarray, again: np.ndarray):
        """With several threads, the resets of ``again`` (Python with the GIL: draws, fields) run on
        the last block's thread while the others step (compiled, without the GIL): they touch
        only the rows of ``again``, which the step skips (``benchmarks.bench_vector``: at 1024 envs
        on 2 threads the resets took ~0.3 ms of a ~2.8 ms step)."""
        if self.num_threads < 2 or not again.size:
            return super()._step_and_reset(actions, mask, again)
        return self._step_envs(actions, mask, before=lambda: self._reset_envs(again, {}))

    def action_masks(self) -> np.ndarray:
        """``(num_envs, 4)`` bools, row ``i`` env ``i``'s ``NHUnicycleEnv.action_masks()`` (discrete only)."""
        if self.continuous:
            raise ValueError("action_masks: only discrete actions have masks, action_type='continuous'")
        return action_masks_after(self._last_mode)

    def _observe(self, idx: np.ndarray):
        e = self.env
        if not self._dict_obs:
            if len(idx):
                observe_kernel(
                    np.asarray(idx, dtype=np.int64),
                    self._pose,
                    self._goal,
                    self._wid,
                    self._obs,
                    self._seg,
                    self._rays,
                    e.max_range,
                    self._starts,
                    self._diag,
                    self._cells,
                )
            return self._obs.copy()
        # the dict layout: envs.navigation.observations' batch, one call per world
        out = {k: np.zeros(sp.shape, sp.dtype) for k, sp in self.observation_space.spaces.items()}
        for w in np.unique(self._wid):
            rows = np.flatnonzero(self._wid == w)
            fields = [
                DistanceField(
                    self._field[i, : self._fn[i, 0], : self._fn[i, 1]],
                    FIELD_RES,
                    tuple(self._fpar[i, :2]),
                    tuple(self._goal[i, :2]),
                    self._field_radius,
                    tuple(self._fpar[i, 3:]),
                )
                for i in rows
            ]
            batch = self._obs_dict.batch(
                self._slots[w], self._pose[rows], self._goal[rows], self._start[rows], self._prev[rows], fields
            )
            for k, v in batch.items():
                out[k][rows] = v
        return out

    def _infos(self) -> dict:
        ones = np.ones(self.num_envs, dtype=bool)
        info = {
            "pose": self._pose.copy(),
            "goal": self._goal.copy(),
            "is_success": self._success.copy(),
            "collision": self._collision.copy(),
            "path_length": self._path.copy(),
            "switches": self._switches.copy(),
            "elapsed": self._steps * self.env.dt,
            "reward_terms": {},
        }
        for k, name in enumerate(REWARD_TERMS):
            info["reward_terms"][name] = self._terms[:, k].copy()
            info["reward_terms"][f"_{name}"] = ones
        for key in list(info):
            info[f"_{key}"] = ones
        return info

    # ------------------------------------------------------------------ pickling
    def __getstate__(self) -> dict:
        state = super().__getstate__()
        state["_row_tab"] = None  # the world's kept rows: its cache does not pickle (rebuilt below)
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._row_tab = np.zeros((1, 1))
        if self._row_field.any():  # the copy's world computes its rows again; the goals give their slots
            world, rows = self._slots[self._row_slot], np.flatnonzero(self._row_field)
            precompute_distance_rows(world, self._field_radius, FIELD_RES)
            self._row_tab, self._cslot[rows], self._cw[rows] = goal_corner_rows(
                world, self._goal[rows, :2], self._field_radius, FIELD_RES
            )

    # ------------------------------------------------------------------ rendering
    def render(self):
        """A tuple of ``num_envs`` RGB frames (H, W, 3) uint8, or None without ``render_mode``."""
        if self.render_mode is None:
            return None
        if self._renderer is None:
            self._renderer = NHUnicycleEnv(**self._env_kwargs, render_mode="rgb_array")
        r = self._renderer
        frames = []
        for i in range(self.num_envs):
            r.world, r.pose, r.goal = self._slots[self._wid[i]], self._pose[i].copy(), self._goal[i].copy()
            frames.append(r.render())
        return tuple(frames)

    def close_extras(self, **kwargs) -> None:
        super().close_extras(**kwargs)
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
