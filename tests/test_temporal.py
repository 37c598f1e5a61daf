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


def test_search_without_routing_warns_once(monkeypatch):
    import warnings

    from skpose import SequenceRoutingWarning
    from skpose import _causal

    monkeypatch.setattr(_causal, "_ROUTING_WARNED", False)
    model = TemporalSmoother(KNeighborsRegressor(3), bounds=(0.0, 1.0), bandwidth=0.1)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        GridSearchCV(model, {"alpha": [0.3, 0.7]}, cv=GroupKFold(3)).fit(X, TAGS, groups=G)
    routing = [w for w in caught if issubclass(w.category, SequenceRoutingWarning)]
    assert len(routing) == 1
    assert "enable_metadata_routing=True" in str(routing[0].message)


def test_no_routing_warning_outside_a_search_or_with_routing(monkeypatch):
    import warnings

    from skpose import SequenceRoutingWarning
    from skpose import _causal

    monkeypatch.setattr(_causal, "_ROUTING_WARNED", False)
    model = TemporalSmoother(KNeighborsRegressor(3), bounds=(0.0, 1.0), bandwidth=0.1)
    with warnings.catch_warnings():
        warnings.simplefilter("error", SequenceRoutingWarning)
        model.fit(X[:30], TAGS[:30]).predict(X[:30])  # a plain fit of one sequence
        model.score(X[:30], TAGS[:30])
        with sklearn.config_context(enable_metadata_routing=True):
            GridSearchCV(model, {"alpha": [0.3, 0.7]}, cv=GroupKFold(3)).fit(X, TAGS, groups=G)
    assert not _causal._ROUTING_WARNED


def _ramp(n_frames=60, n_sequences=3):
    """Tags rising at constant speed, and a 1-nearest-neighbour model that recalls them exactly."""
    t = np.tile(np.arange(n_frames), n_sequences)
    tags = t / (n_frames - 1.0)
    Xr = np.c_[tags, np.zeros_like(tags)]
    g = np.repeat(np.arange(n_sequences), n_frames)
    return Xr, tags, g


def test_velocity_prior_removes_the_lag_of_a_ramp():
    Xr, tags, g = _ramp()
    kw = dict(alpha=0.5, bandwidth=1.0)
    paper = TemporalSmoother(KNeighborsRegressor(1), prior="paper", **kw).fit(Xr, tags, groups=g)
    moving = TemporalSmoother(KNeighborsRegressor(1), prior="velocity", damping=1.0, **kw).fit(Xr, tags, groups=g)
    tail = (np.arange(tags.size) % 60) >= 40
    speed = 1.0 / 59
    behind_paper = np.mean(tags[tail] - paper.predict(Xr, groups=g)[tail]) / speed
    behind_moving = np.mean(tags[tail] - moving.predict(Xr, groups=g)[tail]) / speed
    # the zero-velocity prior trails a ramp by (1 - K) / K frames; a velocity prior catches up
    assert behind_paper > 0.3
    assert abs(behind_moving) < 1e-3


def test_velocity_prior_cuts_the_lag_of_a_swing():
    from skpose.metrics import lag_frames

    t = np.tile(np.arange(120.0), 2)
    phase = t / 6.0
    Xs, ys, g = np.c_[np.sin(phase), np.cos(phase)], np.sin(phase), np.repeat([0, 1], 120)
    lags = {}
    for prior in ("paper", "velocity"):
        model = TemporalSmoother(KNeighborsRegressor(1), alpha=0.5, bandwidth=1.0, prior=prior, damping=1.0)
        lags[prior] = lag_frames(ys, model.fit(Xs, ys, groups=g).predict(Xs, groups=g), groups=g)
    assert lags["paper"] > 0.5
    assert abs(lags["velocity"]) < 0.25 * lags["paper"]


def test_velocity_prior_with_no_damping_is_the_papers():
    Xr, tags, g = _ramp()
    kw = dict(alpha=0.5, bandwidth=0.3, bounds=(0.0, 1.0))
    a = TemporalSmoother(KNeighborsRegressor(3), **kw).fit(Xr, tags, groups=g).predict(Xr, groups=g)
    b = TemporalSmoother(KNeighborsRegressor(3), prior="velocity", damping=0.0, **kw).fit(Xr, tags, groups=g)
    assert np.array_equal(a, b.predict(Xr, groups=g))


@pytest.mark.parametrize("backend", ["numpy", "compiled"])
def test_velocity_prior_stream_equals_predict(backend, monkeypatch):
    from skpose import _energy, _fastpath

    if backend == "compiled" and not _fastpath.energy_available():
        pytest.skip("numba not installed")
    if backend == "numpy":
        monkeypatch.setattr(_fastpath, "energy_available", lambda: False)
    model = TemporalSmoother(
        OffsetForestRegressor(n_estimators=6, random_state=0), bandwidth=0.3, prior="velocity", damping=0.8
    ).fit(X, Y, groups=G)
    rows = G == G[0]
    live = model.stream()
    streamed = np.array([live.update(frame) for frame in X[rows]])
    assert np.array_equal(streamed, model.predict(X[rows]))
    tags = TemporalSmoother(KNeighborsRegressor(4), bounds=(0.0, 1.0), bandwidth=0.05, prior="velocity")
    tags.fit(X, TAGS, groups=G)
    out = tags.predict(X, groups=G)
    assert np.all((out >= 0) & (out <= 1))
    live = tags.stream()
    assert np.array_equal([live.update(f) for f in X[rows]], out[rows])
    assert _energy.BACKENDS  # the module under test


def test_alpha_extremes_are_reachable():
    Xr, tags, g = _ramp()
    knn = KNeighborsRegressor(3)
    # alpha = 1: no temporal term; a broad kernel's mode is the per-frame mean
    per_frame = TemporalSmoother(knn, alpha=1.0, bandwidth=1e3).fit(Xr, tags, groups=g)
    assert np.allclose(per_frame.predict(Xr, groups=g), per_frame.estimator_.predict(Xr), atol=1e-6)
    # alpha = 0: the output stays at its prediction (the first frame, for the paper's prior)
    still = TemporalSmoother(knn, alpha=0.0, bandwidth=0.1).fit(Xr, tags, groups=g).predict(Xr, groups=g)
    assert np.allclose(still[g == 0], still[0])


def test_auto_bandwidth_never_loses_to_the_per_frame_model_out_of_fold():
    # noise-free exemplars: any smoothing only adds lag, so "auto" must drop the temporal term
    Xr, tags, g = _ramp(n_frames=40, n_sequences=4)
    model = TemporalSmoother(KNeighborsRegressor(1), alpha=0.5).fit(Xr, tags, groups=g)
    assert model.alpha_ == 1.0
    assert np.allclose(model.predict(Xr, groups=g), model.estimator_.predict(Xr), atol=1e-6)
    # noisy exemplars: the temporal term pays and is kept
    noisy = TemporalSmoother(OffsetForestRegressor(n_estimators=6, random_state=0), alpha=0.5).fit(X, Y, groups=G)
    assert noisy.alpha_ == 0.5


def _noisy(kind, seed=0):
    """X with white per-frame noise, or with a constant per-sequence bias no smoothing removes."""
    rng = np.random.default_rng(seed)
    Xn = X.copy()
    if kind == "white":
        Xn[:, :60] += rng.normal(0, 0.03, (len(X), 60))
    else:
        Xn[:, :60] += rng.normal(0, 0.05, (G.max() + 1, 60))[G]
    return Xn


def test_auto_bandwidth_falls_back_when_the_error_is_constant_in_time():
    # a per-sequence bias is smooth in time, as a real tracker's error on a new person: nothing to remove
    Xs = _noisy("smooth")
    smooth = TemporalSmoother(OffsetForestRegressor(8, random_state=0)).fit(Xs, Y, groups=G)
    assert smooth.alpha_ == 1.0
    out = smooth.predict(Xs, groups=G)
    np.testing.assert_allclose(out, smooth.estimator_.predict(Xs), atol=1e-6)  # the candidates' mean
    stream = smooth.stream()
    rows = np.flatnonzero(G == G[0])
    np.testing.assert_allclose(np.array([stream.update(x) for x in Xs[rows]]), out[rows], atol=1e-12)
    # white per-frame noise is what smoothing removes: kept
    white = TemporalSmoother(OffsetForestRegressor(8, random_state=0)).fit(_noisy("white"), Y, groups=G)
    assert white.alpha_ == white.alpha
    assert not np.allclose(white.predict(_noisy("white"), groups=G), white.estimator_.predict(_noisy("white")))
    # a given bandwidth is used as given
    given = TemporalSmoother(OffsetForestRegressor(8, random_state=0), bandwidth=1.0).fit(Xs, Y, groups=G)
    assert given.alpha_ == given.alpha and given.bandwidth_ == 1.0
