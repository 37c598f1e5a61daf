"""Model files: skops round trips, untrusted types and corrupt trees refused, 0.1.0 files still load.

The skops round trip of every estimator that takes skeleton rows is
``test_common.py::test_skeleton_api[*-skops_roundtrip]``; here are the others
(CascadeRegressor, TemporalSmoother, LogisticLinkRegressor) inside nested
models, what ``load`` refuses, and older files.
"""

import functools
import os
import sys
import warnings
from pathlib import Path

import joblib
import numpy as np
import pytest
from sklearn.base import BaseEstimator, TransformerMixin, clone
from sklearn.ensemble import RandomForestRegressor
from sklearn.exceptions import InconsistentVersionWarning
from sklearn.model_selection import GroupKFold
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import FunctionTransformer

import skpose
from helpers import toy_skeletons
from skpose import CascadeRegressor, OffsetForestRegressor, SkeletonNormalizer, TemporalSmoother

X, Y, TAGS, G = toy_skeletons(n_frames=20, n_sequences=3, random_state=0)
OLD_FILE = Path(__file__).parent / "data" / "skpose_0_1_0.joblib"


class Shift(TransformerMixin, BaseEstimator):
    """A user's own transformer: a type skpose.load does not know."""

    def fit(self, X, y=None):
        return self

    def transform(self, X):
        return np.asarray(X) + 0.0


def _out(model):
    return model.predict(X, groups=G) if hasattr(model, "stream") else model.predict(X)


def _tagger(n_trees=3):
    return make_pipeline(SkeletonNormalizer(), RandomForestRegressor(n_trees, min_samples_leaf=5, random_state=0))


@functools.cache
def _nested():
    k = skpose.KINECT20
    custom = skpose.Skeleton("k20_big", k.joint_names, k.parents, 1.1 * k.template, k.stable_joints)
    return {
        "custom skeleton": OffsetForestRegressor(3, skeleton=custom, random_state=0).fit(X, Y),
        "extra-trees": OffsetForestRegressor(3, ensemble="extra-trees", random_state=0).fit(X, Y),
        "rfrct, GroupKFold": TemporalSmoother(
            CascadeRegressor(OffsetForestRegressor(3, random_state=0), cv=GroupKFold(2)), bandwidth=1.0
        ).fit(X, Y, groups=G),
        "tag smoother": TemporalSmoother(_tagger(), bandwidth=0.03, bounds=(0.0, 1.0)).fit(X, TAGS, groups=G),
        "logistic link": skpose.baselines.LogisticLinkRegressor().fit(X, TAGS),
    }


@pytest.fixture
def skops():
    return pytest.importorskip("skops.io")


@pytest.mark.parametrize("name", ["custom skeleton", "extra-trees", "rfrct, GroupKFold", "tag smoother", "logistic link"])
def test_nested_models_round_trip_bit_for_bit(skops, tmp_path, name):
    model = _nested()[name]
    path = tmp_path / "model.skops"
    skpose.save(model, path)
    loaded = skpose.load(path)
    np.testing.assert_array_equal(_out(loaded), _out(model))
    # no private helper type reaches the file: only estimators, Skeleton, splitters, Tree
    assert set(skops.get_untrusted_types(file=path)) <= set(skpose.trusted_types())


def test_an_untrusted_pipeline_step_is_refused_unless_named(skops, tmp_path):
    path = tmp_path / "user.skops"
    skpose.save(make_pipeline(Shift(), OffsetForestRegressor(2, random_state=0)).fit(X, Y), path)
    with pytest.raises(TypeError, match=r"does not trust: \['test_persist.Shift'\].*trusted="):
        skpose.load(path)
    assert isinstance(skpose.load(path, trusted=[Shift])[0], Shift)


def test_a_function_in_the_file_is_refused(skops, tmp_path):
    path = tmp_path / "evil.skops"
    skpose.save(make_pipeline(FunctionTransformer(os.system), SkeletonNormalizer()), path)
    with pytest.raises(TypeError, match=f"does not trust: \\['{os.system.__module__}.system'\\]"):
        skpose.load(path)


def _corrupt(tree):
    state = tree.__getstate__()
    state["nodes"] = state["nodes"].copy()
    state["nodes"]["left_child"][0] = 10**9
    tree.__setstate__(state)


def test_a_corrupt_scikit_learn_tree_is_refused(skops, tmp_path):
    tagger = _tagger(2).fit(X, TAGS)
    _corrupt(tagger[-1].estimators_[0].tree_)
    path = tmp_path / "corrupt.skops"
    skpose.save(tagger, path)
    with pytest.raises(ValueError, match="Corrupt model file.*out-of-range"):
        skpose.load(path)


def test_a_corrupt_skpose_tree_is_refused(tmp_path):
    model = OffsetForestRegressor(2, random_state=0).fit(X, Y)
    state = model.__getstate__()
    state["_forest_trees"][1]["nodes"]["right_child"][0] = -5
    broken = object.__new__(OffsetForestRegressor)
    with pytest.raises(ValueError, match="tree 1 has out-of-range"):
        broken.__setstate__(state)


def test_files_of_skpose_0_1_0_still_load():
    # written by tests/data/make_skpose_0_1_0.py with skpose 0.1.0; refit here to compare
    sys.path.insert(0, str(OLD_FILE.parent))
    try:
        from make_skpose_0_1_0 import models
    finally:
        sys.path.pop(0)
    with warnings.catch_warnings():
        # the file's scikit-learn may differ from the one testing it (CI runs the oldest too)
        warnings.simplefilter("ignore", InconsistentVersionWarning)
        old = joblib.load(OLD_FILE)
    for name, fresh in models().items():
        np.testing.assert_array_equal(_out(old[name]), _out(fresh), err_msg=name)
    # parameters added since (verbose) take their defaults: the old model clones and refits
    assert clone(old["rfrct"]).get_params()["estimator__verbose"] == 0
    # ... except where the default would refit another model: 0.1.0 had one forest and kept every layer
    assert old["rfr"].get_params()["ensemble"] == "random-forest" and old["rfr"].forest_.bootstrap is True
    assert old["rfr"].get_params()["mirror"] is False
    assert clone(old["rfrct"]).get_params()["estimator__check_layers"] is False


def test_a_missing_skops_is_named_with_the_extra(monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "skops", None)
    monkeypatch.setitem(sys.modules, "skops.io", None)
    with pytest.raises(ImportError, match=r"needs the optional dependency 'skops': pip install 'skpose\[skops\]'"):
        skpose.save(OffsetForestRegressor(), tmp_path / "model.skops")
