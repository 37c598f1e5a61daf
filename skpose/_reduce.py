"""Per-frame reductions whose result does not depend on the batch.

numpy reduces the last axis of a C-contiguous array row by row with one fixed
summation order, but a strided or transposed layout (which fancy indexing and
broadcasting can produce) may be summed in another order. Making the array
contiguous first gives every frame the same bits alone (streaming) as in a
batch.
"""

import numpy as np

__all__ = ["row_sum", "row_mean"]


def row_sum(a):
    """Sum over the last axis, layout-independent."""
    return np.add.reduce(np.ascontiguousarray(a), axis=-1)


def row_mean(a):
    """Mean over the last axis, layout-independent."""
    return row_sum(a) / a.shape[-1]

