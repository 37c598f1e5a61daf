"""Held bone lengths: the projection, the causal estimate, and TemporalSmoother(bone_lengths=...)."""

import numpy as np
import pytest
from sklearn.ensemble import RandomForestRegressor
from sklearn.pipeline import make_pipeline

from helpers import toy_skeletons
from skpose import KINECT20, OffsetForestRegressor, SkeletonNormalizer, TemporalSmoother
from skpose._bones import (
    RunningLengths,
    TrackerLengths,
    bone_lengths,
    length_keeper,
    length_ratios,
    project_to_lengths,
)
from skpose.metrics import bone_length_cv

X, Y, TAGS, G = toy_skeletons(n_frames=25, n_sequences=4, random_state=12)


def _noisy(n=6, seed=0):
    rng = np.random.default_rng(seed)
    return KINECT20.template + 0.03 * rng.standard_normal((n, 20, 3))


def test_projection_sets_every_length_exactly_and_keeps_the_root():
    frames = _noisy()
    target = np.linspace(0.05, 0.5, KINECT20.n_bones)
    out = project_to_lengths(frames, target, KINECT20)
    np.testing.assert_allclose(bone_lengths(out, KINECT20), np.broadcast_to(target, (6, 19)), rtol=1e-12)
    np.testing.assert_array_equal(out[:, 0], frames[:, 0])
    # Lengths already right: nothing moves.
    same = project_to_lengths(frames, bone_lengths(frames, KINECT20), KINECT20)
    np.testing.assert_allclose(same, frames, atol=1e-12)


def test_projection_moves_a_joint_toward_its_own_estimate():
    frames = _noisy(1)
    lengths = bone_lengths(frames, KINECT20)[0]
    wrist = KINECT20.index("WristLeft")
    k = list(KINECT20.bones).index(wrist)
    longer = lengths.copy()
    longer[k] += 0.1
    out = project_to_lengths(frames, longer, KINECT20)[0]
    # Only the forearm's end and the hand below it move, by the length change, along the forearm.
    moved = np.linalg.norm(out - frames[0], axis=-1) > 1e-12
    assert set(np.flatnonzero(moved)) == {wrist, KINECT20.index("HandLeft")}
    step = out[wrist] - frames[0, wrist]
    forearm = frames[0, wrist] - frames[0, KINECT20.index("ElbowLeft")]
    assert np.linalg.norm(step) == pytest.approx(0.1)
    assert np.dot(step, forearm) / (np.linalg.norm(step) * np.linalg.norm(forearm)) == pytest.approx(1.0)


def test_a_joint_on_its_parent_takes_the_template_direction():
    frames = KINECT20.template[None].copy()
    frames[0, KINECT20.index("HandLeft")] = frames[0, KINECT20.index("WristLeft")]
    out = project_to_lengths(frames, KINECT20.template_bone_lengths, KINECT20)
    np.testing.assert_allclose(out[0], KINECT20.template, atol=1e-12)


def test_running_lengths_are_the_mean_so_far():
    frames = _noisy(5, seed=3)
    keep = RunningLengths(KINECT20)
    out, state = keep.start(frames[:1])
    outputs = [out]
    for t in range(1, 5):
        out, state = keep.next(frames[t:t + 1], state)
        outputs.append(out)
    raw = bone_lengths(frames, KINECT20)
    for t, out in enumerate(outputs):
        np.testing.assert_allclose(bone_lengths(out, KINECT20)[0], raw[: t + 1].mean(axis=0), rtol=1e-12)
    assert state[1][0, 0] == 5.0


def test_keeper_needs_skeleton_outputs():
    assert length_keeper("free", 1, "kinect20") is None
    assert isinstance(length_keeper("sequence", 60, "kinect20"), RunningLengths)
    with pytest.raises(ValueError, match="bone_lengths='sequence' needs skeleton outputs"):
        length_keeper("sequence", 1, "kinect20")


@pytest.fixture(scope="module")
def held():
    forest = OffsetForestRegressor(n_estimators=6, random_state=0)
    return TemporalSmoother(forest, bandwidth=0.3, bone_lengths="sequence").fit(X, Y, groups=G)


def test_smoother_output_keeps_the_running_lengths(held):
    free = TemporalSmoother(OffsetForestRegressor(n_estimators=6, random_state=0), bandwidth=0.3).fit(X, Y, groups=G)
    out = held.predict(X, groups=G)
    assert bone_length_cv(out, G) < 0.5 * bone_length_cv(free.predict(X, groups=G), G)
    rows = np.flatnonzero(G == G[0])
    lengths = bone_lengths(out[rows].reshape(-1, 20, 3), KINECT20)
    # Frame t has the mean of the raw corrected lengths up to t: the last two differ by
    # one frame's share of the running mean only.
    assert np.max(np.abs(lengths[-1] - lengths[-2])) < 0.1 * lengths[-1].max()


def test_smoother_stream_equals_predict_with_held_bones(held):
    batch = held.predict(X, groups=G)
    for g in np.unique(G)[:2]:
        rows = np.flatnonzero(G == g)
        live = held.stream()
        streamed = np.array([live.update(x) for x in X[rows]])
        assert np.array_equal(streamed, batch[rows])


def test_offline_mode_holds_one_length_per_sequence():
    model = TemporalSmoother(OffsetForestRegressor(n_estimators=4, random_state=0), bandwidth=0.3,
                             mode="offline", bone_lengths="sequence", max_iter=20).fit(X, Y, groups=G)
    out = model.predict(X, groups=G)
    assert bone_length_cv(out, G) < 1e-12


def test_bone_lengths_option_is_validated():
    tagger = make_pipeline(SkeletonNormalizer(), RandomForestRegressor(n_estimators=2, random_state=0))
    with pytest.raises(ValueError, match="skeleton outputs"):
        TemporalSmoother(tagger, bandwidth=0.1, bounds=(0, 1), bone_lengths="sequence").fit(X, TAGS, groups=G)
    with pytest.raises(ValueError, match="bone_lengths"):
        TemporalSmoother(bone_lengths="rigid").fit(X, Y, groups=G)


def test_balanced_projection_sets_the_lengths_and_moves_the_joints_less():
    # a skeleton whose joints are all off a little, as a corrector's output: the true
    # lengths are the template's; balanced lands nearer the true joints than the tree walk
    rng = np.random.default_rng(3)
    truth = np.broadcast_to(KINECT20.template, (50, 20, 3))
    noisy = truth + 0.03 * rng.standard_normal((50, 20, 3))
    lengths = KINECT20.template_bone_lengths
    tree = project_to_lengths(noisy, lengths, KINECT20)
    balanced = project_to_lengths(noisy, lengths, KINECT20, method="balanced")
    np.testing.assert_allclose(bone_lengths(balanced, KINECT20), np.broadcast_to(lengths, (50, 19)), rtol=1e-12)

    def error(p):
        return np.linalg.norm(p - truth, axis=-1).mean()

    assert error(balanced) < 0.9 * error(tree)
    # already at their lengths: nothing moves; a frame alone gets the batch's bits
    same = project_to_lengths(balanced, lengths, KINECT20, method="balanced")
    np.testing.assert_allclose(same, balanced, atol=1e-12)
    np.testing.assert_array_equal(project_to_lengths(noisy[7:8], lengths, KINECT20, method="balanced")[0], balanced[7])
    with pytest.raises(ValueError, match="method must be 'tree' or 'balanced'"):
        project_to_lengths(noisy, lengths, KINECT20, method="fabrik")


def test_length_ratios_recover_a_per_bone_factor():
    truth = _noisy(40, seed=5)
    factor = np.linspace(0.5, 1.5, KINECT20.n_bones)
    # a "tracker" whose every bone is the true one times 1/factor
    tracked = project_to_lengths(truth, bone_lengths(truth, KINECT20) / factor, KINECT20)
    np.testing.assert_allclose(length_ratios(tracked, truth, KINECT20), factor, rtol=1e-10)
    tracked[:, KINECT20.bones[3]] = np.nan  # a bone never known: ratio 1
    assert length_ratios(tracked, truth, KINECT20)[3] == 1.0


def test_tracker_keeper_follows_the_inputs_running_mean_times_the_ratios():
    ratios = np.linspace(0.8, 1.2, KINECT20.n_bones)
    keep = TrackerLengths(KINECT20, ratios)
    corrected, observed = _noisy(4, seed=1).reshape(4, -1), bone_lengths(_noisy(4, seed=2), KINECT20)
    observed[1, 0] = np.nan  # unknown in frame 1: left out of the mean
    state = None
    for t in range(4):
        out, state = keep.update(corrected[t:t + 1], state, observed=observed[t:t + 1])
        got = bone_lengths(out.reshape(1, 20, 3), KINECT20)[0]
        np.testing.assert_allclose(got, np.nanmean(observed[: t + 1], axis=0) * ratios, rtol=1e-12)
    # a bone not yet seen keeps the corrected frame's own length
    first = np.full((1, KINECT20.n_bones), np.nan)
    out, _ = keep.update(corrected[:1], None, observed=first)
    np.testing.assert_allclose(out, corrected[:1], atol=1e-12)
    assert isinstance(length_keeper("tracker", 60, "kinect20", ratios), TrackerLengths)


@pytest.fixture(scope="module")
def tracker_held():
    forest = OffsetForestRegressor(n_estimators=6, random_state=0)
    return TemporalSmoother(forest, bandwidth=0.3, bone_lengths="tracker").fit(X, Y, groups=G)


def test_smoother_holds_the_trackers_lengths_rescaled(tracker_held):
    m = tracker_held
    positions = X[:, :60].reshape(-1, 20, 3)
    np.testing.assert_allclose(m.bone_ratios_, length_ratios(positions, Y.reshape(-1, 20, 3), KINECT20))
    out = m.predict(X, groups=G)
    rows = np.flatnonzero(G == G[1])
    seen = bone_lengths(positions[rows], KINECT20)
    running = np.cumsum(seen, axis=0) / np.arange(1, len(rows) + 1)[:, None]
    np.testing.assert_allclose(bone_lengths(out[rows].reshape(-1, 20, 3), KINECT20), running * m.bone_ratios_,
                               rtol=1e-10)
    live = m.stream()
    assert np.array_equal(np.array([live.update(x) for x in X[rows]]), out[rows])


def test_tracker_lengths_offline_and_auto_bandwidth():
    offline = TemporalSmoother(OffsetForestRegressor(n_estimators=4, random_state=0), bandwidth=0.3,
                               mode="offline", bone_lengths="tracker", max_iter=20).fit(X, Y, groups=G)
    assert bone_length_cv(offline.predict(X, groups=G), G) < 1e-12
    auto = TemporalSmoother(OffsetForestRegressor(n_estimators=4, random_state=0), bone_lengths="tracker")
    assert auto.fit(X, Y, groups=G).predict(X, groups=G).shape == Y.shape
    tagger = make_pipeline(SkeletonNormalizer(), RandomForestRegressor(n_estimators=2, random_state=0))
    with pytest.raises(ValueError, match="bone_lengths='tracker' needs skeleton outputs"):
        TemporalSmoother(tagger, bandwidth=0.1, bounds=(0, 1), bone_lengths="tracker").fit(X, TAGS, groups=G)
