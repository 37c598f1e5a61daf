"""skpose.export.to_onnx: one graph that predicts what skpose predicts, and clear refusals."""

import sys

import numpy as np
import pytest
from sklearn.ensemble import ExtraTreesRegressor
from sklearn.frozen import FrozenEstimator
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from skpose import (CascadeRegressor, NearestExemplarRegressor, OffsetForestRegressor, SkeletonNormalizer,
                    TemporalSmoother, baselines, candidates)
from skpose.datasets import make_swings
from skpose.export import to_onnx

TRAIN = make_swings(n_sequences=4, random_state=0)
TEST = make_swings(n_sequences=2, random_state=1)
X32 = TEST.X.astype(np.float32)
X = X32.astype(np.float64)  # what the graph sees, so that both see the same rows


def _run(proto, rows=X32):
    ort = pytest.importorskip("onnxruntime")
    session = ort.InferenceSession(proto.SerializeToString(), providers=["CPUExecutionProvider"])
    return dict(zip([o.name for o in session.get_outputs()], session.run(None, {"X": rows})))


@pytest.fixture(autouse=True)
def _onnx():
    pytest.importorskip("onnx")


@pytest.mark.parametrize("model", [
    OffsetForestRegressor(5, random_state=0),
    OffsetForestRegressor(5, ensemble="extra-trees", random_state=0),
    CascadeRegressor(OffsetForestRegressor(5, random_state=0), cv=2, learning_rate=0.5),
    # the training set here is below joint_pairs="auto"'s 2,000 rows: the pairs forced on
    CascadeRegressor(OffsetForestRegressor(5, joint_pairs=True, random_state=0), cv=2, learning_rate=0.5),
], ids=["RFR", "extra-trees", "RFRC", "RFRC with joint pairs"])
def test_corrected_and_candidates_match_predict(model):
    model.fit(TRAIN.X, TRAIN.y, **({"groups": TRAIN.groups} if isinstance(model, CascadeRegressor) else {}))
    out = _run(to_onnx(model, candidates=True))
    assert list(out) == ["corrected", "candidates", "scale"]
    np.testing.assert_allclose(out["corrected"], model.predict(X), rtol=0, atol=1e-5)  # target: 1e-4 m
    values, scale = model.predict_candidates(X)
    np.testing.assert_allclose(out["candidates"], values, rtol=0, atol=1e-5)
    np.testing.assert_allclose(out["scale"], scale, rtol=1e-6)
    if not isinstance(model, CascadeRegressor):  # 60-column rows: every joint tracked, in the graph too
        model.fit(TRAIN.X[:, :60], TRAIN.y)
        np.testing.assert_allclose(_run(to_onnx(model), X32[:, :60])["corrected"], model.predict(X[:, :60]),
                                   rtol=0, atol=1e-5)


def test_a_tagger_on_joint_pairs_matches_predict():
    tagger = make_pipeline(SkeletonNormalizer(joint_pairs=True), ExtraTreesRegressor(5, random_state=0))
    tagger.fit(TRAIN.X, TRAIN.tags)
    np.testing.assert_allclose(_run(to_onnx(tagger))["tags"][:, 0], tagger.predict(X), rtol=0, atol=1e-6)


def test_tagger_frozen_and_smoother_metadata():
    tagger = baselines.rfr_tagger(5, random_state=0).fit(TRAIN.X, TRAIN.tags)
    np.testing.assert_allclose(_run(to_onnx(FrozenEstimator(tagger)))["tags"][:, 0], tagger.predict(X), atol=1e-6)
    extra = make_pipeline(SkeletonNormalizer(), ExtraTreesRegressor(3, random_state=0)).fit(TRAIN.X, TRAIN.tags)
    np.testing.assert_allclose(_run(to_onnx(extra))["tags"][:, 0], extra.predict(X), atol=1e-6)
    smoother = TemporalSmoother(tagger, bandwidth=0.03, bounds=(0.0, 1.0)).fit(TRAIN.X, TRAIN.tags,
                                                                               groups=TRAIN.groups)
    proto = to_onnx(smoother)
    meta = {p.key: p.value for p in proto.metadata_props}
    assert meta == {"skpose.alpha": "0.5", "skpose.bandwidth": "0.03", "skpose.bounds": "(0.0, 1.0)"}
    np.testing.assert_allclose(_run(proto)["candidates"], candidates(tagger, X).values, atol=1e-6)


def test_smoother_metadata_names_the_velocity_prior_and_the_fitted_weight():
    tagger = baselines.rfr_tagger(5, random_state=0).fit(TRAIN.X, TRAIN.tags)
    smoother = TemporalSmoother(tagger, alpha=0.7, bandwidth=0.03, bounds=(0.0, 1.0), prior="velocity",
                                damping=0.8).fit(TRAIN.X, TRAIN.tags, groups=TRAIN.groups)
    smoother.alpha_ = 1.0  # what bandwidth="auto" sets when the temporal term loses out of fold
    meta = {p.key: p.value for p in to_onnx(smoother).metadata_props}
    assert meta == {"skpose.alpha": "1.0", "skpose.bandwidth": "0.03", "skpose.bounds": "(0.0, 1.0)",
                    "skpose.prior": "'velocity'", "skpose.damping": "0.8"}  # Python literals


def test_smoother_metadata_carries_held_bone_lengths():
    import ast

    forest = OffsetForestRegressor(3, random_state=0).fit(TRAIN.X, TRAIN.y)
    smoother = TemporalSmoother(FrozenEstimator(forest), bandwidth=0.3, bone_lengths="tracker")
    smoother.fit(TRAIN.X, TRAIN.y, groups=TRAIN.groups)
    meta = {p.key: p.value for p in to_onnx(smoother).metadata_props}
    assert ast.literal_eval(meta["skpose.bone_lengths"]) == "tracker"
    np.testing.assert_array_equal(ast.literal_eval(meta["skpose.bone_ratios"]), smoother.bone_ratios_)


def test_what_is_not_exported_is_refused_by_name():
    with pytest.raises(TypeError, match="not NearestExemplarRegressor"):
        to_onnx(NearestExemplarRegressor().fit(TRAIN.X, TRAIN.y))
    rfra = OffsetForestRegressor(2, target="absolute", random_state=0).fit(TRAIN.X, TRAIN.y)
    with pytest.raises(NotImplementedError, match="target='absolute'"):
        to_onnx(rfra)
    sensor = OffsetForestRegressor(2, sensor_features=True, random_state=0).fit(TRAIN.X, TRAIN.y)
    with pytest.raises(NotImplementedError, match=r"not SkeletonNormalizer with \['sensor_features'\]"):
        to_onnx(sensor)
    scaled = make_pipeline(SkeletonNormalizer(), StandardScaler(), ExtraTreesRegressor(2)).fit(TRAIN.X, TRAIN.tags)
    with pytest.raises(NotImplementedError, match="not Pipeline.SkeletonNormalizer, StandardScaler"):
        to_onnx(scaled)
    with pytest.raises(NotImplementedError, match="mode='offline'"):
        to_onnx(TemporalSmoother(OffsetForestRegressor(2), bandwidth=1.0, mode="offline").fit(TRAIN.X, TRAIN.y))


def test_a_missing_onnx_is_named_with_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "onnx", None)
    with pytest.raises(ImportError, match=r"needs the optional dependency 'onnx': pip install 'skpose\[onnx\]'"):
        to_onnx(OffsetForestRegressor())
