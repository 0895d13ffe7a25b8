"""Angled pushes: the push function F_beta (envs.orienting.transfer) against the quasi-static
flow it comes from and against pymunk (envs.orienting.push_physics), and beliefs under it."""

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from envs.common.angles import TWO_PI, wrap_pi_float
from envs.common.geometry import convex_hull
from envs.orienting import Belief, push_function
from envs.orienting.parts import PARTS, random_part, validate_part
from envs.orienting.push_physics import PushSimulator
from envs.orienting.transfer import contact_force_angle, push_functions
from tests.strategies import polygons

DEG = math.pi / 180


def circ(a, b):
    return abs(wrap_pi_float(float(a) - float(b)))


# --------------------------------------------------------------------------- the model


@pytest.mark.parametrize("name", sorted(PARTS))
def test_beta_zero_is_the_square_push_function(name):
    F, G = push_function(PARTS[name]), push_function(PARTS[name], beta=0.0)
    np.testing.assert_allclose(G.step_starts, F.step_starts, rtol=0, atol=1e-12)
    np.testing.assert_allclose(G.step_values, F.step_values, rtol=0, atol=1e-12)
    assert G.period == F.period and G.beta == 0.0 and G.radius is None


@settings(max_examples=30)
@given(polygons(max_vertices=12))
def test_beta_zero_is_the_square_push_function_on_random_parts(v):
    F, G = push_function(v), push_function(v, beta=0.0)
    np.testing.assert_allclose(G.step_starts, F.step_starts, rtol=0, atol=1e-12)
    np.testing.assert_allclose(G.stable, F.stable, rtol=0, atol=1e-12)
    np.testing.assert_allclose(G.unstable, F.unstable, rtol=0, atol=1e-12)


def _flow(hull, beta, phi0, step=5e-4, n_steps=16000):
    """The quasi-static flow, brute force: at contact normal phi the supporting vertex x turns
    the part with the sense of the force's moment x cross u(phi + pi + beta) (CCW lowers phi);
    run every start until it rocks about a rest point."""
    phi = np.array(phi0, dtype=float)
    last = np.zeros_like(phi)
    rest = np.full_like(phi, np.nan)
    for _ in range(n_steps):
        u = np.stack([np.cos(phi), np.sin(phi)], -1)
        x = hull[np.argmax(u @ hull.T, axis=1)]
        d = phi + np.pi + beta
        moment = x[:, 0] * np.sin(d) - x[:, 1] * np.cos(d)
        move = -np.sign(moment)
        rocking = (move * last < 0) & np.isnan(rest)
        rest[rocking] = phi[rocking]
        phi = np.where(np.isnan(rest), phi + step * move, phi)
        last = move
        if not np.isnan(rest).any():
            break
    return rest


@settings(max_examples=12, deadline=None)
@given(st.integers(0, 10_000), st.floats(-1.2, 1.2))
def test_closed_form_matches_the_flow_of_the_force_moment(seed, beta):
    v, c = validate_part(random_part(np.random.default_rng(seed)))
    hull = convex_hull(v) - c
    try:
        F = push_function(v, beta=beta)
    except ValueError as exc:
        assert "beta" in str(exc)
        return
    # the brute-force flow steps 5e-4 rad: a basin narrower than a few steps (a stable point
    # this close to an unstable one) it may step over, into the next basin
    points = np.sort(np.concatenate([F.stable, F.unstable]))
    assume(np.diff(np.append(points, points[0] + TWO_PI)).min() > 4 * 5e-4)
    phi0 = np.random.default_rng(seed + 1).uniform(0, TWO_PI, 60)
    keep = np.array([min(circ(p, u) for u in F.unstable) > 0.02 for p in phi0])
    rest = _flow(hull, beta, phi0[keep])
    for p, r in zip(phi0[keep], rest):
        assert not np.isnan(r) and circ(r, F.scalar(p)) < 2e-3


@settings(max_examples=30)
@given(polygons(max_vertices=12), st.floats(-1.4, 1.4))
def test_stable_edges_are_those_the_force_line_through_the_com_meets(v, beta):
    """An edge flush on the pusher is stable when the line through the com along the
    contact force (the normal turned by beta) meets it."""
    vv, c = validate_part(v)
    hull = convex_hull(vv) - c
    want = []
    for a, b in zip(hull, np.roll(hull, -1, axis=0)):
        e = b - a
        n = math.atan2(-e[0], e[1])  # outward normal (CCW hull)
        d = np.array([math.cos(n + beta), math.sin(n + beta)])
        # the line t * d meets the segment a + s * e, s in [0, 1]
        _, s = np.linalg.solve(np.column_stack([d, -e]), a)
        if 1e-9 < s < 1 - 1e-9:
            want.append(n % TWO_PI)
    try:
        F = push_function(v, beta=beta)
    except ValueError:
        assert not want
        return
    got = sorted(F.stable)
    assert len(got) == len(want)
    for g in got:
        assert min(circ(g, w) for w in want) < 1e-9


def test_unstable_points_are_vertex_directions_shifted_by_beta():
    # the rectangle's vertex directions are +-26.565 deg (mod 180): unstable at those less beta
    beta = math.atan(0.3)
    F = push_function(PARTS["rectangle"], beta=beta)
    vertex = math.degrees(math.atan(0.5))
    want = sorted((x - math.degrees(beta)) % 360 for x in (vertex, 180 - vertex, 180 + vertex, 360 - vertex))
    np.testing.assert_allclose(np.degrees(F.unstable), want, atol=1e-9)
    np.testing.assert_allclose(np.degrees(F.stable), [0, 90, 180, 270], atol=1e-9)  # edges still stable


def test_rotational_symmetry_stays_and_mirror_symmetry_breaks():
    for name, k in (("square", 4), ("hexagon", 6), ("rectangle", 2)):
        assert push_function(PARTS[name], beta=0.3).period == pytest.approx(TWO_PI / k)
    # mirroring the part mirrors the function of the opposite beta
    v = PARTS["L"]
    m = v * [1.0, -1.0]
    a, b = push_function(m, beta=0.4), push_function(v, beta=-0.4)
    np.testing.assert_allclose(np.sort(np.mod(-b.stable, TWO_PI)), a.stable, atol=1e-9)
    np.testing.assert_allclose(np.sort(np.mod(-b.unstable, TWO_PI)), a.unstable, atol=1e-9)


def test_push_functions_share_one_period():
    FL, FR = push_functions(PARTS["T"], betas=(0.3, -0.3))
    assert FL.period == FR.period and FL.beta == 0.3 and FR.beta == -0.3
    (F,) = push_functions(PARTS["T"])
    assert F.beta == 0.0 and F.step_starts == push_function(PARTS["T"]).step_starts
    with pytest.raises(ValueError, match="betas"):
        push_functions(PARTS["T"], betas=())


def test_a_round_part_keeps_turning():
    with pytest.raises(ValueError, match="beta.*keeps turning"):
        push_function(PARTS["hexagon"], beta=math.radians(31))
    assert push_function(PARTS["hexagon"], beta=math.radians(29)).n_per_period == 1


@pytest.mark.parametrize("beta", [float("nan"), float("inf"), math.pi / 2, -2.0, "x", True, None])
def test_bad_beta(beta):
    with pytest.raises(ValueError, match="beta"):
        push_function(PARTS["square"], beta=beta)


def test_contact_force_angle_is_the_clamped_push_angle():
    mu = 0.5
    phi = math.atan(mu)
    assert contact_force_angle(0.2, mu) == 0.2  # sticking
    assert contact_force_angle(1.0, mu) == phi and contact_force_angle(-1.0, mu) == -phi  # sliding
    assert contact_force_angle(0.7, 0.0) == 0.0
    for psi, mu, name in ((math.nan, 0.5, "psi"), (math.pi / 2, 0.5, "psi"), (0.1, -1.0, "mu"), (0.1, "a", "mu")):
        with pytest.raises(ValueError, match=name):
            contact_force_angle(psi, mu)


@settings(max_examples=40)
@given(
    polygons(max_vertices=10),
    st.floats(0, TWO_PI),
    st.lists(st.tuples(st.floats(0, TWO_PI), st.floats(-1.4, 1.4)), min_size=1, max_size=6),
    st.floats(0.0, 1.5),
)
def test_the_belief_always_contains_the_true_orientation(v, theta, pushes, mu):
    """Any start, any sequence of angled pushes (direction alpha, push angle psi) with friction
    mu: the analytic outcome is always one of the belief's orientations."""
    betas = [contact_force_angle(psi, mu) for _, psi in pushes]
    try:
        Fs = push_functions(v, betas=betas)
    except ValueError:
        assume(False)  # some push makes the part keep turning
    belief = Belief.full(Fs[0])
    for (alpha, _), F in zip(pushes, Fs):
        phi = alpha + math.pi - theta
        assume(min(circ(phi, u) for u in F.unstable) > 1e-9)  # a tie may fall either way
        theta = F.apply(theta, alpha)
        belief = belief.push(F, alpha)
        assert min(circ(theta, o) for o in belief.orientations) < 1e-9


# --------------------------------------------------------------------------- physics


def predicted(v, theta, alpha, psi, mu):
    """(orientation, sense of turning: +1 CCW, -1 CW, 0 hardly any) the model says, or None
    when the part keeps turning."""
    try:
        F = push_function(v, beta=contact_force_angle(psi, mu))
    except ValueError:
        return None
    phi = alpha + math.pi - theta
    s = F.scalar(phi)  # phi runs to s; a CCW turn lowers phi
    return F.apply(theta, alpha), (0 if abs(s - phi) < DEG else (1 if s < phi else -1))


def near_boundary(v, theta, alpha, psi, mu, tol=DEG):
    """The push lies within ``tol`` (in theta or psi) of a boundary of the push-stability
    diagram: the outcome changes somewhere in that box."""
    here = predicted(v, theta, alpha, psi, mu)
    for dp in (-tol, 0.0, tol):
        for dt in (-tol, -tol / 2, 0.0, tol / 2, tol):
            other = predicted(v, theta + dt, alpha, psi + dp, mu)
            if here is None or other is None or circ(other[0], here[0]) > 1e-6:
                return True
    return False


def angled_agreement(n_polys, per_poly, seed):
    """(agreeing, total, excluded): random polygons, mu in [0.1, 0.8], psi in [-60, 60] deg;
    a push agrees when physics ends within 1 degree of the model and turned in its sense."""
    rng = np.random.default_rng(seed)
    agree = total = excluded = 0
    for _ in range(n_polys):
        v, mu = random_part(rng), rng.uniform(0.1, 0.8)
        sim = PushSimulator(v, mu_pusher=mu, n_support=16)
        kept = 0
        while kept < per_poly:
            theta, alpha = rng.uniform(0, TWO_PI, 2)
            psi = rng.uniform(-60, 60) * DEG
            if near_boundary(v, theta, alpha, psi, mu):
                excluded += 1
                continue
            kept += 1
            total += 1
            want, sense = predicted(v, theta, alpha, psi, mu)
            out = sim.push(theta, alpha, psi)
            agree += circ(out.orientation, want) < DEG and (sense == 0 or np.sign(out.turn) == sense)
    return agree, total, excluded


def test_angled_pushes_agree_with_pymunk():
    """A small version of ``python -m benchmarks.bench_push_physics --angled`` (100 polygons)."""
    agree, total, excluded = angled_agreement(10, 5, seed=3)
    assert total == 50 and excluded < 25
    assert agree / total >= 0.98


@pytest.mark.slow
def test_angled_pushes_agree_with_pymunk_full():
    agree, total, _ = angled_agreement(100, 5, seed=4)
    assert agree / total >= 0.98


def test_a_steep_push_turns_the_rectangle_off_its_short_edge():
    """Square, the short edge is stable; pushed at 50 deg with sticking friction the force
    line (50 deg) misses it (it spans +-26.6 deg from the com): the part turns onto a long edge,
    clockwise (the force, up and to the right on the part's left end, passes above the com)."""
    v = PARTS["rectangle"]
    # theta = pi: the pusher along +x meets the short edge at x = 1 (normal 0 in the part frame)
    square = PushSimulator(v, mu_pusher=1.5).push(math.pi, 0.0)
    assert circ(square.orientation, math.pi) < DEG
    want, sense = predicted(v, math.pi, 0.0, 50 * DEG, 1.5)
    assert circ(want, math.pi) > 80 * DEG and sense == -1
    out = PushSimulator(v, mu_pusher=1.5).push(math.pi, 0.0, 50 * DEG)
    assert out.settled and circ(out.orientation, want) < DEG and out.turn < 0


def test_psi_zero_is_the_square_push_exactly():
    sim = PushSimulator(PARTS["pentagon"])
    a, b = sim.push(1.0, 2.0), sim.push(1.0, 2.0, 0.0)
    assert (a.orientation, a.steps, a.position.tolist()) == (b.orientation, b.steps, b.position.tolist())


@pytest.mark.parametrize("psi", [math.nan, math.pi / 2, -2.0, "x", True])
def test_bad_push_angle(psi):
    with pytest.raises(ValueError, match="psi"):
        PushSimulator(PARTS["square"]).push(0.0, 0.0, psi)


def test_angled_squeeze_refused():
    with pytest.raises(ValueError, match="psi"):
        PushSimulator(PARTS["square"], mode="squeeze").push(0.0, 0.0, 0.3)
