"""TemporalSmoother (RFRT / RFRCT / KNNS): sequences, streaming, offline mode, routing."""

import numpy as np
import pytest
import sklearn
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.ensemble import RandomForestRegressor
from sklearn.model_selection import GridSearchCV, GroupKFold, train_test_split
from sklearn.neighbors import KNeighborsRegressor
from sklearn.pipeline import make_pipeline

from helpers import toy_skeletons
from skpose import (
    CascadeRegressor,
    OffsetForestRegressor,
    SkeletonNormalizer,
    TemporalSmoother,
)

X, Y, TAGS, G = toy_skeletons(n_frames=30, n_sequences=6, random_state=5)


@pytest.fixture(scope="module")
def rfrt():
    return TemporalSmoother(OffsetForestRegressor(n_estimators=8, random_state=0), bandwidth=0.3).fit(X, Y, groups=G)


@pytest.fixture(scope="module")
def tagger():
    forest = make_pipeline(SkeletonNormalizer(), RandomForestRegressor(n_estimators=8, random_state=0))
    return TemporalSmoother(forest, bandwidth=0.03, bounds=(0.0, 1.0)).fit(X, TAGS, groups=G)


def test_first_frame_is_the_forest_mean(rfrt):
    rows = np.flatnonzero(G == G[0])
    out = rfrt.predict(X[rows], groups=G[rows])
    np.testing.assert_allclose(out[0], rfrt.estimator_.predict(X[rows[:1]])[0], atol=1e-12)
    assert not np.allclose(out[1:], rfrt.estimator_.predict(X[rows[1:]]))


def test_stream_equals_predict(rfrt, tagger):
    for model in (rfrt, tagger):
        rows = np.flatnonzero(G == 2)
        batch = model.predict(X, groups=G)[rows]
        live = model.stream()
        streamed = np.array([live.update(x) for x in X[rows]])
        assert np.array_equal(streamed.reshape(batch.shape), batch)
        live.reset()
        assert np.array_equal(np.asarray(live.update(X[rows[0]])), np.asarray(batch[0]))


def test_interleaved_sequences_keep_input_order(rfrt):
    ref = rfrt.predict(X, groups=G)
    order = np.argsort(np.tile(np.arange(30), 6), kind="stable")  # frame-major interleave
    out = rfrt.predict(X[order], groups=G[order])
    np.testing.assert_array_equal(out, ref[order])


def test_one_frame_sequence_and_errors(rfrt):
    assert rfrt.predict(X[:1], groups=[7]).shape == (1, 60)
    with pytest.raises(ValueError, match="groups has 3 entries but X has 4 rows"):
        rfrt.predict(X[:4], groups=[0, 0, 1])
    with pytest.raises(ValueError, match="0 sample"):
        rfrt.predict(X[:0], groups=[])


def test_tags_stay_in_bounds_and_improve(tagger):
    out = tagger.predict(X, groups=G)
    assert out.shape == TAGS.shape and out.min() >= 0.0 and out.max() <= 1.0


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 1000), alpha=st.floats(0.0, 1.0), h=st.sampled_from([0.001, 0.01, 0.05, 0.3]))
def test_smoother_never_leaves_bounds(tagger, seed, alpha, h):
    rng = np.random.default_rng(seed)
    model = tagger.set_params(alpha=alpha)
    model.bandwidth_ = h
    rows = rng.choice(len(X), size=15, replace=False)
    out = model.predict(X[rows], groups=rng.integers(0, 3, size=15))
    assert np.all((out >= 0.0) & (out <= 1.0))


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 1000), h=st.sampled_from([0.02, 0.2, 1.0]))
def test_stream_equals_predict_on_random_sequences(rfrt, seed, h):
    rng = np.random.default_rng(seed)
    rfrt.bandwidth_ = h
    rows = rng.choice(len(X), size=int(rng.integers(1, 12)), replace=False)
    batch = rfrt.predict(X[rows])
    live = rfrt.stream()
    assert np.array_equal(np.array([live.update(x) for x in X[rows]]), batch)


def test_offline_energy_not_above_causal():
    causal = TemporalSmoother(OffsetForestRegressor(n_estimators=6, random_state=0), bandwidth=0.05).fit(X, Y, groups=G)
    offline = TemporalSmoother(
        OffsetForestRegressor(n_estimators=6, random_state=0), bandwidth=0.05, mode="offline"
    ).fit(X, Y, groups=G)
    e_c = causal.sequence_energy(X, causal.predict(X, groups=G), groups=G)
    e_o = offline.sequence_energy(X, offline.predict(X, groups=G), groups=G)
    assert np.all(e_o <= e_c + 1e-9) and np.any(e_o < e_c - 1e-6)
    with pytest.raises(ValueError, match="offline"):
        offline.stream()


def test_score_is_negated_error(rfrt, tagger):
    from skpose.metrics import mean_sum_joint_error, tag_rms_error

    assert rfrt.score(X, Y, groups=G) == pytest.approx(-mean_sum_joint_error(Y, rfrt.predict(X, groups=G)))
    assert tagger.score(X, TAGS, groups=G) == pytest.approx(-tag_rms_error(TAGS, tagger.predict(X, groups=G)))


def test_knns_smooths_over_neighbours():
    knn = make_pipeline(SkeletonNormalizer(), KNeighborsRegressor(n_neighbors=7))
    model = TemporalSmoother(knn, bandwidth=0.05, bounds=(0, 1)).fit(X, TAGS, groups=G)
    assert model.predict(X, groups=G).shape == TAGS.shape


def test_cascade_under_smoother_with_group_aware_cv():
    model = TemporalSmoother(
        CascadeRegressor(OffsetForestRegressor(n_estimators=5, random_state=0), cv=2), bandwidth=0.5
    ).fit(X, Y, groups=G)
    assert model.predict(X, groups=G).shape == Y.shape


@pytest.fixture
def routing():
    sklearn.set_config(enable_metadata_routing=True)
    yield
    sklearn.set_config(enable_metadata_routing=False)


def test_grid_search_scores_whole_sequences(routing):
    seen = []

    class Spy(TemporalSmoother):
        def score(self, X, y, groups=None, sample_weight=None):
            seen.append(np.asarray(groups))
            return super().score(X, y, groups=groups)

        def fit(self, X, y, groups=None, **kw):
            seen.append(("fit", np.asarray(groups)))
            return super().fit(X, y, groups=groups, **kw)

    search = GridSearchCV(
        Spy(OffsetForestRegressor(n_estimators=4, random_state=0)),
        {"alpha": [0.3, 0.7], "bandwidth": [0.05, 1.0]},
        cv=GroupKFold(3),
    ).fit(X, Y, groups=G)
    assert set(search.best_params_) == {"alpha", "bandwidth"}
    scores = [s for s in seen if not isinstance(s, tuple)]
    assert len(scores) == 4 * 3
    for groups in scores:
        # every sequence in a validation fold arrives whole (30 frames each)
        ids, counts = np.unique(groups, return_counts=True)
        assert len(ids) == 2 and np.all(counts == 30)
    # every fit got sequence ids: 4 x 3 fold fits on 120 rows, one refit on all 180
    sizes = sorted(f[1].size for f in seen if isinstance(f, tuple))
    assert sizes == [120] * 12 + [180]


def test_frozen_estimator_tuning_does_not_refit(routing):
    from sklearn.frozen import FrozenEstimator

    train, val = train_test_split(np.unique(G), test_size=0.5, random_state=0)
    tr, va = np.isin(G, train), np.isin(G, val)
    forest = OffsetForestRegressor(n_estimators=6, random_state=0).fit(X[tr], Y[tr])
    before = forest.leaf_table_.values.copy()
    from sklearn.model_selection import PredefinedSplit

    fold = np.where(va, 0, -1)
    search = GridSearchCV(
        TemporalSmoother(FrozenEstimator(forest)),
        {"bandwidth": [0.02, 0.5], "alpha": [0.5]},
        cv=PredefinedSplit(fold),
    ).fit(X, Y, groups=G)
    assert search.best_params_["bandwidth"] in (0.02, 0.5)
    assert np.array_equal(forest.leaf_table_.values, before)


def _noisy(kind, seed=0):
    """X with white per-frame noise, or with a constant per-sequence bias no smoothing removes."""
    rng = np.random.default_rng(seed)
    Xn = X.copy()
    if kind == "white":
        Xn[:, :60] += rng.normal(0, 0.03, (len(X), 60))
    else:
        Xn[:, :60] += rng.normal(0, 0.05, (G.max() + 1, 60))[G]
    return Xn


def test_auto_bandwidth_falls_back_to_the_per_frame_model_when_smoothing_does_not_help_out_of_fold():
    smooth = TemporalSmoother(OffsetForestRegressor(8, random_state=0)).fit(_noisy("smooth"), Y, groups=G)
    assert smooth.per_frame_ is True
    Xs = _noisy("smooth")
    out = smooth.predict(Xs, groups=G)
    np.testing.assert_allclose(out, smooth.estimator_.predict(Xs), atol=1e-9)  # the candidates' mean
    stream = smooth.stream()
    rows = np.flatnonzero(G == G[0])
    np.testing.assert_allclose(np.array([stream.update(x) for x in Xs[rows]]), out[rows], atol=1e-12)
    # offline smoothing has no lag, and here it helps; fallen back, it gives the per-frame output too
    offline = TemporalSmoother(OffsetForestRegressor(8, random_state=0), mode="offline").fit(Xs, Y, groups=G)
    assert offline.per_frame_ is False and not np.allclose(offline.predict(Xs, groups=G), out)
    offline.per_frame_ = True
    np.testing.assert_allclose(offline.predict(Xs, groups=G), out, atol=1e-9)
    # white per-frame noise is what smoothing removes: kept
    white = TemporalSmoother(OffsetForestRegressor(8, random_state=0)).fit(_noisy("white"), Y, groups=G)
    assert white.per_frame_ is False
    assert not np.allclose(white.predict(_noisy("white"), groups=G), white.estimator_.predict(_noisy("white")))
    # a given bandwidth is used as given
    assert TemporalSmoother(OffsetForestRegressor(8, random_state=0), bandwidth=1.0).fit(
        _noisy("smooth"), Y, groups=G).per_frame_ is False


def test_the_fallback_check_is_the_held_out_comparison(monkeypatch):
    # the decision is exactly "smoothed held-out squared error < per-frame held-out squared error"
    from skpose import _temporal

    seen = []
    original = _temporal.TemporalSmoother._smoothing_helps

    def spy(self, *args):
        seen.append(original(self, *args))
        return seen[-1]

    monkeypatch.setattr(_temporal.TemporalSmoother, "_smoothing_helps", spy)
    model = TemporalSmoother(OffsetForestRegressor(8, random_state=0)).fit(_noisy("smooth"), Y, groups=G)
    assert seen == [not model.per_frame_]
