"""The 1JOC's oracle: the shortest plan of joint motions under the model, its policy and picture.

The search lives in ``envs.orienting.one_joint_planner`` (so that OneJointConveyor-v0 can report
the oracle's length); its guarantee, stated there: from a sensed pose, the fewest motions among
plans whose holds lie on the catch grid (or land the part flat), whose pushes before the last
hold lie on the push grid (or a 3-degree grid for the push just before the last hold), the last
hold at any catch angle and the last push set by the goal orientation, searched by growing
length over a beam of resting states; without sensing, the fewest orienting cycles (a hold,
the push along the belt that makes every pose of a class share its ``x``) over the catch grid,
then the class's finishing plan. Each plan is first sought with margins (physics reproduces it;
at most 11 motions), then without (the model's own plan, at most 15). This module is the face:

- ``plan(vertices, com, goal, sensing, start=...)``: an ``OneJointPlan`` for a part;
- ``OneJointPolicy``: plays the plan in OneJointConveyor-v0 (open loop; it plans at ``reset``
  from the sensed start or, without sensing, for the part);
- ``OneJointGreedyPolicy``: the one-step baseline: the motion after which releasing the part
  would leave it nearest the goal (the model's prediction), the drift once that is the goal;
- ``plot_plan`` and the CLI: ``python -m baselines.one_joint --part L --plot plan.png``.

>>> from envs.orienting.parts import PARTS
>>> p = plan(PARTS["square"], None, (-1.5, 3.141592653589793), "pose", start=(2.5, 8.0, 0.3))
>>> p.success, p.motions[-1]
(True, ('drift', None))

>>> import gymnasium as gym, envs
>>> from baselines.compare.episodes import run_episode
>>> env = gym.make("OneJointConveyor-v0", part="square")
>>> ep = run_episode(env, OneJointPolicy(env), seed=0)
>>> ep["success"], ep["steps"] == env.unwrapped.oracle_motions
(True, True)
"""

from __future__ import annotations

import argparse
import math

from baselines.policy import Policy
from envs.common.angles import TWO_PI
from envs.orienting.one_joint import OneJointDevice, PartGeometry, at_goal, catch, orientation_error, push
from envs.orienting.one_joint import rest_pose as _rest_pose_of
from envs.orienting.one_joint_planner import DEFAULT_TOLERANCE, OneJointPlan, play
from envs.orienting.one_joint_planner import plan as _search

__all__ = ["OneJointPlan", "plan", "OneJointPolicy", "OneJointGreedyPolicy", "plot_plan", "main"]


def plan(
    vertices,
    com,
    goal,
    sensing: str = "pose",
    start=None,
    device: OneJointDevice | None = None,
    tolerance=DEFAULT_TOLERANCE,
    **options,
) -> OneJointPlan:
    """The oracle's plan for a part (vertices, com) to ``goal = (x, theta)``: from ``start =
    (x, y, theta)`` (``sensing="pose"``; default the entry interval's middle, upstream, at
    orientation 0) or for every start (``sensing="none"``). ``options``: the planner's
    (``n_hold``, ``n_push``, ``max_motions``, ``robust``, ``discrete``)."""
    dev = OneJointDevice() if device is None else device
    geom = PartGeometry(vertices, com)
    if start is None:
        start = (0.5 * sum(dev.entry), dev.entry_y, 0.0)
    return _search(geom, dev, start, goal, tolerance, sensing, **options)


class OneJointPolicy(Policy):
    """Plays the oracle's plan in ``OneJointConveyor-v0``; ``result`` is the plan. Where there is
    none it drifts the part (the episode ends)."""

    def __init__(self, env):
        self.env = env
        self.result: OneJointPlan | None = None
        self._i = 0

    def reset(self, obs=None, info=None) -> None:
        self.result = self.env.unwrapped.plan()
        self._i = 0

    def act(self, obs=None, info=None):
        if self.result is None:
            self.reset(obs, info)
        u = self.env.unwrapped
        motions = self.result.motions or [("drift", None)]
        mode, angle = motions[min(self._i, len(motions) - 1)]
        self._i += 1
        return u.encode(mode, angle)


class OneJointGreedyPolicy(Policy):
    """One step of lookahead on the model (sensed pose): each of the discrete grid's motions is
    tried, scored by how far from the goal the part would cross the line if it were released
    right after (orientation error over the period plus ``x`` error over the belt's half width);
    the drift once the current pose is at the goal."""

    def __init__(self, env):
        self.env = env

    def reset(self, obs=None, info=None) -> None:
        pass

    def _score(self, pose) -> float:
        u = self.env.unwrapped
        gx, gth = u.goal
        return abs(pose[0] - gx) / (u.device.belt_width / 2) + orientation_error(u.geom, pose[2], gth) / u.geom.period

    def act(self, obs=None, info=None):
        u = self.env.unwrapped
        geom, dev = u.geom, u.device
        if u.rest is not None and at_goal(geom, u.pose, u.goal, u.goal_tolerance):
            return u.encode("drift", None)
        best, choice = math.inf, ("hold", u.holds[len(u.holds) // 2])
        for h in u.holds:
            ev = catch(geom, dev, u.pose, h, released=u.rest)
            if ev.kind == "rest" and (s := self._score(_rest_pose_of(geom, dev, ev.rest))) < best:
                best, choice = s, ("hold", h)
        if u.rest is not None:
            for p in u.pushes:
                ev = push(geom, dev, u.rest, p)
                if ev.kind == "rest" and (s := self._score(_rest_pose_of(geom, dev, ev.rest))) < best:
                    best, choice = s, ("push", p)
        return u.encode(*choice)


# --------------------------------------------------------------------------- the picture


def _posed(geom: PartGeometry, pose):
    """The part's polygon (not its hull) at ``pose = (x, y, theta)`` of its com."""
    x, y, t = pose
    c, s = math.cos(t), math.sin(t)
    v = geom.vertices - geom.com
    return v @ [[c, s], [-s, c]] + (x, y)


def plot_plan(p: OneJointPlan, vertices, com, start, path: str, device: OneJointDevice | None = None, title=""):
    """Draw the plan step by step: one panel per motion, the belt (moving down), the bar at the
    motion's end (red) and its joint, the part where the model leaves it (the possible poses,
    without sensing) and the goal pose on the goal line (green)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon as Patch

    from baselines.figures import save_figure

    dev = OneJointDevice() if device is None else device
    geom = PartGeometry(vertices, com)
    n = max(1, len(p))
    cols = min(n, 4)
    rows = int(math.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 3.6 * rows), squeeze=False)
    half = dev.belt_width / 2
    events = p.events if p.sensing == "pose" else None
    if events is None and p.sensing == "pose" and start is not None:
        events = play(geom, dev, start, p.motions)
    phi = 1.5 * math.pi
    for i, ax in enumerate(axes.ravel()):
        if i >= n:
            ax.axis("off")
            continue
        mode, angle = p.motions[i] if p.motions else ("drift", None)
        if angle is not None:
            phi = angle
        ax.axvspan(-half, half, color="0.92", zorder=-2)
        gy = dev.goal_line()
        ax.plot([-half, half], [gy, gy], "g-", lw=1)
        g = _posed(geom, (p.goal[0], gy, p.goal[1]))
        ax.add_patch(Patch(g, closed=True, fill=False, edgecolor="g", lw=1.2))
        u = (math.cos(phi), math.sin(phi))
        hl = dev.half_length
        ax.plot([dev.joint_x - hl * u[0], dev.joint_x + hl * u[0]], [-hl * u[1], hl * u[1]], "C3-", lw=3)
        ax.plot([dev.joint_x], [0.0], "ko", ms=4)
        poses = []
        if events is not None and i < len(events):
            ev = events[i]
            if ev.kind == "rest":
                poses = [_rest_pose_of(geom, dev, ev.rest)]
            elif ev.pose is not None:
                poses = [(ev.pose[0], gy, ev.pose[2])]
        elif p.beliefs and i < len(p.beliefs):
            b = p.beliefs[i]
            if not b.is_prior:
                for _, r in b.rests("ends"):
                    poses.append(_rest_pose_of(geom, dev, r))
        for pose in poses:
            ax.add_patch(Patch(_posed(geom, pose), closed=True, facecolor="C0", edgecolor="C0", alpha=0.5))
        label = f"{i + 1}. {mode}" + ("" if angle is None else f" {math.degrees(angle) % 360:.1f}\u00b0")
        ax.set_title(label, fontsize=9)
        ax.set(aspect="equal", xlim=(-half, half), ylim=(gy - 1.0, dev.entry_y + 1.0))
        ax.set_xticks([])
        ax.set_yticks([])
    fig.suptitle(title, fontsize=10)
    save_figure(fig, path, dpi=100)


def main(argv=None) -> int:
    from envs.orienting.parts import add_part_argument, named_part

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_part_argument(ap, "L")
    ap.add_argument("--goal-x", type=float, default=-1.5, help="goal x (part units)")
    ap.add_argument("--goal-theta", type=float, default=180.0, help="goal orientation (deg)")
    ap.add_argument("--sensing", default="pose", choices=("pose", "none"))
    ap.add_argument("--start-x", type=float, default=None, help="entry x (sensing pose; default the entry's middle)")
    ap.add_argument("--start-theta", type=float, default=30.0, help="entry orientation (deg)")
    ap.add_argument("--plot", default=None, help="save a drawing of the plan here (PNG)")
    args = ap.parse_args(argv)
    v = named_part(ap, args.part)
    dev = OneJointDevice()
    sx = 0.5 * sum(dev.entry) if args.start_x is None else args.start_x
    start = (sx, dev.entry_y, math.radians(args.start_theta))
    goal = (args.goal_x, math.radians(args.goal_theta) % TWO_PI)
    p = plan(v, None, goal, args.sensing, start=start, device=dev)
    if not p.success:
        print(f"part {args.part}: {p.reason}")
        return 1
    print(f"part {args.part}: {len(p)} motions ({'with' if p.robust else 'without'} the robustness margins)")
    for i, (mode, angle) in enumerate(p.motions):
        print(f"  {i + 1}: {mode:5s}" + ("" if angle is None else f" {math.degrees(angle) % 360:8.3f} deg"))
    if p.final_pose is not None:
        print(f"  crosses the line at x = {p.final_pose[0]:.4f}, theta = {math.degrees(p.final_pose[1]):.3f} deg")
    if args.plot:
        plot_plan(p, v, None, start, args.plot, dev, title=f"{args.part}: {len(p)} motions ({args.sensing})")
        print(f"  figure: {args.plot}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
