import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from skpose import KINECT20, Skeleton, flatten_skeleton, skeleton_scale
from skpose._scale import scale_from_positions


def test_template_has_unit_scale():
    assert abs(skeleton_scale(KINECT20.template[None])[0] - 1.0) < 1e-9


def test_scaled_translated_template():
    X = flatten_skeleton(1.7 * KINECT20.template[None] + np.array([3.0, -2.0, 11.0]), np.ones((1, 20)))
    assert abs(skeleton_scale(X)[0] - 1.7) < 1e-9
    assert abs(skeleton_scale(X[:, :60])[0] - 1.7) < 1e-9


def _reference_scale(pos):
    """Literal Eq. 1-2, one frame at a time."""
    sk = KINECT20
    r = []
    for j in sk.stable_indices:
        p = sk.parents[j]
        r.append(np.linalg.norm(pos[j] - pos[p]) / np.linalg.norm(sk.template[j] - sk.template[p]))
    r = np.array(r)
    mean = r.sum() / len(r)
    th = 3 * np.sqrt(np.sum((r - mean) ** 2) / len(r))
    keep = np.abs(r - mean) <= th
    if th == 0 or keep.sum() == 0:
        return mean
    return (r * keep).sum() / keep.sum()


def test_three_sigma_rule_cannot_reject_one_of_nine_ratios():
    # Samuelson's inequality: |r_i - mean| <= std * sqrt(n - 1) = 2.83 std for the nine
    # stable bones, so Eq. 1-2 as written average all nine ratios, outliers included.
    pos = KINECT20.template.copy()
    i, p = KINECT20.index("Head"), KINECT20.index("ShoulderCenter")
    pos[i] = pos[p] + (pos[i] - pos[p]) * 30.0  # Head is a leaf: one ratio changes
    lam = skeleton_scale(pos[None])[0]
    assert lam == pytest.approx(_reference_scale(pos))
    assert lam == pytest.approx((30 + 8) / 9)


def _chain(n):
    names = [f"j{k}" for k in range(n)]
    template = np.c_[np.zeros(n), np.arange(n, dtype=float), np.zeros(n)]
    return Skeleton(f"chain{n}", names, [-1] + list(range(n - 1)), template, names[1:])


def test_outlier_ratio_is_rejected_with_enough_stable_bones():
    sk = _chain(16)  # 15 stable bones: one outlier can exceed 3 sigma
    pos = sk.template.copy()
    pos[8:] += np.array([0.0, 9.0, 0.0])  # bone 7-8 is ten times too long
    assert skeleton_scale(pos[None], sk)[0] == pytest.approx(1.0)
    assert np.mean([10.0] + [1.0] * 14) > 1.5
    # two equal outliers of fifteen lie sqrt(13 / 2) = 2.55 sigma out: both kept
    pos[8:] -= np.array([0.0, 7.0, 0.0])
    pos[4:] += np.array([0.0, 2.0, 0.0])
    assert skeleton_scale(pos[None], sk)[0] == pytest.approx((3 + 3 + 13) / 15)


def test_median_method_is_robust():
    pos = KINECT20.template.copy()
    i, p = KINECT20.index("Head"), KINECT20.index("ShoulderCenter")
    pos[i] = pos[p] + (pos[i] - pos[p]) * 30.0
    assert skeleton_scale(pos[None], method="median")[0] == pytest.approx(1.0)


def test_matches_literal_equations_on_noisy_frames():
    rng = np.random.default_rng(1)
    pos = KINECT20.template[None] * rng.uniform(0.8, 1.3, size=(50, 1, 1))
    pos = pos + rng.normal(scale=0.03, size=pos.shape)
    pos[::7, 13] += 0.6  # knee outliers
    expected = np.array([_reference_scale(p) for p in pos])
    assert np.allclose(skeleton_scale(pos), expected, rtol=1e-12)


def test_degenerate_skeleton_has_zero_scale():
    # every joint at one point in front of the sensor (all zeros would be a lost frame)
    assert skeleton_scale(np.tile([0.1, 0.2, 2.5], (2, 20))).tolist() == [0.0, 0.0]


def test_lost_frame_is_refused_like_a_nan_frame():
    """Forgiving input: a frame with every joint at (0, 0, 0) is a lost frame."""
    X = flatten_skeleton(np.stack([KINECT20.template + [0, 0, 2.5], np.zeros((20, 3))]))
    with pytest.raises(ValueError, match=r"lost frames.*row 1"):
        skeleton_scale(X)


def test_joint_arrays_with_a_confidence_channel():
    """Forgiving input: (n, J, 4) arrays, the fourth channel confidence, are accepted."""
    pos = 1.3 * KINECT20.template[None] + [0.0, 0.0, 2.5]
    with_conf = np.concatenate([pos, np.zeros((1, 20, 1))], axis=2)
    assert skeleton_scale(with_conf)[0] == pytest.approx(1.3)


def test_errors():
    with pytest.raises(ValueError, match="61 columns"):
        skeleton_scale(np.zeros((2, 61)))
    X = flatten_skeleton(KINECT20.template[None])
    X[0, 4] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        skeleton_scale(X)


@settings(max_examples=60, deadline=None)
@given(
    s=st.floats(1e-3, 1e3),
    shift=st.tuples(*[st.floats(-100, 100)] * 3),
    seed=st.integers(0, 2**31 - 1),
)
def test_scale_equivariance(s, shift, seed):
    rng = np.random.default_rng(seed)
    pos = KINECT20.template[None] + rng.normal(scale=0.05, size=(3, 20, 3))
    base = scale_from_positions(pos, KINECT20)
    moved = scale_from_positions(s * pos + np.array(shift), KINECT20)
    assert np.allclose(moved, s * base, rtol=1e-7)
