"""Angles: the one home for the constant 2*pi and the two wrapping conventions.

Two ranges are in use, each where the lecture's model asks for it:

- ``[0, 2*pi)`` for part orientations and push directions (the radius function, the push
  function and Goldberg's intervals live on the circle read from 0);
- ``(-pi, pi]`` for headings and heading errors of the unicycle (a signed turn).

Each comes as a numpy function that takes scalars or arrays, and as a plain-float twin for
the environments' step paths, where numpy's call overhead dominates a scalar; and as compiled
twins for the kernels (``wrap_pi_kernel``, ``wrap_2pi_kernel``, ``mod_2pi_kernel``).
"""

from __future__ import annotations

import math

import numpy as np

from envs.common.jit import njit

__all__ = [
    "TWO_PI",
    "wrap_2pi",
    "wrap_pi",
    "wrap_2pi_float",
    "wrap_pi_float",
    "wrap_pi_kernel",
    "wrap_2pi_kernel",
    "mod_2pi_kernel",
    "angle_diff",
]

TWO_PI = 2.0 * math.pi


def wrap_2pi(a):
    """Angle(s) reduced to ``[0, 2*pi)``; a float for a scalar, an array for an array."""
    out = np.mod(a, TWO_PI)
    # np.mod can return exactly 2*pi for tiny negative inputs.
    if np.ndim(out):
        return np.where(out >= TWO_PI, 0.0, out)
    return 0.0 if out >= TWO_PI else float(out)


def wrap_pi(a):
    """Angle(s) reduced to ``(-pi, pi]``; a float for a scalar, an array for an array."""
    w = np.pi - np.mod(np.pi - np.asarray(a, dtype=float), TWO_PI)
    return float(w) if np.ndim(w) == 0 else w


def wrap_2pi_float(a: float) -> float:
    """``wrap_2pi`` on one plain float."""
    out = a % TWO_PI
    return 0.0 if out >= TWO_PI else out


def wrap_pi_float(a: float) -> float:
    """``wrap_pi`` on one plain float."""
    w = math.pi - math.fmod(math.pi - a, TWO_PI)
    return w - TWO_PI if w > math.pi else (w + TWO_PI if w <= -math.pi else w)


@njit
def wrap_pi_kernel(a):
    """``wrap_pi_float`` to the bit, compiled for the kernels (numba has no ``math.fmod``;
    ``np.fmod`` is the same C call). fmod returns ``x`` itself for ``0 <= x < 2 pi``, the usual
    case, where the call is skipped (NHP's search wraps up to four headings an expansion)."""
    x = math.pi - a
    w = math.pi - (x if 0.0 <= x < TWO_PI else np.fmod(x, TWO_PI))
    return w - TWO_PI if w > math.pi else (w + TWO_PI if w <= -math.pi else w)


@njit
def mod_2pi_kernel(x):
    """``x % TWO_PI`` as Python computes it, and ``np.mod(x, TWO_PI)``'s float (fmod, then the
    divisor's sign; ``-0.0`` comes out as ``0.0``), compiled for the kernels, without the libm
    call on the three ranges a push produces."""
    if 0.0 <= x < TWO_PI:
        return x + 0.0
    if TWO_PI <= x < 2.0 * TWO_PI:
        return x - TWO_PI  # exact (Sterbenz), as fmod is
    if -TWO_PI < x < 0.0:
        return x + TWO_PI  # fmod(x) = x, then Python adds the divisor
    return x % TWO_PI


@njit
def wrap_2pi_kernel(x):
    """``wrap_2pi_float`` to the bit, compiled: ``mod_2pi_kernel``, exactly 2*pi (from a tiny
    negative) to 0."""
    m = mod_2pi_kernel(x)
    return 0.0 if m >= TWO_PI else m


def angle_diff(a, b):
    """The signed difference ``a - b`` wrapped to ``(-pi, pi]``."""
    return wrap_pi(np.asarray(a, dtype=float) - np.asarray(b, dtype=float))
