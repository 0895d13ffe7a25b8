"""OneJointConveyor-v0 (the 1JOC): the oracle's success in the model, physics' agreement, time to plan.

1. The model: the oracle's plan (``envs.orienting.one_joint_planner``, sensed pose) from
   ``--starts`` random starts per named part and one start on each of ``--random-parts`` random
   parts, to the env's default goal; each plan replayed in the model must cross the line at
   the goal (5 mm, 3 degrees). The share that succeed, the plan lengths, the time to plan.
2. Physics: whole oracle plans played in pymunk (``envs.orienting.one_joint_physics``) from
   ``--physics-starts`` random starts per named part: the share ending within 5 mm and 3 degrees
   of the goal (the goal: at least 90 %), and the errors' median and worst.
3. Without sensing: per named part, whether the sensorless planner finds a plan, its length,
   its time and the share of ``--starts`` random starts it takes to the goal in the model;
   where the fence design (``baselines.fences.plan``) also applies, its length plus the 1JOC's
   positioning (the sensorless plan's motions after its last orienting cycle).

``--full`` runs the brief's sizes: 2000 starts per named part and 100 random parts (hours).
Run: ``python -m benchmarks.bench_one_joint [--quick] [--full]``.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from envs.orienting.one_joint import OneJointDevice, PartGeometry, at_goal, orientation_error
from envs.orienting.one_joint_conveyor import DEFAULT_GOAL
from envs.orienting.one_joint_planner import DEFAULT_TOLERANCE, plan, play
from envs.orienting.parts import PARTS, random_part

GOAL = DEFAULT_GOAL


def _starts(dev, rng, n):
    return [(float(rng.uniform(*dev.entry)), dev.entry_y, float(rng.uniform(0, 2 * np.pi))) for _ in range(n)]


def model(n_starts: int, n_random: int, dev) -> None:
    print(f"\n1. the model: oracle plans (sensed pose) to goal x = {GOAL[0]}, theta = {math.degrees(GOAL[1]):.0f} deg")
    print("| part | starts | success | robust | lengths (min/median/max) | time to plan s (median/max) |")
    print("|---|---|---|---|---|---|")
    rng = np.random.default_rng(0)
    rows = [(name, PARTS[name], _starts(dev, rng, n_starts)) for name in PARTS]
    rows.append(("random parts", None, _starts(dev, rng, n_random)))
    for name, v, starts in rows:
        ok = robust = 0
        lens, times = [], []
        for st in starts:
            verts = v if v is not None else random_part(rng)
            geom = PartGeometry(verts)
            t = time.perf_counter()
            p = plan(geom, dev, st, GOAL)
            times.append(time.perf_counter() - t)
            if not p.success:
                continue
            ev = play(geom, dev, st, p.motions)
            if ev[-1].kind == "free" and at_goal(geom, ev[-1].pose, GOAL, DEFAULT_TOLERANCE):
                ok += 1
                robust += p.robust
                lens.append(len(p))
        ls = f"{min(lens)}/{int(np.median(lens))}/{max(lens)}" if lens else "-"
        print(
            f"| {name} | {len(starts)} | {ok / len(starts):.0%} | {robust / max(ok, 1):.0%} | {ls} | "
            f"{np.median(times):.2f}/{max(times):.2f} |",
            flush=True,
        )


def physics(n_starts: int, dev) -> None:
    from envs.orienting.one_joint_physics import OneJointSimulator, SimState

    print(f"\n2. physics: whole oracle plans in pymunk from {n_starts} random starts per part (goal: >= 90% within")
    print("5 mm and 3 deg)")
    print("| part | plans | within 5 mm, 3 deg | x error mm (median/max) | orientation error deg (max) | s per plan |")
    print("|---|---|---|---|---|---|")
    for name in PARTS:
        geom = PartGeometry(PARTS[name])
        sim = OneJointSimulator(PARTS[name], device=dev)
        rng = np.random.default_rng(11)
        dx, dth, good = [], [], 0
        t = time.perf_counter()
        for st in _starts(dev, rng, n_starts):
            p = plan(geom, dev, st, GOAL)
            if not p.success:
                continue
            s = SimState(st)
            for mode, a in p.motions:
                s = sim.catch(s, a) if mode == "hold" else sim.push(s, a) if mode == "push" else sim.release(s)
            dx.append(abs(s.pose[0] - GOAL[0]))
            dth.append(orientation_error(geom, s.pose[2], GOAL[1]))
            good += dx[-1] <= DEFAULT_TOLERANCE[0] and dth[-1] <= DEFAULT_TOLERANCE[1]
        n = len(dx)
        el = (time.perf_counter() - t) / max(n, 1)
        print(
            f"| {name} | {n} | {good / max(n, 1):.0%} | {1000 * np.median(dx):.2f}/{1000 * max(dx):.1f} | "
            f"{math.degrees(max(dth)):.2f} | {el:.1f} |",
            flush=True,
        )


def sensorless(n_starts: int, dev) -> None:
    from baselines.fences import plan as fence_plan

    print("\n3. without sensing: the sensorless plan per part, its success from random starts in the model, and")
    print("the fence design (baselines.fences) followed by the 1JOC's positioning")
    print("| part | plan | motions | time s | success | fences | fences + positioning |")
    print("|---|---|---|---|---|---|---|")
    for name in PARTS:
        geom = PartGeometry(PARTS[name])
        t = time.perf_counter()
        p = plan(geom, dev, None, GOAL, sensing="none")
        el = time.perf_counter() - t
        fp = fence_plan(PARTS[name])
        fences = len(fp) if fp.success else "-"
        if not p.success:
            print(f"| {name} | none | - | {el:.1f} | - | {fences} | - |", flush=True)
            continue
        rng = np.random.default_rng(3)
        ok = 0
        for st in _starts(dev, rng, n_starts):
            ev = play(geom, dev, st, p.motions)
            ok += ev[-1].kind == "free" and at_goal(geom, ev[-1].pose, GOAL, DEFAULT_TOLERANCE)
        # the positioning: a first cycle (a hold, the push along the belt: x known) and the finishing plan
        positioning = len(p) - p.orienting + 2
        both = f"{fences + positioning}" if fp.success else "-"
        print(f"| {name} | found | {len(p)} | {el:.1f} | {ok / n_starts:.0%} | {fences} | {both} |", flush=True)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a few starts per row")
    ap.add_argument("--full", action="store_true", help="the brief's sizes: 2000 starts, 100 random parts")
    ap.add_argument("--starts", type=int, default=20)
    ap.add_argument("--random-parts", type=int, default=20)
    ap.add_argument("--physics-starts", type=int, default=20)
    args = ap.parse_args(argv)
    if args.quick:
        args.starts, args.random_parts, args.physics_starts = 3, 3, 3
    if args.full:
        args.starts, args.random_parts, args.physics_starts = 2000, 100, 100
    dev = OneJointDevice()
    model(args.starts, args.random_parts, dev)
    physics(args.physics_starts, dev)
    sensorless(args.starts, dev)


if __name__ == "__main__":
    main()
