"""Per-frame reductions whose result does not depend on the batch.

numpy reduces the last axis of a C-contiguous array row by row with one fixed
summation order, but a strided or transposed layout (which fancy indexing and
broadcasting can produce) may be summed in another order. Making the array
contiguous first gives every frame the same bits alone (streaming) as in a
batch.
"""

import numpy as np

__all__ = ["row_sum", "row_mean", "row_norm"]


def row_sum(a):
    """Sum over the last axis, layout-independent."""
    return np.add.reduce(np.ascontiguousarray(a), axis=-1)


def row_mean(a):
    """Mean over the last axis, layout-independent."""
    return row_sum(a) / a.shape[-1]



def row_norm(a):
    """Euclidean length over a short last axis (3-D vectors), components added in order.

    The sum is written out component by component: the same order for any
    layout and batch size, and on (n, J, 3) arrays several times faster than
    numpy's reduction over an axis of three.
    """
    total = a[..., 0] * a[..., 0]
    for k in range(1, a.shape[-1]):
        total += a[..., k] * a[..., k]
    return np.sqrt(total)
