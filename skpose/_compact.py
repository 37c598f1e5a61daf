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

__all__ = ["compact_forest", "supports_compaction"]

# Criteria whose node value is the weighted mean of the node's targets.
_MEAN_CRITERIA = {"squared_error", "friedman_mse", "poisson"}
# What this module reads of scikit-learn's private Tree state (Tree.__getstate__
# and __setstate__); any other layout is pickled in full.
_STATE_KEYS = {"max_depth", "node_count", "nodes", "values"}
_NODE_FIELDS = {"left_child", "right_child", "weighted_n_node_samples"}


def supports_compaction(tree):
    """Whether ``tree``'s private state has the layout this module rebuilds."""
    state = tree.__getstate__()
    fields = getattr(getattr(state.get("nodes"), "dtype", None), "names", None) or ()
    return _STATE_KEYS <= set(state) and _NODE_FIELDS <= set(fields)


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

    Returns the forest itself when its criterion is not mean-valued, or when
    scikit-learn's Tree state is not the layout this module knows (a full
    pickle is always safe; ``tests/test_compact.py`` fails when that happens).
    """
    if getattr(forest, "criterion", None) not in _MEAN_CRITERIA or not hasattr(forest, "estimators_"):
        return forest
    if not supports_compaction(forest.estimators_[0].tree_):
        return forest
    light = copy.copy(forest)
    light.estimators_ = []
    for est in forest.estimators_:
        twin = copy.copy(est)
        twin.tree_ = _LeafOnlyTree(est.tree_)
        light.estimators_.append(twin)
    return light
