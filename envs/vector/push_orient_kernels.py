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

__all__ = ["push_all", "observe_rows", "candidate_rows"]


@njit
def _bisect_right(a, r, n, x):
    """``bisect.bisect_right(a[r, :n], x)`` (row ``r`` read in place: a view per call costs
    reference counting, more than the search)."""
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
def _full_turn_index(uf, m, M, c, phi):
    """``TransferFunction.step_index`` of table row ``uf[m]`` (``M + 1`` used), ``c``."""
    u0 = uf[m, 0]
    p = _mod_2pi(phi - u0) + u0
    i = _bisect_right(uf, m, M + 1, p) - 1
    i = 0 if i < 0 else (M - 1 if i >= M else i)
    return (i + c) % M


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
def push_all(alpha, mask, rows, theta, alpha_prev, full, bel, pushes, terminated, belief, obs, write_mask,
             uf, Ms, cs, stable, us, ns, svs, periods, separated):
    """Push every env ``e`` with ``mask[e]`` along ``alpha[e]``: orientation, belief, count,
    termination, ``info["belief"]`` rows and (``write_mask``) the observation's belief mask
    updated in place (``envs.push_orient.PushOrientEnv.step``)."""
    new = np.zeros(bel.shape[1], dtype=np.bool_)
    n_bins = obs.shape[1] // 2
    scale = n_bins / TWO_PI
    width = belief.shape[1]
    for e in range(len(alpha)):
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
                    i = 0 if i < 0 else (M - 1 if i >= M else i)
                    new[(i + c) % M] = True
            for j in range(M):
                bel[e, j] = new[j]
        alpha_prev[e] = al
        pushes[e] += 1
        a = al + math.pi
        # Belief.is_oriented: one stable class, or (classes within the tolerance) the slow test
        first, same = -1, True
        for j in range(M):
            if bel[e, j]:
                if first < 0:
                    first = j % n
                elif j % n != first:
                    same = False
                    break
        terminated[e] = same or (not separated[m] and _oriented(bel, e, M, n, stable, m, a, T))
        # Belief.orientation_list and Belief.mask: the same orientations
        if write_mask:
            if was_full:
                for b in range(n_bins):
                    obs[e, b] = 0.0
            else:  # clear only the bins the last belief set (its orientations are in belief[e])
                for i in range(width):
                    o = belief[e, i]
                    if o != o:
                        break
                    obs[e, int(o * scale) % n_bins] = 0.0
        kk = 0
        for j in range(M):
            if bel[e, j]:
                o = _mod_2pi(a - stable[m, j])
                belief[e, kk] = o
                kk += 1
                if write_mask:
                    obs[e, int(o * scale) % n_bins] = 1.0
        _insertion_sort(belief, e, kk)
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
def observe_rows(idx, rows, alpha_prev, full, bel, Ms, stable, pot, obs):
    """``belief_observation`` of envs ``idx`` into their rows of ``obs``."""
    n_bins = pot.shape[1]
    scale = n_bins / TWO_PI
    for e in idx:
        m = rows[e]
        for b in range(n_bins):
            obs[e, n_bins + b] = pot[m, b]
        if full[e]:
            for b in range(n_bins):
                obs[e, b] = 1.0
            continue
        for b in range(n_bins):
            obs[e, b] = 0.0
        a = alpha_prev[e] + math.pi
        for j in range(Ms[m]):
            if bel[e, j]:
                obs[e, int(_mod_2pi(a - stable[m, j]) * scale) % n_bins] = 1.0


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
