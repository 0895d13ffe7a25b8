"""OneJointConveyor-v0 (the 1JOC): conformance, the model's primitives, the belief, the oracle,
the native vector env, bad input."""

import math
import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.seeding import np_random

import envs  # noqa: F401
from baselines.compare.episodes import run_episode
from baselines.one_joint import OneJointGreedyPolicy, OneJointPolicy, plan
from envs.orienting.costs import MAX_PUSHES
from envs.orienting.one_joint import (
    OneJointDevice,
    PartGeometry,
    Rest,
    at_goal,
    catch,
    catch_frame,
    push,
    push_stability,
    rest_pose,
)
from envs.orienting.one_joint_belief import OneJointBelief
from envs.orienting.one_joint_planner import DEFAULT_TOLERANCE, play, vertical_target
from envs.orienting.parts import PARTS, random_part
from envs.orienting.transfer import push_function
from tests.env_checks import assert_checkers_pass

GOAL = (-1.5, math.pi)
DEV = OneJointDevice()

VARIANTS = [
    dict(part="square"),
    dict(part="square", action_type="discrete", oracle_info=False),
    dict(part="rectangle", sensing="none", oracle_info=False),
    dict(part="random", oracle_info=False),
    dict(part="triangle", sensing="none", action_type="discrete", oracle_info=False, n_bins=36, n_x=24),
]


@pytest.mark.parametrize("kwargs", VARIANTS)
def test_checkers_pass_without_warnings(kwargs):
    assert_checkers_pass(gym.make("OneJointConveyor-v0", **kwargs))


def test_registration():
    spec = gym.spec("OneJointConveyor-v0")
    assert spec.max_episode_steps == MAX_PUSHES
    assert spec.vector_entry_point == "envs.vector.one_joint:OneJointConveyorVectorEnv"


@pytest.mark.parametrize("kwargs", [dict(part="square"), dict(part="pentagon", sensing="none", oracle_info=False)])
def test_seeded_rollouts_identical(kwargs):
    def rollout():
        env = gym.make("OneJointConveyor-v0", **kwargs)
        env.action_space.seed(3)
        obs, info = env.reset(seed=11)
        out = [obs, info["pose"], info["oracle_motions"]]
        for _ in range(6):
            obs, r, term, trunc, info = env.step(env.action_space.sample())
            out += [obs, r, info["pose"], info["event"]]
            if term or trunc:
                obs, info = env.reset()
                out += [obs, info["pose"]]
        return out

    for x, y in zip(rollout(), rollout()):
        np.testing.assert_array_equal(np.asarray(x, dtype=object), np.asarray(y, dtype=object))


def test_pickle_round_trip():
    env = gym.make("OneJointConveyor-v0", part="random", render_mode="rgb_array", oracle_info=False)
    env.reset(seed=2)
    env.step(np.array([-1.0, 0.2], dtype=np.float32))
    env.render()
    env2 = pickle.loads(pickle.dumps(env))
    a = np.array([0.0, -0.4], dtype=np.float32)
    x, y = env.step(a), env2.step(a)
    np.testing.assert_array_equal(x[0], y[0])
    assert x[1:4] == y[1:4] and x[4]["pose"] == y[4]["pose"]


def test_observation_types_rewards_and_the_failure_cost():
    env = gym.make("OneJointConveyor-v0", part="square", oracle_info=False)
    obs, info = env.reset(seed=0)
    assert obs.dtype == np.float32 and obs.shape == (84,) and info["event"] == "start"
    obs, r, term, trunc, info = env.step(np.array([-1.0, 0.0], dtype=np.float32))  # a hold at 0
    assert type(r) is float and r == -1.0 and type(term) is bool and not term and info["on_fence"]
    # a drift now crosses the line off the goal: the motions left up to the limit are paid too
    obs, r, term, trunc, info = env.step(np.array([1.0, 0.0], dtype=np.float32))
    assert term and not info["is_success"] and r == -1.0 * (MAX_PUSHES - 1)


@pytest.mark.parametrize("name", ["square", "triangle", "hexagon"])
def test_the_oracle_policy_reaches_the_goal_in_its_plans_length(name):
    env = gym.make("OneJointConveyor-v0", part=name, goal=GOAL)
    for seed in range(2):
        pol = OneJointPolicy(env)
        ep = run_episode(env, pol, seed=seed)
        info = env.reset(seed=seed)[1]
        assert ep["success"] and ep["steps"] == info["oracle_motions"] == len(pol.result)
        assert ep["return"] == -float(len(pol.result))


def test_the_discrete_oracle_plays_grid_motions_to_the_goal():
    env = gym.make("OneJointConveyor-v0", part="square", action_type="discrete")
    pol = OneJointPolicy(env)
    ep = run_episode(env, pol, seed=2)
    assert ep["success"] and ep["steps"] == len(pol.result)
    u = env.unwrapped
    for mode, angle in pol.result.motions:  # every motion is one of the grid's
        assert angle is None or min(abs(angle - g) for g in (u.holds if mode == "hold" else u.pushes)) < 1e-12


def test_the_greedy_baseline_plays_valid_motions():
    env = gym.make("OneJointConveyor-v0", part="square", action_type="discrete", oracle_info=False)
    ep = run_episode(env, OneJointGreedyPolicy(env), seed=0)
    assert 1 <= ep["steps"] <= MAX_PUSHES


# --------------------------------------------------------------------------- the model


def test_a_hold_leaves_the_part_where_the_angled_push_function_says():
    """The roll's resting orientation is the angled push function's (beta = the belt's angle to
    the fence's normal, inside the friction cone), on named and random parts."""
    rng = np.random.default_rng(0)
    for trial in range(60):
        v = PARTS[sorted(PARTS)[trial % len(PARTS)]] if trial < 24 else random_part(rng)
        geom = PartGeometry(v)
        th, x0, phi = rng.uniform(0, 2 * np.pi), rng.uniform(*DEV.entry), DEV.catch_angle(rng.uniform(-1, 1))
        ev = catch(geom, DEV, (x0, DEV.entry_y, th), phi, slides=False)
        if ev.kind != "rest":
            continue
        _, _, _, _, alpha, beta = catch_frame(DEV, phi)
        predicted = push_function(v, beta=beta).apply(th, alpha)
        d = (rest_pose(geom, DEV, ev.rest)[2] - predicted) % geom.period
        assert min(d, geom.period - d) < 1e-6


def test_a_push_turns_the_part_rigidly_about_the_joint():
    geom = PartGeometry(PARTS["rectangle"])
    ev = catch(geom, DEV, (2.5, DEV.entry_y, 0.0), 0.0)
    assert ev.kind == "rest" and ev.pivots == 0 or ev.kind == "rest"
    ep = push(geom, DEV, ev.rest, math.pi / 2)
    assert ep.kind == "rest"
    a, b = np.array(rest_pose(geom, DEV, ev.rest)[:2]), np.array(rest_pose(geom, DEV, ep.rest)[:2])
    assert np.linalg.norm(a) == pytest.approx(np.linalg.norm(b), abs=1e-12)  # the joint is the origin
    assert (rest_pose(geom, DEV, ep.rest)[2] - rest_pose(geom, DEV, ev.rest)[2]) % (2 * math.pi) == pytest.approx(
        math.pi / 2
    )


def test_the_push_check_is_the_jam_condition_for_a_slow_push():
    """Turning slowly (the belt's speed dominating) the fence must hold the part as at rest: only
    inside the friction cone (|tan phi| <= mu_fence)."""
    geom = PartGeometry(PARTS["square"])
    slow = OneJointDevice(turn_rate=1e-9)
    rest = catch(geom, slow, (2.5, slow.entry_y, 0.0), 0.0).rest
    phis = np.radians([0.0, 30.0, 44.0, 46.0, 60.0])
    ok = push_stability(geom, slow, rest, phis)
    assert ok.tolist() == [True, True, True, False, False]  # atan(1.0) = 45 degrees


def test_the_belief_holds_every_pose_the_part_can_reach():
    rng = np.random.default_rng(1)
    for name in ("pentagon", "L", "rectangle"):
        geom = PartGeometry(PARTS[name])
        for phi in (DEV.catch_angle(-0.5), DEV.catch_angle(0.3)):
            b = OneJointBelief.prior(DEV).hold(geom, DEV, phi)
            for _ in range(40):
                ev = catch(geom, DEV, (rng.uniform(*DEV.entry), DEV.entry_y, rng.uniform(0, 2 * np.pi)), phi)
                if ev.kind == "rest":
                    assert b.contains(geom, DEV, ev.rest, tol=1e-3)


def test_a_push_along_the_belt_gives_every_pose_of_a_class_one_x():
    geom = PartGeometry(PARTS["square"])
    b = OneJointBelief.prior(DEV).hold(geom, DEV, 0.1)
    r = b.rests("ends")[0][1]
    b2 = b.push(vertical_target(geom, r))
    (_, lo, hi), *_ = b2.x_ranges(geom, DEV)
    assert b2.n_classes() == 1 and hi - lo < 1e-9


# --------------------------------------------------------------------------- the oracle


def _random_start(rng) -> tuple:
    return (rng.uniform(*DEV.entry), DEV.entry_y, rng.uniform(0, 2 * np.pi))


def _reaches_goal(geom, start, motions) -> bool:
    """The motions played in the model from ``start`` cross the line at the goal."""
    ev = play(geom, DEV, start, motions)
    return ev[-1].kind == "free" and at_goal(geom, ev[-1].pose, GOAL, DEFAULT_TOLERANCE)


def _check_sensed_oracle(name, seed, n_starts):
    geom = PartGeometry(PARTS[name])
    rng = np.random.default_rng(seed)
    for _ in range(n_starts):
        start = _random_start(rng)
        p = plan(PARTS[name], None, GOAL, "pose", start=start)
        assert p.success, (name, start, p.reason)
        assert _reaches_goal(geom, start, p.motions)


@pytest.mark.parametrize("name", ["square", "triangle", "hexagon", "rectangle"])
def test_the_oracle_reaches_the_goal_from_sampled_starts(name):
    _check_sensed_oracle(name, 7, 3)


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(PARTS))
def test_the_oracle_reaches_the_goal_from_2000_starts(name):
    _check_sensed_oracle(name, 0, 2000)


@pytest.mark.slow
def test_the_oracles_plans_on_100_random_parts_reach_the_goal():
    """Every plan the oracle finds for a random part reaches the goal in the model; the share it
    finds at all is measured by ``benchmarks/bench_one_joint.py`` (83 to 96 % of 30 to 50 random
    parts within 15 motions)."""
    rng = np.random.default_rng(5)
    found = 0
    for _ in range(100):
        v = random_part(rng)
        geom = PartGeometry(v)
        start = _random_start(rng)
        p = plan(v, None, GOAL, "pose", start=start)
        if p.success:
            found += 1
            assert _reaches_goal(geom, start, p.motions)
    assert found >= 50


def test_the_sensorless_plan_works_from_every_sampled_start():
    p = plan(PARTS["rectangle"], None, GOAL, "none")
    assert p.success, p.reason
    geom = PartGeometry(PARTS["rectangle"])
    rng = np.random.default_rng(3)
    for _ in range(200):  # the plan is open-loop: every start must reach the goal
        assert _reaches_goal(geom, _random_start(rng), p.motions)


def test_physics_mode_plays_the_oracle_to_the_goal():
    env = gym.make("OneJointConveyor-v0", part="square", physics="pymunk")
    obs, info = env.reset(seed=1)
    pol = OneJointPolicy(env)
    pol.reset(obs, info)
    for _ in range(MAX_PUSHES):
        obs, r, term, trunc, info = env.step(pol.act(obs, info))
        assert info["physics_agrees"] in (True, False)
        if term or trunc:
            break
    assert term and info["is_success"] and info["pose"][1] == DEV.goal_line()


def test_the_sensorless_plan_against_a_fence_design_and_the_positioning():
    """Where both apply: the fence design's fences, then the 1JOC's positioning of the oriented
    part (a first cycle, whose push along the belt makes its x known, and the finishing plan).
    The 1JOC's first cycle orients as its first fence does; each later cycle costs 3 motions (a
    turn away from the joint's line, a hold, the push along the belt) where a fence costs one:
    the plan is longer than the fences and the positioning by at most 2 a later cycle (the
    rectangle: 2 fences, 2 cycles, one motion more)."""
    from baselines.fences import plan as fence_plan

    p = plan(PARTS["rectangle"], None, GOAL, "none")
    fences = fence_plan(PARTS["rectangle"])
    assert p.success and fences.success
    positioning = 2 + len(p) - p.orienting
    later_cycles = (p.orienting - 2) // 3
    assert (p.orienting - 2) % 3 == 0
    assert len(p) <= len(fences) + positioning + 2 * later_cycles


# --------------------------------------------------------------------------- the vector env


@pytest.mark.parametrize("mode", ["next_step", "same_step"])
def test_vector_env_equals_the_single_env_step_by_step(mode):
    kw = dict(part="square", oracle_info=False)
    vec = gym.make_vec("envs:OneJointConveyor-v0", num_envs=2, autoreset_mode=mode, **kw)
    vec.action_space.seed(0)
    obs, _ = vec.reset(seed=5)
    seeds = np_random(5)[0].integers(0, 2**31 - 1, size=2)
    singles = [gym.make("OneJointConveyor-v0", **kw).unwrapped for _ in range(2)]
    for e, s in zip(singles, seeds):
        e.reset(seed=int(s))
    np.testing.assert_array_equal(obs, np.stack([e._obs() for e in singles]))
    for _ in range(8):
        actions = vec.action_space.sample()
        obs, rew, term, trunc, info = vec.step(actions)
        for i, e in enumerate(singles):
            if e._done or e.motions >= MAX_PUSHES:
                break  # the vector env resets on its own schedule from here
            o, r, t, _, inf = e.step(actions[i])
            if not (t and mode == "same_step"):
                np.testing.assert_array_equal(obs[i], o)
            assert rew[i] == r and term[i] == t and info["pose"][i] == inf["pose"] or t
    vec.close()


# --------------------------------------------------------------------------- rendering and bad input


def test_rgb_array_draws_belt_fence_part_and_goal():
    env = gym.make("OneJointConveyor-v0", part="L", render_mode="rgb_array", oracle_info=False)
    env.reset(seed=0)
    env.step(np.array([-1.0, 0.0], dtype=np.float32))
    img = env.render()
    assert img.dtype == np.uint8 and img.shape == (480, 480, 3)

    def count(colour):
        return int(np.all(img == np.array(colour, dtype=np.uint8), axis=-1).sum())

    assert count((90, 110, 160)) > 100  # the part
    assert count((200, 60, 40)) > 100  # the fence
    assert count((225, 225, 220)) > 10000  # the belt
    assert count((40, 140, 60)) > 50  # the goal
    env.close()
    env.close()


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(goal=(-20.0, 0.0)), "goal"),
        (dict(goal="left"), "goal"),
        (dict(goal=(np.nan, 0.0)), "goal"),
        (dict(part="square", goal=(0.1, 0.0)), "goal"),  # straddles the joint's line
        (dict(sensing="camera"), "sensing"),
        (dict(action_type="x"), "action_type"),
        (dict(n_hold=1), "n_hold"),
        (dict(part="blob"), "part"),
        (dict(part="square", com=(3, 3)), "com"),
        (dict(device={"mu_fence": 0.0}), "mu_fence"),
        (dict(device={"speed": 1.0}), "device"),
        (dict(goal_tolerance=(0.0, 0.1)), "goal_tolerance"),
        (dict(physics="bullet"), "physics"),
        (dict(physics_kwargs={"mu_table": 0.5}), "physics_kwargs"),
        (dict(oracle_info="yes"), "oracle_info"),
    ],
)
def test_bad_constructor_input_names_the_argument(kwargs, match):
    with pytest.raises(ValueError, match=match):
        gym.make("OneJointConveyor-v0", **{"oracle_info": False, **kwargs})


@pytest.mark.parametrize(
    "kwargs, action",
    [
        (dict(), np.array([1.5, 0.0], dtype=np.float32)),
        (dict(), np.array([np.nan, 0.0], dtype=np.float32)),
        (dict(), np.array([0.1], dtype=np.float32)),
        (dict(), "hold"),
        (dict(action_type="discrete"), 8 + 72 + 1),
        (dict(action_type="discrete"), -1),
        (dict(action_type="discrete"), 2.5),
        (dict(action_type="discrete"), True),
    ],
)
def test_bad_actions_are_refused(kwargs, action):
    env = gym.make("OneJointConveyor-v0", part="square", oracle_info=False, **kwargs)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(action)


def test_bad_reset_options_are_refused():
    env = gym.make("OneJointConveyor-v0", part="square", oracle_info=False)
    with pytest.raises(ValueError, match="options"):
        env.reset(options={"orientation": 1.0})
    with pytest.raises(ValueError, match="start"):
        env.reset(options={"start": (9.0, 0.0)})
    obs, info = env.reset(options={"start": (2.5, 0.25)})
    assert info["pose"] == (2.5, DEV.entry_y, 0.25)


def test_the_rest_pose_puts_the_edge_on_the_fence_face():
    geom = PartGeometry(PARTS["pentagon"])
    for k in range(geom.n):
        r = Rest(0.3, 1, k, 1.7)
        x, y, th = rest_pose(geom, DEV, r)
        c, s = math.cos(th), math.sin(th)
        for j in (k, (k + 1) % geom.n):
            hx, hy = geom.hull[j]
            px, py = x + c * hx - s * hy, y + s * hx + c * hy
            # on the face: distance fence_radius from the bar's line, on the + side
            assert (-math.sin(0.3) * px + math.cos(0.3) * py) == pytest.approx(DEV.fence_radius, abs=1e-12)
