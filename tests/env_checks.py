"""Shared test helpers: the env checkers, with any warning an error."""

import warnings

from gymnasium.utils.env_checker import check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env


def assert_checkers_pass(env, sb3: bool = True) -> None:
    """Gymnasium's ``check_env`` (and SB3's, stricter on types) pass on ``env`` without a warning."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)
        if sb3:
            sb3_check_env(env.unwrapped)
