"""Input checks shared by the analytic references.

Each raises ``ValueError`` naming the argument and the offending value, so that
a bad reference input is caught before it becomes a silent NaN.
"""

from __future__ import annotations

import numpy as np

STANDARD_GRAVITY = 9.81
"""m/s², the g that docs/physics.md's check values use; every function takes its own g."""


def as_finite(name: str, value) -> np.ndarray:
    """Return ``value`` as a float array, raising if any element is NaN or infinite."""
    array = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return array


def as_positive(name: str, value) -> np.ndarray:
    """Return ``value`` as a float array, raising unless every element is finite and > 0."""
    array = as_finite(name, value)
    if not np.all(array > 0):
        raise ValueError(f"{name} must be > 0, got {value!r}")
    return array


def as_nonnegative(name: str, value) -> np.ndarray:
    """Return ``value`` as a float array, raising unless every element is finite and >= 0."""
    array = as_finite(name, value)
    if not np.all(array >= 0):
        raise ValueError(f"{name} must be >= 0, got {value!r}")
    return array


def as_in_range(name: str, value, low: float, high: float, *, closed: str = "both") -> np.ndarray:
    """Return ``value`` as a float array, raising unless it lies in [low, high].

    ``closed`` is one of "both", "left", "right", "neither" and says which ends belong.
    """
    array = as_finite(name, value)
    above = array >= low if closed in ("both", "left") else array > low
    below = array <= high if closed in ("both", "right") else array < high
    if not np.all(above & below):
        left = "[" if closed in ("both", "left") else "("
        right = "]" if closed in ("both", "right") else ")"
        raise ValueError(f"{name} must lie in {left}{low}, {high}{right}, got {value!r}")
    return array


def scalar_or_array(result: np.ndarray):
    """Return a Python float for a 0-d result, the array otherwise."""
    return float(result) if np.ndim(result) == 0 else result


def as_scalar(name: str, array: np.ndarray) -> float:
    """Return a 0-d array as a float, raising ValueError naming ``name`` if it is not one."""
    if np.ndim(array) != 0:
        raise ValueError(f"{name} must be a scalar, got shape {np.shape(array)}")
    return float(array)
