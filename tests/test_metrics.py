import numpy as np
import pytest
from sklearn.dummy import DummyRegressor

from skpose import KINECT20
from skpose.metrics import (
    bone_length_cv,
    mean_per_joint_position_error,
    mean_sum_joint_error,
    msje_scorer,
    per_joint_error,
    sum_joint_errors,
    tag_rms_error,
    tag_rms_scorer,
)


def test_sje_and_msje():
    rng = np.random.default_rng(0)
    gt = rng.normal(size=(5, 60))
    ct = gt.copy()
    ct[:, 0] += 0.3  # joint 0 off by 0.3 in x
    ct[0, 3:6] += np.array([0.0, 0.3, 0.4])  # joint 1 of frame 0 off by 0.5
    assert np.allclose(sum_joint_errors(gt, ct), [0.8, 0.3, 0.3, 0.3, 0.3])
    assert mean_sum_joint_error(gt, ct) == pytest.approx(2.0 / 5)
    assert mean_per_joint_position_error(gt, ct) == pytest.approx(2.0 / 5 / 20)
    assert per_joint_error(gt, ct).shape == (5, 20)
    # (n, J, 3) arrays and 80-column rows give the same
    assert sum_joint_errors(gt.reshape(5, 20, 3), np.c_[ct, np.ones((5, 20))]) == pytest.approx(
        sum_joint_errors(gt, ct)
    )
    w = np.array([1.0, 0, 0, 0, 0])
    assert mean_sum_joint_error(gt, ct, sample_weight=w) == pytest.approx(0.8)


def test_tag_rms():
    assert tag_rms_error([0.0, 1.0], [0.0, 0.0]) == pytest.approx(np.sqrt(0.5))
    with pytest.raises(ValueError, match="2 tags"):
        tag_rms_error([0.0, 1.0], [0.0])


def test_bone_length_cv():
    T = KINECT20.template
    rigid = np.repeat(T[None], 10, axis=0) + np.arange(10)[:, None, None]
    assert bone_length_cv(rigid) == pytest.approx(0.0, abs=1e-12)
    wobbly = np.concatenate([rigid, np.stack([T * s for s in (0.9, 1.1)])])
    groups = np.r_[np.zeros(10), np.ones(2)]
    table = bone_length_cv(wobbly, groups, average=False)
    assert table.shape == (2, 19)
    assert np.allclose(table[0], 0, atol=1e-12) and np.allclose(table[1], 0.1)


def test_errors():
    with pytest.raises(ValueError, match="5 frames but y_pred has 4"):
        mean_sum_joint_error(np.ones((5, 60)), np.ones((4, 60)))
    with pytest.raises(ValueError, match="59 columns"):
        sum_joint_errors(np.ones((5, 59)), np.ones((5, 59)))
    with pytest.raises(ValueError, match="NaN"):
        sum_joint_errors(np.full((1, 60), np.nan), np.ones((1, 60)))
    with pytest.raises(ValueError, match="lost frames"):
        sum_joint_errors(np.ones((2, 60)), np.zeros((2, 60)))
    with pytest.raises(ValueError, match="empty"):
        mean_sum_joint_error(np.zeros((0, 60)), np.zeros((0, 60)))


def test_scorers_are_negated_errors():
    rng = np.random.default_rng(0)
    X, y = rng.normal(size=(20, 3)), rng.normal(size=(20, 60))
    model = DummyRegressor().fit(X, y)
    assert msje_scorer(model, X, y) == pytest.approx(-mean_sum_joint_error(y, model.predict(X)))
    t = rng.uniform(size=20)
    model = DummyRegressor().fit(X, t)
    assert tag_rms_scorer(model, X, t) == pytest.approx(-tag_rms_error(t, model.predict(X)))
