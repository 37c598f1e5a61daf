"""Compact saved state of OffsetForestRegressor: leaf values only, as plain arrays, same predictions."""

import pickle

import numpy as np

from helpers import toy_skeletons
from skpose import OffsetForestRegressor
from skpose._compact import compact_trees, supports_compaction

X, Y, _, _ = toy_skeletons(n_frames=40, n_sequences=4, random_state=6)


def test_pickle_is_smaller_than_the_plain_forest_and_predicts_the_same():
    model = OffsetForestRegressor(n_estimators=10, random_state=0).fit(X, Y)
    blob = pickle.dumps(model)
    assert len(blob) < 0.7 * len(pickle.dumps(model.forest_))
    loaded = pickle.loads(blob)
    np.testing.assert_array_equal(loaded.predict(X), model.predict(X))
    F = model.normalizer_.transform(X)
    np.testing.assert_array_equal(loaded.forest_.predict(F), model.forest_.predict(F))
    for a, b in zip(model.forest_.estimators_, loaded.forest_.estimators_):
        np.testing.assert_allclose(b.tree_.value, a.tree_.value, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(loaded.feature_importances_, model.feature_importances_)


def test_pickling_leaves_the_model_untouched():
    model = OffsetForestRegressor(n_estimators=3, random_state=0).fit(X, Y)
    before = model.predict(X)
    pickle.dumps(model)
    assert hasattr(model, "leaf_table_")
    assert type(model.forest_.estimators_[0].tree_).__name__ == "Tree"
    np.testing.assert_array_equal(model.predict(X), before)


def test_median_criterion_keeps_full_trees():
    model = OffsetForestRegressor(n_estimators=2, criterion="absolute_error", random_state=0).fit(X[:60], Y[:60])
    loaded = pickle.loads(pickle.dumps(model))
    np.testing.assert_array_equal(loaded.predict(X), model.predict(X))


def test_scikit_learn_tree_state_is_the_layout_we_rebuild():
    """Fails when scikit-learn changes Tree's private state: compaction would silently stop."""
    model = OffsetForestRegressor(n_estimators=2, random_state=0).fit(X, Y)
    assert supports_compaction(model.forest_.estimators_[0].tree_)
    shell, trees = compact_trees(model.forest_)
    assert shell is not model.forest_ and len(trees) == 2
    assert not hasattr(model.__getstate__()["forest_"].estimators_[0], "tree_")
