"""Compiled kernels of the native ``PushOrient-v0`` vector env: one push of every env at once.

The arithmetic is the single env's, operation for operation (``TransferFunction.scalar`` and
``apply``, ``TransferFunction.next_indices``, ``Belief.is_oriented``, ``Belief.mask``,
``Belief.orientation_list``), so the vector env's floats equal the reference's bit for bit;
the test of ``envs.vector.push_orient`` compares them step by step.

The part models live in rows of padded tables (``PartTables``): row ``m`` holds one
``PartModel``'s transfer function. The belief of env ``e`` is a boolean row over the stable
points of its part (``bel[e, j]``: ``alpha[e] + pi - stable[j]`` is possible), or ``full[e]``.
"""

from __future__ import annotations

import math

import numpy as np

from envs.angles import TWO_PI
from envs.jit import njit
from envs.transfer import ORIENTATION_TOL

__all__ = ["push_all", "mask_bins", "candidate_rows", "gather_infos", "useful_pushes"]


@njit
def _bisect_right(a, r, n, x):
    """``bisect.bisect_right(a[r, :n], x)`` for a sorted row and a number ``x`` (row ``r``
    read in place: a view per call costs reference counting, more than the search). Up to 16
    points it counts the points ``<= x`` without branches: a binary search's branches are
    mispredicted on random pushes, and that made the belief push 40% of the step kernel."""
    if n <= 16:
        k = 0
        for i in range(n):
            k += a[r, i] <= x
        return k
    lo, hi = 0, n
    while lo < hi:
        mid = (lo + hi) // 2
        if x < a[r, mid]:
            hi = mid
        else:
            lo = mid + 1
    return lo


@njit
def _mod_2pi(x):
    """``x % TWO_PI`` as Python computes it (fmod, then the divisor's sign), without the
    libm call on the three ranges a push produces; ``-0.0`` comes out as ``0.0`` as there."""
    if 0.0 <= x < TWO_PI:
        return x + 0.0
    if TWO_PI <= x < 2.0 * TWO_PI:
        return x - TWO_PI  # exact (Sterbenz), as fmod is
    if -TWO_PI < x < 0.0:
        return x + TWO_PI  # fmod(x) = x, then Python adds the divisor
    return x % TWO_PI


@njit
def _bin(o, scale, n_bins):
    """``int(o * scale) % n_bins`` for ``0 <= o <= 2*pi`` (the product is at most ``n_bins``
    after rounding), without the integer division."""
    b = int(o * scale)
    return b - n_bins if b >= n_bins else b


@njit
def _full_turn_index(uf, m, M, c, phi):
    """``TransferFunction.step_index`` of table row ``uf[m]`` (``M + 1`` used), ``c``."""
    u0 = uf[m, 0]
    p = _mod_2pi(phi - u0) + u0
    i = _bisect_right(uf, m, M + 1, p) - 1
    i = 0 if i < 0 else (M - 1 if i >= M else i)
    i += c  # (i + c) % M without an integer division (0 <= i < M, c in {0, 1})
    return i - M if i >= M else i


@njit
def _oriented(bel, e, M, n, stable, m, a, T):
    """The tolerance half of ``Belief.is_oriented`` (distinct classes, ``a = alpha + pi``):
    classes closer than ``ORIENTATION_TOL`` are one orientation."""
    seen = np.zeros(n, dtype=np.bool_)
    for j in range(M):
        if bel[e, j]:
            seen[j % n] = True
    p = np.empty(n)
    k = 0
    for r in range(n):
        if seen[r]:
            p[k] = (a - stable[m, r]) % T
            k += 1
    p = np.sort(p[:k])
    if p[k - 1] - p[0] <= ORIENTATION_TOL:
        return True
    for i in range(k):
        b = p[i + 1] if i + 1 < k else p[0] + T
        if b - p[i] >= T - ORIENTATION_TOL:
            return True
    return False


@njit
def push_all(lo, hi, alpha, mask, rows, theta, alpha_prev, full, bel, pushes, terminated, belief,
             uf, Ms, cs, stable, us, ns, svs, periods, separated):
    """Push every env ``e`` of ``lo:hi`` with ``mask[e]`` along ``alpha[e]``: orientation, belief, count,
    termination and ``info["belief"]`` rows updated in place
    (``envs.push_orient.PushOrientEnv.step``). The observation is written afterwards into a
    fresh array (``mask_bins``): updating a kept buffer's bins here, in place, then copying it
    cost more than this whole kernel at 1024 envs (scattered writes into 590 kB)."""
    new = np.zeros(bel.shape[1], dtype=np.bool_)
    tmp = np.empty(bel.shape[1])
    width = belief.shape[1]
    for e in range(lo, hi):  # env e writes only its own rows: blocks of envs may run on threads
        if not mask[e]:
            continue
        m = rows[e]
        al = alpha[e]
        T = periods[m]
        n = ns[m]
        M = Ms[m]
        # TransferFunction.apply -> scalar: theta' = alpha + pi - F(alpha + pi - theta)
        phi = al + math.pi - theta[e]
        q = math.floor((phi - us[m, 0]) / T)
        p = phi - q * T
        k = _bisect_right(us, m, n + 1, p) - 1
        k = 0 if k < 0 else (n - 1 if k >= n else k)
        out = _mod_2pi(al + math.pi - (svs[m, k] + q * T))
        theta[e] = 0.0 if out >= TWO_PI else out
        # Belief.push: the whole circle goes to every stable point; else next_indices
        was_full = full[e]
        if was_full:
            for j in range(M):
                bel[e, j] = True
            full[e] = False
        else:
            for j in range(M):
                new[j] = False
            shift = al - alpha_prev[e]
            uf0 = uf[m, 0]
            c = cs[m]
            for j in range(M):
                if bel[e, j]:
                    i = _bisect_right(uf, m, M + 1, _mod_2pi((shift - uf0) + stable[m, j]) + uf0) - 1
                    i = (0 if i < 0 else (M - 1 if i >= M else i)) + c
                    new[i - M if i >= M else i] = True  # (i + c) % M: integer divisions were a third of this kernel
            for j in range(M):
                bel[e, j] = new[j]
        alpha_prev[e] = al
        pushes[e] += 1
        a = al + math.pi
        # Belief.is_oriented: one stable class, or (classes within the tolerance) the slow test
        first, same, r = -1, True, 0
        for j in range(M):  # r = j % n, counted
            if bel[e, j]:
                if first < 0:
                    first = r
                elif r != first:
                    same = False
                    break
            r = 0 if r + 1 == n else r + 1
        terminated[e] = same or (not separated[m] and _oriented(bel, e, M, n, stable, m, a, T))
        # Belief.orientation_list; a - stable[j] grows as j falls, so in that order the values
        # rise but for one wrap (a - stable[j] spans less than 2*pi)
        kk, w = 0, 0
        for j in range(M - 1, -1, -1):
            if bel[e, j]:
                o = _mod_2pi(a - stable[m, j])
                if kk and o < tmp[kk - 1]:
                    w = kk
                tmp[kk] = o
                kk += 1
        # rotated at the wrap, the row is sorted (checked: rounding could leave a tie unsorted)
        for i in range(kk):
            belief[e, i] = tmp[w + i] if w + i < kk else tmp[w + i - kk]
        for i in range(1, kk):
            if belief[e, i] < belief[e, i - 1]:
                _insertion_sort(belief, e, kk)
                break
        if belief[e, kk - 1] >= TWO_PI:  # float % can round a tiny negative up to 2*pi
            for i in range(kk):
                if belief[e, i] >= TWO_PI:
                    belief[e, i] = 0.0
            _insertion_sort(belief, e, kk)
        for i in range(kk, width):
            belief[e, i] = np.nan


@njit
def _insertion_sort(a, r, k):
    """Sort ``a[r, :k]`` in place (a handful of values)."""
    for i in range(1, k):
        x = a[r, i]
        j = i - 1
        while j >= 0 and a[r, j] > x:
            a[r, j + 1] = a[r, j]
            j -= 1
        a[r, j + 1] = x


@njit
def mask_bins(lo, hi, alpha_prev, full, bel, rows, Ms, stable, obs):
    """The set bins of ``Belief.mask`` into ``obs[lo:hi, :n_bins]``, which must be zero (a full
    belief: every bin)."""
    n_bins = obs.shape[1] // 2
    scale = n_bins / TWO_PI
    for e in range(lo, hi):
        if full[e]:
            for b in range(n_bins):
                obs[e, b] = 1.0
            continue
        m = rows[e]
        a = alpha_prev[e] + math.pi
        for j in range(Ms[m]):
            if bel[e, j]:
                obs[e, _bin(_mod_2pi(a - stable[m, j]), scale, n_bins)] = 1.0


@njit
def gather_infos(rows, pushes, alpha_prev, periods, optimal, goldberg, period_out, optimal_out, goldberg_out,
                 alpha_out, pushed_out):
    """The per-part and per-push infos of every env in one pass (numpy's fancy indexing and
    ``np.where`` took five passes): ``alpha`` NaN and ``pushed`` False before a first push."""
    for e in range(len(rows)):
        m = rows[e]
        period_out[e] = periods[m]
        optimal_out[e] = optimal[m]
        goldberg_out[e] = goldberg[m]
        pushed_out[e] = pushes[e] > 0
        alpha_out[e] = alpha_prev[e] if pushes[e] > 0 else np.nan


@njit
def candidate_rows(idx, rows, alpha_prev, full, bel, uf, Ms, cs, stable, pot, n_angles, obs):
    """``envs.candidate_obs.candidate_observation`` of envs ``idx`` into ``obs[e]``."""
    n = pot.shape[1]
    scale = n / TWO_PI
    for e in idx:
        m = rows[e]
        M = Ms[m]
        o = obs[e]
        o[:, : 2 * n] = 0.0
        for k in range(n_angles):
            o[k, 2 * n:] = pot[m]
        if full[e]:
            for k in range(n_angles):
                o[k, :n] = 1.0
                for j in range(M):
                    o[k, n + np.int64(np.rint(stable[m, j] * scale)) % n] = 1.0
            continue
        for k in range(n_angles):
            shift = TWO_PI * k / n_angles - alpha_prev[e]
            for j in range(M):
                if bel[e, j]:
                    phi = shift + stable[m, j]
                    o[k, np.int64(np.rint(phi * scale)) % n] = 1.0
                    s = stable[m, _full_turn_index(uf, m, M, cs[m], phi)]
                    o[k, n + np.int64(np.rint(s * scale)) % n] = 1.0


@njit
def useful_pushes(rows, alpha_prev, full, bel, uf, Ms, cs, stable, n_angles, out):
    """``envs.belief.Belief.useful_pushes(n_angles)`` of every env into ``out[e]``: whether the
    grid push ``k`` changes env ``e``'s set of stable points (all True before the first push and
    where no push changes it), with ``push_all``'s arithmetic."""
    new = np.zeros(bel.shape[1], dtype=np.bool_)
    for e in range(len(rows)):
        if full[e]:
            out[e, :] = True
            continue
        m = rows[e]
        M = Ms[m]
        uf0 = uf[m, 0]
        c = cs[m]
        any_useful = False
        for k in range(n_angles):
            shift = TWO_PI * k / n_angles - alpha_prev[e]
            for j in range(M):
                new[j] = False
            for j in range(M):
                if bel[e, j]:
                    i = _bisect_right(uf, m, M + 1, _mod_2pi((shift - uf0) + stable[m, j]) + uf0) - 1
                    i = (0 if i < 0 else (M - 1 if i >= M else i)) + c
                    new[i - M if i >= M else i] = True
            changed = False
            for j in range(M):
                if new[j] != bel[e, j]:
                    changed = True
                    break
            out[e, k] = changed
            any_useful = any_useful or changed
        if not any_useful:
            out[e, :] = True
