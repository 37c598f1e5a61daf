"""PersonCalibration: a per-joint offset from one person's paired frames, bone lengths from their tracked frames."""

import numpy as np
import pytest
from sklearn.frozen import FrozenEstimator

from helpers import toy_skeletons
from skpose import KINECT20, OffsetForestRegressor, PersonCalibration, TemporalSmoother, skeleton_scale
from skpose._bones import bone_lengths, project_to_lengths
from skpose.datasets import make_swings
from skpose.metrics import mean_sum_joint_error

X, Y, TAGS, G = toy_skeletons(n_frames=40, n_sequences=6, random_state=3)


def test_a_persons_constant_error_is_learned_from_a_few_frames():
    model = OffsetForestRegressor(10, random_state=0).fit(X[G < 4], Y[G < 4])
    # the new person: the tracker puts their joints 4 cm off everywhere, which no
    # training person showed; 20 frames of one take calibrate, the other take is scored
    shift = np.tile([0.04, -0.02, 0.03], 20)
    new_X = X[G >= 4].copy()
    new_X[:, :60] += shift
    new_Y, new_G = Y[G >= 4], G[G >= 4]
    calib, rest = np.flatnonzero(new_G == 4)[:20], new_G == 5
    cal = PersonCalibration(FrozenEstimator(model), bone_lengths="free").fit(new_X[calib], new_Y[calib])
    assert cal.estimator_ is not model and cal.estimator_.estimator is model  # frozen: not refitted
    before = mean_sum_joint_error(new_Y[rest], model.predict(new_X[rest]))
    after = mean_sum_joint_error(new_Y[rest], cal.predict(new_X[rest]))
    assert after < 0.7 * before
    # the offset is the mean residual in template units, applied times lambda(ST)
    residual = (new_Y[calib] - model.predict(new_X[calib])) / skeleton_scale(new_X[calib])[:, None]
    np.testing.assert_allclose(cal.offset_, residual.mean(axis=0))
    np.testing.assert_allclose(cal.predict(new_X[:3]) - model.predict(new_X[:3]),
                               skeleton_scale(new_X[:3])[:, None] * cal.offset_)


def test_unfrozen_estimator_is_fitted_and_errors_are_named():
    cal = PersonCalibration(OffsetForestRegressor(5, random_state=0)).fit(X, Y)
    assert cal.estimator_.n_features_in_ == 80 and cal.offset_.shape == (60,)
    with pytest.raises(ValueError, match=r"y has shape \(10, 59\)"):
        PersonCalibration(OffsetForestRegressor(2)).fit(X[:10], Y[:10, :59])
    with pytest.raises(ValueError, match="features"):
        cal.predict(X[:, :70])


def test_ground_truth_with_gaps():
    model = OffsetForestRegressor(10, random_state=0).fit(X[G < 4], Y[G < 4])
    new_X = X[G >= 4].copy()
    new_X[:, :60] += np.tile([0.04, -0.02, 0.03], 20)
    new_Y = Y[G >= 4].copy()
    gaps = new_Y.copy()
    gaps[:, 9:12] = np.nan  # joint 3 never known
    gaps[::2, 21:24] = np.nan  # joint 7 known on every other frame
    full = PersonCalibration(FrozenEstimator(model)).fit(new_X, new_Y)
    cal = PersonCalibration(FrozenEstimator(model)).fit(new_X, gaps)
    assert np.all(np.isfinite(cal.offset_)) and np.all(cal.offset_[9:12] == 0.0)
    np.testing.assert_allclose(cal.offset_[:9], full.offset_[:9])  # the known joints as without gaps
    residual = (new_Y[1::2, 21:24] - model.predict(new_X[1::2])[:, 21:24]) / skeleton_scale(new_X[1::2])[:, None]
    np.testing.assert_allclose(cal.offset_[21:24], residual.mean(axis=0))


# --- bone lengths from tracked frames alone (y=None) -----------------------------------------


def _lengths(rows):
    return bone_lengths(np.asarray(rows)[:, :60].reshape(-1, 20, 3), KINECT20)


@pytest.fixture(scope="module")
def frozen():
    return FrozenEstimator(OffsetForestRegressor(10, random_state=0).fit(X[G < 4], Y[G < 4]))


def test_tracked_frames_alone_give_the_median_output_lengths_and_predictions_have_them(frozen):
    person = X[G == 4]
    cal = PersonCalibration(frozen).fit(person)  # y=None: the default bone_lengths="corrected"
    assert np.all(cal.offset_ == 0.0) and cal.bone_lengths_.shape == (19,)
    # the median over the frames where the tracker tracked both ends of the bone
    out, conf = _lengths(frozen.predict(person)), person[:, 60:] > 0
    both = conf[:, KINECT20.bones] & conf[:, KINECT20.parent_index[KINECT20.bones]]
    for k in range(19):
        assert cal.bone_lengths_[k] == pytest.approx(np.median(out[both[:, k], k]))
    assert not both.all()  # the toy's side views flag the left arm inferred: some frames were left out
    pred = cal.predict(X[G == 5])
    np.testing.assert_allclose(_lengths(pred), np.broadcast_to(cal.bone_lengths_, (int(np.sum(G == 5)), 19)))
    # the tracker's own lengths, and the ground truth's when paired
    tracked = PersonCalibration(frozen, bone_lengths="tracked").fit(person)
    np.testing.assert_allclose(tracked.bone_lengths_, [np.median(_lengths(person)[both[:, k], k]) for k in range(19)])
    truth = PersonCalibration(frozen, bone_lengths="ground-truth").fit(person, Y[G == 4])
    np.testing.assert_allclose(truth.bone_lengths_, np.median(_lengths(Y[G == 4]), axis=0))
    assert np.any(truth.offset_ != 0.0)  # paired: the offset as well
    # bone_lengths="free" with paired frames: the offset alone
    assert PersonCalibration(frozen, bone_lengths="free").fit(person, Y[G == 4]).bone_lengths_ is None


def test_untracked_bones(frozen):
    person = X[G == 4].copy()
    lengths = _lengths(person)
    # the right hand is flagged inferred and misplaced in every other frame: those frames have no say
    hand = KINECT20.index("HandRight")
    person[::2, 3 * hand: 3 * hand + 3] += 0.5
    person[::2, 60 + hand] = 0.0
    # the left foot is never tracked: its bone takes the median over every frame
    foot = KINECT20.index("FootLeft")
    person[:, 60 + foot] = 0.0
    cal = PersonCalibration(frozen, bone_lengths="tracked").fit(person)
    assert cal.bone_lengths_[hand - 1] == pytest.approx(np.median(lengths[1::2, hand - 1]))
    assert cal.bone_lengths_[foot - 1] == pytest.approx(np.median(lengths[:, foot - 1]))
    # position-only rows: a NaN (or (0, 0, 0)) joint is untracked too
    rows = X[G == 4, :60].copy()
    rows[::2, 3 * hand: 3 * hand + 3] = np.nan
    rows[1::4, 3 * hand: 3 * hand + 3] = 0.0
    model = FrozenEstimator(OffsetForestRegressor(5, random_state=0).fit(X[G < 4, :60], Y[G < 4]))
    cal = PersonCalibration(model, bone_lengths="tracked").fit(rows)
    assert cal.bone_lengths_[hand - 1] == pytest.approx(np.median(lengths[3::4, hand - 1]))
    assert np.all(np.isfinite(cal.predict(rows)))
    # ground truth that never knows a bone leaves that bone as the corrector gives it
    gaps = Y[G == 4].copy()
    gaps[:, 3 * hand: 3 * hand + 3] = np.nan
    cal = PersonCalibration(frozen, bone_lengths="ground-truth").fit(X[G == 4], gaps)
    assert np.isnan(cal.bone_lengths_[hand - 1]) and np.isfinite(np.delete(cal.bone_lengths_, hand - 1)).all()
    plain = cal.estimator_.predict(X[G == 5]) + skeleton_scale(X[G == 5])[:, None] * cal.offset_
    np.testing.assert_allclose(_lengths(cal.predict(X[G == 5]))[:, hand - 1], _lengths(plain)[:, hand - 1])


def test_bad_calibration_input_is_named(frozen):
    with pytest.raises(ValueError, match="requires y.*FrozenEstimator"):
        PersonCalibration(OffsetForestRegressor(2)).fit(X[:10])
    with pytest.raises(ValueError, match="bone_lengths='ground-truth' needs ground truth y"):
        PersonCalibration(frozen, bone_lengths="ground-truth").fit(X[:10])
    with pytest.raises(ValueError, match="bone_lengths='free' needs ground truth y"):
        PersonCalibration(frozen, bone_lengths="free").fit(X[:10])
    with pytest.raises(ValueError, match="bone_lengths"):
        PersonCalibration(frozen, bone_lengths="median").fit(X[:10])
    with pytest.raises(ValueError, match="80 columns"):
        PersonCalibration(frozen).fit(X[:10, :70])


def test_composes_with_a_frozen_temporal_smoother_and_its_groups():
    smoother = TemporalSmoother(OffsetForestRegressor(5, random_state=0), bandwidth=0.3, bone_lengths="sequence")
    smoother.fit(X[G < 4], Y[G < 4], groups=G[G < 4])
    cal = PersonCalibration(FrozenEstimator(smoother)).fit(X[G == 4])
    rest, groups = X[G >= 4], G[G >= 4]
    pred = cal.predict(rest, groups=groups)
    np.testing.assert_allclose(_lengths(pred), np.broadcast_to(cal.bone_lengths_, (len(rest), 19)))
    # the groups reach the smoother: each take smoothed on its own, as without calibration
    plain = project_to_lengths(smoother.predict(rest, groups=groups).reshape(-1, 20, 3), cal.bone_lengths_, KINECT20,
                               method="balanced")
    np.testing.assert_allclose(pred, plain.reshape(pred.shape))
    assert not np.allclose(pred, cal.predict(rest))
    # calibration frames of two takes: fit's groups reach the smoother's predict too
    two = PersonCalibration(FrozenEstimator(smoother), bone_lengths="corrected").fit(rest, groups=groups)
    out = smoother.predict(rest, groups=groups).reshape(-1, 20, 3)
    both = (rest[:, 60:][:, KINECT20.bones] > 0) & (rest[:, 60:][:, KINECT20.parent_index[KINECT20.bones]] > 0)
    lengths = bone_lengths(out, KINECT20)
    np.testing.assert_allclose(two.bone_lengths_, [np.median(lengths[both[:, k], k]) for k in range(19)])
    # a per-frame corrector gets no groups in predict
    forest = FrozenEstimator(smoother.estimator_)
    assert PersonCalibration(forest).fit(rest, groups=groups).bone_lengths_.shape == (19,)


@pytest.fixture(scope="module")
def lifts():
    """Lifts seen from the front half, as the real-like benchmark's pairs; subjects 6 and 7 held out."""
    data = make_swings(n_sequences=16, n_subjects=8, action="lift", frame_rate=15.0, view_range=(-45.0, 45.0),
                       random_state=0)
    model = FrozenEstimator(OffsetForestRegressor(10, random_state=0).fit(data.X[data.subject < 6],
                                                                         data.y[data.subject < 6]))
    people = []
    for s in (6, 7):
        new = data.subject == s
        first = new & (data.groups == data.groups[new][0])
        people.append((first, new & ~first))  # calibrate on their first take, score the other
    return data, model, people


def test_calibrated_lengths_are_closer_to_a_held_out_persons_own(lifts):
    data, model, people = lifts
    before, after = [], []
    for first, rest in people:
        cal = PersonCalibration(model).fit(data.X[first])  # their first take's tracked frames, no ground truth
        true = _lengths(data.y[rest])
        before.append(np.abs(_lengths(model.predict(data.X[rest])) - true).mean())
        after.append(np.abs(_lengths(cal.predict(data.X[rest])) - true).mean())
    assert all(a < b for a, b in zip(after, before))
    assert np.mean(after) < 0.85 * np.mean(before)


def test_paired_offset_and_lengths_beat_the_offset_alone(lifts):
    data, model, people = lifts
    errors = {"free": [], "corrected": []}
    for first, rest in people:
        for option in errors:
            cal = PersonCalibration(model, bone_lengths=option).fit(data.X[first], data.y[first])
            errors[option].append(mean_sum_joint_error(data.y[rest], cal.predict(data.X[rest])))
    assert np.mean(errors["corrected"]) < 0.97 * np.mean(errors["free"])
