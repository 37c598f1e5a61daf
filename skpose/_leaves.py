"""Leaf values of a fitted scikit-learn forest as one contiguous table.

Every tree's leaf means :math:`\\bar D^{(lf)}` (paper Sec. 3.3.2) are stacked
into a single ``(n_leaves_total, n_outputs)`` array built once after ``fit``,
so gathering all T candidates of many frames is one indexed read.
"""

from __future__ import annotations

import numpy as np

from . import _fastpath

__all__ = ["LeafTable"]

# Up to this many frames the compiled traversal (one call for all trees) wins;
# beyond it scikit-learn's per-tree Cython apply does, its nodes being packed
# structs. Both reach the same leaves. The compiled mean wins at every size
# (about 5x numpy's gather-and-add per tree); both add in the same order.
_COMPILED_MAX_ROWS = 64


def _stack(trees, node_rows):
    """All trees' node arrays end to end, child indices shifted to global ids."""
    offsets = np.cumsum([0] + [t.node_count for t in trees[:-1]])
    left = np.concatenate([np.where(t.children_left >= 0, t.children_left + o, -1) for t, o in zip(trees, offsets)])
    right = np.concatenate([np.where(t.children_right >= 0, t.children_right + o, -1) for t, o in zip(trees, offsets)])
    feature = np.concatenate([np.maximum(t.feature, 0) for t in trees]).astype(np.intp)
    threshold = np.concatenate([t.threshold for t in trees]).astype(np.float64)
    return (
        feature,
        threshold,
        left.astype(np.intp),
        right.astype(np.intp),
        offsets.astype(np.intp),
        np.concatenate(node_rows).astype(np.intp),
    )


class LeafTable:
    """Stacked leaf values of a fitted ``RandomForestRegressor``/``ExtraTreesRegressor``.

    Parameters
    ----------
    forest : fitted forest regressor
        Anything with ``estimators_`` whose members have a ``tree_``.
    dtype : numpy dtype, default=np.float32
        Storage type of the table.

    Attributes
    ----------
    values : ndarray of shape (n_leaves_total, n_outputs)
        Leaf predictions of all trees, tree after tree.
    n_trees : int
    n_outputs : int
    """

    def __init__(self, forest, dtype=np.float32):
        trees = [est.tree_ for est in forest.estimators_]
        node_rows, blocks, start = [], [], 0
        for tree in trees:
            is_leaf = tree.children_left == -1
            n_leaves = int(is_leaf.sum())
            rows = np.full(tree.node_count, -1, dtype=np.intp)
            rows[is_leaf] = np.arange(start, start + n_leaves)
            node_rows.append(rows)
            blocks.append(tree.value[is_leaf, :, 0])
            start += n_leaves
        self.values = np.ascontiguousarray(np.concatenate(blocks), dtype=dtype)
        self._stacked = _stack(trees, node_rows)
        self._forest = forest
        self._trees = trees
        self._node_rows = node_rows
        self.n_trees = len(trees)
        self.n_outputs = self.values.shape[1]

    def rows(self, features):
        """Table row of the leaf each frame reaches in each tree, shape (n, T)."""
        F = np.ascontiguousarray(features, dtype=np.float32)
        if F.shape[0] <= _COMPILED_MAX_ROWS and _fastpath.available():
            return _fastpath.leaf_rows(F, self._stacked)
        out = np.empty((F.shape[0], self.n_trees), dtype=np.intp)
        for t, (tree, node_rows) in enumerate(zip(self._trees, self._node_rows)):
            out[:, t] = node_rows[tree.apply(F)]
        return out

    def candidates(self, features):
        """Every tree's prediction for every frame, shape (n, T, n_outputs)."""
        return self.values[self.rows(features)]

    def mean(self, features):
        """Forest prediction (the mean over trees) in float64, shape (n, n_outputs)."""
        rows = self.rows(features)
        if _fastpath.available():
            return _fastpath.leaf_mean(self.values, rows)
        # Tree-by-tree accumulation: the same operations for one frame as for many,
        # so a streamed frame gets bit-identical output to a batch (and to the
        # compiled kernel, which adds in the same order).
        acc = np.zeros((rows.shape[0], self.n_outputs))
        for t in range(self.n_trees):
            acc += self.values[rows[:, t]]
        return acc / self.n_trees

    def __reduce__(self):
        # Derived from the trees: pickle the forest (stored once by pickle's memo when
        # the owner pickles it too) and rebuild the table on load.
        return (type(self), (self._forest, self.values.dtype))
