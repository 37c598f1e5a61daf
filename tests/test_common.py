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

_X, _Y, _TAGS, _G = toy_skeletons(n_frames=25, n_sequences=4, random_state=3)


def _is_sequence_model(est):
    method = getattr(est, "predict", None) or getattr(est, "transform", None)
    return "groups" in inspect.signature(method).parameters


def _fit(est, X=_X, y=_Y, groups=_G):
    if not is_regressor(est):
        return est.fit(X)
    if _is_sequence_model(est):
        return est.fit(X, y, groups=groups)
    return est.fit(X, y)


def _out(est, X=_X, groups=_G):
    if hasattr(est, "predict"):
        if _is_sequence_model(est):
            return est.predict(X, groups=groups)
        return est.predict(X)
    return est.transform(X)


def _assert_same(a, b):
    np.testing.assert_array_equal(np.asarray(a), np.asarray(b))


def _twin_fit_returns_self(est):
    assert _fit(est) is est
    out = np.asarray(_out(est))
    assert out.shape[0] == _X.shape[0] and np.all(np.isfinite(out))
    if is_regressor(est):
        assert out.shape == _Y.shape


def _twin_params_not_overwritten(est):
    before = joblib.hash(est.get_params(deep=True))
    _fit(est)
    assert joblib.hash(est.get_params(deep=True)) == before
    public = [k for k in vars(est) if not k.startswith("_")]
    init = set(inspect.signature(type(est).__init__).parameters) - {"self"}
    assert all(k in init or k.endswith("_") for k in public)


def _twin_pickle_roundtrip(est):
    _fit(est)
    ref = _out(est)
    _assert_same(_out(pickle.loads(pickle.dumps(est))), ref)
    buf = io.BytesIO()
    joblib.dump(est, buf)
    buf.seek(0)
    _assert_same(_out(joblib.load(buf)), ref)


def _twin_skops_roundtrip(est):
    # skpose.save/load trust every public estimator: the same outputs, bit for bit
    pytest.importorskip("skops")
    _fit(est)
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "model.skops")
        skpose.save(est, path)
        _assert_same(_out(skpose.load(path)), _out(est))


def _twin_clone(est):
    _fit(est)
    fresh = clone(est)
    assert not [k for k in vars(fresh) if k.endswith("_") and not k.startswith("_")]
    assert joblib.hash(fresh.get_params()) == joblib.hash(est.get_params())


def _twin_fit_idempotent(est):
    a = np.array(_out(_fit(est)), copy=True)
    _assert_same(_out(_fit(est)), a)


def _twin_subset_invariance(est):
    _fit(est)
    full = np.asarray(_out(est))
    if _is_sequence_model(est):
        rows = np.flatnonzero(_G == _G[0])
        part = np.asarray(_out(est, _X[rows], _G[rows]))
    else:
        rows = np.arange(10, 30)
        part = np.asarray(_out(est, _X[rows]))
    np.testing.assert_allclose(part, full[rows], rtol=1e-12, atol=1e-12)


def _twin_sample_order_invariance(est):
    _fit(est)
    full = np.asarray(_out(est))
    if _is_sequence_model(est):
        # whole sequences may come in any order; rows within each keep time order
        order = np.concatenate([np.flatnonzero(_G == g) for g in np.unique(_G)[::-1]])
    else:
        order = np.random.default_rng(0).permutation(_X.shape[0])
    np.testing.assert_allclose(
        np.asarray(_out(est, _X[order], _G[order])) if _is_sequence_model(est) else np.asarray(_out(est, _X[order])),
        full[order],
        rtol=1e-12,
        atol=1e-12,
    )


def _twin_dtypes(est):
    ref = np.asarray(_out(_fit(clone(est))))
    for X in (_X.astype(np.float32), np.round(_X).astype(np.int64)):
        out = np.asarray(_out(_fit(clone(est), X=X), X=X))
        assert out.shape == ref.shape and np.all(np.isfinite(out))
        if hasattr(est, "transform") and not hasattr(est, "predict"):
            assert out.dtype == np.float64


def _twin_readonly_input(est):
    X = _X.copy()
    X.setflags(write=False)
    y = _Y.copy()
    y.setflags(write=False)
    a = np.asarray(_out(_fit(clone(est), X=X, y=y), X=X))
    _assert_same(a, _out(_fit(clone(est))))


def _twin_f_contiguous(est):
    X = np.asfortranarray(_X)
    _assert_same(_out(_fit(clone(est), X=X), X=X), _out(_fit(clone(est))))


def _twin_list_input(est):
    _assert_same(_out(_fit(clone(est), X=_X.tolist(), y=_Y.tolist()), X=_X.tolist()), _out(_fit(clone(est))))


def _twin_missing_and_inf(est):
    """NaN joints are imputed (docs: missing joints); inf and empty frames are errors."""
    X = _X.copy()
    X[3, 21:24] = np.nan  # joint 7 (HandLeft) dropped by the tracker
    fitted = _fit(clone(est), X=X)
    out = np.asarray(_out(fitted, X=X))
    assert np.all(np.isfinite(out))
    ref = _fit(clone(est))
    assert np.all(np.isfinite(np.asarray(_out(ref, X=X))))
    bad = _X.copy()
    bad[3, 7] = np.inf
    with pytest.raises(ValueError, match="infinity|inf"):
        _fit(clone(est), X=bad)
    with pytest.raises(ValueError, match="infinity|inf"):
        _out(ref, X=bad)
    lost = _X.copy()
    lost[5, :60] = np.nan
    with pytest.raises(ValueError, match="every joint missing"):
        _out(ref, X=lost)
    conf = _X.copy()
    conf[2, 65] = np.nan
    with pytest.raises(ValueError, match="NaN confidences"):
        _out(ref, X=conf)
    if get_tags(est).target_tags.required:
        y = _Y.copy()
        y[0, 0] = np.nan
        with pytest.raises(ValueError, match="NaN"):
            _fit(clone(est), y=y)


def _twin_n_features_in(est):
    _fit(est)
    assert est.n_features_in_ == _X.shape[1]
    with pytest.raises(ValueError, match="features|columns"):
        _out(est, X=_X[:, :60])


def _twin_dict_unchanged(est):
    _fit(est)
    before = joblib.hash(vars(est))
    _out(est)
    assert joblib.hash(vars(est)) == before


def _twin_pipeline_consistency(est):
    _fit(est)
    pipe = make_pipeline(clone(est))
    if is_regressor(est) and _is_sequence_model(est):
        pytest.skip("sequence models in a Pipeline need metadata routing (tested in test_temporal)")
    _fit(pipe)
    _assert_same(_out(pipe) if hasattr(pipe, "predict") and is_regressor(est) else pipe.transform(_X), _out(est))


def _twin_one_sample(est):
    _fit(est)
    out = np.asarray(_out(est, X=_X[:1], groups=_G[:1]) if _is_sequence_model(est) else _out(est, X=_X[:1]))
    assert out.shape[0] == 1 and np.all(np.isfinite(out))


def _twin_empty_input(est):
    with pytest.raises(ValueError, match="0 sample|empty"):
        _fit(clone(est), X=_X[:0], y=_Y[:0], groups=_G[:0])


def _twin_wrong_columns(est):
    for n_cols in (59, 61, 1):
        with pytest.raises(ValueError, match=f"{n_cols} columns"):
            _fit(clone(est), X=np.zeros((5, n_cols)), y=_Y[:5], groups=_G[:5])


def _twin_predict_1d_rejected(est):
    _fit(est)
    with pytest.raises(ValueError, match="2D|2-D"):
        if hasattr(est, "predict"):
            est.predict(_X[0])
        else:
            est.transform(_X[0])


def _twin_fit_transform_consistent(est):
    if not hasattr(est, "transform"):
        pytest.skip("not a transformer")
    _assert_same(clone(est).fit_transform(_X), clone(est).fit(_X).transform(_X))


def _twin_set_output_pandas(est):
    if not hasattr(est, "transform"):
        pytest.skip("not a transformer")
    pd = pytest.importorskip("pandas")
    out = clone(est).set_output(transform="pandas").fit(_X).transform(_X)
    assert isinstance(out, pd.DataFrame)
    assert list(out.columns) == list(clone(est).fit(_X).get_feature_names_out())


def _twin_feature_names_out(est):
    if not hasattr(est, "get_feature_names_out"):
        pytest.skip("no get_feature_names_out")
    names = clone(est).fit(_X).get_feature_names_out()
    assert len(names) == clone(est).fit_transform(_X).shape[1] and len(set(names)) == len(names)


def _twin_feature_names_in(est):
    pd = pytest.importorskip("pandas")
    df = pd.DataFrame(_X, columns=[f"c{i}" for i in range(_X.shape[1])])
    fitted = _fit(clone(est), X=df)
    assert list(fitted.feature_names_in_) == list(df.columns)
    with pytest.warns(UserWarning, match="feature names"):
        _out(fitted, X=_X)


SKELETON_API = {
    name[len("_twin_"):]: func for name, func in globals().items() if name.startswith("_twin_")
}
missing = set(SKELETON_ROW_CHECKS.values()) - set(SKELETON_API)
assert not missing, f"sklearn checks mapped to twins that do not exist: {missing}"


@pytest.mark.parametrize("check", sorted(SKELETON_API), ids=str)
@pytest.mark.parametrize("cls", SKELETON_ESTIMATORS, ids=lambda c: c.__name__)
def test_skeleton_api(cls, check):
    SKELETON_API[check](fast_instance(cls))
