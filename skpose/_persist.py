"""Model files others can load safely, with skops (``pip install 'skpose[skops]'``).

A pickle or joblib file runs code when it is loaded. A skops file holds data
and the names of the types to rebuild; :func:`load` refuses every type it was
not told to trust before it builds anything, and checks every decision tree
it built before the model is used (scikit-learn follows a tree's node indices
without bounds checks, so a crafted tree could crash the process).
See :doc:`/guide/persistence`.
"""

from __future__ import annotations

import numpy as np

from ._optional import require
from ._params import PATH, validate_args

__all__ = ["save", "load", "trusted_types"]


def _skops_io():
    return require("skops.io", "skops", "skpose.save and skpose.load")


def _type_name(t):
    return t if isinstance(t, str) else f"{t.__module__}.{t.__qualname__}"


def trusted_types():
    """The type names :func:`load` trusts beyond skops' own defaults.

    skops already trusts scikit-learn's estimators, numpy arrays and Python's
    containers. On top of them: skpose's estimators and :class:`Skeleton`
    (a validated value object); scikit-learn's cross-validation splitters (a
    ``cv`` parameter, plain numbers inside); and ``sklearn.tree._tree.Tree``,
    which skops leaves out because scikit-learn follows its node indices
    without bounds checks, and which :func:`load` therefore checks itself.
    skpose's private helpers (leaf tables, candidate sources) never reach a
    file: they are rebuilt on load.

    Returns
    -------
    names : list of str
        ``"module.QualName"``, as skops names types.

    Examples
    --------
    >>> import skpose
    >>> "skpose._forest.OffsetForestRegressor" in skpose.trusted_types()
    True
    """
    from sklearn import model_selection
    from sklearn.base import BaseEstimator
    from sklearn.model_selection._split import BaseCrossValidator, BaseShuffleSplit

    import skpose
    from skpose import baselines

    classes = {
        obj
        for module in (skpose, baselines)
        for obj in (getattr(module, name) for name in module.__all__)
        if isinstance(obj, type) and (issubclass(obj, BaseEstimator) or obj is skpose.Skeleton)
    }
    # the experimental Halving* searches raise on attribute access: not splitters anyway
    splitters = (getattr(model_selection, n) for n in model_selection.__all__ if not n.startswith("Halving"))
    classes |= {c for c in splitters if isinstance(c, type) and issubclass(c, (BaseCrossValidator, BaseShuffleSplit))}
    return sorted({_type_name(c) for c in classes} | {"sklearn.tree._tree.Tree"})


@validate_args({"model": [object], "path": PATH})
def save(model, path):
    """Save a model to a skops file, which :func:`load` opens without running code from it.

    Parameters
    ----------
    model : estimator
        Any skpose or scikit-learn model, fitted or not, or a Pipeline or
        meta-estimator of them.
    path : str or path-like
        Usually ending in ``.skops``.

    Examples
    --------
    >>> import os, tempfile
    >>> import skpose
    >>> from skpose.datasets import make_swings
    >>> data = make_swings(n_sequences=2, random_state=0)
    >>> model = skpose.OffsetForestRegressor(n_estimators=3, random_state=0).fit(data.X, data.y)
    >>> path = os.path.join(tempfile.mkdtemp(), "rfr.skops")
    >>> skpose.save(model, path)
    >>> bool((skpose.load(path).predict(data.X[:5]) == model.predict(data.X[:5])).all())
    True
    """
    _skops_io().dump(model, path)


@validate_args({"path": PATH, "trusted": [list, tuple, None]})
def load(path, trusted=None):
    """Load a model saved by :func:`save`, building only trusted types.

    Parameters
    ----------
    path : str or path-like
    trusted : list of str or type, default=None
        Further types to trust, e.g. your own estimator classes, as classes or
        by their ``"module.QualName"``. Name only types you know: skops rebuilds
        a trusted type from the file's data, and a function named here can be
        called. By default only skops' defaults (scikit-learn's estimators) and
        :func:`trusted_types` are trusted.

    Returns
    -------
    model : estimator

    Raises
    ------
    TypeError
        When the file holds a type that is not trusted; nothing is built.
    ValueError
        When a decision tree in the file has out-of-range node or feature
        indices, or does not fit its model.

    Examples
    --------
    See :func:`save`.
    """
    sio = _skops_io()
    allowed = trusted_types() + [_type_name(t) for t in (trusted or [])]
    unknown = sorted(set(sio.get_untrusted_types(file=path)) - set(allowed))
    if unknown:
        raise TypeError(
            f"{path} contains types that skpose does not trust: {unknown}. Load it only if you trust "
            f"where it comes from, naming them: skpose.load(path, trusted={unknown!r})."
        )
    model = sio.load(path, trusted=allowed)
    check_trees(model)
    return model


def check_trees(obj):
    """Raise ValueError if a scikit-learn tree reachable from ``obj`` has out-of-range indices.

    Walks containers and object attributes; a tree must also split on the
    columns its owner (a tree or forest estimator) validates inputs against.
    """
    from sklearn.tree._tree import Tree

    from ._compact import check_tree_nodes

    seen, stack = set(), [obj]
    while stack:
        item = stack.pop()
        if id(item) in seen or isinstance(item, (str, bytes, int, float, np.ndarray, np.generic, type(None))):
            continue
        seen.add(id(item))
        if isinstance(item, Tree):
            check_tree_nodes(item.children_left, item.children_right, item.feature, item.n_features)
            continue
        n_in = getattr(item, "n_features_in_", None) if hasattr(item, "__dict__") else None
        if n_in is not None:
            for member in [item, *getattr(item, "estimators_", [])]:
                tree = getattr(member, "tree_", None)
                if isinstance(tree, Tree) and tree.n_features != n_in:
                    raise ValueError(f"Corrupt model file: a tree of {tree.n_features} features in a model "
                                     f"of {n_in}.")
        if isinstance(item, dict):
            stack.extend(item.values())
        elif isinstance(item, (list, tuple, set, frozenset)):
            stack.extend(item)
        elif hasattr(item, "__dict__"):
            stack.extend(vars(item).values())
