import numpy as np
import pytest
from sklearn.dummy import DummyRegressor

from helpers import toy_skeletons
from skpose import HoltFilter, OffsetForestRegressor, OneEuroFilter, TemporalSmoother

X, Y, TAGS, G = toy_skeletons(n_frames=20, n_sequences=3, random_state=4)


def _const(n=10):
    row = X[:1].copy()
    return np.repeat(row, n, axis=0)


@pytest.mark.parametrize("cls", [OneEuroFilter, HoltFilter])
def test_constant_input_is_a_fixed_point(cls):
    Xc = _const()
    out = cls().fit(Xc).predict(Xc)
    np.testing.assert_allclose(out, Xc[:, :60], atol=1e-12)


def test_one_euro_first_steps_by_hand():
    f = OneEuroFilter(min_cutoff=1.0, beta=0.0, frame_rate=30.0).fit(X)
    seq = X[G == 0]
    out = f.predict(seq)
    r = 2 * np.pi * 1.0 / 30.0
    a = r / (r + 1)
    np.testing.assert_allclose(out[0], seq[0, :60])
    np.testing.assert_allclose(out[1], a * seq[1, :60] + (1 - a) * seq[0, :60])


def test_holt_follows_the_sdk():
    f = HoltFilter(smoothing=0.5, correction=0.5, prediction=0.0, jitter_radius=0.05, max_deviation_radius=10.0)
    seq = X[G == 1][:3].copy()
    seq[:, 60:] = 1.0
    out = f.fit(seq).predict(seq)
    np.testing.assert_allclose(out[0], seq[0, :60])
    np.testing.assert_allclose(out[1], 0.5 * (seq[0, :60] + seq[1, :60]))  # SDK's second frame
    # the deviation clamp keeps every joint within max_deviation_radius of the raw input
    out = HoltFilter(max_deviation_radius=0.01).fit(X).predict(X, groups=G)
    dev = np.linalg.norm((out - X[:, :60]).reshape(-1, 20, 3), axis=2)
    conf = X[:, 60:]
    assert np.all(dev[conf >= 0.5] <= 0.01 + 1e-12) and np.all(dev <= 0.02 + 1e-12)


@pytest.mark.parametrize("cls", [OneEuroFilter, HoltFilter])
def test_stream_equals_predict_and_smooths(cls):
    f = cls().fit(X)
    batch = f.predict(X, groups=G)
    rows = np.flatnonzero(G == 2)
    live = f.stream()
    np.testing.assert_array_equal(np.array([live.update(x) for x in X[rows]]), batch[rows])
    jerk = lambda a: np.abs(np.diff(a, 2, axis=0)).mean()
    assert jerk(batch[rows]) < jerk(X[rows, :60])


def test_filter_on_top_of_a_model():
    f = OneEuroFilter(estimator=OffsetForestRegressor(n_estimators=5, random_state=0)).fit(X, Y)
    assert f.predict(X, groups=G).shape == (len(X), 60)
    with pytest.raises(ValueError, match="needs y"):
        OneEuroFilter(estimator=OffsetForestRegressor()).fit(X)


def _smoother():
    return TemporalSmoother(OffsetForestRegressor(n_estimators=5, random_state=0), alpha=0.5, bandwidth=0.3)


@pytest.mark.parametrize("cls", [OneEuroFilter, HoltFilter])
def test_filter_on_a_sequence_model_keeps_sequences_apart(cls):
    # the smoother runs inside the filter, frame by frame: the same as filtering its own predict(groups)
    f = cls(estimator=_smoother()).fit(X, Y, groups=G)
    inner = f.estimator_.predict(X, groups=G)
    by_hand = cls().fit(X).predict(np.hstack([inner, X[:, 60:]]), groups=G)
    batch = f.predict(X, groups=G)
    np.testing.assert_allclose(batch, by_hand, rtol=0, atol=1e-12)
    # one long sequence differs: the smoother links the end of one swing to the start of the next
    assert not np.allclose(f.predict(X), batch)
    rows = np.flatnonzero(G == 2)
    live = f.stream()
    np.testing.assert_allclose(np.array([live.update(x) for x in X[rows]]), batch[rows], rtol=0, atol=1e-12)


def test_filter_passes_groups_to_the_sequence_model_fit():
    f = HoltFilter(estimator=_smoother()).fit(X, Y, groups=G)
    alone = _smoother().fit(X, Y, groups=G)
    np.testing.assert_array_equal(f.estimator_.predict(X, groups=G), alone.predict(X, groups=G))
    with pytest.raises(ValueError, match="groups"):
        HoltFilter(estimator=_smoother()).fit(X, Y, groups=G[:-1])


def test_filter_refuses_offline_and_non_skeleton_models():
    offline = TemporalSmoother(OffsetForestRegressor(n_estimators=3, random_state=0), mode="offline")
    with pytest.raises(ValueError, match="mode='offline'"):
        HoltFilter(estimator=offline).fit(X, Y, groups=G)
    f = HoltFilter(estimator=DummyRegressor()).fit(X, Y[:, :30])
    with pytest.raises(ValueError, match="must predict 60 columns"):
        f.predict(X, groups=G)
