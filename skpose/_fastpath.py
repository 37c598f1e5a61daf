"""Optional compiled kernels (numba), used when installed: ``pip install 'skpose[fast]'``.

The numpy/scikit-learn code paths are the reference. The tree kernels reach
the same leaves and accumulate in the same order, so they agree bit for bit;
the compiled minimiser runs the same algorithm as :mod:`skpose._energy` with
direct (not Gram) distances and reassociated (vectorised) sums, so it agrees
to rounding, about 1e-15 m (tests check both). A
model uses one path for every frame, so ``stream()`` still equals
``predict``. Set ``SKPOSE_DISABLE_NUMBA=1`` to use the reference paths.
"""

from __future__ import annotations

import os
import warnings

import numpy as np

__all__ = ["available", "energy_available", "leaf_rows", "leaf_mean", "minimize_frames"]

_KERNELS = None  # skpose._kernels once imported; False when numba is missing or unusable


def _kernels():
    """The compiled kernels module, or None (numba missing or ``SKPOSE_DISABLE_NUMBA`` set)."""
    global _KERNELS
    if os.environ.get("SKPOSE_DISABLE_NUMBA"):
        return None
    if _KERNELS is None:
        try:
            from . import _kernels as module
        except ImportError:
            module = False
        except RuntimeError as exc:
            # numba raises this while decorating when it has nowhere to write its cache
            # (read-only package directory and no writable user cache directory)
            warnings.warn(
                f"skpose's compiled kernels are off ({exc}); set NUMBA_CACHE_DIR to a writable "
                "directory to use them.",
                UserWarning,
                stacklevel=3,
            )
            module = False
        _KERNELS = module
    return _KERNELS or None


def available():
    """Whether the compiled kernels can be used (numba importable and not disabled)."""
    return _kernels() is not None


def energy_available():
    """Whether the compiled minimiser can be used."""
    return available()


def leaf_rows(F32, stacked):
    """Table rows of the leaves reached, (n, T), by the compiled traversal."""
    feature, threshold, left, right, roots, node_row = stacked
    out = np.empty((F32.shape[0], roots.shape[0]), dtype=np.intp)
    _kernels().tree_rows(F32, feature, threshold, left, right, roots, node_row, out)
    return out


def leaf_mean(values, rows):
    """Mean of the gathered leaf values over trees, accumulated tree by tree in float64."""
    out = np.empty((rows.shape[0], values.shape[1]))
    _kernels().tree_mean(values, rows, out)
    return out


# the kernel reads its bounds only when it has some: any 2-D float64 array will do
_NO_BOUNDS = np.zeros((1, 1))


def _per_frame(bound, n, d):
    """A bound (scalar, per column (d,) or per frame and column (n, d)) as an (n, d) array."""
    bound = np.asarray(bound, dtype=np.float64)
    if bound.ndim == 2:
        return np.ascontiguousarray(bound)
    out = np.empty((n, d))
    out[...] = bound
    return out


def minimize_frames(C, inv_s2, prior, alpha, bounds, tol, max_iter, *, starts, keep, merge, grid_step, grid_cap,
                    n_seeds):
    """Compiled twin of :func:`skpose._energy.minimize_frames` (same algorithm, per frame).

    The search constants (``keep`` ... ``n_seeds``) come from :mod:`skpose._energy`,
    their one source; call that module's ``minimize_frames`` rather than this.
    """
    if not energy_available():
        raise RuntimeError("the compiled minimiser needs numba: pip install 'skpose[fast]'")
    n, K, d = C.shape
    out = np.empty((n, d))
    has_prior = prior is not None
    has_bounds = bounds is not None
    if has_bounds:
        lo, hi = _per_frame(bounds[0], n, d), _per_frame(bounds[1], n, d)
    else:
        lo = hi = _NO_BOUNDS
    _kernels().minimize(
        np.ascontiguousarray(C), np.ascontiguousarray(inv_s2, dtype=np.float64),
        np.ascontiguousarray(prior) if has_prior else np.zeros((n, d)), has_prior, float(alpha),
        lo, hi, has_bounds, float(tol), int(max_iter), starts == "all", int(keep), float(merge),
        float(grid_step), int(grid_cap), int(n_seeds), out,
    )
    return out
