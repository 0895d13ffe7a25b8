"""What every sensorless orienting environment shares: its part, the part's model, the belief.

``PushOrient-v0`` (square pushes in any direction) is built on this module, and so is any
environment whose actions are constrained pushes, such as fences over a conveyor (each fence
a push along a direction the belt allows): only the set of actions and the optimum it
allows differ. The pieces:

- The ``part`` argument (``resolve_part``, ``is_random_part``): a name in ``envs.orienting.parts.PARTS``,
  a vertex sequence, or ``"random"`` (a fresh polygon each reset, ``envs.orienting.parts.random_part``;
  its com is its centroid, so a ``com`` with ``"random"`` is refused).
- ``PartModel``: a part's vertices, com, transfer function, the belief observation's part
  half, Goldberg's plan length, and the optimum reachable with the env's actions (an
  ``optimum`` function: ``grid_optimum(n_angles)`` for a grid of push directions; -1 when no
  plan of at most ``MAX_PUSHES`` pushes orients the part).
- ``draw_part_model``: a random part drawn from the env's ``np_random`` and drawn again until
  some plan orients it, so that every episode can be won and seeding stays deterministic.
- The observation (``belief_observation_space``, ``belief_observation``): ``2 * n_bins`` floats
  in ``[0, 1]``, the belief mask over world orientations then the part's potential.
- ``check_reset_options``: ``reset(options=...)`` checked: ``"orientation"`` (a finite angle),
  ``"part"`` and ``"com"`` (as the kwargs), nothing else.
- ``belief_info``: the belief for ``info``: None while it is the whole circle, else a tuple
  of floats, which Gymnasium's vector envs keep as an object (a length-changing array would
  not batch).

>>> import numpy as np
>>> from envs.orienting.part_model import draw_part_model, grid_optimum, PartModel
>>> rng = np.random.default_rng(5936)
>>> m = draw_part_model(rng, lambda v: PartModel.build(v, None, "push", 72, grid_optimum(36)))
>>> m.optimal_pushes >= m.goldberg_pushes >= 1
True
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from gymnasium import spaces

from envs.common.angles import wrap_2pi_float
from envs.common.jit import njit
from envs.orienting.belief import Belief
from envs.orienting.costs import MAX_PUSHES
from envs.orienting.optimal_plans import goldberg_widths, shortest_grid_plan
from envs.orienting.parts import PARTS, random_part, validate_part
from envs.orienting.transfer import TransferFunction, transfer_function

__all__ = [
    "PartModel",
    "is_random_part",
    "resolve_part",
    "grid_optimum",
    "draw_part_model",
    "belief_observation_space",
    "belief_observation",
    "belief_info",
    "RESET_OPTIONS",
    "check_reset_options",
]

#: The keys ``reset(options=...)`` understands.
RESET_OPTIONS = ("orientation", "part", "com")
#: The registered episode length: a plan longer than this cannot be played.
# Random parts tried before giving up; the unsolvable ones are a few per cent at 36 directions.
_MAX_DRAWS = 1000


def is_random_part(spec: Any) -> bool:
    """True for ``part="random"``."""
    return isinstance(spec, str) and spec == "random"


def resolve_part(spec: Any, com: Any = None, name: str = "part") -> tuple[np.ndarray, np.ndarray]:
    """``(vertices, com)`` of a named part or a vertex sequence, validated (``ValueError``
    naming ``name`` or ``com``): ``validate_part``'s outputs, which the model builders take
    with ``checked=True`` (``PartModel.build``). ``"random"`` is the caller's to draw."""
    if isinstance(spec, str):
        if spec not in PARTS:
            raise ValueError(f"{name} must be one of {sorted(PARTS)}, 'random' or a vertex sequence, got {spec!r}")
        spec = PARTS[spec]
    return validate_part(spec, com, name=name)


def grid_optimum(n_angles: int, max_pushes: int = MAX_PUSHES) -> Callable[[TransferFunction], int | None]:
    """An ``optimum`` for ``PartModel.build``: the shortest plan on ``n_angles`` directions."""

    def optimum(F: TransferFunction) -> int | None:
        plan = shortest_grid_plan(F, n_angles, max_pushes)
        return None if plan is None else len(plan)

    return optimum


@dataclass(frozen=True, eq=False)
class PartModel:
    """A part and what an orienting env derives from it.

    Attributes:
        vertices, com: the validated part (CCW) and its centre of mass.
        transfer: its push or squeeze function.
        potential_obs: the part half of the observation, the potential at part-frame
            angles ``2*pi*b/n_bins`` divided by its maximum (float32).
        goldberg_pushes: Goldberg's plan length (any push direction).
        optimal_pushes: the shortest plan with the env's actions; -1 when none of at most
            ``MAX_PUSHES`` pushes exists.
    """

    vertices: np.ndarray
    com: np.ndarray
    transfer: TransferFunction
    potential_obs: np.ndarray
    goldberg_pushes: int
    optimal_pushes: int

    def observation_template(self, extra: int = 0) -> np.ndarray:
        """``belief_observation``'s array before the belief is written: zeros, the potential,
        ``extra`` zeros (cached, read-only: copy it)."""
        cache = self.__dict__.setdefault("_templates", {})  # frozen: the instance dict, not setattr
        out = cache.get(extra)
        if out is None:
            n = len(self.potential_obs)
            out = np.zeros(2 * n + extra, dtype=np.float32)
            out[n : 2 * n] = self.potential_obs
            out.flags.writeable = False
            cache[extra] = out
        return out

    @property
    def solvable(self) -> bool:
        """Some plan the env's actions allow orients the part."""
        return self.optimal_pushes > 0

    @classmethod
    def build(
        cls,
        vertices,
        com,
        mode: str,
        n_bins: int,
        optimum: Callable[[TransferFunction], int | None] | None = None,
        *,
        checked: bool = False,
    ) -> PartModel:
        """The model of a part; ``optimum(F)`` is the shortest plan length with the env's
        actions, or None when there is none (default: Goldberg's, free directions). The part
        is validated (``ValueError`` naming ``vertices`` or ``com``) unless ``checked=True``:
        the caller guarantees ``(vertices, com)`` are ``validate_part``'s outputs
        (``resolve_part``'s, or ``random_part``'s with ``part_centroid``; see
        ``envs.orienting.radius.radius_function``)."""
        F = transfer_function(vertices, com, mode, checked=checked)
        samples = F.potential.on_grid(n_bins)  # the potential at 2*pi*b/n_bins
        goldberg = len(goldberg_widths(F))
        best = goldberg if optimum is None else optimum(F)
        return cls(vertices, com, F, _over_max_f32(samples), goldberg, -1 if best is None else int(best))


@njit
def _over_max_f32(samples):
    # (samples / samples.max()).astype(np.float32), in one compiled call for a random part's
    # model in the vector env's pool (benchmarks/bench_vector.py, random parts)
    if samples.shape[0] == 0:
        raise ValueError("zero-size array to reduction operation maximum which has no identity")
    top = samples[0]
    for x in samples:
        top = max(top, x)
    out = np.empty(samples.shape[0], np.float32)
    for i in range(samples.shape[0]):
        out[i] = samples[i] / top
    return out


def draw_part_model(np_random: np.random.Generator, build: Callable[[np.ndarray], PartModel]) -> PartModel:
    """``build(random_part(np_random))``, drawn again (from the same generator) until solvable."""
    for _ in range(_MAX_DRAWS):
        model = build(random_part(np_random))
        if model.solvable:
            return model
    raise RuntimeError(f"no solvable random part in {_MAX_DRAWS} draws")


def belief_observation_space(n_bins: int) -> spaces.Box:
    """``Box(0, 1, (2 * n_bins,), float32)``: belief mask, then the part's potential."""
    return spaces.Box(0.0, 1.0, shape=(2 * n_bins,), dtype=np.float32)


def belief_observation(belief: Belief, model: PartModel, extra: int = 0) -> np.ndarray:
    """The observation: ``belief.mask`` over ``n_bins`` world orientations, then
    ``model.potential_obs``, then ``extra`` zeros for the env's own entries."""
    # a copy of the model's template and the belief's set bins: a third of the time of
    # filling a new array (this is a sizeable part of env.step; benchmarks/bench_push_orient.py)
    n = len(model.potential_obs)
    obs = model.observation_template(extra).copy()
    if belief.is_full:
        obs[:n] = 1.0
    else:
        for b in belief.bins(n):
            obs[b] = 1.0
    return obs


def belief_info(belief: Belief) -> tuple | None:
    """``info["belief"]``: None for the whole circle, else the sorted possible orientations."""
    return None if belief.is_full else belief.orientation_tuple


def check_reset_options(options: Any) -> dict:
    """``reset``'s ``options`` as a new dict of known keys, ``"orientation"`` (when given) as a
    float in ``[0, 2*pi)``; else ``ValueError`` naming ``options`` or the key."""
    if options is not None and not isinstance(options, dict):
        raise ValueError(f"options must be a dict or None, got {type(options).__name__}")
    options = dict(options or {})
    unknown = [k for k in options if k not in RESET_OPTIONS]
    if unknown:
        raise ValueError(f"options has unknown keys {sorted(map(repr, unknown))}; allowed: {', '.join(RESET_OPTIONS)}")
    if "orientation" in options:
        theta = options["orientation"]
        if isinstance(theta, (bool, np.bool_)) or not isinstance(theta, (numbers.Real, np.floating, np.integer)):
            raise ValueError(f"options['orientation'] must be a finite angle in radians, got {theta!r}")
        if not math.isfinite(float(theta)):
            raise ValueError(f"options['orientation'] must be finite, got {theta!r}")
        options["orientation"] = wrap_2pi_float(float(theta))
    return options
