"""Common checks over every public skpose estimator, found automatically.

Two layers:

* scikit-learn's own ``parametrize_with_checks``. Its synthetic data has 2-10
  columns, which is no skeleton row (skpose needs 3 J or 4 J columns), so the
  checks that fit on such data are expected failures, each with its reason
  and the skeleton-data twin below that tests the same property.
* ``test_skeleton_api``: the same properties on skeleton rows.
"""

from __future__ import annotations

import inspect
import io
import os
import pickle
import tempfile
import warnings
from typing import NamedTuple

import joblib
import numpy as np
import pytest
from sklearn.base import BaseEstimator, clone, is_regressor
from sklearn.neighbors import KNeighborsRegressor
from sklearn.pipeline import make_pipeline
from sklearn.utils import get_tags
from sklearn.utils.estimator_checks import check_param_validation, parametrize_with_checks

import skpose
from helpers import toy_skeletons

_ROWS = "fits on sklearn's synthetic 2-10 column X, which is not a skeleton row (60/80 columns)"

# check name -> the skeleton-data twin in test_skeleton_api that covers it
SKELETON_ROW_CHECKS = {
    "check_fit_score_takes_y": "fit_returns_self",
    "check_estimators_overwrite_params": "params_not_overwritten",
    "check_dont_overwrite_parameters": "params_not_overwritten",
    "check_estimators_fit_returns_self": "fit_returns_self",
    "check_readonly_memmap_input": "readonly_input",
    "check_n_features_in_after_fitting": "n_features_in",
    "check_positive_only_tag_during_fit": "fit_returns_self",
    "check_estimators_dtypes": "dtypes",
    "check_dtype_object": "dtypes",
    "check_pipeline_consistency": "pipeline_consistency",
    "check_estimators_nan_inf": "missing_and_inf",
    "check_estimators_pickle": "pickle_roundtrip",
    "check_f_contiguous_array_estimator": "f_contiguous",
    "check_transformer_data_not_an_array": "list_input",
    "check_transformer_general": "fit_transform_consistent",
    "check_transformer_preserve_dtypes": "dtypes",
    "check_methods_sample_order_invariance": "sample_order_invariance",
    "check_methods_subset_invariance": "subset_invariance",
    "check_fit2d_1sample": "one_sample",
    "check_fit2d_1feature": "wrong_columns",
    "check_dict_unchanged": "dict_unchanged",
    "check_fit_idempotent": "fit_idempotent",
    "check_fit_check_is_fitted": "n_features_in",
    "check_n_features_in": "n_features_in",
    "check_fit2d_predict1d": "predict_1d_rejected",
    "check_regressors_train": "fit_returns_self",
    "check_regressor_data_not_an_array": "list_input",
    "check_regressors_no_decision_function": "fit_returns_self",
    "check_supervised_y_2d": "fit_returns_self",
    "check_supervised_y_no_nan": "missing_and_inf",
    "check_regressors_int": "dtypes",
    "check_regressor_multioutput": "fit_returns_self",
    "check_requires_y_none": "fit_returns_self",
    "check_sample_weight_equivalence_on_dense_data": "fit_returns_self",
    "check_sample_weights_not_an_array": "list_input",
    "check_sample_weights_list": "list_input",
    "check_sample_weights_shape": "fit_returns_self",
    "check_sample_weights_not_overwritten": "dict_unchanged",
    "check_sample_weights_pandas_series": "list_input",
    "check_set_output_transform": "set_output_pandas",
    "check_set_output_transform_pandas": "set_output_pandas",
    "check_global_output_transform_pandas": "set_output_pandas",
    "check_global_set_output_transform_polars": "set_output_pandas",
    "check_set_output_transform_polars": "set_output_pandas",
    "check_transformer_get_feature_names_out": "feature_names_out",
    "check_transformer_get_feature_names_out_pandas": "feature_names_out",
    "check_estimators_empty_data_messages": "empty_input",
    "check_fit1d": "predict_1d_rejected",
    "check_estimators_partial_fit_n_features": "n_features_in",
    "check_dataframe_column_names_consistency": "feature_names_in",
    "check_estimator_sparse_array": "fit_returns_self",
    "check_estimator_sparse_matrix": "fit_returns_self",
    "check_array_api_input": "fit_returns_self",
}


def _reason(check_name):
    twin = SKELETON_ROW_CHECKS[check_name]
    return f"{_ROWS}; covered by test_skeleton_api[<estimator>-{twin}]"


# Checks that fail for every skpose estimator only because they fit on synthetic X.
_ANY = {
    "check_fit_score_takes_y", "check_estimators_overwrite_params",
    "check_dont_overwrite_parameters", "check_estimators_fit_returns_self",
    "check_readonly_memmap_input", "check_n_features_in_after_fitting",
    "check_positive_only_tag_during_fit", "check_estimators_dtypes", "check_dtype_object",
    "check_pipeline_consistency", "check_estimators_nan_inf", "check_estimators_pickle",
    "check_f_contiguous_array_estimator", "check_methods_sample_order_invariance",
    "check_methods_subset_invariance", "check_fit2d_1sample", "check_fit2d_1feature",
    "check_dict_unchanged", "check_fit_idempotent", "check_fit_check_is_fitted",
    "check_n_features_in", "check_fit2d_predict1d",
}
_TRANSFORMER = _ANY | {
    "check_transformer_data_not_an_array", "check_transformer_general",
    "check_transformer_preserve_dtypes", "check_set_output_transform",
    "check_set_output_transform_pandas", "check_global_output_transform_pandas",
    "check_transformer_get_feature_names_out", "check_transformer_get_feature_names_out_pandas",
    "check_dataframe_column_names_consistency",
}
_REGRESSOR = _ANY | {
    "check_regressors_train", "check_regressor_data_not_an_array",
    "check_regressors_no_decision_function", "check_supervised_y_2d",
    "check_regressors_int", "check_regressor_multioutput",
    "check_dataframe_column_names_consistency",
}

# Every expected failure, listed next to its estimator (reasons from SKELETON_ROW_CHECKS,
# plus estimator-specific ones given inline).
EXPECTED_FAILED_CHECKS: dict[str, dict[str, str]] = {
    "SkeletonNormalizer": {c: _reason(c) for c in _TRANSFORMER},
    "OffsetRegressor": {c: _reason(c) for c in _REGRESSOR},
    "OffsetForestRegressor": {c: _reason(c) for c in _REGRESSOR},
    "NearestExemplarRegressor": {c: _reason(c) for c in _REGRESSOR},
    "CascadeRegressor": {c: _reason(c) for c in _REGRESSOR},
    "PoseTagRegressor": {c: _reason(c) for c in _REGRESSOR},
    "PersonCalibration": {c: _reason(c) for c in _REGRESSOR},
    "OneEuroFilter": {c: _reason(c) for c in _REGRESSOR},
    "HoltFilter": {c: _reason(c) for c in _REGRESSOR},
    "TemporalSmoother": {
        **{c: _reason(c) for c in _REGRESSOR},
        "check_non_transformer_estimators_n_iter": (
            "max_iter caps the per-frame minimiser at predict time; fit runs no iterations "
            "to report in n_iter_ (and the check fits on synthetic X)"
        ),
    },
    # LogisticLinkRegressor takes any numeric X: no expected failures.
}


def public_estimators():
    """Every estimator class exported from skpose (and its public submodules)."""
    found = {}
    for module in (skpose, getattr(skpose, "baselines", None)):
        if module is None:
            continue
        for name in getattr(module, "__all__", []):
            obj = getattr(module, name)
            if inspect.isclass(obj) and issubclass(obj, BaseEstimator) and not inspect.isabstract(obj):
                found[obj.__name__] = obj
    return [found[k] for k in sorted(found)]


# Non-default parameters for the checks, each with its reason.
CHECK_PARAMS = {
    # sklearn's check targets are arbitrary reals; tags live in (0, 1) by default.
    "LogisticLinkRegressor": lambda: {"bounds": None},
    # the default regressor/estimator is an unseeded forest; checks need determinism
    "OffsetRegressor": lambda: {
        "regressor": make_pipeline(skpose.SkeletonNormalizer(), KNeighborsRegressor(3))
    },
    "CascadeRegressor": lambda: {"estimator": skpose.OffsetForestRegressor()},
    "PersonCalibration": lambda: {"estimator": skpose.OffsetForestRegressor()},
    "TemporalSmoother": lambda: {"estimator": skpose.OffsetForestRegressor()},
}


def fast_instance(cls):
    """Estimator for the checks: defaults, shrunk so the checks run quickly."""
    est = cls(**CHECK_PARAMS.get(cls.__name__, dict)())
    small = {"n_estimators": 5, "random_state": 0, "max_iter": 50}
    params = est.get_params(deep=True)
    for key in params:  # also nested forests inside meta-estimators
        leaf = key.rsplit("__", 1)[-1]
        if leaf in small:
            est.set_params(**{key: small[leaf]})
    return est


def expected_failed_checks(est):
    return EXPECTED_FAILED_CHECKS.get(type(est).__name__, {})


@parametrize_with_checks(
    [fast_instance(cls) for cls in public_estimators()],
    expected_failed_checks=expected_failed_checks,
)
def test_sklearn_compatible(estimator, check):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", category=FutureWarning)
        check(estimator)


@pytest.mark.parametrize("cls", public_estimators(), ids=lambda c: c.__name__)
def test_check_param_validation(cls):
    """Every parameter has a rule in _parameter_constraints, and a bad value is refused by name."""
    est = fast_instance(cls)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", category=FutureWarning)
        check_param_validation(cls.__name__, est)


def test_every_estimator_is_discovered():
    names = {cls.__name__ for cls in public_estimators()}
    assert {"SkeletonNormalizer", "OffsetForestRegressor", "LogisticLinkRegressor"} <= names


def takes_skeleton_rows(cls):
    return any(k.rsplit("__", 1)[-1] == "skeleton" for k in cls().get_params(deep=True))


SKELETON_ESTIMATORS = [cls for cls in public_estimators() if takes_skeleton_rows(cls)]


@pytest.mark.parametrize("cls", SKELETON_ESTIMATORS, ids=lambda c: c.__name__)
def test_synthetic_rows_are_rejected_with_a_clear_message(cls):
    """Justifies the expected failures: a 3-column X is refused, naming the layout."""
    est = fast_instance(cls)
    with pytest.raises(ValueError, match="3 columns.*60 columns"):
        est.fit(np.zeros((10, 3)), np.zeros(10))


# --------------------------------------------------------------------------
# The skeleton-data twins of sklearn's checks.
# --------------------------------------------------------------------------

class SkeletonData(NamedTuple):
    """Toy skeleton rows for the twins: X (n, 4 J), Y (n, 3 J), G (n,), the skeleton's name, J, tags (n,)."""

    X: np.ndarray
    Y: np.ndarray
    G: np.ndarray
    skeleton: str
    J: int
    tags: np.ndarray


def _toy(skeleton, n_frames):
    X, Y, T, G = toy_skeletons(n_frames=n_frames, n_sequences=4, random_state=3, skeleton=skeleton)
    return SkeletonData(X, Y, G, skeleton, skpose.get_skeleton(skeleton).n_joints, T)


# Estimators fitted on the skeleton and then the tag: their twins' Y has 3 J + 1 columns.
POSE_AND_TAG = {"PoseTagRegressor"}


def data_for(est, d):
    """The toy data ``est`` is fitted on: ``d``, with the tag after the joints for POSE_AND_TAG."""
    if type(est).__name__ in POSE_AND_TAG:
        return d._replace(Y=np.column_stack([d.Y, d.tags]))
    return d


# Every twin runs on the Kinect v1 layout and on a 25-joint (Kinect v2) one, smaller to stay fast.
DATASETS = {"kinect20": _toy("kinect20", 25), "kinect25": _toy("kinect25", 16)}


def on_skeleton(est, skeleton):
    """``est`` with every (nested) ``skeleton`` parameter set to ``skeleton``."""
    keys = [k for k in est.get_params(deep=True) if k.rsplit("__", 1)[-1] == "skeleton"]
    return est.set_params(**{k: skeleton for k in keys})


def _is_sequence_model(est):
    method = getattr(est, "predict", None) or getattr(est, "transform", None)
    return "groups" in inspect.signature(method).parameters


def _fit(est, d, X=None, y=None, groups=None):
    X = d.X if X is None else X
    y = d.Y if y is None else y
    groups = d.G if groups is None else groups
    if not is_regressor(est):
        return est.fit(X)
    if _is_sequence_model(est):
        return est.fit(X, y, groups=groups)
    return est.fit(X, y)


def _out(est, d, X=None, groups=None):
    X = d.X if X is None else X
    groups = d.G if groups is None else groups
    if hasattr(est, "predict"):
        if _is_sequence_model(est):
            return est.predict(X, groups=groups)
        return est.predict(X)
    return est.transform(X)


def _assert_same(a, b):
    np.testing.assert_array_equal(np.asarray(a), np.asarray(b))


def _twin_fit_returns_self(est, d):
    assert _fit(est, d) is est
    out = np.asarray(_out(est, d))
    assert out.shape[0] == d.X.shape[0] and np.all(np.isfinite(out))
    if is_regressor(est):
        assert out.shape == d.Y.shape


def _twin_params_not_overwritten(est, d):
    before = joblib.hash(est.get_params(deep=True))
    _fit(est, d)
    assert joblib.hash(est.get_params(deep=True)) == before
    public = [k for k in vars(est) if not k.startswith("_")]
    init = set(inspect.signature(type(est).__init__).parameters) - {"self"}
    assert all(k in init or k.endswith("_") for k in public)


def _twin_pickle_roundtrip(est, d):
    _fit(est, d)
    ref = _out(est, d)
    _assert_same(_out(pickle.loads(pickle.dumps(est)), d), ref)
    buf = io.BytesIO()
    joblib.dump(est, buf)
    buf.seek(0)
    _assert_same(_out(joblib.load(buf), d), ref)


def _twin_skops_roundtrip(est, d):
    # skpose.save/load trust every public estimator: the same outputs, bit for bit
    pytest.importorskip("skops")
    _fit(est, d)
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "model.skops")
        skpose.save(est, path)
        _assert_same(_out(skpose.load(path), d), _out(est, d))


def _twin_clone(est, d):
    _fit(est, d)
    fresh = clone(est)
    assert not [k for k in vars(fresh) if k.endswith("_") and not k.startswith("_")]
    assert joblib.hash(fresh.get_params()) == joblib.hash(est.get_params())


def _twin_fit_idempotent(est, d):
    a = np.array(_out(_fit(est, d), d), copy=True)
    _assert_same(_out(_fit(est, d), d), a)


def _twin_subset_invariance(est, d):
    _fit(est, d)
    full = np.asarray(_out(est, d))
    if _is_sequence_model(est):
        rows = np.flatnonzero(d.G == d.G[0])
        part = np.asarray(_out(est, d, d.X[rows], d.G[rows]))
    else:
        rows = np.arange(10, 30)
        part = np.asarray(_out(est, d, d.X[rows]))
    np.testing.assert_allclose(part, full[rows], rtol=1e-12, atol=1e-12)


def _twin_sample_order_invariance(est, d):
    _fit(est, d)
    full = np.asarray(_out(est, d))
    if _is_sequence_model(est):
        # whole sequences may come in any order; rows within each keep time order
        order = np.concatenate([np.flatnonzero(d.G == g) for g in np.unique(d.G)[::-1]])
    else:
        order = np.random.default_rng(0).permutation(d.X.shape[0])
    np.testing.assert_allclose(np.asarray(_out(est, d, d.X[order], d.G[order])), full[order], rtol=1e-12, atol=1e-12)


def _twin_dtypes(est, d):
    ref = np.asarray(_out(_fit(clone(est), d), d))
    for X in (d.X.astype(np.float32), np.round(d.X).astype(np.int64)):
        out = np.asarray(_out(_fit(clone(est), d, X=X), d, X=X))
        assert out.shape == ref.shape and np.all(np.isfinite(out))
        if hasattr(est, "transform") and not hasattr(est, "predict"):
            assert out.dtype == np.float64


def _twin_readonly_input(est, d):
    X = d.X.copy()
    X.setflags(write=False)
    y = d.Y.copy()
    y.setflags(write=False)
    a = np.asarray(_out(_fit(clone(est), d, X=X, y=y), d, X=X))
    _assert_same(a, _out(_fit(clone(est), d), d))


def _twin_f_contiguous(est, d):
    X = np.asfortranarray(d.X)
    _assert_same(_out(_fit(clone(est), d, X=X), d, X=X), _out(_fit(clone(est), d), d))


def _twin_list_input(est, d):
    _assert_same(
        _out(_fit(clone(est), d, X=d.X.tolist(), y=d.Y.tolist()), d, X=d.X.tolist()), _out(_fit(clone(est), d), d)
    )


def _twin_missing_and_inf(est, d):
    """NaN and (0, 0, 0) joints are imputed (docs: forgiving input); inf and lost frames are errors."""
    p = 3 * d.J
    X = d.X.copy()
    X[3, 21:24] = np.nan  # joint 7 dropped by the tracker
    X[4, 24:27] = 0.0  # joint 8 reported untracked, the Kinect SDK way
    fitted = _fit(clone(est), d, X=X)
    out = np.asarray(_out(fitted, d, X=X))
    assert np.all(np.isfinite(out))
    ref = _fit(clone(est), d)
    assert np.all(np.isfinite(np.asarray(_out(ref, d, X=X))))
    as_nan = X.copy()
    as_nan[4, 24:27] = np.nan
    _assert_same(_out(ref, d, X=X), _out(ref, d, X=as_nan))  # a (0, 0, 0) joint is a NaN joint
    bad = d.X.copy()
    bad[3, 7] = np.inf
    with pytest.raises(ValueError, match="infinity|inf"):
        _fit(clone(est), d, X=bad)
    with pytest.raises(ValueError, match="infinity|inf"):
        _out(ref, d, X=bad)
    for value in (np.nan, 0.0):  # a lost frame, as NaN or as the trackers' zeros
        lost = d.X.copy()
        lost[5, :p] = value
        with pytest.raises(ValueError, match="every joint missing"):
            _out(ref, d, X=lost)
    conf = d.X.copy()
    conf[2, p + 5] = np.nan
    with pytest.raises(ValueError, match="NaN confidences"):
        _out(ref, d, X=conf)
    if get_tags(est).target_tags.required:
        y = d.Y.copy()
        y[0, 0] = np.nan
        if y.shape[1] in (p, p + 1):  # the skeleton, or the skeleton then the tag
            # ground truth with gaps (docs: own recordings) is learnt from the known entries
            assert np.all(np.isfinite(np.asarray(_out(_fit(clone(est), d, y=y), d))))
            y[0, 0] = np.inf
            with pytest.raises(ValueError, match="infinity|inf"):
                _fit(clone(est), d, y=y)
        else:
            with pytest.raises(ValueError, match="NaN"):
                _fit(clone(est), d, y=y)


def _twin_n_features_in(est, d):
    _fit(est, d)
    p = 3 * d.J
    assert est.n_features_in_ == d.X.shape[1]
    with pytest.raises(ValueError, match="features|columns"):
        _out(est, d, X=d.X[:, : p - 3])
    # 3 J columns after fitting on 4 J: all joints tracked (docs: forgiving input)
    tracked = d.X.copy()
    tracked[:, p:] = 1.0
    _assert_same(_out(est, d, X=d.X[:, :p]), _out(est, d, X=tracked))


def _twin_joint_arrays(est, d):
    """(n, J, 3) and (n, J, 4) arrays are the same frames as their flat rows (docs: forgiving input)."""
    p, n = 3 * d.J, d.X.shape[0]
    positions = d.X[:, :p].reshape(n, d.J, 3)
    with_conf = np.concatenate([positions, d.X[:, p:, None]], axis=2)
    y = d.Y.reshape(n, d.J, 3) if d.Y.shape[1] == p else d.Y  # (n, J, 3) has no room for a tag
    fitted = _fit(clone(est), d, X=with_conf, y=y)
    assert fitted.n_features_in_ == d.X.shape[1]
    ref = _fit(clone(est), d)
    _assert_same(_out(fitted, d, X=with_conf), _out(ref, d))
    _assert_same(_out(ref, d, X=positions), _out(ref, d, X=d.X[:, :p]))


def _twin_confidences_ignored_after_positions(est, d):
    """4 J columns after fitting on 3 J: confidences ignored, said in one warning (docs: forgiving input)."""
    p = 3 * d.J
    est = _fit(clone(est), d, X=d.X[:, :p])
    with pytest.warns(UserWarning, match="confidence columns of X are ignored"):
        out = _out(est, d)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _assert_same(_out(est, d), out)  # said once per estimator
    _assert_same(out, _out(est, d, X=d.X[:, :p]))


def _twin_dict_unchanged(est, d):
    _fit(est, d)
    before = joblib.hash(vars(est))
    _out(est, d)
    assert joblib.hash(vars(est)) == before


def _twin_pipeline_consistency(est, d):
    _fit(est, d)
    pipe = make_pipeline(clone(est))
    if is_regressor(est) and _is_sequence_model(est):
        pytest.skip("sequence models in a Pipeline need metadata routing (tested in test_temporal)")
    _fit(pipe, d)
    _assert_same(_out(pipe, d) if hasattr(pipe, "predict") and is_regressor(est) else pipe.transform(d.X), _out(est, d))


def _twin_one_sample(est, d):
    _fit(est, d)
    out = np.asarray(_out(est, d, X=d.X[:1], groups=d.G[:1]))
    assert out.shape[0] == 1 and np.all(np.isfinite(out))


def _twin_empty_input(est, d):
    with pytest.raises(ValueError, match="0 sample|empty"):
        _fit(clone(est), d, X=d.X[:0], y=d.Y[:0], groups=d.G[:0])


def _twin_wrong_columns(est, d):
    p = 3 * d.J
    for n_cols in (p - 1, p + 1, 1):
        with pytest.raises(ValueError, match=f"{n_cols} columns"):
            _fit(clone(est), d, X=np.ones((5, n_cols)), y=d.Y[:5], groups=d.G[:5])


def _twin_predict_1d_rejected(est, d):
    _fit(est, d)
    with pytest.raises(ValueError, match="2D|2-D"):
        if hasattr(est, "predict"):
            est.predict(d.X[0])
        else:
            est.transform(d.X[0])


def _twin_fit_transform_consistent(est, d):
    if not hasattr(est, "transform"):
        pytest.skip("not a transformer")
    _assert_same(clone(est).fit_transform(d.X), clone(est).fit(d.X).transform(d.X))


def _twin_set_output_pandas(est, d):
    if not hasattr(est, "transform"):
        pytest.skip("not a transformer")
    pd = pytest.importorskip("pandas")
    out = clone(est).set_output(transform="pandas").fit(d.X).transform(d.X)
    assert isinstance(out, pd.DataFrame)
    assert list(out.columns) == list(clone(est).fit(d.X).get_feature_names_out())


def _twin_feature_names_out(est, d):
    if not hasattr(est, "get_feature_names_out"):
        pytest.skip("no get_feature_names_out")
    names = clone(est).fit(d.X).get_feature_names_out()
    assert len(names) == clone(est).fit_transform(d.X).shape[1] and len(set(names)) == len(names)


def _twin_feature_names_in(est, d):
    pd = pytest.importorskip("pandas")
    df = pd.DataFrame(d.X, columns=[f"c{i}" for i in range(d.X.shape[1])])
    fitted = _fit(clone(est), d, X=df)
    assert list(fitted.feature_names_in_) == list(df.columns)
    with pytest.warns(UserWarning, match="feature names"):
        _out(fitted, d, X=d.X)


SKELETON_API = {
    name[len("_twin_"):]: func for name, func in globals().items() if name.startswith("_twin_")
}
missing = set(SKELETON_ROW_CHECKS.values()) - set(SKELETON_API)
assert not missing, f"sklearn checks mapped to twins that do not exist: {missing}"


@pytest.mark.parametrize("skeleton", sorted(DATASETS))
@pytest.mark.parametrize("check", sorted(SKELETON_API), ids=str)
@pytest.mark.parametrize("cls", SKELETON_ESTIMATORS, ids=lambda c: c.__name__)
def test_skeleton_api(cls, check, skeleton):
    est = on_skeleton(fast_instance(cls), skeleton)
    SKELETON_API[check](est, data_for(est, DATASETS[skeleton]))


@pytest.mark.parametrize("cls", SKELETON_ESTIMATORS, ids=lambda c: c.__name__)
def test_32_joint_smoke(cls):
    """Every skeleton estimator fits, predicts and streams on the 32-joint Azure Kinect skeleton."""
    est = on_skeleton(fast_instance(cls), "azure32")
    d = data_for(est, _toy("azure32", 10))
    est = _fit(est, d)
    out = np.asarray(_out(est, d))
    assert out.shape[0] == d.X.shape[0] and np.all(np.isfinite(out))
    if hasattr(est, "stream") and getattr(est, "mode", "causal") == "causal":
        live = est.stream()
        rows = d.X[d.G == d.G[0]]
        np.testing.assert_allclose([live.update(x) for x in rows], out[d.G == d.G[0]], rtol=1e-12, atol=1e-12)
