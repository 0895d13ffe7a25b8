"""Unicycle models: footprint, actions and exact arcs, continuous collision checks (vs brute force), lidar."""

import math

import numpy as np
import pytest
import reference_kernels as ref
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from envs.common.angles import wrap_pi as wrap_angle
from envs.common.angles import wrap_pi_float, wrap_pi_kernel
from envs.common.jit import HAVE_NUMBA
from envs.navigation.clearance import clearance
from envs.navigation.collision import CollisionChecker, check_pose
from envs.navigation.footprint import DEFAULT_FOOTPRINT, Footprint
from envs.navigation.kinematics import ACTIONS, Action, action_velocities, arc_end, arc_poses, integrate
from envs.navigation.lidar import lidar
from envs.navigation.worlds import World, make_world

L_SHAPE = [(-0.2, -0.2), (0.4, -0.2), (0.4, 0.1), (0.1, 0.1), (0.1, 0.4), (-0.2, 0.4)]


def test_default_footprint_and_specs():
    f = Footprint.from_spec(None)
    np.testing.assert_allclose(f.vertices, DEFAULT_FOOTPRINT)
    assert f.inscribed_radius == pytest.approx(0.15)
    assert f.circumscribed_radius == pytest.approx(math.hypot(0.2, 0.15))
    d = Footprint.from_spec(0.3)
    assert d.is_disk and d.inscribed_radius == d.circumscribed_radius == 0.3
    L = Footprint.from_spec(L_SHAPE)
    assert len(L.convex_pieces) == 2 and L.inscribed_radius == pytest.approx(math.hypot(0.1, 0.1))  # the reflex corner
    off = Footprint.from_spec([(1, 1), (2, 1), (2, 2)])  # reference point outside
    assert off.inscribed_radius == 0.0


@pytest.mark.parametrize(
    "spec, match",
    [
        (-0.1, "radius"),
        (0.0, "radius"),
        (np.nan, "radius"),
        ("big", "footprint"),
        ([(0, 0), (1, 1), (1, 0), (0, 1)], "not simple"),
        ([(0, 0), (1, 0), (2, 0)], "degenerate"),
    ],
)
def test_bad_footprints(spec, match):
    with pytest.raises(ValueError, match=match):
        Footprint.from_spec(spec)


def test_action_numbering():
    assert ACTIONS == ("fwd", "rev", "ccw", "cw")
    assert [int(a) for a in (Action.FWD, Action.REV, Action.CCW, Action.CW)] == [0, 1, 2, 3]
    assert action_velocities(Action.CW, 2.0, 1.5) == (0.0, -1.5)
    assert [action_velocities(a, 2.0, 1.5) for a in range(4)] == [(2.0, 0.0), (-2.0, 0.0), (0.0, 1.5), (0.0, -1.5)]
    with pytest.raises(ValueError, match="action"):
        action_velocities(4, 2.0, 1.5)


def test_integrate_known_arcs():
    np.testing.assert_allclose(integrate((1, 2, np.pi / 2), 2.0, 0.0, 0.5), (1, 3, np.pi / 2), atol=1e-12)
    # quarter circle of radius 2 / pi
    np.testing.assert_allclose(integrate((0, 0, 0), 1.0, np.pi / 2, 1.0), (2 / np.pi, 2 / np.pi, np.pi / 2), atol=1e-12)
    np.testing.assert_allclose(integrate((0, 0, 3.0), 0.0, 1.0, 1.0), (0, 0, 4.0 - 2 * np.pi), atol=1e-12)
    assert wrap_angle(np.pi) == pytest.approx(np.pi) and wrap_angle(-np.pi) == pytest.approx(np.pi)


@settings(max_examples=50, deadline=None)
@given(st.floats(-3, 3), st.floats(-3, 3), st.floats(0, 1), st.floats(0, 1), st.floats(-np.pi, np.pi))
def test_integrate_composes(v, om, t1, t2, th):
    p0 = np.array([0.5, -0.2, th])
    a = integrate(integrate(p0, v, om, t1), v, om, t2)
    b = integrate(p0, v, om, t1 + t2)
    np.testing.assert_allclose(a[:2], b[:2], atol=1e-9)
    assert abs(wrap_angle(a[2] - b[2])) < 1e-9
    # the reference point stays on the circle about the instantaneous centre
    if abs(om) > 1e-3:
        r = v / om
        c = p0[:2] + r * np.array([-np.sin(th), np.cos(th)])
        assert np.hypot(*(b[:2] - c)) == pytest.approx(abs(r), abs=1e-9)


def brute_force_hits(world, fp, pose, v, om, dt, n=40):
    """Dense samples along the motion; True if any sampled footprint touches or leaves."""
    box = shapely.box(*world.bounds)
    poses = integrate(pose, v, om, np.linspace(0, dt, n + 1))
    gaps = []
    for q in poses:
        g = fp.polygon_at(q, 32)
        if not box.contains_properly(g) or world.union.intersects(g):
            return True, 0.0
        gaps.append(min(world.union.distance(g) if world.polygons else np.inf, box.exterior.distance(g)))
    return False, min(gaps)


@pytest.mark.parametrize("fp", [None, 0.2, L_SHAPE], ids=["rect", "disk", "L"])
@pytest.mark.parametrize("name", ["maze", "forest"])
def test_motion_checks_never_optimistic_and_tight(name, fp):
    w = make_world(name)
    cc = CollisionChecker(w, fp)
    rng = np.random.default_rng(7)
    for _ in range(80):
        p = np.array([rng.uniform(0, 10), rng.uniform(0, 10), rng.uniform(-np.pi, np.pi)])
        if rng.random() < 0.5:
            v, om = action_velocities(Action(int(rng.integers(4))), 2.0, np.pi / 2)
        else:
            v, om = rng.uniform(-2, 2), rng.uniform(-np.pi / 2, np.pi / 2)
        hit, gap = brute_force_hits(w, cc.footprint, p, v, om, 0.1)
        free = cc.motion_free(p, v, om, 0.1)
        if free:
            assert not hit, (p, v, om)
        else:
            # refused: there was a collision, or the sweep came within the growth margin
            # (plus the brute force's sampling error: 0.2 m / 40 steps)
            assert hit or gap <= cc.margin + 0.01, (p, v, om, gap)
        hit_p, _ = brute_force_hits(w, cc.footprint, p, 0.0, 0.0, 0.0, n=0)
        assert cc.pose_free(p) == (not hit_p)


def test_step_through_thin_wall_collides():
    w = World((0, 0, 10, 10), [[(5.0, 2.0), (5.01, 2.0), (5.01, 8.0), (5.0, 8.0)]])
    cc = CollisionChecker(w)
    start = np.array([4.75, 5.0, 0.0])  # front at 4.95
    end = integrate(start, 2.0, 0.0, 0.25)  # back at 5.05: past the wall
    assert cc.pose_free(start) and cc.pose_free(end)
    assert not cc.motion_free(start, 2.0, 0.0, 0.25)
    assert cc.motion_free(start, 2.0, 0.0, 0.02)  # stops 1 cm short of the wall
    disk = CollisionChecker(w, 0.1)
    assert disk.pose_free((4.85, 5, 0)) and disk.pose_free((5.16, 5, 0))
    assert not disk.motion_free((4.85, 5, 0), 2.0, 0.0, 0.155)


def test_walls_and_touching():
    w = make_world("empty")
    cc = CollisionChecker(w)
    assert cc.pose_free((0.2 + 1e-6, 5, 0)) and not cc.pose_free((0.2, 5, 0))  # touching the wall collides
    assert not cc.pose_free((np.nan, 5, 0))
    assert not cc.motion_free((9.5, 5, 0), 2.0, 0.0, 0.2)  # runs into x = 10
    assert cc.motion_free((9.5, 5, np.pi), 2.0, 0.0, 0.2)
    # turning in place in a corridor just wider than the rectangle's width but not its diagonal
    narrow = World((0, 0, 10, 0.4), [])
    t = CollisionChecker(narrow)
    assert t.pose_free((5, 0.2, 0.0)) and not t.motion_free((5, 0.2, 0.0), 0.0, np.pi / 2, 1.0)


@pytest.mark.parametrize("fp", [None, 0.2])
def test_batched_checks_equal_scalar(fp):
    w = make_world("forest")
    cc = CollisionChecker(w, fp)
    rng = np.random.default_rng(3)
    poses = np.column_stack([rng.uniform(0, 10, (300, 2)), rng.uniform(-np.pi, np.pi, 300)])
    for v, om in [(2.0, 0.0), (0.0, -np.pi / 2), (1.0, 1.0)]:
        batch = cc.motions_free(poses, v, om, 0.1)
        assert batch.tolist() == [cc.motion_free(p, v, om, 0.1) for p in poses]
    assert cc.poses_free(poses).tolist() == [cc.pose_free(p) for p in poses]


def test_checker_validation():
    with pytest.raises(ValueError, match="world"):
        CollisionChecker("maze")
    with pytest.raises(ValueError, match="margin"):
        CollisionChecker(make_world("empty"), margin=-1)


def test_check_pose_wraps_and_names_the_argument():
    cc = CollisionChecker(make_world("empty"))
    np.testing.assert_allclose(check_pose((5, 5, 3 * np.pi), "start", cc), (5, 5, np.pi))
    np.testing.assert_allclose(check_pose((5, 5), "goal", cc, need_heading=False), (5, 5, 0))
    for bad, why in [
        ((5, 5), "expected"),
        ((np.inf, 5, 0), "finite"),
        ((11, 5, 0), "outside"),
        ((0.1, 5, 0), "collision"),
        ("here", "expected"),
        ((10**400, 5, 0), "expected"),
    ]:
        with pytest.raises(ValueError, match=f"start: .*{why}"):
            check_pose(bad, "start", cc)


def test_big_turns_are_cut_into_half_turns_at_most():
    # a full turn in one step: the sagitta bound needs sub-steps of at most pi
    cc = CollisionChecker(make_world("empty"), 0.2)
    assert cc.sweep_margin(0.0, 2 * np.pi, 1.0)[0] >= 2
    assert cc.sweep_margin(0.0, 0.0, 1.0) == (1, 0.0)


def analytic_box_ranges(x, y, th, n, W, H, max_range):
    out = []
    for k in range(n):
        a = th + 2 * np.pi * k / n
        dx, dy = np.cos(a), np.sin(a)
        ts = []
        if dx > 1e-12:
            ts.append((W - x) / dx)
        if dx < -1e-12:
            ts.append(-x / dx)
        if dy > 1e-12:
            ts.append((H - y) / dy)
        if dy < -1e-12:
            ts.append(-y / dy)
        out.append(min(min(ts), max_range))
    return np.array(out)


@settings(max_examples=40, deadline=None)
@given(st.floats(0.1, 5.9), st.floats(0.1, 3.9), st.floats(-np.pi, np.pi))
def test_lidar_matches_analytic_box(x, y, th):
    w = World((0, 0, 6, 4), [])
    np.testing.assert_allclose(lidar(w, (x, y, th), 32, 4.0), analytic_box_ranges(x, y, th, 32, 6, 4, 4.0), atol=1e-9)


def test_lidar_sees_obstacles():
    w = World((0, 0, 10, 10), [[(6, 4), (7, 4), (7, 6), (6, 6)]])
    r = lidar(w, (5, 5, 0.0), 4, 20.0)
    np.testing.assert_allclose(r, [1.0, 5.0, 5.0, 5.0])  # east: the box's face; north, west, south: walls
    r = lidar(w, (5, 5, np.pi), 4, 3.0)
    np.testing.assert_allclose(r, [3.0, 3.0, 1.0, 3.0])  # capped; ray 2 points east


needs_numba = pytest.mark.skipif(not HAVE_NUMBA, reason="ENVS_NO_NUMBA set: the kernels run interpreted")


@needs_numba
@pytest.mark.parametrize("fp", [None, 0.2, L_SHAPE], ids=["rect", "disk", "L"])
@pytest.mark.parametrize("name", ["maze", "forest", "empty"])
def test_compiled_checks_equal_numpy_reference(name, fp):
    cc = CollisionChecker(make_world(name), fp)
    rng = np.random.default_rng(11)
    p = np.column_stack([rng.uniform(0, 10, (400, 2)), rng.uniform(-np.pi, np.pi, 400)])
    for v, om in [(2.0, 0.0), (-2.0, 0.0), (0.0, np.pi / 2), (1.3, -1.1), (0.0, 0.0)]:
        n, d = cc.sweep_margin(v, om, 0.1)
        poses = ref.arc_poses(p, v, om, 0.1, n)
        assert np.array_equal(cc._free(poses, d), ref.free(cc, poses, d))
        np.testing.assert_allclose(arc_poses(p, v, om, 0.1, n), poses, atol=1e-12)


@settings(max_examples=300, deadline=None)
@given(
    st.one_of(
        st.floats(-20.0, 20.0),
        st.sampled_from(
            [math.pi, -math.pi, 3 * math.pi, -3 * math.pi, 0.0, -0.0, 2 * math.pi, math.nextafter(math.pi, 0.0)]
        ),
    )
)
def test_wrap_pi_kernel_is_wrap_pi_float_bit_for_bit(a):
    # the compiled wrap skips fmod where it is the identity: the same float, sign of zero included
    got, want = wrap_pi_kernel(a), wrap_pi_float(a)
    assert math.copysign(1.0, got) == math.copysign(1.0, want) and got == want
    assert -math.pi < got <= math.pi


def test_arc_end_is_arc_poses_last_pose_bit_for_bit():
    rng = np.random.default_rng(5)
    p = np.column_stack([rng.uniform(0, 10, (300, 2)), rng.uniform(-4.0, 4.0, 300)])
    for v, om in [(2.0, 0.0), (-2.0, 0.0), (0.0, np.pi / 2), (1.3, -1.1), (0.5, 1e-10), (0.0, 0.0)]:
        end = arc_poses(p, v, om, 0.1, 1)[:, 1]
        got = np.array([arc_end(x, y, th, v, om, 0.1) for x, y, th in p])
        assert np.array_equal(got, end), (v, om)


@needs_numba
@pytest.mark.parametrize("name", ["maze", "forest", "bugtrap"])
def test_compiled_lidar_and_clearance_equal_reference(name):
    w = make_world(name)
    rng = np.random.default_rng(12)
    for q in np.column_stack([rng.uniform(0, 10, (200, 2)), rng.uniform(-np.pi, np.pi, 200)]):
        # points inside obstacles included: they see the obstacle's own walls in both paths
        np.testing.assert_allclose(lidar(w, q, 32, 4.0), ref.lidar(w, *q, 32, 4.0), atol=1e-12)
    pts = rng.uniform(-0.5, 10.5, (2000, 2))
    xmin, ymin, xmax, ymax = w.bounds
    walls = np.maximum(np.minimum.reduce([pts[:, 0] - xmin, xmax - pts[:, 0], pts[:, 1] - ymin, ymax - pts[:, 1]]), 0)
    np.testing.assert_allclose(
        clearance(w, pts), np.minimum(walls, shapely.distance(w.union, shapely.points(pts))), atol=1e-12
    )


def test_piece_tables_equal_numpy_reference():
    # the checker's piece arrays in one compiled pass: the floats of the padded numpy expressions,
    # and a zero-length edge takes edge_normals' neighbour rule
    from envs.navigation.collision import _piece_tables

    worlds = [make_world(n) for n in ("maze", "forest", "bugtrap")]
    worlds += [make_world("random", np.random.default_rng(s)) for s in range(30)]
    cases = [w.convex_pieces for w in worlds]
    repeated = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [0.0, 1.0]])  # a zero-length edge
    cases.append([repeated, np.array([[2.0, 2.0], [3.0, 2.0], [3.0, 3.0]])])
    for pieces in cases:
        for got, want in zip(_piece_tables(pieces), ref.piece_tables(pieces)):
            np.testing.assert_array_equal(got, want)


@pytest.mark.parametrize("fp", [None, 0.2, L_SHAPE], ids=["rect", "disk", "L"])
def test_quick_proofs_from_the_capped_grid_decide_as_the_exact_grid(fp):
    # the checker reads a grid capped at R + QUICK_REACH below its limit and the exact grid
    # above it: the same answers as the exact grid's lower bound at every level
    from envs.navigation.clearance import clearance_grid

    for seed in range(5):
        w = make_world("random", np.random.default_rng(seed))
        cc = CollisionChecker(w, fp)
        rng = np.random.default_rng(seed)
        pts = rng.uniform(-0.1, 10.1, size=(300, 2))
        got = [[cc.clearance_exceeds(x, y, t) for t in (cc.R, cc.R + 0.2)] for x, y in pts]
        assert cc._quick.cap < np.inf and w.kept(("clearance", 0.1)) is None  # nothing exact built yet
        got = [g + [cc.clearance_exceeds(x, y, t) for t in (cc.R + 0.5, 3.0)] for g, (x, y) in zip(got, pts)]
        exact = clearance_grid(w, 0.1)
        want = [[exact.lower_bound(x, y) > t for t in (cc.R, cc.R + 0.2, cc.R + 0.5, 3.0)] for x, y in pts]
        assert got == want
        assert cc.grid is exact
    # a planner's world keeps the exact grid first: the checker reads it, no capped grid is built
    w = make_world("random", np.random.default_rng(9))
    exact = clearance_grid(w, 0.1)
    cc = CollisionChecker(w, fp)
    cc.pose_free((5.0, 5.0, 0.0))
    assert cc._quick is exact and w.kept(("clearance_upto", 0.1)) is None


def test_lidar_tables_equal_numpy_reference():
    from envs.navigation.lidar import lidar_tables

    worlds = [make_world(n) for n in ("empty", "maze", "forest", "bugtrap")]
    worlds += [make_world("random", np.random.default_rng(s)) for s in range(20)]
    worlds.append(
        World((-3.0, 2.0, 7.3, 5.1), [[(0, 3), (2, 3), (2, 4.05), (0, 4.05)], [(1, 3.5), (3, 3.5), (3, 4.5)]])
    )
    for w in worlds:
        for n_rays in (1, 5, 32):
            got, want = lidar_tables(w, n_rays), ref.lidar_tables(w, n_rays)
            for a, b in zip(got, want):
                assert a.shape == b.shape and a.dtype == b.dtype and a.flags.c_contiguous
                np.testing.assert_array_equal(a, b)
