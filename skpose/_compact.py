"""Compact, checked saved state of regression forests: leaf values only, as plain arrays.

A fitted regression tree stores a value for every node, but predictions use
the leaves alone; for mean-valued criteria an internal node's value is the
sample-weighted mean of its children's, so it can be rebuilt on load. Leaving
internal values out roughly halves a multi-output forest's file. Leaves
(and so every prediction) come back bit for bit; rebuilt internal values may
differ from the originals in the last bits.

Each tree is saved as a dict of named numpy columns, not as scikit-learn's
``Tree``: a file then holds only arrays, which skops loads without trusting
``sklearn.tree._tree.Tree`` (whose node indices scikit-learn follows without
bounds checks, so a crafted file could crash the process), and
:func:`restore_trees` checks every index before it builds a ``Tree`` again.
Named columns also survive a change of scikit-learn's node layout.
"""

from __future__ import annotations

import copy

import numpy as np
from sklearn.tree._tree import NODE_DTYPE, Tree

__all__ = ["check_tree_nodes", "compact_trees", "restore_trees", "supports_compaction"]

# Criteria whose node value is the weighted mean of the node's targets.
_MEAN_CRITERIA = {"squared_error", "friedman_mse", "poisson"}
# What this module reads of scikit-learn's private Tree state (Tree.__getstate__
# and __setstate__); any other layout is saved in full.
_STATE_KEYS = {"max_depth", "node_count", "nodes", "values"}
_NODE_FIELDS = {"left_child", "right_child", "feature", "weighted_n_node_samples"}
# Saved node columns (impurity too: feature_importances_ needs it).
_COLUMNS = ("left_child", "right_child", "feature", "threshold", "impurity", "n_node_samples",
            "weighted_n_node_samples", "missing_go_to_left")


def supports_compaction(tree):
    """Whether ``tree``'s private state has the layout this module rebuilds."""
    state = tree.__getstate__()
    fields = getattr(getattr(state.get("nodes"), "dtype", None), "names", None) or ()
    return _STATE_KEYS <= set(state) and _NODE_FIELDS <= set(fields)


def compact_trees(forest):
    """``(shell, trees)``: a shallow copy of ``forest`` whose members have no ``tree_``, and the trees.

    ``trees`` is a list of dicts of plain arrays. When the criterion is not
    mean-valued, or scikit-learn's Tree state is not the layout this module
    knows, the forest comes back unchanged with ``trees=None`` (a full save is
    always safe; ``tests/test_compact.py`` fails when that happens).
    """
    if getattr(forest, "criterion", None) not in _MEAN_CRITERIA or not hasattr(forest, "estimators_"):
        return forest, None
    if not supports_compaction(forest.estimators_[0].tree_):
        return forest, None
    shell = copy.copy(forest)
    shell.estimators_ = []
    trees = []
    for est in forest.estimators_:
        twin = copy.copy(est)
        tree = twin.__dict__.pop("tree_")
        state = tree.__getstate__()
        nodes = state["nodes"]
        leaf = nodes["left_child"] == -1
        trees.append({
            "n_features": int(tree.n_features),
            "n_outputs": int(tree.n_outputs),
            "max_depth": int(state["max_depth"]),
            "nodes": {name: np.ascontiguousarray(nodes[name]) for name in _COLUMNS if name in nodes.dtype.names},
            "leaf_values": np.ascontiguousarray(state["values"][leaf]),
        })
        shell.estimators_.append(twin)
    return shell, trees


def check_tree_nodes(left, right, feature, n_features, what="tree"):
    """Raise ValueError unless the node arrays describe a valid scikit-learn tree.

    Children are -1 together (a leaf) or both point forward to existing nodes
    (scikit-learn numbers children after their parents, so every descent
    ends), and split features are columns of the input: what scikit-learn's
    and skpose's traversals rely on without checking.
    """
    left, right, feature = (np.asarray(a) for a in (left, right, feature))
    n = left.shape[0]
    idx = np.arange(n)
    internal = left != -1
    ok = (
        n >= 1
        and left.ndim == right.ndim == feature.ndim == 1
        and right.shape[0] == n
        and feature.shape[0] == n
        and np.array_equal(~internal, right == -1)
        and bool(np.all((left[internal] > idx[internal]) & (left[internal] < n)))
        and bool(np.all((right[internal] > idx[internal]) & (right[internal] < n)))
        and bool(np.all((feature[internal] >= 0) & (feature[internal] < n_features)))
    )
    if not ok:
        raise ValueError(f"Corrupt model file: {what} has out-of-range node or feature indices.")


def _rebuild_values(nodes, leaf_values):
    """Node values from the leaves: internal nodes are weighted means of their children.

    Level by level, deepest first, each level in one vectorised step (a Python
    loop over nodes took half of a model's load time); every node gets the
    same arithmetic, so the same bits, as one at a time.
    """
    left, right = nodes["left_child"], nodes["right_child"]
    n = left.shape[0]
    leaf = left == -1
    values = np.zeros((n,) + leaf_values.shape[1:])
    values[leaf] = leaf_values
    w = nodes["weighted_n_node_samples"]
    levels, frontier = [], np.array([0])
    while frontier.size and len(levels) < n:  # at most n levels, even for a malformed tree
        inner = frontier[left[frontier] != -1]
        levels.append(inner)
        frontier = np.concatenate([left[inner], right[inner]])
    shape = (-1,) + (1,) * (values.ndim - 1)
    for ids in reversed(levels):
        a, b = left[ids], right[ids]
        wa, wb = w[a].reshape(shape), w[b].reshape(shape)
        values[ids] = (wa * values[a] + wb * values[b]) / (wa + wb)
    return values


def _tree_from_saved(saved, what):
    columns = saved["nodes"]
    n_features, n_outputs = int(saved["n_features"]), int(saved["n_outputs"])
    check_tree_nodes(columns["left_child"], columns["right_child"], columns["feature"], n_features, what)
    n_leaves = int(np.sum(np.asarray(columns["left_child"]) == -1))
    leaf_values = np.asarray(saved["leaf_values"], dtype=np.float64)
    if leaf_values.shape != (n_leaves, n_outputs, 1) or not np.all(np.isfinite(leaf_values)):
        raise ValueError(f"Corrupt model file: {what} has leaf values of shape {leaf_values.shape}.")
    nodes = np.zeros(len(columns["left_child"]), dtype=NODE_DTYPE)
    for name in _COLUMNS:
        if name in columns and name in NODE_DTYPE.names:
            nodes[name] = columns[name]
    tree = Tree(n_features, np.ones(n_outputs, dtype=np.intp), n_outputs)
    tree.__setstate__({"max_depth": int(saved["max_depth"]), "node_count": nodes.shape[0], "nodes": nodes,
                       "values": _rebuild_values(nodes, leaf_values)})
    return tree


def restore_trees(shell, trees):
    """Put the checked trees of :func:`compact_trees` back into the forest ``shell``, in place."""
    if len(trees) != len(shell.estimators_):
        raise ValueError(f"Corrupt model file: {len(trees)} trees for {len(shell.estimators_)} estimators.")
    n_features = getattr(shell, "n_features_in_", None)
    for k, (est, saved) in enumerate(zip(shell.estimators_, trees)):
        if n_features is not None and int(saved["n_features"]) != n_features:
            raise ValueError(f"Corrupt model file: tree {k} has {saved['n_features']} features, "
                             f"the forest {n_features}.")
        est.tree_ = _tree_from_saved(saved, f"tree {k}")
    return shell


def _rebuild_tree(args, max_depth, node_count, nodes, leaf_values):
    # Loads pickles written by skpose 0.1.0, whose trees pickled as a call of this function.
    tree = Tree(*args)
    tree.__setstate__({"max_depth": max_depth, "node_count": node_count, "nodes": nodes,
                       "values": _rebuild_values(nodes, leaf_values)})
    return tree
