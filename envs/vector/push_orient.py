"""PushOrient-v0 as a native vector env: every env's part, orientation and belief in arrays.

``gym.make_vec("PushOrient-v0", num_envs=1024)`` builds :class:`PushOrientVectorEnv` (the
registration's ``vector_entry_point``) with every kwarg of ``envs.orienting.push_orient.PushOrientEnv``.
In ``"next_step"`` mode with the belief observation (the defaults) one ``step`` is one
compiled call (``envs.vector.push_orient_kernels.step_alone``; ``next_step``, then
``step_kernel`` over chunks of envs, where workers share it): the ended envs start their next
episode, the others are pushed with the single env's arithmetic operation for operation, then
each env's flags, observation (its potential, then its belief's bins) and infos. Otherwise
the push, the observation and the infos are separate passes of the same kernel (and
``candidate_rows`` for the candidates observation). So from the same part, start orientation
and actions the observations, rewards, flags and infos equal the single env's. From 256 envs
the chunks are shared with ``num_threads - 1`` worker threads that wait by spinning
(``envs.vector.spin``): a thread woken from a lock costs more than half of a step.

## Random parts: a pool

Building a random part's model (radius function, push function, Goldberg's plan, in discrete
mode the grid optimum) costs about 0.1 ms for square pushes with continuous actions and near
1 ms for squeezes or with the grid optimum, far more than a push. So ``part="random"`` keeps a
*pool* of ``part_pool_size`` models drawn from ``np_random`` as the single env draws them
(``envs.orienting.part_model.draw_part_model``: discrete parts redrawn until solvable); each reset
picks a pool entry uniformly, and for every ``part_reuse`` episode starts (on average) the
oldest entry is replaced by a fresh draw. Effect on the distribution: each episode's part
still has exactly the single env's distribution (every pool entry is an independent draw
from it), but parts are reused, about ``part_reuse`` episodes each, so episodes are not
independent of each other; ``part_reuse=1`` draws a fresh part for every episode (exact
i.i.d., at the single env's cost). A seeded ``reset(seed=s)`` redraws the whole pool, so
seeding stays deterministic.

## Differences from ``SyncVectorEnv`` over single envs

- ``info["belief"]`` is a float array ``(num_envs, K)``: each env's sorted possible
  orientations, NaN-padded; a row of NaNs is the whole circle (the single env's ``None``).
  (A tuple per env, as Gymnasium batches them, would cost more than the step.)
- ``info["alpha"]`` is NaN (and ``info["_alpha"]`` False) where no push has been made yet.
- Same-step autoreset: ``info["final_obs"]`` is an object array as Gymnasium's.
- ``physics="pymunk"`` and ``mask_revisits=True`` are single-env only (``ValueError``); ``render_mode="rgb_array"``
  returns a tuple of one frame per env (``"human"`` is refused).

## Arguments

``num_envs``, ``max_episode_steps`` (20 as registered; ``make_vec`` passes it),
``autoreset_mode`` (``"next_step"`` or ``"same_step"``), the single env's kwargs, and for
random parts ``part_pool_size`` (default ``min(256, 8 * num_envs)``) and ``part_reuse``
(default 64), ``num_threads`` (default: ``envs.vector.base.default_threads``; the answers are
the same for any number). ``reset(options=...)`` takes the single env's keys
(``"orientation"``, ``"part"``, ``"com"``), each one value for every env or a sequence of
``num_envs`` values.

>>> import gymnasium as gym, numpy as np, envs
>>> vec = gym.make_vec("PushOrient-v0", num_envs=4, part="rectangle", action_type="discrete")
>>> obs, info = vec.reset(seed=0, options={"orientation": [0.0, 0.5, 1.0, 1.5]})
>>> obs.shape, bool(np.isnan(info["belief"]).all())
((4, 144), True)
>>> obs, rew, term, trunc, info = vec.step(np.zeros(4, dtype=np.int64))
>>> rew.tolist(), term.tolist(), np.isfinite(info["belief"]).sum(axis=1).tolist()
([-1.0, -1.0, -1.0, -1.0], [False, False, False, False], [4, 4, 4, 4])
"""

from __future__ import annotations

import inspect
import math
import numbers
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from envs.common.angles import TWO_PI, wrap_2pi
from envs.common.checks import check_int
from envs.orienting import costs
from envs.orienting.belief import Belief
from envs.orienting.costs import MAX_PUSHES
from envs.orienting.part_model import PartModel, draw_part_model, grid_optimum, is_random_part, resolve_part
from envs.orienting.parts import part_centroid
from envs.orienting.push_orient import PushOrientEnv
from envs.vector.base import ArrayVectorEnv
from envs.vector.part_tables import PartTables
from envs.vector.push_orient_kernels import (
    actions_ok,
    candidate_rows,
    finish_steps,
    next_step,
    run_steps,
    serve_steps,
    start_rows,
    step_alone,
    useful_pushes,
)
from envs.vector.spin import SpinPool

__all__ = ["PushOrientVectorEnv"]

_SINGLE_KWARGS = tuple(k for k in inspect.signature(PushOrientEnv).parameters)


class PushOrientVectorEnv(ArrayVectorEnv):
    """``num_envs`` PushOrient-v0 envs stepped together (see the module docstring)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}
    option_keys = ("orientation", "part", "com")

    def __init__(
        self,
        num_envs: int = 1,
        max_episode_steps: int | None = MAX_PUSHES,
        autoreset_mode: Any = "next_step",
        part_pool_size: int | None = None,
        part_reuse: int = 64,
        num_threads: int | None = None,
        **kwargs,
    ):
        super().__init__(num_envs, max_episode_steps, autoreset_mode, num_threads)
        unknown = [k for k in kwargs if k not in _SINGLE_KWARGS]
        if unknown:
            raise TypeError(f"PushOrientVectorEnv got unexpected keyword arguments {sorted(unknown)}")
        if kwargs.get("physics", "analytic") == "pymunk":
            raise ValueError("physics: 'pymunk' is single-env only; use gym.make_vec(..., vectorization_mode='sync')")
        if kwargs.get("mask_revisits"):
            raise ValueError(
                "mask_revisits: single-env only (each episode's stable sets are a set); "
                "use gym.make_vec(..., vectorization_mode='sync') or training.train --vec dummy"
            )
        if kwargs.get("render_mode") not in (None, "rgb_array"):
            raise ValueError(
                f"render_mode must be None or 'rgb_array' for the vector env, got {kwargs['render_mode']!r}"
            )
        # the single env validates every kwarg and builds a fixed part's model: one home for both
        self._ref = PushOrientEnv(**kwargs)
        ref = self._ref
        self.render_mode = ref.render_mode
        self._part_spec = kwargs.get("part", "pentagon")
        self._obs_type = getattr(ref, "obs_type", "belief")
        self.single_observation_space = ref.observation_space
        self.single_action_space = ref.action_space
        self.observation_space = batch_space(ref.observation_space, self.num_envs)
        self.action_space = batch_space(ref.action_space, self.num_envs)
        self._discrete = ref.action_type == "discrete"

        n = self.num_envs
        self._tables = PartTables(ref.n_bins, capacity=2 + n)
        self._random = is_random_part(self._part_spec)
        if self._random:
            self.part_pool_size = check_int(
                min(256, 8 * n) if part_pool_size is None else part_pool_size, "part_pool_size", minimum=1
            )
            self.part_reuse = check_int(part_reuse, "part_reuse", minimum=1)
            self._pool = np.zeros(0, dtype=np.int64)
        else:
            self._tables.write(0, ref.model)
            self._pool = np.zeros(1, dtype=np.int64)
        self._next_refresh, self._credit, self._pool_stale = 0, 0.0, self._random
        self._rows = np.zeros(n, dtype=np.int64)
        self._theta = np.zeros(n)
        self._alpha = np.zeros(n)
        self._full = np.ones(n, dtype=bool)
        self._bel = np.zeros((n, self._tables.belief_columns), dtype=bool)
        self._pushes = np.zeros(n, dtype=np.int64)
        self._term = np.zeros(n, dtype=bool)
        self._obs = np.zeros((n, *ref.observation_space.shape), dtype=np.float32)
        self._blank = np.zeros((n, 2 * ref.n_bins), dtype=np.float32)  # each env's potential, a zero mask
        self._blank_stale = True  # a fixed part's blank rows are written once, unless options change parts
        self._fused = self.autoreset_mode == AutoresetMode.NEXT_STEP and self._obs_type != "candidates"
        # step_kernel's outputs where a section is off (empty, never written), its arguments where nothing is pushed
        self._none = {
            "float": np.zeros(0),
            "float_rows": np.zeros((0, 0)),
            "int": np.zeros(0, np.int64),
            "bool": np.zeros(0, dtype=bool),
            "obs": np.zeros((0, 0), dtype=np.float32),
            "no_push": np.zeros(n, dtype=bool),
            "alpha": np.zeros(n),
            "actions": np.zeros(0, dtype=self.action_space.dtype),
        }
        self._spin: SpinPool | None = None  # built on first use (threads do not pickle)
        self._kernel_angles = ref.n_angles if self._discrete else 0  # the kernels' switch: > 0 discrete
        self._uniforms, self._cursor = np.zeros(0), np.zeros(1, dtype=np.int64)  # see _draw_ahead

    # ------------------------------------------------------------------ parts
    def _build(self, vertices, com, checked: bool = False) -> PartModel:
        """The part's model (``checked``: ``(vertices, com)`` are ``validate_part``'s outputs,
        ``resolve_part``'s or a random part and its centroid; see ``PartModel.build``)."""
        optimum = grid_optimum(self._ref.n_angles) if self._discrete else None  # a closure: not kept (pickling)
        return PartModel.build(vertices, com, self._ref.mode, self._ref.n_bins, optimum, checked=checked)

    def _draw(self) -> PartModel:
        # random_part's polygons are valid by construction: their model is built unchecked
        return draw_part_model(self.np_random, lambda v: self._build(v, part_centroid(v), checked=True))

    def _store(self, models: list[PartModel], released: np.ndarray) -> np.ndarray:
        """Rows holding ``models``, in rows that neither the pool nor the envs still in their
        episodes (all but ``released``) use."""
        keep = np.ones(self.num_envs, dtype=bool)
        keep[released] = False
        rows = self._tables.free_rows(len(models), self._pool, self._rows[keep])
        for r, m in zip(rows.tolist(), models):
            self._tables.write(r, m)
        self._fit_width()
        return rows

    def _fit_width(self) -> None:
        """Widen the belief rows to the tables' (a part with more stable points arrived)."""
        grow = self._tables.belief_columns - self._bel.shape[1]
        if grow > 0:
            self._bel = np.pad(self._bel, ((0, 0), (0, grow)))

    def _refill_pool(self, released: np.ndarray) -> None:
        self._pool = np.zeros(0, dtype=np.int64)
        self._pool = self._store([self._draw() for _ in range(self.part_pool_size)], released)
        self._next_refresh, self._credit, self._pool_stale = 0, 0.0, False

    def _refresh_pool(self, started: int) -> None:
        """One fresh draw per ``part_reuse`` episode starts, replacing the oldest entry (its
        row lives on while envs play it)."""
        self._credit += started / self.part_reuse
        while self._credit >= 1.0:
            self._credit -= 1.0
            slot = self._next_refresh
            row = int(self._tables.free_rows(1, self._pool, self._rows)[0])
            self._tables.write(row, self._draw())
            self._fit_width()
            self._pool[slot] = row
            self._next_refresh = (slot + 1) % len(self._pool)

    # ------------------------------------------------------------------ options
    _single_orientation = staticmethod(lambda value: np.ndim(value) == 0)
    _single_com = staticmethod(lambda value: value is None or np.ndim(value) == 1)

    @staticmethod
    def _single_part(value) -> bool:
        if isinstance(value, str):
            return True
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):  # ragged: a sequence of specs
            return False
        return arr.ndim == 2

    def _orientations(self, values: list) -> np.ndarray:
        for theta in values:
            if (
                isinstance(theta, (bool, np.bool_))
                or not isinstance(theta, (numbers.Real, np.floating, np.integer))
                or not math.isfinite(float(theta))
            ):
                raise ValueError(f"options['orientation'] must be finite angles in radians, got {theta!r}")
        return wrap_2pi(np.asarray(values, dtype=float))

    def _option_models(self, parts: list, coms: list) -> list[PartModel]:
        cache: dict = {}
        out = []
        for spec, com in zip(parts, coms):
            key = (spec if isinstance(spec, str) else id(spec), None if com is None else id(com))
            if is_random_part(spec):
                if com is not None:
                    raise ValueError(f"options['com'] cannot be given for a random part, got {com!r}")
                out.append(self._draw())
                continue
            if key not in cache:
                cache[key] = self._build(*resolve_part(spec, com, name="options['part']"), checked=True)
            out.append(cache[key])
        return out

    # ------------------------------------------------------------------ hooks
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if seed is not None and self._random:
            self._pool_stale = True  # reset(seed=s) draws the same pool every time
        if seed is not None:
            self._uniforms, self._cursor[0] = self._uniforms[:0], 0  # drawn before the reseed
        return super().reset(seed=seed, options=options)

    def _draw_starts(self, idx: np.ndarray, options: dict[str, list]) -> None:
        """The part (row) and orientation of envs ``idx``'s next episode, from the options or
        ``np_random``, and their observations' potential half."""
        k, pooled = len(idx), False
        if "part" in options or "com" in options:
            parts = [options["part"][i] for i in idx] if "part" in options else [self._part_spec] * k
            coms = [options["com"][i] for i in idx] if "com" in options else [None] * k
            if self._random and self._pool_stale:
                self._refill_pool(idx)
            self._rows[idx] = self._store(self._option_models(parts, coms), idx)
        elif self._random:
            if self._pool_stale:
                self._refill_pool(idx)
            picks = self.np_random.integers(0, len(self._pool), size=k)
            # the potential half too (else below): the refresh writes only rows no env uses
            pooled, idx64 = True, np.asarray(idx, dtype=np.int64)
            start_rows(
                idx64, picks, self._pool, self._rows, self._blank, self._tables.pot, self._obs_type != "candidates"
            )
            self._refresh_pool(k)  # after the rows are taken: their models are not replaced
        else:
            self._rows[idx] = 0
        if "orientation" in options:
            self._theta[idx] = self._orientations([options["orientation"][i] for i in idx])
        elif self._random:
            self._theta[idx] = self.np_random.uniform(0.0, TWO_PI, size=k)
        else:
            c = self._draw_ahead(k)
            self._theta[idx] = self._uniforms[c : c + k]
            self._cursor[0] = c + k
        parts_given = "part" in options or "com" in options
        if self._obs_type != "candidates" and (self._random or self._blank_stale or parts_given):
            if not pooled:  # else start_rows wrote them
                self._blank[idx, self._ref.n_bins :] = self._tables.pot[self._rows[idx]]
            # stale while some env's row may still hold an option's part
            self._blank_stale = parts_given or (self._blank_stale and len(idx) < self.num_envs)

    def _draw_ahead(self, k: int) -> int:
        """The cursor into ``_uniforms`` after making sure ``k`` are left: the fixed part's start
        orientations, ``np_random.uniform(0, TWO_PI)`` drawn ahead for the compiled step. All of that
        part's draws come from there, in order: the same numbers as drawing each when needed (a
        seeded reset empties it)."""
        c = int(self._cursor[0])
        if len(self._uniforms) - c < k:
            more = self.np_random.uniform(0.0, TWO_PI, size=max(k, 4 * self.num_envs, 4096))
            self._uniforms, self._cursor[0], c = np.concatenate([self._uniforms[c:], more]), 0, 0
        return c

    def _reset_envs(self, idx: np.ndarray, options: dict[str, list]) -> None:
        self._draw_starts(idx, options)
        self._run(self._none["no_push"], self._none["alpha"], again=idx)  # the kernel's start of an episode

    def step(self, actions: Any):
        """``ArrayVectorEnv.step``; in ``"next_step"`` mode with the belief observation the same answers
        from ``step_alone``, or ``next_step`` and ``finish_steps`` where the workers share the step."""
        if not (self._fused and self._ready):
            return super().step(actions)
        (pool := self._spin_pool()).begin()  # a parked worker wakes while the actions are checked, starts drawn
        t, n = self._tables, self.num_envs
        if self._random or self._blank_stale:  # parts from the pool, template rows: drawn here
            actions = self._check_actions(actions)
            again = self._autoreset.nonzero()[0]  # np.flatnonzero's, without its wrappers (1-D)
            if again.size:
                self._draw_starts(again, {})
        else:  # the fixed part's orientations, from the buffer (the kernel checks the actions first)
            actions, again = self._as_actions(actions), self._none["int"]
            self._draw_ahead(n)
        args = (
            actions.reshape(n),
            self._kernel_angles,
            again,
            self._uniforms,
            self._cursor,
            -1 if self.max_episode_steps is None else self.max_episode_steps,
            costs.PUSH_REWARD,
            self._rows,
            self._theta,
            self._alpha,
            self._full,
            self._bel,
            self._pushes,
            self._term,
            self._elapsed,
            self._autoreset,
            t.uf,
            t.Ms,
            t.cs,
            t.stable,
            t.us,
            t.ns,
            t.svs,
            t.periods,
            t.separated,
            t.optimal,
            t.goldberg,
            self._blank_rows(),
            t.width,
            self._none["bool"],
            self._none["float"],
        )
        shared = pool.sharing()
        ok, obs, (reward, orientation, period, alpha), (pushes, optimal, goldberg), bools, belief = (
            next_step(pool.ctrl, pool.slot, *args) if shared else step_alone(*args)
        )
        if not ok:  # nothing changed
            raise ValueError(f"actions: expected an element of {self.action_space}, got {actions!r}")
        pool.wake()  # a worker that parked again since begin() (a long draw of parts) takes chunks too
        terminated, truncated, success, pushed, true = bools
        info = self._info(orientation, belief, period, pushes, success, optimal, goldberg, alpha, pushed, true)
        if shared and not finish_steps(pool.ctrl, pool.slot):
            raise RuntimeError("step: a SpinPool worker thread stopped in the middle of a step")
        pool.end()
        return obs, reward, terminated, truncated, info

    def _blank_rows(self) -> np.ndarray:
        """The observations' template: one row while every env plays the fixed part."""
        return self._blank[:1] if not (self._random or self._blank_stale) else self._blank

    def _spin_pool(self) -> SpinPool:
        """The step's chunks of envs and the ``num_threads - 1`` workers sharing them."""
        if self._spin is None:
            self._spin = SpinPool(
                self.num_envs,
                self.num_threads - 1,
                serve_steps,
                self._args(self._none["no_push"], self._none["alpha"], None, None, None, False),
            )
        return self._spin

    def _args(self, push, alpha, again, flags, obs, infos) -> tuple:
        """``step_kernel``'s arguments after ``lo, hi``; ``_open_step`` builds the same tuple (one slot type)."""
        t, n, none = self._tables, self.num_envs, self._none
        f, i, b = none["float"], none["int"], none["bool"]
        out = (
            (
                np.empty(n),
                np.empty((n, t.width)),
                np.empty(n),
                np.empty(n, np.int64),
                np.empty(n, dtype=bool),
                np.empty(n, np.int64),
                np.empty(n, np.int64),
                np.empty(n),
                np.empty(n, dtype=bool),
            )
            if infos
            else (f, none["float_rows"], f, i, b, i, i, f, b)
        )
        again = i if again is None else np.asarray(again, dtype=np.int64)
        return (
            push,
            alpha,
            none["actions"],
            self._kernel_angles,
            again,
            self._elapsed,
            -1 if self.max_episode_steps is None else self.max_episode_steps,
            costs.PUSH_REWARD,
            self._rows,
            self._theta,
            self._alpha,
            self._full,
            self._bel,
            self._pushes,
            self._term,
            t.uf,
            t.Ms,
            t.cs,
            t.stable,
            t.us,
            t.ns,
            t.svs,
            t.periods,
            t.separated,
            t.optimal,
            t.goldberg,
            flags is not None,
            *(flags or (f, b, b)),
            self._autoreset,
            self._blank_rows(),
            none["obs"] if obs is None else obs,
            infos,
            *out,
        )

    def _run(
        self,
        push: np.ndarray,
        alpha: np.ndarray,
        again: np.ndarray | None = None,
        flags: tuple | None = None,
        obs: np.ndarray | None = None,
        infos: bool = False,
    ) -> dict | None:
        """``step_kernel`` over every env (in the pool's chunks) with the sections the
        arguments ask for; returns the info dict when ``infos``."""
        (pool := self._spin_pool()).wake()
        args = self._args(push, alpha, again, flags, obs, infos)
        if not run_steps(pool.ctrl, pool.slot, args):
            raise RuntimeError("a SpinPool worker thread stopped in the middle of a step")
        return self._info(*args[-9:]) if infos else None

    def _info(self, orientation, belief, period, pushes, success, optimal, goldberg, alpha, pushed, m=None) -> dict:
        """The info dict of ``step_kernel``'s info outputs (in its order; ``pushed``: ``alpha``'s mask).
        Every other key's mask is all True: ``m`` (made here if None), one array made read-only for
        all of them (seven cost 2 us a step; read-only: none can be changed through another)."""
        m = np.ones(self.num_envs, dtype=bool) if m is None else m
        m.flags.writeable = False
        return {
            "orientation": orientation,
            "_orientation": m,
            "belief": belief,
            "_belief": m,
            "period": period,
            "_period": m,
            "pushes": pushes,
            "_pushes": m,
            "is_success": success,
            "_is_success": m,
            "optimal_pushes": optimal,
            "_optimal_pushes": m,
            "goldberg_pushes": goldberg,
            "_goldberg_pushes": m,
            "alpha": alpha,
            "_alpha": pushed,
        }

    def _push_angles(self, actions: np.ndarray) -> np.ndarray:
        a = actions.reshape(self.num_envs)
        return TWO_PI * a.astype(np.int64) / self._ref.n_angles if self._discrete else math.pi * a.astype(np.float64)

    def _step_envs(self, actions: np.ndarray, mask: np.ndarray):
        self._run(mask, self._push_angles(actions))
        if self._obs_type == "candidates":
            self._write_obs(np.flatnonzero(mask))
        return np.full(self.num_envs, costs.PUSH_REWARD), self._term.copy()

    def action_masks(self) -> np.ndarray:
        """``(num_envs, n_angles)`` bools, row ``i`` env ``i``'s ``PushOrientEnv.action_masks()``
        (pushes that change the belief; discrete actions only)."""
        if not self._discrete:
            raise ValueError("action_masks: only discrete actions have masks, action_type='continuous'")
        t, out = self._tables, np.empty((self.num_envs, self._ref.n_angles), dtype=bool)
        useful_pushes(
            self._rows, self._alpha, self._full, self._bel, t.uf, t.Ms, t.cs, t.stable, self._ref.n_angles, out
        )
        return out

    def _write_obs(self, idx: np.ndarray) -> None:
        """The candidates observation of envs ``idx`` into the kept buffer."""
        t = self._tables
        candidate_rows(
            idx,
            self._rows,
            self._alpha,
            self._full,
            self._bel,
            t.uf,
            t.Ms,
            t.cs,
            t.stable,
            t.pot,
            self._ref.n_angles,
            self._obs.reshape(self.num_envs, self._ref.n_angles, -1),
        )

    def _observe(self, idx: np.ndarray):
        if self._obs_type == "candidates":
            if len(idx):
                self._write_obs(np.asarray(idx, dtype=np.int64))
            return self._obs.copy()
        obs = np.empty_like(self._blank)  # the kernel writes each env's blank row, then its set bins
        self._run(self._none["no_push"], self._none["alpha"], obs=obs)
        return obs

    def _as_actions(self, actions: Any) -> np.ndarray:
        """``actions`` in the batched action space's dtype and shape (bounds unchecked)."""
        space = self.action_space
        try:
            arr = np.asarray(actions, dtype=space.dtype)
        except (TypeError, ValueError, OverflowError):
            arr = None
        if arr is None or arr.shape != space.shape:
            raise ValueError(f"actions: expected an element of {space}, got {actions!r}")
        return arr

    def _check_actions(self, actions: Any) -> np.ndarray:
        """The base's check, the bounds in one compiled loop (``Box.contains``: 30 us at 1024 envs)."""
        arr = self._as_actions(actions)
        if not actions_ok(arr.reshape(-1), self._kernel_angles):
            raise ValueError(f"actions: expected an element of {self.action_space}, got {actions!r}")
        return arr

    def _infos(self) -> dict:
        return self._run(self._none["no_push"], self._none["alpha"], infos=True)

    # ------------------------------------------------------------------ rendering
    def render(self):
        """A tuple of one ``rgb_array`` frame per env (the single env's drawing)."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' to make_vec")
            return None
        env, frames = self._ref, []
        for e in range(self.num_envs):
            model = self._tables.models[self._rows[e]]
            F = model.transfer
            env.model = model
            kept = np.flatnonzero(self._bel[e, : len(F.stable)])
            env.belief = Belief.full(F) if self._full[e] else Belief(F, float(self._alpha[e]), tuple(kept.tolist()))
            env.orientation = float(self._theta[e])
            env.pushes = int(self._pushes[e])
            env.last_alpha = float(self._alpha[e]) if self._pushes[e] else None
            frames.append(env.render())
        return tuple(frames)

    def close_extras(self, **kwargs) -> None:
        super().close_extras(**kwargs)
        if self._spin is not None:
            self._spin.close()
            self._spin = None
        self._ref.close()

    def __getstate__(self) -> dict:
        state = super().__getstate__()
        state["_spin"] = None  # threads and the typed slot do not pickle: a copy builds its own
        return state
