"""Compiled kernels of the native ``PushOrient-v0`` vector env: a whole step of every env at once.

The arithmetic is the single env's, operation for operation (``TransferFunction.scalar`` and
``apply``, ``TransferFunction.next_indices``, ``Belief.is_oriented``, ``Belief.mask``,
``Belief.orientation_list``), so the vector env's floats equal the reference's bit for bit;
the test of ``envs.vector.push_orient`` compares them step by step.

The part models live in rows of padded tables (``envs.vector.part_tables.PartTables``): row
``m`` holds one ``PartModel``'s transfer function. The belief of env ``e`` is a boolean row
over the stable points of its part (``bel[e, j]``: ``alpha[e] + pi - stable[j]`` is possible),
or ``full[e]``; the rows are padded to whole ``uint64`` words, which the kernels read eight
points at a time, walking the set ones with count-leading/trailing-zeros.

``step_kernel(lo, hi, ...)`` steps a chunk of envs; ``step_alone`` (a step on the caller's
thread), ``next_step`` and ``finish_steps`` (a step shared with workers), ``run_steps`` (the
other passes) and ``serve_steps`` (the workers' loop) run it over the chunks of an
``envs.vector.spin.SpinPool``.
"""

from __future__ import annotations

import math

import numpy as np

from envs.common.angles import TWO_PI, mod_2pi_kernel
from envs.common.jit import HAVE_NUMBA, njit
from envs.orienting.transfer import ORIENTATION_TOL
from envs.vector.spin import await_step, claim, done, publish, wait

__all__ = [
    "step_kernel",
    "serve_steps",
    "run_steps",
    "finish_steps",
    "actions_ok",
    "next_step",
    "step_alone",
    "candidate_rows",
    "useful_pushes",
    "start_rows",
]


if HAVE_NUMBA:
    from numba.cpython.unsafe.numbers import leading_zeros, trailing_zeros
else:  # interpreted: the same answers from Python ints

    def trailing_zeros(x):
        x = int(x)
        return (x & -x).bit_length() - 1

    def leading_zeros(x):
        return 64 - int(x).bit_length()


_ONE = np.uint64(1)
_BYTES = np.uint64(0x0101010101010101)  # bit 0 of each byte: a word of True bytes


@njit
def _true_bytes(k):
    """A belief word whose first ``k`` bytes are True (``k`` <= 0: none, >= 8: all)."""
    if k <= 0:
        return np.uint64(0)
    return _BYTES if k >= 8 else _BYTES >> np.uint64(8 * (8 - k))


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
def _bin(o, scale, n_bins):
    """``int(o * scale) % n_bins`` for ``0 <= o <= 2*pi`` (the product is at most ``n_bins``
    after rounding), without the integer division."""
    b = int(o * scale)
    return b - n_bins if b >= n_bins else b


@njit
def _full_turn_index(uf, m, M, c, phi):
    """``TransferFunction.step_index`` of table row ``uf[m]`` (``M + 1`` used), ``c``."""
    u0 = uf[m, 0]
    p = mod_2pi_kernel(phi - u0) + u0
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
def step_kernel(
    lo,
    hi,
    push,
    alpha,
    actions,
    n_angles,
    again_idx,
    elapsed,
    max_steps,
    push_reward,
    rows,
    theta,
    alpha_prev,
    full,
    bel,
    pushes,
    term,
    uf,
    Ms,
    cs,
    stable,
    us,
    ns,
    svs,
    periods,
    separated,
    optimal,
    goldberg,
    flags,
    reward,
    terminated,
    truncated,
    autoreset,
    blank,
    obs,
    infos,
    orientation,
    belief,
    period,
    pushes_out,
    success,
    optimal_out,
    goldberg_out,
    alpha_out,
    pushed,
):
    """Envs ``lo:hi`` in one pass (the per-env infos of 5. in element-wise passes after it), each
    section on when its switch says so:

    1. the envs in ``again_idx`` (part and orientation already drawn) start their episode;
    2. every env ``e`` with ``push[e]`` is pushed along ``alpha[e]``: orientation, belief,
       count and termination (``envs.orienting.push_orient.PushOrientEnv.step``); with ``actions`` (not
       empty), every env not in ``autoreset``, along ``TWO_PI * a / n_angles`` (``n_angles >
       0``, discrete) or ``pi * a`` for its action ``a``;
    3. ``flags``: ``ArrayVectorEnv.step``'s ``"next_step"`` bookkeeping: a pushed env gets
       reward ``push_reward`` (``envs.orienting.costs.PUSH_REWARD``), its step counted and truncation at
       ``max_steps`` (< 0: never); an env of
       ``again_idx`` reward 0 and flags False; ``autoreset`` becomes terminated or truncated;
    4. ``obs`` (not empty): row ``e`` of ``blank`` (each env's potential after a zero mask;
       row 0 for all if it has one row: a row read from the cache instead of 590 kB at 1024
       envs), then the set bins of ``Belief.mask`` into ``obs[e, :n_bins]`` (a full belief: every bin);
    5. ``infos``: ``info["belief"]`` (``Belief.orientation_list`` sorted, NaN-padded; all NaN
       for the whole circle) and the per-part and per-push infos.

    One function for all sections, each env's rows read in place (no per-env helper over
    views of whole rows; only scalar helpers, ``_bisect_right``, ``mod_2pi_kernel``, ``_true_bytes``, and
    the rarely taken ``_oriented`` and ``_insertion_sort``): written as separate kernels with such helpers,
    the same work cost twice as much. Env ``e`` writes only its own rows: blocks of envs may
    run on threads."""
    words = bel.view(np.uint64)  # byte j of a belief row is bit 8 * (j % 8) of its word j // 8
    nw = words.shape[1]
    new = np.zeros(nw, dtype=np.uint64)
    width = belief.shape[1]
    n_bins = obs.shape[1] // 2
    scale = n_bins / TWO_PI
    for j in range(again_idx.shape[0]):
        e = again_idx[j]
        if lo <= e < hi:
            full[e] = True
            for k in range(nw):
                words[e, k] = 0
            alpha_prev[e] = 0.0
            pushes[e] = 0
            term[e] = False
            elapsed[e] = 0
    # an unsigned env index: its rows are read without the negative-index test a signed one
    # costs at every access (the step 6-10% faster, A/B in one process; the same answers)
    for e in range(np.uint64(lo), np.uint64(hi)):
        m = np.uint64(rows[e])  # unsigned, as e: the tables' rows read without a negative-index test
        M = Ms[m]
        given = actions.shape[0] > 0
        if (not autoreset[e]) if given else push[e]:
            if not given:
                al = alpha[e]
            elif n_angles > 0:
                al = TWO_PI * actions[e] / n_angles
            else:
                al = math.pi * np.float64(actions[e])
            T = periods[m]
            n = ns[m]
            # TransferFunction.apply -> scalar: theta' = alpha + pi - F(alpha + pi - theta)
            phi = al + math.pi - theta[e]
            q = math.floor((phi - us[m, 0]) / T)
            p = phi - q * T
            k = _bisect_right(us, m, n + 1, p) - 1
            k = 0 if k < 0 else (n - 1 if k >= n else k)
            out = mod_2pi_kernel(al + math.pi - (svs[m, np.uint64(k)] + q * T))
            theta[e] = 0.0 if out >= TWO_PI else out
            # Belief.push: the whole circle goes to every stable point; else next_indices
            if full[e]:
                for k in range(nw):
                    words[e, k] = _true_bytes(M - 8 * k)
                full[e] = False
            else:
                shift = al - alpha_prev[e]
                uf0 = uf[m, 0]
                c = cs[m]
                for k in range(nw):
                    new[k] = 0
                for k in range(nw):  # the set stable points, lowest first
                    b = words[e, k]
                    while b:
                        j = 8 * k + (np.int64(trailing_zeros(b)) >> 3)
                        b &= b - _ONE
                        x = mod_2pi_kernel((shift - uf0) + stable[m, np.uint64(j)]) + uf0
                        i = _bisect_right(uf, m, M + 1, x) - 1
                        i = (0 if i < 0 else (M - 1 if i >= M else i)) + c
                        i = i - M if i >= M else i  # (i + c) % M: integer divisions were a third of this
                        new[np.uint64(i >> 3)] |= _ONE << np.uint64(8 * (i & 7))
                for k in range(nw):
                    words[e, k] = new[k]
            alpha_prev[e] = al
            pushes[e] += 1
            # Belief.is_oriented: one stable class, or (classes within the tolerance) the slow test
            first, same = -1, True
            for k in range(nw):
                b = words[e, k]
                while b:
                    j = 8 * k + (np.int64(trailing_zeros(b)) >> 3)
                    b &= b - _ONE
                    cl = j if j < n else j % n
                    first = cl if first < 0 else first
                    same = same & (cl == first)
            term[e] = same or (not separated[m] and _oriented(bel, e, M, n, stable, m, al + math.pi, T))
            if flags:
                elapsed[e] += 1
                reward[e] = push_reward
                terminated[e] = term[e]
                truncated[e] = 0 <= max_steps <= elapsed[e]
        elif flags:
            reward[e] = 0.0
            terminated[e] = False
            truncated[e] = False
        if flags:
            autoreset[e] = terminated[e] or truncated[e]
        if n_bins:
            r = e if blank.shape[0] > 1 else np.uint64(0)
            for i in range(obs.shape[1]):
                obs[e, i] = blank[r, i]
            if full[e]:
                for b in range(n_bins):
                    obs[e, b] = 1.0
        if infos:  # info["belief"]: the row filled with NaN first (3x faster than padding after the values)
            for i in range(width):
                belief[e, i] = np.nan
        # the possible orientations a - stable[j] (mod 2 pi), each once for the bins and info["belief"],
        # rising: by falling j they rise but for one wrap, after the stable points up to a (a - 2 pi
        # past 2 pi), so that those come first (checked: rounding could leave a tie unsorted)
        kk, unsorted = 0, False
        if not full[e] and (n_bins or infos):
            a = alpha_prev[e] + math.pi
            top = _bisect_right(stable, m, M, a if a < TWO_PI else a - TWO_PI)
            prev = -1.0
            for half in range(2):
                for k in range(nw - 1, -1, -1):  # the set stable points, highest first
                    low = _true_bytes(top - 8 * k)
                    b = words[e, k] & (low if half == 0 else ~low)
                    while b:
                        t = 63 - np.int64(leading_zeros(b))
                        b ^= _ONE << np.uint64(t)
                        o = mod_2pi_kernel(a - stable[m, np.uint64(8 * k + (t >> 3))])
                        if n_bins:
                            obs[e, np.uint64(_bin(o, scale, n_bins))] = 1.0
                        if infos:
                            belief[e, np.uint64(kk)] = o
                        unsorted = unsorted | (o < prev)
                        prev = o
                        kk += 1
        if not infos:
            continue
        if kk:
            if unsorted:
                _insertion_sort(belief, e, kk)
            if belief[e, kk - 1] >= TWO_PI:  # float % can round a tiny negative up to 2*pi
                for i in range(kk):
                    if belief[e, i] >= TWO_PI:
                        belief[e, i] = 0.0
                _insertion_sort(belief, e, kk)
    if infos:  # the per-env infos in passes of their own: element-wise loops, vectorised (2% of the step)
        for e in range(np.uint64(lo), np.uint64(hi)):
            orientation[e] = theta[e]
        for e in range(np.uint64(lo), np.uint64(hi)):
            pushes_out[e] = pushes[e]
            pushed[e] = pushes[e] > 0
        for e in range(np.uint64(lo), np.uint64(hi)):
            alpha_out[e] = alpha_prev[e] if pushes[e] > 0 else np.nan
        for e in range(np.uint64(lo), np.uint64(hi)):
            success[e] = term[e]
        for e in range(np.uint64(lo), np.uint64(hi)):
            m = np.uint64(rows[e])
            period[e] = periods[m]
            optimal_out[e] = optimal[m]
            goldberg_out[e] = goldberg[m]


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
def serve_steps(ctrl, w, slot, spins):
    """``SpinPool`` worker ``w``'s loop (``envs.vector.spin``): the chunks of each step it
    sees, until it parks or stops (the answer of ``await_step``)."""
    seen = -1
    while True:
        go = await_step(ctrl, w, seen, spins)
        if go < 0:
            return go
        seen = go
        while True:
            lo, hi = claim(ctrl)
            if lo >= hi:
                break
            step_kernel(lo, hi, *slot[0])  # read after the claim: then it is this step's
            done(ctrl)


@njit
def run_steps(ctrl, slot, args):
    """``step_kernel(lo, hi, *args)`` over the chunks of ``ctrl``, with the ``SpinPool``'s
    workers (``envs.vector.spin``); False if a worker stopped mid-step."""
    publish(ctrl, slot, args)
    return finish_steps(ctrl, slot)


@njit
def finish_steps(ctrl, slot):
    """The chunks still free of the step ``slot`` holds, on this thread; then ``wait``."""
    args = slot[0]
    while True:
        lo, hi = claim(ctrl)
        if lo >= hi:
            return wait(ctrl)
        step_kernel(lo, hi, *args)
        done(ctrl)


@njit
def actions_ok(actions, n_angles):
    """Whether every action is in the action space: grid indices ``0 <= a < n_angles``
    (``n_angles > 0``, discrete) or directions in ``[-1, 1]`` (NaN is not)."""
    for a in actions:
        if not ((0 <= a < n_angles) if n_angles > 0 else (-1.0 <= a <= 1.0)):
            return False
    return True


@njit
def _open_step(
    actions,
    n_angles,
    again,
    uniforms,
    cursor,
    max_steps,
    push_reward,
    rows,
    theta,
    alpha_prev,
    full,
    bel,
    pushes,
    term,
    elapsed,
    autoreset,
    uf,
    Ms,
    cs,
    stable,
    us,
    ns,
    svs,
    periods,
    separated,
    optimal,
    goldberg,
    blank,
    width,
    none_b,
    none_f,
):
    """``next_step``'s and ``step_alone``'s first half: ``(ok, args, obs, floats, ints, bools,
    belief)``, ``args`` the ``step_kernel`` arguments of the step (after ``lo, hi``).

    Checked first: an action outside the space (``actions_ok``) returns ``ok`` False with
    nothing changed. With ``again`` empty, the envs in ``autoreset`` (ended at the last step)
    start an episode of the fixed part (row 0) at the orientations ``uniforms[cursor[0]:]``,
    in order (``np_random.uniform(0, TWO_PI)`` drawn beforehand: the same numbers as drawing
    them now); else ``again`` lists them, their starts drawn. The outputs are written into
    five arrays, each boxed once (a returned array costs 0.6 us to box: 14 of them cost more
    than the Python of a step): ``obs``, ``belief``, and the rows of ``floats`` (reward,
    orientation, period, alpha), ``ints`` (pushes, optimal, goldberg pushes) and ``bools``
    (terminated, truncated, is_success, pushed, then True: the other infos' mask)."""
    n = rows.shape[0]
    ok = actions_ok(actions, n_angles)
    if ok and again.shape[0] == 0:
        again = np.empty(n, dtype=np.int64)
        k, c = 0, cursor[0]
        for e in range(n):
            if autoreset[e]:
                again[k] = e
                rows[e] = 0
                theta[e] = uniforms[c + k]
                k += 1
        cursor[0] = c + k
        again = again[:k]
    m = n if ok else 0
    obs, belief = np.empty((m, blank.shape[1]), dtype=np.float32), np.empty((m, width))
    fl, it, bo = np.empty((4, m)), np.empty((3, m), dtype=np.int64), np.empty((5, m), dtype=np.bool_)
    bo[4] = True
    on = n >= 0  # a bool, not a literal: the tuple's type is the slot's (PushOrientVectorEnv._args')
    args = (
        none_b,
        none_f,
        actions,
        n_angles,
        again,
        elapsed,
        max_steps,
        push_reward,
        rows,
        theta,
        alpha_prev,
        full,
        bel,
        pushes,
        term,
        uf,
        Ms,
        cs,
        stable,
        us,
        ns,
        svs,
        periods,
        separated,
        optimal,
        goldberg,
        on,
        fl[0],
        bo[0],
        bo[1],
        autoreset,
        blank,
        obs,
        on,
        fl[1],
        belief,
        fl[2],
        it[0],
        bo[2],
        it[1],
        it[2],
        fl[3],
        bo[3],
    )
    return ok, args, obs, fl, it, bo, belief


@njit
def next_step(
    ctrl,
    slot,
    actions,
    n_angles,
    again,
    uniforms,
    cursor,
    max_steps,
    push_reward,
    rows,
    theta,
    alpha_prev,
    full,
    bel,
    pushes,
    term,
    elapsed,
    autoreset,
    uf,
    Ms,
    cs,
    stable,
    us,
    ns,
    svs,
    periods,
    separated,
    optimal,
    goldberg,
    blank,
    width,
    none_b,
    none_f,
):
    """Open a whole ``"next_step"`` step with the belief observation, published to the
    workers: ``step_kernel`` with every section on, the actions read in it (``_open_step``).
    Returns ``(ok, obs, floats, ints, bools, belief)``, written once ``finish_steps``
    returns: the caller's Python in between, and the boxing of these arrays, overlap the
    workers' chunks."""
    ok, args, obs, fl, it, bo, belief = _open_step(
        actions,
        n_angles,
        again,
        uniforms,
        cursor,
        max_steps,
        push_reward,
        rows,
        theta,
        alpha_prev,
        full,
        bel,
        pushes,
        term,
        elapsed,
        autoreset,
        uf,
        Ms,
        cs,
        stable,
        us,
        ns,
        svs,
        periods,
        separated,
        optimal,
        goldberg,
        blank,
        width,
        none_b,
        none_f,
    )
    if ok:
        publish(ctrl, slot, args)
    return ok, obs, fl, it, bo, belief


@njit
def step_alone(
    actions,
    n_angles,
    again,
    uniforms,
    cursor,
    max_steps,
    push_reward,
    rows,
    theta,
    alpha_prev,
    full,
    bel,
    pushes,
    term,
    elapsed,
    autoreset,
    uf,
    Ms,
    cs,
    stable,
    us,
    ns,
    svs,
    periods,
    separated,
    optimal,
    goldberg,
    blank,
    width,
    none_b,
    none_f,
):
    """``next_step`` and ``finish_steps`` in one call, every env on this thread (no workers,
    or a step they do not share): no pool to pass, the whole step done on return."""
    ok, args, obs, fl, it, bo, belief = _open_step(
        actions,
        n_angles,
        again,
        uniforms,
        cursor,
        max_steps,
        push_reward,
        rows,
        theta,
        alpha_prev,
        full,
        bel,
        pushes,
        term,
        elapsed,
        autoreset,
        uf,
        Ms,
        cs,
        stable,
        us,
        ns,
        svs,
        periods,
        separated,
        optimal,
        goldberg,
        blank,
        width,
        none_b,
        none_f,
    )
    if ok:
        step_kernel(0, rows.shape[0], *args)
    return ok, obs, fl, it, bo, belief


@njit
def candidate_rows(idx, rows, alpha_prev, full, bel, uf, Ms, cs, stable, pot, n_angles, obs):
    """``envs.orienting.candidate_observations.candidate_observation`` of envs ``idx`` into ``obs[e]``."""
    n = pot.shape[1]
    scale = n / TWO_PI
    for e in idx:
        m = rows[e]
        M = Ms[m]
        o = obs[e]
        o[:, : 2 * n] = 0.0
        for k in range(n_angles):
            o[k, 2 * n :] = pot[m]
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
    """``envs.orienting.belief.Belief.useful_pushes(n_angles)`` of every env into ``out[e]``: whether the
    grid push ``k`` changes env ``e``'s set of stable points (all True before the first push and
    where no push changes it), with ``step_kernel``'s arithmetic."""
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
                    i = _bisect_right(uf, m, M + 1, mod_2pi_kernel((shift - uf0) + stable[m, j]) + uf0) - 1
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


@njit
def start_rows(idx, picks, pool, rows, blank, pot, with_blank):
    """Envs ``idx`` start on pool entries ``picks``: ``rows[idx] = pool[picks]`` and, with
    ``with_blank``, their observations' potential half ``blank[idx, n_bins:] = pot[rows[idx]]``
    (a random part's episode starts in the vector env's step, ``benchmarks/bench_vector.py``,
    random parts: numpy's fancy indexing cost 2% more of the step)."""
    n_bins = pot.shape[1]
    for i in range(idx.shape[0]):
        e = idx[i]
        r = pool[picks[i]]
        rows[e] = r
        if with_blank:
            for b in range(n_bins):
                blank[e, n_bins + b] = pot[r, b]
