"""How short a sensorless orienting plan can be: for any push direction, and on a grid of them.

- ``goldberg_widths`` (Goldberg 1993, "Orienting polygonal parts without sensors"): the
  interval widths ``Theta_1 .. Theta_n`` of Goldberg's algorithm; ``n`` is the length of the
  shortest plan when the push direction is free (``PushOrient-v0``'s continuous actions).
  The plan itself is built in ``baselines.goldberg``.
- ``shortest_grid_plan``: the shortest plan when every push direction lies on a grid of
  ``n_angles`` directions (the discrete actions), by breadth-first search on the exact belief.
  A grid may need more pushes than Goldberg's ``n``, or admit no plan at all.

The search state. After a push along ``alpha`` the part rests at ``alpha + pi - s_j`` for a set
``J`` of stable indices, and a push along ``alpha + d`` sends index ``j`` to the step holding the
contact normal ``d + s_j`` (``TransferFunction.next_indices``): the next belief depends on ``J``
and the grid offset ``d`` only. So a state is ``J`` modulo the period (a bit mask over the
``n`` stable classes), an action is one of ``n_angles`` offsets, and the first push (from the
whole circle) gives every class. A contact normal within ``1e-9`` of an unstable point (a push
at an equilibrium, where rounding decides) may go to either neighbouring step: the search
takes both, so a plan found orients the part whichever way rounding falls, and a push that
only works by the luck of rounding is never counted.
"""

from __future__ import annotations

import numpy as np

from envs.common.angles import TWO_PI
from envs.common.checks import check_int
from envs.common.jit import njit
from envs.orienting.belief import Belief
from envs.orienting.costs import MAX_PUSHES
from envs.orienting.transfer import WIDTH_MARGIN, TransferFunction, lifted_steps, window_ends

__all__ = ["goldberg_widths", "shortest_grid_plan"]

# Contact normals this close to an unstable point may fall either way (see the docstring).
_TIE = 1e-9


def goldberg_widths(F: TransferFunction) -> np.ndarray:
    """Goldberg (1993): the widths ``Theta_1 .. Theta_n``, ``n`` the shortest plan's length.

    ``Theta_1`` is the widest step; ``Theta_{i+1}`` the widest interval whose image is narrower
    than ``Theta_i``; the sequence ends once an interval of a whole period qualifies.
    """
    # compiled over the steps' arrays, TransferFunction.windows' search (a fifth of a random
    # part's model in the vector env's pool: benchmarks/bench_vector.py, random parts)
    widths, status = _goldberg_kernel(np.array(F.step_starts), np.array(F.step_values), F.period, WIDTH_MARGIN)
    if status == 1:
        raise RuntimeError("Goldberg's iteration made no progress (degenerate push function)")
    if status == 2:
        raise RuntimeError("Goldberg's iteration did not terminate")
    return widths


@njit
def _goldberg_kernel(u, s, T, margin):
    """``goldberg_widths``' widths and 0, or 1 (no progress) or 2 (no end) after the widths so
    far. ``u``, ``s``: the step starts (``n + 1``) and values (``n``) of one period ``T``; the
    windows of a width ``tau`` are ``TransferFunction.windows``' (``lifted_steps``,
    ``window_ends``)."""
    n = s.shape[0]
    out = np.empty(4 * n + 3)
    w = u[1] - u[0]
    for i in range(1, n):
        w = max(w, u[i + 1] - u[i])
    out[0] = w
    if n == 1:  # one stable orientation per period: a single push orients the part
        return out[:1], 0
    U, S = lifted_steps(u, s, T)
    count = 1
    while True:
        ends = window_ends(S, n, out[count - 1] - margin)
        whole = False
        for k in range(n):
            j = ends[k]
            width = U[j + 1] - U[k]
            w = width if k == 0 else max(w, width)
            whole = whole or j - k >= n - 1
        out[count] = w
        count += 1
        if whole:
            # some window holds a whole period: the first push, from the whole circle, lands
            # in an interval narrower than the previous width (the loop's exit, Theta >= T)
            return out[:count], 0
        if out[count - 1] <= out[count - 2] + margin:
            return out[:count], 1
        if count > 4 * n + 2:
            return out[:count], 2


def _offset_images(F: TransferFunction, n_angles: int) -> np.ndarray:
    """``rows[k, j]``: the bit mask of the classes that class ``j`` may go to under grid
    offset ``k`` (two bits where the contact normal is a tie)."""
    n = F.n_per_period
    d = TWO_PI * np.arange(n_angles) / n_angles
    phi = d[:, None] + np.asarray(F.stable_angles[:n])[None, :]
    one = np.int64(1)
    return (one << (F.step_indices(phi - _TIE) % n)) | (one << (F.step_indices(phi + _TIE) % n))


def shortest_grid_plan(F: TransferFunction, n_angles: int, max_pushes: int = MAX_PUSHES) -> list[int] | None:
    """The shortest plan of pushes along grid directions ``2*pi*k/n_angles`` that orients the
    part, as grid indices ``k`` (the first ``0``), or None when no plan of at most
    ``max_pushes`` pushes exists. Rounding-proof (see the module docstring).

    Breadth-first, a whole level of beliefs at a time: a level's images under every offset
    are one array operation (a part has few reachable beliefs, some tens to hundreds)."""
    n_angles = check_int(n_angles, "n_angles", minimum=1)
    max_pushes = check_int(max_pushes, "max_pushes", minimum=1)
    n = F.n_per_period
    if n > 62:
        raise ValueError(f"transfer: {n} stable classes per period do not fit the search's bit masks")
    if F.classes_separated:

        def oriented(mask: int) -> bool:
            return mask & (mask - 1) == 0
    else:  # classes within the tolerance of each other count as one orientation

        def oriented(mask: int) -> bool:
            return Belief(F, 0.0, tuple(j for j in range(n) if mask >> j & 1)).is_oriented()

    full = (1 << n) - 1
    if oriented(full):
        return [0]
    rows = _offset_images(F, n_angles)
    shifts = np.arange(n, dtype=np.int64)
    level = np.array([full], dtype=np.int64)
    parent = {full: None}  # mask -> (previous mask, grid offset)
    for _ in range(max_pushes - 1):
        bits = ((level[:, None] >> shifts) & 1).astype(bool)  # (beliefs, classes)
        images = np.bitwise_or.reduce(np.where(bits[:, None, :], rows[None, :, :], 0), axis=2)
        masks, first = np.unique(images.ravel(), return_index=True)
        fresh = []
        for mask, i in zip(masks.tolist(), first.tolist()):
            if mask in parent:
                continue
            parent[mask] = (int(level[i // n_angles]), i % n_angles)
            if oriented(mask):
                return _unwind(parent, mask, n_angles)
            fresh.append(mask)
        if not fresh:
            return None
        level = np.array(fresh, dtype=np.int64)
    return None


def _unwind(parent: dict, mask: int, n_angles: int) -> list[int]:
    """Grid indices of the plan that reached ``mask`` (first push 0)."""
    offsets = []
    while parent[mask] is not None:
        mask, d = parent[mask]
        offsets.append(d)
    plan, k = [0], 0
    for d in reversed(offsets):
        k = (k + d) % n_angles
        plan.append(k)
    return plan
