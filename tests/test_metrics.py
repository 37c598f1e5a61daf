import numpy as np
import pytest
from sklearn.dummy import DummyRegressor

from skpose import KINECT20
from skpose.metrics import (
    acceleration_error,
    bone_length_cv,
    jitter,
    lag_frames,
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


# ---------------------------------------------------------------- motion metrics
def _skeleton_path(x):
    """Every joint of a skeleton moving along x(t) in the first axis, from distinct rest points."""
    rest = np.arange(60.0).reshape(20, 3) * 0.01 + 1.0
    frames = np.repeat(rest[None], x.size, axis=0)
    frames[:, :, 0] += x[:, None]
    return frames


def test_acceleration_error_of_parabolas():
    t = np.arange(12.0)
    # second differences are 2 c: |2 * 0.3 - 2 * 1.0| = 1.4 for every joint and frame
    assert acceleration_error(_skeleton_path(t**2), _skeleton_path(0.3 * t**2)) == pytest.approx(1.4)
    assert acceleration_error(t**2, 0.3 * t**2) == pytest.approx(1.4)
    # a constant offset or a constant velocity costs nothing
    assert acceleration_error(t**2, t**2 + 5.0 + 0.2 * t) == pytest.approx(0.0, abs=1e-12)
    # flat rows and (n, J, 3) arrays agree
    assert acceleration_error(_skeleton_path(t**2).reshape(12, 60), _skeleton_path(0.3 * t**2)) == pytest.approx(1.4)


def test_motion_metrics_never_difference_across_sequences():
    t = np.arange(10.0)
    # two sequences, each a parabola, the second far away: joined, the jump would count
    y = np.r_[t**2, 100.0 + t**2]
    g = np.r_[np.zeros(10), np.ones(10)]
    assert acceleration_error(y, np.zeros_like(y) + 3.0, groups=g) == pytest.approx(2.0)
    assert acceleration_error(y, np.zeros_like(y) + 3.0) > 2.5
    assert jitter(np.r_[t**3, 50.0 - t**3], groups=g) == pytest.approx(6.0)
    # interleaved rows of two sequences are each taken in their own time order
    order = np.argsort(np.r_[np.arange(10) * 2, np.arange(10) * 2 + 1], kind="stable")
    assert acceleration_error(y[order], (np.zeros_like(y) + 3.0)[order], groups=g[order]) == pytest.approx(2.0)


def test_jitter_of_a_cubic():
    t = np.arange(9.0)
    assert jitter(0.5 * t**3) == pytest.approx(3.0)
    assert jitter(_skeleton_path(t**3)) == pytest.approx(6.0)
    assert jitter(t**2) == pytest.approx(0.0)


@pytest.mark.parametrize("shift", [0.0, 3.0, -2.0, 2.5, 1.3])
def test_lag_frames_recovers_a_known_shift(shift):
    t = np.arange(300.0)
    truth = np.sin(2 * np.pi * t / 40.0)
    out = np.sin(2 * np.pi * (t - shift) / 40.0) + 0.7  # an offset does not matter
    assert lag_frames(truth, out) == pytest.approx(shift, abs=0.03)
    assert lag_frames(_skeleton_path(truth), _skeleton_path(out)) == pytest.approx(shift, abs=0.03)


def test_lag_frames_per_sequence():
    t = np.arange(120.0)
    truth = np.r_[np.sin(t / 6.0), np.cos(t / 9.0)]
    out = np.r_[np.sin((t - 2.0) / 6.0), np.cos((t - 2.0) / 9.0)]
    g = np.repeat([0, 1], 120)
    assert lag_frames(truth, out, groups=g) == pytest.approx(2.0, abs=0.02)


def test_motion_metrics_skip_joints_without_ground_truth():
    t = np.arange(60.0)
    truth = _skeleton_path(np.sin(t / 5.0))
    out = _skeleton_path(np.sin((t - 2.0) / 5.0))
    out[:, 7] += np.linspace(0.0, 30.0, t.size)[:, None] ** 2  # joint 7 is wildly wrong...
    gaps = truth.copy()
    gaps[:, 7] = np.nan  # ...but has no ground truth, so it is not scored
    keep = np.delete(np.arange(20), 7)
    expected = np.mean(np.linalg.norm(np.diff(out - truth, n=2, axis=0)[:, keep], axis=-1))
    assert acceleration_error(gaps, out) == pytest.approx(expected)
    assert acceleration_error(truth, out) > 3 * expected  # scored, joint 7 dominates
    assert lag_frames(gaps, out) == pytest.approx(2.0, abs=0.05)
    with pytest.raises(ValueError, match="no known joint"):
        acceleration_error(np.full_like(truth, np.nan), out)
    with pytest.raises(ValueError, match="NaN"):
        acceleration_error(truth, gaps)  # the output must be complete


def test_motion_metrics_refuse_bad_input():
    t = np.arange(10.0)
    with pytest.raises(ValueError, match="does not move"):
        lag_frames(np.ones(10), t)
    with pytest.raises(ValueError, match="at least 3 frames"):
        acceleration_error([0.0, 1.0], [0.0, 1.0])
    with pytest.raises(ValueError, match="at least 4 frames"):
        jitter(np.arange(6.0), groups=[0, 0, 1, 1, 2, 2])
    with pytest.raises(ValueError, match="shape"):
        acceleration_error(t, t[:-1])
    with pytest.raises(ValueError, match="NaN"):
        jitter(np.r_[t, np.nan])
    with pytest.raises(ValueError, match="groups has 3 entries"):
        jitter(t, groups=[0, 0, 1])
    with pytest.raises(ValueError, match="max_lag"):
        lag_frames(t, t, max_lag=0)
    with pytest.raises(ValueError, match="columns|shape"):
        acceleration_error(np.zeros((10, 7)) + 1, np.zeros((10, 7)) + 1)


def test_sequence_scorers_predict_each_sequence():
    from sklearn.model_selection import GridSearchCV, GroupKFold

    import sklearn
    from skpose import TemporalSmoother
    from skpose.datasets import make_swings
    from skpose.metrics import acceleration_error_scorer, jitter_scorer, lag_scorer
    from sklearn.neighbors import KNeighborsRegressor

    data = make_swings(n_sequences=4, random_state=0)
    model = TemporalSmoother(KNeighborsRegressor(5), bounds=(0.0, 1.0), bandwidth=0.1).fit(
        data.X, data.tags, groups=data.groups
    )
    pred = model.predict(data.X, groups=data.groups)
    assert acceleration_error_scorer(model, data.X, data.tags, groups=data.groups) == pytest.approx(
        -acceleration_error(data.tags, pred, groups=data.groups)
    )
    assert jitter_scorer(model, data.X, data.tags, groups=data.groups) == pytest.approx(
        -jitter(pred, groups=data.groups)
    )
    assert lag_scorer(model, data.X, data.tags, groups=data.groups) == pytest.approx(
        -abs(lag_frames(data.tags, pred, groups=data.groups))
    )
    with sklearn.config_context(enable_metadata_routing=True):
        search = GridSearchCV(
            TemporalSmoother(KNeighborsRegressor(5), bounds=(0.0, 1.0)), {"bandwidth": [0.03, 0.3]},
            scoring=acceleration_error_scorer, cv=GroupKFold(2),
        ).fit(data.X, data.tags, groups=data.groups)
    assert np.all(search.cv_results_["mean_test_score"] < 0)
