"""Radius, diameter, push and squeeze functions: known answers, properties, bad input."""

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from envs.orienting import (
    ORIENTATION_TOL,
    Belief,
    convex_hull,
    diameter_function,
    push_function,
    radius_function,
    squeeze_function,
    validate_part,
)
from envs.orienting.parts import PARTS
from tests.strategies import polygons

TWO_PI = 2 * np.pi


def regular(n, phase=0.0, radius=1.0):
    a = phase + TWO_PI * np.arange(n) / n
    return np.column_stack([radius * np.cos(a), radius * np.sin(a)])


def brute_radius(v, com, phi):
    h = convex_hull(v) - com
    u = np.stack([np.cos(phi), np.sin(phi)], axis=-1)
    return (u @ h.T).max(axis=-1)


# --------------------------------------------------------------------------- known answers


def test_square_radius_and_push_function():
    sq = PARTS["square"]
    r = radius_function(sq)
    np.testing.assert_allclose(r(np.array([0.0, np.pi / 4, np.pi / 2])), [0.5, np.sqrt(0.5), 0.5])
    F = push_function(sq)
    np.testing.assert_allclose(F.stable, [0, np.pi / 2, np.pi, 3 * np.pi / 2], atol=1e-12)
    np.testing.assert_allclose(F.unstable, np.pi / 4 + np.arange(4) * np.pi / 2, atol=1e-12)
    assert F.period == pytest.approx(np.pi / 2)
    # between two corners the part settles on the edge between them
    np.testing.assert_allclose(F(np.array([0.1, -0.7, 1.0, 2.0])), [0.0, 0.0, np.pi / 2, np.pi / 2], atol=1e-12)


def test_rectangle_unstable_at_diagonals():
    F = push_function(PARTS["rectangle"])  # 2 x 1
    d = np.arctan2(0.5, 1.0)
    np.testing.assert_allclose(F.unstable, [d, np.pi - d, np.pi + d, TWO_PI - d], atol=1e-12)
    assert F.period == pytest.approx(np.pi)


def test_right_triangle_extrema_from_edges():
    # 3-4-5 triangle: every edge's foot from the centroid lies inside it -> 3 stable edges
    F = push_function(PARTS["right-triangle"])
    assert len(F.stable) == 3 and len(F.unstable) == 3
    assert F.period == pytest.approx(TWO_PI)
    # the hypotenuse's outward normal is a stable orientation
    hyp = np.arctan2(3.0, 4.0)  # normal of the edge from (0.9, 0) to (0, 1.2)
    assert np.min(np.abs(F.stable - hyp)) < 1e-12


def test_obtuse_triangle_has_unstable_edge():
    # a very obtuse triangle: the foot of the com on a short edge falls outside it
    tri = np.array([[0.0, 0.0], [10.0, 0.0], [11.0, 1.0]])
    F = push_function(tri)
    # centroid (7, 1/3): its foot lies inside the base and the long edge, not the short edge
    base, long_edge = 1.5 * np.pi, np.mod(np.arctan2(-1.0, -11.0) - np.pi / 2, TWO_PI)
    np.testing.assert_allclose(F.stable, np.sort([base, long_edge]), atol=1e-12)
    short_normal = np.mod(np.pi / 4 - np.pi / 2, TWO_PI)
    assert np.abs(F.stable - short_normal).min() > 0.1
    assert F.period == pytest.approx(TWO_PI)


@pytest.mark.parametrize("n", [3, 4, 5, 6, 7, 8, 12, 17])
@pytest.mark.parametrize("phase", [0.0, 0.3, 1.234])
def test_regular_polygons_keep_symmetry(n, phase):
    v = regular(n, phase) * 3.7 + [1.3, -2.1]
    F = push_function(v)
    assert F.period == pytest.approx(TWO_PI / n, rel=1e-12)
    S = squeeze_function(v)
    assert S.period == pytest.approx(TWO_PI / (n if n % 2 == 0 else 2 * n), rel=1e-12)
    x = np.linspace(-10, 10, 2001) + 1e-3
    np.testing.assert_allclose(F(x + F.period), F(x) + F.period, atol=1e-12)
    np.testing.assert_allclose(S(x + S.period), S(x) + S.period, atol=1e-12)


def test_squeeze_function_period_pi_at_most():
    S = squeeze_function(PARTS["pentagon"])
    assert S.period == pytest.approx(np.pi)
    d = diameter_function(PARTS["pentagon"])
    phi = np.linspace(0, TWO_PI, 500)
    np.testing.assert_allclose(d(phi), d(phi + np.pi), atol=1e-12)


def test_nonconvex_part_uses_hull():
    L = PARTS["L"]
    hull = convex_hull(L)
    assert len(hull) == 5
    _, com = validate_part(L)
    r1, r2 = radius_function(L, com), radius_function(hull, com)
    phi = np.linspace(0, TWO_PI, 300)
    np.testing.assert_allclose(r1(phi), r2(phi))


# --------------------------------------------------------------------------- properties


@given(polygons())
def test_radius_function_matches_definition(v):
    r = radius_function(v)
    _, com = validate_part(v)
    phi = np.linspace(-7, 7, 257)
    np.testing.assert_allclose(r(phi), brute_radius(v, com, phi), rtol=1e-9, atol=1e-12)


@given(polygons())
def test_diameter_is_sum_of_opposite_radii(v):
    r, d = radius_function(v), diameter_function(v)
    phi = np.linspace(0, TWO_PI, 301)
    np.testing.assert_allclose(d(phi), r(phi) + r(phi + np.pi), rtol=1e-9, atol=1e-12)


@given(polygons(), st.sampled_from(["push", "squeeze"]))
def test_extrema_are_local_extrema_and_alternate(v, mode):
    F = push_function(v) if mode == "push" else squeeze_function(v)
    pot = F.potential
    eps = 1e-5
    for s in F.stable:
        assert pot(s) <= pot(s - eps) + 1e-12 and pot(s) <= pot(s + eps) + 1e-12
    for u in F.unstable:
        assert pot(u) >= pot(u - eps) - 1e-12 and pot(u) >= pot(u + eps) - 1e-12
    # stable and unstable points alternate around the circle
    tags = np.concatenate([np.zeros(len(F.stable)), np.ones(len(F.unstable))])
    order = np.argsort(np.concatenate([F.stable, F.unstable]))
    assert np.all(np.diff(tags[order]) != 0)
    # between consecutive maxima r has no lower value than at the stable point (sampled)
    for lo, hi, s in F.steps:
        grid = np.linspace(lo, hi, 60)[1:-1]
        assert pot(grid).min() >= pot(s) - 1e-9


@given(polygons(), st.sampled_from(["push", "squeeze"]), st.floats(-20, 20))
def test_transfer_idempotent_monotone_equivariant(v, mode, x0):
    F = push_function(v) if mode == "push" else squeeze_function(v)
    x = x0 + np.linspace(0, 3 * TWO_PI, 997)
    # away from step boundaries (measure zero, where rounding decides)
    dist = np.abs(np.mod(x[:, None] - F.unstable[None, :] + np.pi, TWO_PI) - np.pi).min(axis=1)
    x = x[dist > 1e-9]
    y = F(x)
    assert np.all(np.diff(y) >= 0)  # monotone
    np.testing.assert_allclose(F(y), y, atol=1e-12)  # idempotent
    np.testing.assert_allclose(F(x + TWO_PI), y + TWO_PI, atol=1e-9)
    np.testing.assert_allclose(F(x + F.period), y + F.period, atol=1e-9)
    assert np.all(np.abs(y - x) < TWO_PI)  # a push turns the part by less than a turn
    k = round(TWO_PI / F.period)
    assert TWO_PI / k == pytest.approx(F.period)


@given(polygons())
def test_stable_points_are_edge_normals_with_foot_inside(v):
    v2, com = validate_part(v)
    h = convex_hull(v2)
    F = push_function(v2)
    edges = np.roll(h, -1, axis=0) - h
    normals = np.mod(np.arctan2(edges[:, 1], edges[:, 0]) - np.pi / 2, TWO_PI)
    t = np.einsum("ij,ij->i", com - h, edges) / np.einsum("ij,ij->i", edges, edges)
    expected = np.sort(normals[(t > 1e-9) & (t < 1 - 1e-9)])
    np.testing.assert_allclose(np.sort(F.stable), expected, atol=1e-9)


# --------------------------------------------------------------------------- beliefs


def test_belief_full_then_finite_and_hull():
    F = push_function(PARTS["rectangle"])
    b = Belief.full(F)
    assert b.is_full and b.interval_hull() == (0.0, F.period) and not b.is_oriented()
    b1 = b.push(F, 0.0)
    np.testing.assert_allclose(b1.orientations, np.sort(np.mod(np.pi - F.stable, TWO_PI)), atol=1e-12)
    assert np.all(np.diff(b1.orientations) > 0)
    start, width = b1.interval_hull()
    assert width == pytest.approx(np.pi / 2)  # two classes mod pi, a quarter turn apart
    assert b1.mask(72).sum() == 4


@given(polygons(), st.floats(0, TWO_PI), st.floats(0, TWO_PI))
def test_belief_contains_true_orientation(v, theta, alpha):
    F = push_function(v)
    b = Belief.full(F).push(F, alpha)
    t = F.apply(theta, alpha)
    assume(np.abs(np.mod(alpha + np.pi - theta - F.unstable + np.pi, TWO_PI) - np.pi).min() > 1e-9)
    d = np.abs(np.mod(b.orientations - t + np.pi, TWO_PI) - np.pi)
    assert d.min() < ORIENTATION_TOL


# --------------------------------------------------------------------------- bad input


@pytest.mark.parametrize(
    "vertices, match",
    [
        ([(0, 0), (1, 0)], "at least 3"),
        ([(0, 0), (1, 1), (2, 2)], "zero area"),
        ([(0, 0), (1, 0), (0, 1), (1, 1)], "self-intersects"),
        ([(0, 0), (1, np.nan), (0, 1)], "NaN"),
        ([(0, 0), (1, np.inf), (0, 1)], "NaN or infinite"),
        ("abc", "vertices"),
        ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], "shape"),
    ],
)
def test_bad_vertices(vertices, match):
    with pytest.raises(ValueError, match=match):
        push_function(vertices)


def test_bad_com():
    with pytest.raises(ValueError, match="com"):
        push_function(PARTS["square"], com=(2.0, 0.0))
    with pytest.raises(ValueError, match="com"):
        push_function(PARTS["square"], com=(0.5, 0.0))  # on the hull boundary
    with pytest.raises(ValueError, match="com"):
        push_function(PARTS["square"], com=(np.nan, 0.0))


def test_repeated_vertices_dropped_and_winding_free():
    sq = PARTS["square"]
    rep = np.vstack([sq[:1], sq[:1], sq[1:], sq[:1]])
    a, b, c = push_function(sq), push_function(rep), push_function(sq[::-1])
    np.testing.assert_allclose(a.stable, b.stable)
    np.testing.assert_allclose(a.stable, c.stable)


def test_checked_models_of_random_parts_equal_the_validated_ones():
    """``random_part``'s polygons are valid by construction: ``validate_part`` gives them back
    with ``part_centroid`` (GEOS's centroid), and the model built from them with
    ``checked=True`` is the validated one, to the float."""
    from shapely.geometry import Polygon

    from envs.orienting.part_model import PartModel, resolve_part
    from envs.orienting.parts import part_centroid, random_part

    rng = np.random.default_rng(3)
    for i in range(400):
        v = random_part(rng)
        c = part_centroid(v)
        sv, sc = resolve_part(v)
        assert np.array_equal(sv, v) and np.array_equal(sc, c)
        assert np.array_equal(c, np.array(Polygon(v).centroid.coords[0]))
        for mode in ("push", "squeeze") if i % 4 == 0 else ("push",):
            a = PartModel.build(v, None, mode, 72)
            b = PartModel.build(v, c, mode, 72, checked=True)
            F, G = a.transfer, b.transfer
            assert F.step_starts == G.step_starts and F.step_values == G.step_values and F.period == G.period
            assert np.array_equal(F.stable, G.stable) and np.array_equal(F.unstable, G.unstable)
            assert np.array_equal(a.potential_obs, b.potential_obs) and a.goldberg_pushes == b.goldberg_pushes
            r = F.potential
            np.testing.assert_array_equal(r.on_grid(72), r(2 * np.pi * np.arange(72) / 72))
    for name in PARTS:  # the named parts' centroids too
        v, c = resolve_part(name)
        assert np.array_equal(c, np.array(Polygon(v).centroid.coords[0]))


def test_bad_parts_still_raise_through_the_public_paths():
    from envs.orienting.part_model import PartModel, resolve_part
    from envs.orienting.radius import radius_function
    from envs.orienting.transfer import push_function, transfer_function

    bow = np.array([[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]])  # self-intersecting
    for call in (
        lambda: radius_function(bow),
        lambda: push_function(bow),
        lambda: transfer_function(bow, None, "squeeze"),
        lambda: PartModel.build(bow, None, "push", 8),
    ):
        with pytest.raises(ValueError, match="vertices"):
            call()
    with pytest.raises(ValueError, match="part"):
        resolve_part(bow)
    with pytest.raises(ValueError, match="com"):
        PartModel.build(PARTS["square"], np.array([5.0, 5.0]), "push", 8)
    with pytest.raises(ValueError, match="com"):
        radius_function(PARTS["square"], checked=True)  # checked takes validate_part's com


# The numpy formulations the compiled paths of a random part's model replaced (the vector env's
# pool, benchmarks/bench_vector.py, random parts): the same floats and draws, to the bit.


def _numpy_random_part(np_random, n_vertices=None, min_vertices=3, max_vertices=10):
    if n_vertices is None:
        n_vertices = int(np_random.integers(min_vertices, max_vertices + 1))
    while True:
        gaps = np_random.uniform(0.3, 1.0, size=n_vertices)
        gaps = gaps / gaps.sum() * (2 * np.pi)
        if gaps.max() >= 0.9 * np.pi or gaps.min() < 0.05:
            continue
        angles = np_random.uniform(0.0, 2 * np.pi) + gaps.cumsum()
        radii = np_random.uniform(0.4, 1.0, size=n_vertices)
        x, y = radii * np.cos(angles), radii * np.sin(angles)
        area = 0.5 * float((x * np.roll(y, -1) - np.roll(x, -1) * y).sum())
        if area > 0.25:
            return np.column_stack([x, y])


def _numpy_wrap(a):
    out = np.mod(a, 2 * np.pi)
    return np.where(out >= 2 * np.pi, 0.0, out)


def _numpy_radius(hull_rel):
    nxt = np.concatenate((hull_rel[1:], hull_rel[:1]))
    edge = nxt - hull_rel
    normal = _numpy_wrap(np.arctan2(edge[:, 1], edge[:, 0]) - np.pi / 2)
    order = np.argsort(normal)
    return normal[order], nxt[order]


def _numpy_extrema(b, w):
    tol = 1e-12 * np.sqrt(np.max(np.sum(w * w, axis=1)))
    sb, cb = np.sin(b), np.cos(b)
    d_right = -w[:, 0] * sb + w[:, 1] * cb
    wp = np.roll(w, 1, axis=0)
    d_left = -wp[:, 0] * sb + wp[:, 1] * cb
    d_end = -w[:, 0] * np.roll(sb, -1) + w[:, 1] * np.roll(cb, -1)
    minima = b[(d_left < -tol) & (d_right > tol)]
    peak = (d_right > tol) & (d_end < -tol)
    return np.sort(minima), np.sort(_numpy_wrap(np.arctan2(w[peak, 1], w[peak, 0])))


def _numpy_period(stable, unstable, base):
    m = len(stable)
    for k in sorted((k for k in range(base, m + 1, base) if m % k == 0), reverse=True):
        T = 2 * np.pi / k
        if all(
            np.abs(np.mod((p + T)[:, None] - p[None, :] + np.pi, 2 * np.pi) - np.pi).min(axis=1).max(initial=0.0)
            <= 1e-9
            for p in (stable, unstable)
        ):
            return k
    return base


def _windows_widths(F):
    # goldberg_widths over TransferFunction.windows (its lists and bisect)
    u, n = F.step_starts, F.n_per_period
    widths = [max(b - a for a, b in zip(u, u[1:]))]
    while n > 1:
        wins = F.windows(widths[-1])
        widths.append(max(end - start for _, _, start, end in wins))
        if any(j - k >= n - 1 for k, j, _, _ in wins):
            break
    return np.array(widths)


def _same(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and a.dtype == b.dtype and np.array_equal(a.view(np.uint8), b.view(np.uint8))


def test_numbas_sine_and_cosine_are_numpys():
    """The premise of the compiled ``random_part`` and ``extrema``: numpy's float64 sine and cosine
    (the C library's) and numba's give the same floats."""
    from envs.common.jit import njit

    @njit
    def sin_cos(a):
        s, c = np.empty(a.shape[0]), np.empty(a.shape[0])
        for i in range(a.shape[0]):
            s[i], c[i] = np.sin(a[i]), np.cos(a[i])
        return s, c

    rng = np.random.default_rng(0)
    for a in (rng.uniform(0.0, 14.0, 200_000), rng.uniform(-1e3, 1e3, 50_000), rng.uniform(0.0, 14.0, 7)):
        s, c = sin_cos(a)
        assert _same(s, np.sin(a)) and _same(c, np.cos(a))


def test_compiled_sums_and_wraps_are_numpys():
    from envs.orienting.parts import _pairwise_sum
    from envs.orienting.radius import _wrapped_sorted

    rng = np.random.default_rng(1)
    for n in [*range(0, 40), 127, 128, 129, 136, 300, 1031, 5000]:
        for _ in range(200):
            a = rng.standard_normal(n) * 10.0 ** rng.integers(-3, 4, n)
            assert _pairwise_sum(a) == a.sum()
            assert _same(_wrapped_sorted(a), np.sort(_numpy_wrap(a)))
    tiny = np.array([-1e-300, -0.0, 0.0, 2 * np.pi, -2 * np.pi, np.nextafter(2 * np.pi, 0.0), -1e-17])
    assert _same(_wrapped_sorted(tiny), np.sort(_numpy_wrap(tiny)))


def test_random_part_draws_as_the_numpy_expressions_did():
    from envs.orienting.parts import random_part

    for seed in range(300):
        a, b = np.random.default_rng(seed), np.random.default_rng(seed)
        for _ in range(5):
            assert _same(random_part(a), _numpy_random_part(b))
        assert a.bit_generator.state == b.bit_generator.state
    a, b = np.random.default_rng(7), np.random.default_rng(7)
    for n in (3, 8, 9, 16, 17):  # the pairwise sums' branches
        assert _same(random_part(a, n_vertices=n), _numpy_random_part(b, n_vertices=n))


def test_compiled_model_pieces_are_the_numpy_formulations():
    """The radius function's pieces, its extrema, the period and Goldberg's widths of random
    parts, named ones and symmetric ones, against the numpy expressions they replaced."""
    from envs.common.geometry import convex_hull_cycle
    from envs.orienting.optimal_plans import goldberg_widths
    from envs.orienting.parts import part_centroid, random_part
    from envs.orienting.radius import diameter_function, radius_function
    from envs.orienting.transfer import _find_period, push_function, squeeze_function

    rng = np.random.default_rng(11)
    parts = [random_part(rng) for _ in range(300)] + list(PARTS.values())
    for k in (3, 4, 5, 6, 8):  # regular polygons, turned: symmetries to find
        a = rng.uniform(0, 2 * np.pi) + 2 * np.pi * np.arange(k) / k
        parts.append(np.column_stack([np.cos(a), np.sin(a)]))
    for v in parts:
        c = part_centroid(np.asarray(v, dtype=float))
        r = radius_function(v)
        b, w = _numpy_radius(convex_hull_cycle(np.asarray(v, dtype=float)) - c)
        assert _same(r.breaks, b) and _same(r.weights, w)
        for f, base, F in ((r, 1, push_function(v)), (diameter_function(v), 2, squeeze_function(v))):
            lo, hi = f.extrema()
            nlo, nhi = _numpy_extrema(f.breaks, f.weights)
            assert _same(lo, nlo) and _same(hi, nhi)
            assert _find_period(lo, hi, base) == _numpy_period(lo, hi, base)
            assert _same(goldberg_widths(F), _windows_widths(F))
