"""PersonCalibration: a per-joint offset from one person's paired frames."""

import numpy as np
import pytest
from sklearn.frozen import FrozenEstimator

from helpers import toy_skeletons
from skpose import OffsetForestRegressor, PersonCalibration, skeleton_scale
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
    cal = PersonCalibration(FrozenEstimator(model)).fit(new_X[calib], new_Y[calib])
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
