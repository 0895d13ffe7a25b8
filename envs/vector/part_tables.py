"""The part models of the native ``PushOrient-v0`` vector env, in rows of padded arrays.

Row ``m`` holds one ``envs.orienting.part_model.PartModel``: its push (or squeeze) function as the
compiled kernels of ``envs.vector.push_orient_kernels`` read it (the unstable points of a full
turn, the stable angles, the steps of one period), its potential's observation half, and its
plan lengths. The tables grow as parts with more stable points arrive.
"""

from __future__ import annotations

import numpy as np

from envs.common.angles import TWO_PI
from envs.common.jit import njit
from envs.orienting.part_model import PartModel

__all__ = ["PartTables"]


class PartTables:
    """Part models in rows of padded arrays, as the kernels read them; rows are reused once
    no env and no pool entry refers to them."""

    def __init__(self, n_bins: int, capacity: int = 8):
        self.models: list[PartModel | None] = [None] * capacity
        self.n_bins = n_bins
        self._alloc(capacity, 8, 4)

    def _alloc(self, cap: int, width: int, n_width: int) -> None:
        old = getattr(self, "Ms", None)
        fields = dict(
            uf=(cap, width + 1, np.float64),
            Ms=(cap, None, np.int64),
            cs=(cap, None, np.int64),
            stable=(cap, width, np.float64),
            us=(cap, n_width + 1, np.float64),
            ns=(cap, None, np.int64),
            svs=(cap, n_width, np.float64),
            periods=(cap, None, np.float64),
            separated=(cap, None, np.bool_),
            pot=(cap, self.n_bins, np.float32),
            optimal=(cap, None, np.int64),
            goldberg=(cap, None, np.int64),
        )
        for name, (rows, cols, dtype) in fields.items():
            arr = np.zeros((rows,) if cols is None else (rows, cols), dtype=dtype)
            if old is not None:
                prev = getattr(self, name)
                arr[tuple(slice(0, s) for s in prev.shape)] = prev
            setattr(self, name, arr)
        self.width, self.n_width = width, n_width

    @property
    def belief_columns(self) -> int:
        """Columns of a belief row over these parts' stable points: ``width`` rounded up to a
        multiple of 8, so that the kernels read a row as ``uint64`` words, eight points a word."""
        return -(-self.width // 8) * 8

    def write(self, row: int, model: PartModel) -> None:
        F = model.transfer
        M, n = len(F.stable), F.n_per_period
        cap = len(self.models)
        if row >= cap or M > self.width or n > self.n_width:
            new_cap = max(cap, row + 1) if row < cap else max(2 * cap, row + 1)
            self._alloc(new_cap, max(self.width, M), max(self.n_width, n))
            self.models += [None] * (new_cap - cap)
        self.models[row] = model
        # one compiled pass over the row (numpy's assignments of lists and tuples were a tenth
        # of a random part's draw in the vector env's pool: benchmarks/bench_vector.py, random parts)
        _write_row(
            row,
            F.unstable,
            F.stable,
            np.array(F.step_starts),
            np.array(F.step_values),
            F.period,
            F.classes_separated,
            model.potential_obs,
            model.optimal_pushes,
            model.goldberg_pushes,
            self.uf,
            self.Ms,
            self.cs,
            self.stable,
            self.us,
            self.ns,
            self.svs,
            self.periods,
            self.separated,
            self.pot,
            self.optimal,
            self.goldberg,
        )

    def free_rows(self, k: int, used: np.ndarray, more: np.ndarray) -> np.ndarray:
        """The ``k`` lowest rows (int64) that neither ``used`` nor ``more`` (row indices still
        referred to) names."""
        return _free_rows(len(self.models), k, used, more)


@njit
def _write_row(
    row, unstable, stable, starts, values, period, separated, pot, optimal, goldberg,
    t_uf, t_Ms, t_cs, t_stable, t_us, t_ns, t_svs, t_periods, t_separated, t_pot, t_optimal, t_goldberg,
):  # fmt: skip
    # TransferFunction.step_index's full turn: the unstable points closed by the first + 2*pi
    M, n = stable.shape[0], values.shape[0]
    for i in range(M):
        t_uf[row, i] = unstable[i]
        t_stable[row, i] = stable[i]
    t_uf[row, M] = unstable[0] + TWO_PI
    t_cs[row] = 1 if stable[0] < unstable[0] else 0
    t_Ms[row], t_ns[row] = M, n
    for i in range(n + 1):
        t_us[row, i] = starts[i]
    for i in range(n):
        t_svs[row, i] = values[i]
    t_periods[row], t_separated[row] = period, separated
    t_pot[row, :] = pot
    t_optimal[row], t_goldberg[row] = optimal, goldberg


@njit
def _free_rows(n_rows, k, used, more):
    taken = np.zeros(n_rows + k, np.bool_)
    for r in used:
        taken[r] = True
    for r in more:
        taken[r] = True
    out = np.empty(k, np.int64)
    j = 0
    for r in range(n_rows + k):
        if j == k:
            break
        if not taken[r]:
            out[j] = r
            j += 1
    return out
