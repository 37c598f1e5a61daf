"""Compact pickling of regression forests: leaf values only.

A fitted regression tree stores a value for every node, but predictions use
the leaves alone; for mean-valued criteria an internal node's value is the
sample-weighted mean of its children's, so it can be rebuilt on load. Leaving
internal values out roughly halves a multi-output forest's pickle. Leaves
(and so every prediction) come back bit for bit; rebuilt internal values may
differ from the originals in the last bits.
"""

from __future__ import annotations

import copy

import numpy as np
from sklearn.tree._tree import Tree

__all__ = ["compact_forest"]

# Criteria whose node value is the weighted mean of the node's targets.
_MEAN_CRITERIA = {"squared_error", "friedman_mse", "poisson"}


def _rebuild_tree(args, max_depth, node_count, nodes, leaf_values):
    n_outputs = args[2]
    values = np.zeros((node_count, n_outputs, leaf_values.shape[-1]))
    left, right = nodes["left_child"], nodes["right_child"]
    leaf = left == -1
    values[leaf] = leaf_values
    w = nodes["weighted_n_node_samples"]
    # scikit-learn numbers children after their parents: fill internal nodes backwards
    for i in np.flatnonzero(~leaf)[::-1]:
        l, r = left[i], right[i]
        values[i] = (w[l] * values[l] + w[r] * values[r]) / (w[l] + w[r])
    tree = Tree(*args)
    tree.__setstate__({"max_depth": max_depth, "node_count": node_count, "nodes": nodes, "values": values})
    return tree


class _LeafOnlyTree:
    """Stands in for a Tree while pickling; unpickles as the full Tree."""

    def __init__(self, tree):
        state = tree.__getstate__()
        self._args = (tree.n_features, np.asarray(tree.n_classes), tree.n_outputs)
        self._state = state

    def __reduce__(self):
        s = self._state
        leaf = s["nodes"]["left_child"] == -1
        return (_rebuild_tree, (self._args, s["max_depth"], s["node_count"], s["nodes"], s["values"][leaf]))


def compact_forest(forest):
    """A shallow copy of a fitted forest whose trees pickle without internal values.

    Returns the forest itself when its criterion is not mean-valued.
    """
    if getattr(forest, "criterion", None) not in _MEAN_CRITERIA or not hasattr(forest, "estimators_"):
        return forest
    light = copy.copy(forest)
    light.estimators_ = []
    for est in forest.estimators_:
        twin = copy.copy(est)
        twin.tree_ = _LeafOnlyTree(est.tree_)
        light.estimators_.append(twin)
    return light
