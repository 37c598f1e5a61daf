"""Missing joints (NaN coordinates): imputed, flagged inferred, never NaN out."""

import numpy as np
import pytest

from skpose import KINECT20, OffsetForestRegressor, SkeletonNormalizer, TemporalSmoother, flatten_skeleton
from skpose._missing import impute_missing_joints

from helpers import toy_skeletons


def _yaw(deg):
    a = np.deg2rad(deg)
    return np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])


@pytest.mark.parametrize("deg", [0.0, 35.0, -80.0])
@pytest.mark.parametrize("joint", ["HandLeft", "ElbowRight", "KneeLeft", "Head"])
def test_missing_joint_goes_where_the_template_puts_it(deg, joint):
    R = _yaw(deg)
    pose = 1.2 * KINECT20.template @ R.T + np.array([0.3, 0.1, 2.5])
    X = flatten_skeleton(pose[None], np.ones((1, 20)))
    j = KINECT20.index(joint)
    X[0, 3 * j : 3 * j + 3] = np.nan
    out = impute_missing_joints(X, KINECT20)
    np.testing.assert_allclose(out[0, 3 * j : 3 * j + 3], pose[j], atol=1e-9)
    assert out[0, 60 + j] == 0.0 and np.all(np.delete(out[0, 60:], j) == 1.0)
    assert np.isnan(X[0, 3 * j])  # the input is not modified


def test_missing_chain_and_root():
    pose = KINECT20.template + np.array([0.0, 0.0, 3.0])
    X = flatten_skeleton(pose[None], np.ones((1, 20)))
    for name in ("HipCenter", "ElbowLeft", "WristLeft", "HandLeft"):
        j = KINECT20.index(name)
        X[0, 3 * j : 3 * j + 3] = np.nan
    out = impute_missing_joints(X, KINECT20)
    np.testing.assert_allclose(out[0, :60].reshape(20, 3), pose, atol=1e-9)


def test_partly_missing_joint_is_missing_as_a_whole():
    X = flatten_skeleton(KINECT20.template[None], np.ones((1, 20)))
    X[0, 22] = np.nan  # only y of HandLeft
    out = impute_missing_joints(X, KINECT20)
    np.testing.assert_allclose(out[0, 21:24], KINECT20.template[7], atol=1e-9)


def test_estimators_accept_missing_joints_and_flag_them():
    X, Y, _, G = toy_skeletons(n_frames=20, n_sequences=3, random_state=1)
    Xm = X.copy()
    rng = np.random.default_rng(0)
    rows = rng.choice(len(X), size=15, replace=False)
    for r in rows:
        j = rng.integers(1, 20)
        Xm[r, 3 * j : 3 * j + 3] = np.nan
    H = SkeletonNormalizer().fit(X).transform(Xm)
    assert np.all(np.isfinite(H))
    model = TemporalSmoother(OffsetForestRegressor(n_estimators=5, random_state=0), bandwidth=0.5)
    out = model.fit(X, Y, groups=G).predict(Xm, groups=G)
    assert np.all(np.isfinite(out))
    live = model.stream()
    streamed = np.array([live.update(x) for x in Xm[G == 0]])
    np.testing.assert_array_equal(streamed, out[G == 0])


def test_sixty_columns_and_references_are_imputed():
    X = flatten_skeleton(KINECT20.template[None])
    X[0, 3:6] = np.nan
    out = impute_missing_joints(X, KINECT20)
    assert out.shape == (1, 60) and np.all(np.isfinite(out))
    stacked = np.hstack([flatten_skeleton(KINECT20.template[None], np.ones((1, 20))), X])
    out = impute_missing_joints(stacked, KINECT20, n_position_blocks=2)
    np.testing.assert_allclose(out[0, 80:], KINECT20.template.ravel(), atol=1e-9)
