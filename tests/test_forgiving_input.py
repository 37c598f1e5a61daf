"""Forgiving input, one test a rule of docs/data-format.rst ("Forgiving input").

test_common.py runs the estimator-level rules on every skeleton estimator
(twins ``joint_arrays``, ``n_features_in``, ``confidences_ignored_after_positions``
and ``missing_and_inf``); here each rule is shown once, end to end, including
the places that are not estimators (streams, metrics, skeleton_scale).
"""

import warnings

import numpy as np
import pytest

from helpers import toy_skeletons
from skpose import (
    KINECT20,
    OffsetForestRegressor,
    SkeletonNormalizer,
    TemporalSmoother,
    bone_directions,
    skeleton_scale,
)
from skpose.baselines import rfr_tagger
from skpose.metrics import bone_length_cv, mean_sum_joint_error

X, Y, TAGS, G = toy_skeletons(n_frames=15, n_sequences=3, random_state=2)
P = X[:, :60].reshape(-1, 20, 3)  # (n, J, 3)
PC = np.concatenate([P, X[:, 60:, None]], axis=2)  # (n, J, 4), confidence as the fourth channel


@pytest.fixture(autouse=True)
def _numpy_minimiser(monkeypatch):
    # the compiled twin gives the same numbers; skipping its compilation keeps this module fast
    monkeypatch.setenv("SKPOSE_DISABLE_NUMBA", "1")


@pytest.fixture(scope="module")
def rfrt():
    return TemporalSmoother(OffsetForestRegressor(n_estimators=4, random_state=0), bandwidth=0.5).fit(X, Y, groups=G)


def test_joint_arrays_everywhere(rfrt):
    """Rule 1: (n, J, 3) positions and (n, J, 4) positions + confidence, wherever skeletons are taken."""
    ref = rfrt.predict(X, groups=G)
    np.testing.assert_array_equal(rfrt.predict(PC, groups=G), ref)
    fitted_on_arrays = TemporalSmoother(OffsetForestRegressor(n_estimators=4, random_state=0), bandwidth=0.5)
    fitted_on_arrays.fit(PC, Y.reshape(-1, 20, 3), groups=G)  # ground truth as joint arrays too
    np.testing.assert_array_equal(fitted_on_arrays.predict(X, groups=G), ref)
    assert rfrt.score(PC, Y.reshape(-1, 20, 3), groups=G) == rfrt.score(X, Y, groups=G)
    live = rfrt.stream()
    rows = np.flatnonzero(G == 0)
    np.testing.assert_array_equal([live.update(PC[i]) for i in rows], ref[rows])  # one (J, 4) frame at a time
    rfr = rfrt.estimator_
    assert rfr.score(P, Y.reshape(-1, 20, 3)) == rfr.score(X[:, :60], Y)
    np.testing.assert_array_equal(SkeletonNormalizer().fit(X).transform(PC), SkeletonNormalizer().fit(X).transform(X))
    assert mean_sum_joint_error(Y.reshape(-1, 20, 3), PC) == mean_sum_joint_error(Y, X)
    np.testing.assert_array_equal(skeleton_scale(PC), skeleton_scale(X))
    np.testing.assert_array_equal(bone_directions(PC), bone_directions(P))
    assert bone_length_cv(PC, G) == bone_length_cv(X, G)


def test_wrong_joint_arrays_say_what_is_expected(rfrt):
    with pytest.raises(ValueError, match=r"shape \(45, 25, 3\); joint arrays must be \(n_frames, 20, 3\)"):
        rfrt.predict(np.zeros((45, 25, 3)))
    with pytest.raises(ValueError, match=r"\(n_frames, 20, 3\) positions or \(n_frames, 20, 4\)"):
        skeleton_scale(np.zeros((2, 20, 5)))


def test_positions_only_after_fitting_with_confidences(rfrt):
    """Rule 2: 3 J columns after fitting on 4 J mean every joint tracked (confidence 1)."""
    tracked = X.copy()
    tracked[:, 60:] = 1.0
    np.testing.assert_array_equal(rfrt.predict(X[:, :60], groups=G), rfrt.predict(tracked, groups=G))
    live = rfrt.stream()
    assert np.array_equal(live.update(X[0, :60]), rfrt.stream().update(tracked[0]))


def test_confidences_after_fitting_on_positions_are_ignored_with_one_warning():
    """Rule 3: 4 J columns after fitting on 3 J: confidences dropped, said once per estimator."""
    model = OffsetForestRegressor(n_estimators=3, random_state=0).fit(X[:, :60], Y)
    with pytest.warns(UserWarning, match=r"fitted on 60-column rows .* the 20 confidence columns of X are ignored"):
        out = model.predict(X)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        np.testing.assert_array_equal(model.predict(X), out)
    np.testing.assert_array_equal(out, model.predict(X[:, :60]))
    other = OffsetForestRegressor(n_estimators=3, random_state=0).fit(X[:, :60], Y)
    with pytest.warns(UserWarning, match="ignored"):  # once per estimator, not once per session
        other.predict(X)


def test_a_zero_joint_is_untracked(rfrt):
    """Rule 4: a joint at exactly (0, 0, 0) is not tracked: imputed like a NaN joint and flagged inferred."""
    zero, nan = X.copy(), X.copy()
    hand = KINECT20.index("HandLeft")
    zero[4, 3 * hand : 3 * hand + 3] = 0.0
    nan[4, 3 * hand : 3 * hand + 3] = np.nan
    H = SkeletonNormalizer().fit(X).transform(zero)
    assert H[4, 57 + hand] == 0.0  # its confidence feature says "inferred"
    np.testing.assert_array_equal(H, SkeletonNormalizer().fit(X).transform(nan))
    np.testing.assert_array_equal(rfrt.predict(zero, groups=G), rfrt.predict(nan, groups=G))
    assert np.all(np.isfinite(rfrt.predict(zero, groups=G)))
    # a single zero coordinate is a position: only all three make an untracked joint
    one = X.copy()
    one[4, 3 * hand] = 0.0
    assert SkeletonNormalizer().fit(X).transform(one)[4, 57 + hand] == X[4, 60 + hand]


def test_a_lost_frame_gets_the_error_of_an_all_nan_frame(rfrt):
    """Rule 5: every joint at (0, 0, 0) is a lost frame: the same error as an all-NaN frame."""
    messages = []
    for value in (np.nan, 0.0):
        lost = X.copy()
        lost[6, :60] = value
        with pytest.raises(ValueError, match="every joint missing") as info:
            rfrt.predict(lost, groups=G)
        messages.append(str(info.value))
        with pytest.raises(ValueError, match="every joint missing"):
            rfrt.stream().update(lost[6])
    assert messages[0] == messages[1]
    lost = X.copy()
    lost[6, :60] = 0.0
    for geometry in (skeleton_scale, lambda a: mean_sum_joint_error(Y, a)):
        with pytest.raises(ValueError, match=r"lost frames, every joint at \(0, 0, 0\), e.g. row 6"):
            geometry(lost)


def test_a_tagger_given_skeletons_says_so():
    """Rule 6: a tagger (a TemporalSmoother with bounds) given 3 J-column targets names the mistake."""
    tagger = TemporalSmoother(rfr_tagger(n_estimators=3, random_state=0), bounds=(0.0, 1.0))
    with pytest.raises(ValueError, match=r"is a tagger, but y has 60 columns: the joint positions of 'kinect20'"):
        tagger.fit(X, Y, groups=G)
    assert tagger.fit(X, TAGS, groups=G).predict(X[:3]).shape == (3,)
    from skpose.baselines import lr_tagger

    with pytest.raises(ValueError, match=r"LogisticLinkRegressor is a tagger.*60 columns look like skeletons"):
        lr_tagger().fit(X, Y)
