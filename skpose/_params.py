"""Argument rules shared by skpose's public functions and estimators.

Public functions declare their arguments with scikit-learn's
``validate_params`` (as estimators do with ``_parameter_constraints``), so a
wrong type or range is refused with one message style everywhere:
"The 'frame_rate' parameter of make_swings must be a float in the range
(0.0, inf). Got 0 instead." What those rules cannot say -- a relation between
arguments, or the order inside a (low, high) pair -- is checked in the
function with :func:`check_pair`.
"""

from __future__ import annotations

import os
from numbers import Real

import numpy as np
from sklearn.utils._param_validation import Interval, validate_params

from ._skeleton import Skeleton

__all__ = ["SKELETON", "RANDOM_STATE", "PATH", "PAIR", "POSITIVE", "validate_args", "check_pair"]

#: A registered skeleton name or a Skeleton instance.
SKELETON = [str, Skeleton]
#: scikit-learn's random states, plus numpy Generators.
RANDOM_STATE = ["random_state", np.random.Generator]
#: A file path.
PATH = [str, os.PathLike]
#: One number, or a (low, high) pair (its order is checked by :func:`check_pair`).
PAIR = [Real, tuple, list]
#: A positive, finite number (rates, distances).
POSITIVE = [Interval(Real, 0, None, closed="neither")]


def validate_args(constraints):
    """Decorator: scikit-learn's ``validate_params`` with skpose's defaults.

    Nested calls (a public function calling another) skip re-validation.
    """
    return validate_params(constraints, prefer_skip_nested_validation=True)


def check_pair(value, name, low=-np.inf, high=np.inf):
    """A ``(lo, hi)`` pair, or one number meaning ``(v, v)``, inside ``[low, high]``."""
    if isinstance(value, Real) and not isinstance(value, bool):
        value = (value, value)
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a number or a (low, high) pair, got {value!r}.") from None
    if not (np.isfinite(lo) and np.isfinite(hi)) or lo > hi or lo < low or hi > high:
        raise ValueError(f"{name} must satisfy {low} <= low <= high <= {high}, got ({lo}, {hi}).")
    return lo, hi
