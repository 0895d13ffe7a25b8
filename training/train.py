"""Train a PPO agent (stable-baselines3) on one of the package's environments.

Usage::

    python -m training.train --env PushOrient-v0 --env-kwargs part='"pentagon"' \
        action_type=discrete n_angles=36 --timesteps 200000 --seed 0 --out runs/po_fixed

Hyperparameters come from ``training/hyperparams/ppo.yml`` in rl-zoo3's format: a mapping from
a key to ``n_envs``, ``n_timesteps``, ``policy``, ``normalize``, ``env_kwargs`` and PPO's own
arguments. The key is the env id (what ``python -m rl_zoo3.train`` reads) or, for the main
variants, ``ENV_ID/VARIANT`` (e.g. ``PushOrient-v0/random``): rl-zoo3 looks up only its env id
and ignores the other keys. ``--variant VARIANT`` picks one; without it the entry whose ``env_kwargs``
agree with most of the given ``--env-kwargs`` and contradict none is chosen (ties: the env
id's own entry), so ``--env-kwargs part=random`` trains with ``PushOrient-v0/random``.

``--env-kwargs`` values are Python literals (``n_angles=36``, ``goal_tolerance=(0.2,None)``);
anything that does not parse as one is taken as a string (``part=random``).

The run directory ``--out DIR`` receives ``model.zip``, ``vecnormalize.pkl`` (when the
hyperparameters normalise), ``config.json`` (env id and kwargs, hyperparameters, seed,
timesteps, versions and the command: all that is needed to rebuild the env and reproduce the
run), ``checkpoints/``, ``best/`` (the EvalCallback's best model, with its normalisation),
``eval/evaluations.npz`` and TensorBoard logs under ``tb/`` when tensorboard is installed.
``--resume`` loads ``DIR/model.zip`` (and its normalisation) and trains ``--timesteps`` more.
``--init-from RUN_OR_CHECKPOINT`` starts a new run from another run's weights and observation
statistics (a curriculum, e.g. random worlds first, then the maze); ``config.json`` records
the source and its own config under ``init_from``.
"""

from __future__ import annotations

import argparse
import ast
import json
import os
import platform
import shlex
import sys
import time
from pathlib import Path
from typing import Any

import yaml

DEFAULT_HYPERPARAMS = Path(__file__).resolve().parent / "hyperparams" / "ppo.yml"

# Keys of an rl-zoo3 entry that configure the run rather than the PPO constructor.
_RUN_KEYS = (
    "n_envs",
    "n_timesteps",
    "policy",
    "normalize",
    "env_kwargs",
    "monitor_kwargs",
    "env_wrapper",
    "callback",
    "frame_stack",
    "normalize_kwargs",
)


def parse_env_kwargs(items: list[str] | None, flag: str = "--env-kwargs") -> dict[str, Any]:
    """Parse ``KEY=VALUE`` strings: VALUE as a Python literal, else as a plain string.

    Raises ``ValueError`` naming ``flag`` for an item without ``=`` or with an
    empty or non-identifier key.
    """
    out: dict[str, Any] = {}
    for item in items or []:
        if "=" not in item:
            raise ValueError(f"{flag}: expected KEY=VALUE, got {item!r}")
        key, value = item.split("=", 1)
        key = key.strip()
        if not key.isidentifier():
            raise ValueError(f"{flag}: {key!r} in {item!r} is not a valid keyword name")
        try:
            out[key] = ast.literal_eval(value)
        except (ValueError, SyntaxError):
            # A bare word such as `random` or `maze` is meant as a string.
            out[key] = value
    return out


def canonical_env_id(env_id: str) -> str:
    """``envs:PushOrient-v0`` -> ``PushOrient-v0`` (the hyperparameter key and config id)."""
    return env_id.split(":", 1)[1] if ":" in env_id else env_id


def check_env_id(env_id: str) -> str:
    """Return the canonical id, or raise ``ValueError`` naming ``--env`` if it is unknown."""
    import gymnasium as gym

    import envs  # noqa: F401  (registers the ids)

    cid = canonical_env_id(env_id)
    if cid not in gym.registry:
        known = sorted(k for k in gym.registry if k.startswith(("PushOrient", "NHUnicycle")))
        raise ValueError(f"--env: unknown environment id {env_id!r}; this package provides {known}")
    return cid


def load_hyperparams(env_id: str, env_kwargs: dict | None = None, variant: str | None = None,
                     path: str | os.PathLike = DEFAULT_HYPERPARAMS) -> tuple[str, dict]:
    """Return ``(key, entry)`` from an rl-zoo3 style YAML file (see the module docstring)."""
    with open(path) as f:
        table = yaml.safe_load(f) or {}
    env_id = canonical_env_id(env_id)
    if variant is not None:
        key = f"{env_id}/{variant}"
        if key not in table:
            variants = sorted(k.split("/", 1)[1] for k in table if k.startswith(env_id + "/"))
            raise ValueError(f"--variant: no entry {key!r} in {path}; variants of {env_id}: {variants}")
        return key, dict(table[key])
    # The entry agreeing with most of the given kwargs and contradicting none; ties go to
    # the env id's own entry (so `part=random` picks PushOrient-v0/random).
    given = env_kwargs or {}
    best, best_score = None, -1
    for key in [env_id] + sorted(k for k in table if k.startswith(env_id + "/")):
        if key not in table:
            continue
        vk = table[key].get("env_kwargs") or {}
        if any(k in vk and vk[k] != v for k, v in given.items()):
            continue
        score = sum(1 for k in given if k in vk)
        if score > best_score:
            best, best_score = key, score
    if best is None and env_id in table:
        best = env_id
    if best is not None:
        return best, dict(table[best])
    raise ValueError(f"--env: no hyperparameters for {env_id!r} in {path}")


def linear_schedule(initial: float):
    """rl-zoo3's ``lin_X``: X at the start of training, falling linearly to 0."""

    def schedule(progress_remaining: float) -> float:
        return progress_remaining * initial

    schedule.initial = initial  # for config.json
    return schedule


def _eval_expr(text: str):
    """rl-zoo3 evaluates ``policy_kwargs`` strings; we allow only dicts of literals, torch.nn
    and this module's feature extractors."""
    import torch.nn as nn

    import importlib

    # from the importable module, also under `python -m training.train` (where this one is
    # __main__), so that saved models refer to training.train.CircularPushFeatures
    home = importlib.import_module("training.train")
    names = {"dict": dict, "nn": nn, "list": list, "tuple": tuple,
             "CircularPushFeatures": home.circular_push_features_class()}
    tree = ast.parse(text, mode="eval")
    for node in ast.walk(tree):
        if isinstance(node, ast.Name) and node.id not in (*names, "True", "False", "None"):
            raise ValueError(f"hyperparams: name {node.id!r} not allowed in {text!r}")
    return eval(compile(tree, "<hyperparams>", "eval"), {"__builtins__": {}}, names)


_CIRCULAR = None


def circular_push_features_class():
    """``CircularPushFeatures``: a features extractor for PushOrient-v0 that sees the world frame.

    The observation holds the belief ``b`` over world orientations and the part's potential
    ``r`` over part-frame angles, on the same ``n_bins`` grid. A part at orientation
    ``theta_j`` presents ``r(psi - theta_j)`` at world angle ``psi``, so the belief-weighted
    circular convolution ``m = (b * r) / |b|`` (via FFT) is the potential seen in the world
    frame, averaged over the possible orientations. Circular 1-D convolutions over
    ``[b, m]`` then give features that rotate with the world, as push directions do; the
    MLP heads on top map them to the push angles. Built lazily so that importing this
    module needs no torch.
    """
    global _CIRCULAR
    if _CIRCULAR is not None:
        return _CIRCULAR
    import torch
    import torch.nn as nn
    from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

    class CircularPushFeatures(BaseFeaturesExtractor):
        def __init__(self, observation_space, channels: int = 16, layers: int = 3, kernel: int = 9):
            n = observation_space.shape[0] // 2
            super().__init__(observation_space, features_dim=channels * n)
            self.n = n
            mods, c_in = [], 2
            for _ in range(layers):
                mods += [nn.Conv1d(c_in, channels, kernel, padding=kernel // 2, padding_mode="circular"), nn.ReLU()]
                c_in = channels
            self.net = nn.Sequential(*mods)

        def forward(self, obs):
            b, r = obs[:, : self.n], obs[:, self.n:]
            m = torch.fft.irfft(torch.fft.rfft(b) * torch.fft.rfft(r), n=self.n)
            m = m / b.sum(dim=1, keepdim=True).clamp(min=1.0)
            return self.net(torch.stack([b, m], dim=1)).flatten(1)

    CircularPushFeatures.__module__ = "training.train"
    CircularPushFeatures.__qualname__ = "CircularPushFeatures"
    _CIRCULAR = CircularPushFeatures
    return _CIRCULAR


def __getattr__(name):
    # PPO.load unpickles the extractor as training.train.CircularPushFeatures
    if name == "CircularPushFeatures":
        return circular_push_features_class()
    raise AttributeError(name)


def ppo_kwargs(entry: dict) -> dict:
    """PPO constructor arguments of an rl-zoo3 entry (schedules and policy_kwargs resolved)."""
    kw = {k: v for k, v in entry.items() if k not in _RUN_KEYS}
    for name in ("learning_rate", "clip_range"):
        v = kw.get(name)
        if isinstance(v, str):
            if not v.startswith("lin_"):
                raise ValueError(f"hyperparams: {name}={v!r}: only floats or 'lin_X' are understood")
            kw[name] = linear_schedule(float(v[4:]))
    if isinstance(kw.get("policy_kwargs"), str):
        kw["policy_kwargs"] = _eval_expr(kw["policy_kwargs"])
    return kw


def normalize_kwargs(entry: dict) -> dict | None:
    """VecNormalize kwargs of an entry (``normalize: true`` or a dict string), or None."""
    norm = entry.get("normalize", False)
    if isinstance(norm, str):
        norm = _eval_expr(norm)
    if norm is True:
        return {}
    if isinstance(norm, dict):
        return dict(norm)
    return None


def versions() -> dict[str, str]:
    import gymnasium
    import numpy
    import stable_baselines3
    import torch

    out = {"python": platform.python_version(), "numpy": numpy.__version__, "torch": torch.__version__,
           "stable_baselines3": stable_baselines3.__version__, "gymnasium": gymnasium.__version__}
    try:
        from importlib.metadata import version

        out["manip_uncertainty_gym"] = version("manip-uncertainty-gym")
    except Exception:  # not installed as a distribution (e.g. running from a checkout)
        pass
    return out


def make_vec(env_id: str, env_kwargs: dict, n_envs: int, seed: int, vec_env: str = "auto"):
    """Monitor-wrapped vector env; ``envs:ID`` so that subprocess workers register the ids."""
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    if vec_env == "auto":
        # Worker processes pay only when there are spare cores for them; on a 2-core machine
        # the IPC costs more than these cheap envs' steps.
        vec_env = "subproc" if n_envs > 1 and (os.cpu_count() or 1) >= 4 else "dummy"
    cls = SubprocVecEnv if vec_env == "subproc" else DummyVecEnv
    return make_vec_env(f"envs:{canonical_env_id(env_id)}", n_envs=n_envs, seed=seed, env_kwargs=env_kwargs,
                        vec_env_cls=cls, monitor_kwargs={"info_keywords": ("is_success",)})


def _jsonable(obj):
    if callable(obj) and hasattr(obj, "initial"):
        return f"lin_{obj.initial}"
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, (str, int, float, bool)) or obj is None:
        return obj
    if hasattr(obj, "item"):
        return obj.item()
    return repr(obj)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m training.train", description=__doc__.split("\n\n")[0])
    p.add_argument("--env", required=True, help="environment id, e.g. PushOrient-v0 or NHUnicycle-v0")
    p.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE",
                   help="env kwargs (Python literals; bare words are strings); override the YAML's")
    p.add_argument("--timesteps", type=int, default=None, help="timesteps to train (default: YAML n_timesteps)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--n-envs", type=int, default=None, help="parallel envs (default: YAML n_envs)")
    p.add_argument("--out", default=None, help="run directory (default runs/<env>_<variant>_s<seed>)")
    p.add_argument("--resume", action="store_true", help="continue the run saved in --out")
    p.add_argument("--init-from", default=None, metavar="RUN_OR_CHECKPOINT",
                   help="curriculum: start from another run's weights (its folder or a checkpoint .zip)")
    p.add_argument("--variant", default=None, help="hyperparameter variant (YAML key ENV_ID/VARIANT)")
    p.add_argument("--conf-file", default=str(DEFAULT_HYPERPARAMS), help="rl-zoo3 style YAML file")
    p.add_argument("--hyperparams", nargs="*", default=[], metavar="KEY=VALUE",
                   help="override entries of the YAML entry (as rl-zoo3's --hyperparams), e.g. ent_coef=0.0")
    p.add_argument("--eval-freq", type=int, default=None, help="evaluate every this many timesteps")
    p.add_argument("--eval-episodes", type=int, default=50)
    p.add_argument("--checkpoint-freq", type=int, default=None, help="checkpoint every this many timesteps")
    p.add_argument("--stop-at", type=int, default=None,
                   help="stop after this many timesteps while keeping --timesteps' schedules (reproduces a checkpoint)")
    p.add_argument("--vec-env", choices=("auto", "dummy", "subproc"), default="auto")
    p.add_argument("--threads", type=int, default=1, help="torch threads (default 1: cores are shared)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--quiet", action="store_true", help="no SB3 log table")
    return p


def _fail(parser: argparse.ArgumentParser, exc: Exception):
    parser.error(str(exc))  # prints usage + message, exits with status 2


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    argv_list = list(sys.argv[1:] if argv is None else argv)
    command = "python -m training.train " + " ".join(shlex.quote(a) for a in argv_list)

    try:
        env_id = check_env_id(args.env)
        cli_kwargs = parse_env_kwargs(args.env_kwargs)
        prev_cfg = Path(args.out or "", "config.json") if args.out else None
        if args.resume and not cli_kwargs and prev_cfg is not None and prev_cfg.is_file():
            # resuming without --env-kwargs: the run's own env
            cli_kwargs = dict(json.loads(prev_cfg.read_text()).get("env_kwargs") or {})
        key, entry = load_hyperparams(env_id, cli_kwargs, args.variant, args.conf_file)
        for k, v in parse_env_kwargs(args.hyperparams, "--hyperparams").items():
            entry[k] = v
        env_kwargs = {**(entry.get("env_kwargs") or {}), **cli_kwargs}
        kw = ppo_kwargs(entry)
        norm_kw = normalize_kwargs(entry)
        if args.timesteps is not None and args.timesteps <= 0:
            raise ValueError(f"--timesteps must be positive, got {args.timesteps}")
        if args.n_envs is not None and args.n_envs <= 0:
            raise ValueError(f"--n-envs must be positive, got {args.n_envs}")
        out = Path(args.out or f"runs/{key.replace('/', '_')}_s{args.seed}")
        if args.resume and not (out / "model.zip").is_file():
            raise ValueError(f"--resume: no model to resume at {out / 'model.zip'}")
        if args.resume and args.init_from:
            raise ValueError("--init-from: cannot be combined with --resume")
        init = resolve_init(args.init_from) if args.init_from else None
        # Fail on bad env kwargs here, with the env's own message, not inside a worker.
        import gymnasium as gym

        gym.make(env_id, **env_kwargs).close()
    except (ValueError, TypeError) as exc:
        _fail(parser, exc)

    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import (
        CallbackList,
        CheckpointCallback,
        EvalCallback,
    )
    from stable_baselines3.common.utils import set_random_seed
    from stable_baselines3.common.vec_env import VecNormalize

    torch.set_num_threads(max(1, args.threads))
    n_envs = args.n_envs or int(entry.get("n_envs", 1))
    timesteps = args.timesteps or int(float(entry.get("n_timesteps", 100_000)))
    out.mkdir(parents=True, exist_ok=True)
    set_random_seed(args.seed)

    venv = make_vec(env_id, env_kwargs, n_envs, args.seed, args.vec_env)
    # Evaluation on other seeds than training, so eval/success_rate is on unseen episodes.
    eval_env = make_vec(env_id, env_kwargs, 1, args.seed + 10_000, "dummy")
    if norm_kw is not None:
        if args.resume and (out / "vecnormalize.pkl").is_file():
            venv = VecNormalize.load(str(out / "vecnormalize.pkl"), venv)
            venv.training = True
        else:
            venv = VecNormalize(venv, **norm_kw)
        eval_env = VecNormalize(eval_env, training=False, norm_reward=False,
                                **{k: v for k, v in norm_kw.items() if k not in ("norm_reward", "training")})

    try:
        import tensorboard  # noqa: F401

        tb_log = str(out / "tb")
    except ImportError:
        tb_log = None
        if not args.quiet:
            print("tensorboard is not installed: no TensorBoard logs (pip install tensorboard)")

    config_path = out / "config.json"
    previous = json.loads(config_path.read_text()) if args.resume and config_path.is_file() else None
    if args.resume:
        model = PPO.load(str(out / "model.zip"), env=venv, tensorboard_log=tb_log, device="cpu")
        model.set_random_seed(args.seed + int(model.num_timesteps))
    else:
        policy = entry.get("policy", "MlpPolicy")
        model = PPO(policy, venv, seed=args.seed, verbose=0 if args.quiet else 1, tensorboard_log=tb_log,
                    device="cpu", **kw)
        if init is not None:
            # Curriculum: start from another run's weights (and observation statistics).
            src = PPO.load(str(init["model"]), device="cpu")
            if src.observation_space != venv.observation_space or src.action_space != venv.action_space:
                raise SystemExit(f"--init-from: {init['model']} has other spaces than {env_id} {env_kwargs}")
            model.policy.load_state_dict(src.policy.state_dict())
            if isinstance(venv, VecNormalize) and init["vecnormalize"] is not None:
                import pickle

                with open(init["vecnormalize"], "rb") as f:
                    src_norm = pickle.load(f)
                for name in ("obs_rms", "ret_rms"):  # obs_rms exists only with norm_obs
                    if name in src_norm.__dict__ and name in venv.__dict__:
                        setattr(venv, name, src_norm.__dict__[name])

    eval_freq = args.eval_freq or max(timesteps // 20, min(1000, timesteps))
    ckpt_freq = args.checkpoint_freq or max(timesteps // 5, min(1000, timesteps))
    best_dir = out / "best"

    class _SaveNormOnBest(CheckpointCallback):
        """Saves the VecNormalize statistics beside the EvalCallback's best model."""

        def _on_step(self) -> bool:
            if isinstance(venv, VecNormalize):
                best_dir.mkdir(parents=True, exist_ok=True)
                venv.save(str(best_dir / "vecnormalize.pkl"))
            return True

    # eval_freq and save_freq count calls of the vector env, i.e. timesteps / n_envs.
    eval_cb = EvalCallback(eval_env, n_eval_episodes=args.eval_episodes, eval_freq=max(eval_freq // n_envs, 1),
                           best_model_save_path=str(best_dir), log_path=str(out / "eval"), deterministic=True,
                           verbose=0 if args.quiet else 1,
                           callback_on_new_best=_SaveNormOnBest(save_freq=1, save_path=str(best_dir)))
    ckpt_cb = CheckpointCallback(save_freq=max(ckpt_freq // n_envs, 1), save_path=str(out / "checkpoints"),
                                 name_prefix="model", save_vecnormalize=norm_kw is not None)
    progress = not args.no_progress
    if progress:
        try:
            import rich  # noqa: F401
            import tqdm  # noqa: F401
        except ImportError:
            progress = False

    runs = list((previous or {}).get("runs", []))
    this_run = {"command": command, "timesteps": timesteps, "stop_at": args.stop_at, "wall_time_s": 0.0,
                "finished": None}
    runs.append(this_run)

    def write_config(status: str) -> None:
        config = {
            "env_id": env_id,
            "env_kwargs": _jsonable(env_kwargs),
            "hyperparams_key": key,
            "hyperparams": _jsonable(entry),
            "normalize": norm_kw is not None,
            "seed": args.seed,
            "timesteps": int(model.num_timesteps),
            "n_envs": n_envs,
            "wall_time_s": round(sum(r["wall_time_s"] for r in runs), 1),
            "versions": versions(),
            "command": (previous or {}).get("command", command),
            "runs": runs,
            "init_from": (previous or {}).get("init_from") or (None if init is None else {
                "path": str(args.init_from), "timesteps": init["timesteps"], "config": init["config"]}),
            "status": status,
            "last_eval_success_rate": _last_success(out / "eval" / "evaluations.npz"),
        }
        config_path.write_text(json.dumps(config, indent=2) + "\n")

    # Written first too, so that a run stopped early still documents its checkpoints.
    write_config("running")
    callbacks = [eval_cb, ckpt_cb]
    if args.stop_at is not None:
        callbacks.append(_StopAt(args.stop_at))
    t0 = time.time()
    model.learn(total_timesteps=timesteps, callback=CallbackList(callbacks), progress_bar=progress,
                reset_num_timesteps=not args.resume, tb_log_name="PPO")
    this_run["wall_time_s"] = round(time.time() - t0, 1)
    this_run["finished"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())

    model.save(str(out / "model.zip"))
    if isinstance(venv, VecNormalize):
        venv.save(str(out / "vecnormalize.pkl"))
    write_config("done")
    venv.close()
    eval_env.close()
    print(f"saved {out / 'model.zip'} after {model.num_timesteps} timesteps ({this_run['wall_time_s']:.0f} s)")
    return 0


def resolve_init(path: str) -> dict:
    """``--init-from``: a run folder (its model.zip) or a checkpoint ``.../model_N_steps.zip``."""
    p = Path(path)
    if p.is_dir():
        model, norm, cfg_path = p / "model.zip", p / "vecnormalize.pkl", p / "config.json"
    else:
        model = p
        stem = p.name[: -len(".zip")] if p.name.endswith(".zip") else p.name
        norm = p.parent / stem.replace("model_", "model_vecnormalize_", 1)
        norm = norm.with_name(norm.name + ".pkl")
        cfg_path = p.parent.parent / "config.json"
    if not model.is_file():
        raise ValueError(f"--init-from: no model at {model}")
    cfg = json.loads(cfg_path.read_text()) if cfg_path.is_file() else None
    steps = None
    if not p.is_dir():
        digits = "".join(c for c in p.name if c.isdigit())
        steps = int(digits) if digits else None
    elif cfg is not None:
        steps = cfg.get("timesteps")
    return {"model": model, "vecnormalize": norm if norm.is_file() else None, "config": cfg, "timesteps": steps}


def _StopAt(n: int):
    """A callback that ends training once ``n`` timesteps are done (the schedules still span
    ``--timesteps``, so a shipped mid-run checkpoint can be reproduced exactly)."""
    from stable_baselines3.common.callbacks import BaseCallback

    class StopAt(BaseCallback):
        def _on_step(self) -> bool:
            return self.num_timesteps < n

    return StopAt()


def _last_success(path: Path):
    try:
        import numpy as np

        data = np.load(path)
        return float(np.mean(data["successes"][-1]))
    except Exception:
        return None


if __name__ == "__main__":
    sys.exit(main())
