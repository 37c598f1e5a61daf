"""Optional compiled kernels (numba), used when installed: ``pip install 'skpose[fast]'``.

The numpy/scikit-learn code paths are the reference; each kernel here computes
the same thing in the same order (tests check they agree exactly), so results
do not depend on whether numba is present. Set ``SKPOSE_DISABLE_NUMBA=1`` to
use the reference paths.
"""

from __future__ import annotations

import os

import numpy as np

__all__ = ["available", "leaf_rows", "leaf_mean"]

_KERNELS = None


def _build():
    import numba

    @numba.njit(cache=True, nogil=True)
    def rows_kernel(F, feature, threshold, left, right, roots, node_row, out):
        n, T = out.shape
        # tree-major: one tree's nodes stay in cache while every frame descends it
        for t in range(T):
            for i in range(n):
                node = roots[t]
                while left[node] != -1:
                    # float32 feature against the float64 threshold, as sklearn's Tree does
                    if F[i, feature[node]] <= threshold[node]:
                        node = left[node]
                    else:
                        node = right[node]
                out[i, t] = node_row[node]

    @numba.njit(cache=True, nogil=True)
    def mean_kernel(values, rows, out):
        n, T = rows.shape
        d = values.shape[1]
        for i in range(n):
            for k in range(d):
                out[i, k] = 0.0
            for t in range(T):
                r = rows[i, t]
                for k in range(d):
                    out[i, k] += values[r, k]
            for k in range(d):
                out[i, k] /= T

    return rows_kernel, mean_kernel


def available():
    """Whether the compiled kernels can be used (numba importable and not disabled)."""
    global _KERNELS
    if os.environ.get("SKPOSE_DISABLE_NUMBA"):
        return False
    if _KERNELS is None:
        try:
            _KERNELS = _build()
        except ImportError:
            _KERNELS = False
    return _KERNELS is not False


def leaf_rows(F32, stacked):
    """Table rows of the leaves reached, (n, T), by the compiled traversal."""
    feature, threshold, left, right, roots, node_row = stacked
    out = np.empty((F32.shape[0], roots.shape[0]), dtype=np.intp)
    _KERNELS[0](F32, feature, threshold, left, right, roots, node_row, out)
    return out


def leaf_mean(values, rows):
    """Mean of the gathered leaf values over trees, accumulated tree by tree in float64."""
    out = np.empty((rows.shape[0], values.shape[1]))
    _KERNELS[1](values, rows, out)
    return out
