"""pair_recordings (clock, registration, joint map, errors) and ground truth with gaps."""

import numpy as np
import pytest

from skpose import KINECT20, CascadeRegressor, OffsetForestRegressor, TemporalSmoother, baselines
from skpose.datasets import default_joint_map, make_swings, pair_recordings
from skpose.datasets._clock import interpolate
from skpose.datasets._rigid import robust_rigid_fit, rotation_angle
from skpose.metrics import mean_per_joint_position_error, mean_sum_joint_error

LIMBS = ["ShoulderLeft", "ElbowLeft", "WristLeft", "ShoulderRight", "ElbowRight", "WristRight",
         "HipLeft", "KneeLeft", "AnkleLeft", "HipRight", "KneeRight", "AnkleRight"]  # fmt: skip
LIMB_IDX = [KINECT20.index(n) for n in LIMBS]


def _rotation(axis, deg):
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    t = np.radians(deg)
    return np.eye(3) + np.sin(t) * K + (1 - np.cos(t)) * K @ K


@pytest.fixture(scope="module")
def swings():
    return make_swings(n_sequences=2, n_subjects=1, random_state=3)


def _pair_case(swings, offset=2.3, rate=1.0004, R=None, noise=0.0, seed=0, simulated=True):
    """A 30 Hz tracker (simulated Kinect, or the truth plus 1 cm noise) and a 120 Hz mocap of the truth."""
    rng = np.random.default_rng(seed)
    truth = swings.y.reshape(-1, 20, 3)
    t = np.arange(len(truth)) / 30.0
    t_m = np.arange(0.0, t[-1], 1 / 120.0)  # mocap clock: t_tracker = offset + rate * t_m
    lab = interpolate(t, truth, rate * t_m)
    R = _rotation([0.3, 1.0, -0.2], 35.0) if R is None else R
    lab = lab @ R.T + np.array([1.0, -0.5, 3.0]) + rng.normal(scale=noise, size=lab.shape)
    rows = swings.X if simulated else (swings.y + rng.normal(scale=0.01, size=swings.y.shape))
    tracker = (t + offset, rows)
    mocap = (t_m, {n: lab[:, KINECT20.index(n)] for n in LIMBS})
    return tracker, mocap, R


def test_recovers_clock_and_frame(swings):
    tracker, mocap, R = _pair_case(swings, rate=1.012, simulated=False)
    X, y, good, rep = pair_recordings(tracker, mocap, rate_range=(0.97, 1.03))
    assert abs(rep.offset - 2.3) * 30 < 0.5  # within half a tracker frame
    assert abs(rep.rate - 1.012) < 1.5e-3
    # sensor = R_est @ lab + t  and  lab = R @ sensor + c, so R_est ~ R^T
    assert rotation_angle(rep.rotation @ R) < 0.5
    assert rep.confidence > 0.9 and rep.margin > 0.05
    assert X.shape == (len(rep.rows), 80 if X.shape[1] == 80 else 60) and y.shape == (len(rep.rows), 60)
    known = np.isfinite(y.reshape(len(y), 20, 3)).all(axis=2)
    assert known[good][:, LIMB_IDX].all() and not known[:, [0, 1, 2, 3, 7, 11, 15, 19]].any()
    assert good.mean() > 0.9
    text = str(rep)
    assert "clock" in text and "ShoulderLeft" in text


@pytest.mark.parametrize("rate_range", [(0.98, 1.02), (1.0, 1.0)])
def test_rate_stays_in_range(rate_range):
    # one short swing: the correlation is flat in the rate, and the refinement
    # once wandered to 1.057 with (0.98, 1.02) asked for
    swing = make_swings(n_sequences=1, random_state=5)
    tracker, mocap, _ = _pair_case(swing, rate=1.0)
    rep = pair_recordings(tracker, mocap, rate_range=rate_range)[3]
    assert rate_range[0] - 1e-9 <= rep.rate <= rate_range[1] + 1e-9


def test_exact_pairs_are_reproduced():
    """Noise-free points: the rigid fit is exact and the resampling reproduces the truth."""
    rng = np.random.default_rng(0)
    pts = rng.normal(size=(50, 6, 3))
    R = _rotation([1, 2, 3], 70)
    fit = robust_rigid_fit(pts @ R.T + [1, 2, 3], pts)
    assert rotation_angle(fit.rotation @ R) < 1e-6
    np.testing.assert_allclose(fit.translation, -R.T @ [1, 2, 3], atol=1e-8)
    vertical = robust_rigid_fit(pts @ _rotation([0, 1, 0], 50).T, pts, up=np.array([0.0, 1.0, 0.0]))
    assert rotation_angle(vertical.rotation @ _rotation([0, 1, 0], 50)) < 1e-6


def test_rigid_fit_trims_a_misplaced_joint():
    rng = np.random.default_rng(1)
    pts = rng.normal(size=(200, 8, 3))
    R = _rotation([0, 0, 1], 20)
    dst = pts @ R.T
    dst[:, 3] += [0.0, 0.0, 0.6]  # one joint systematically 60 cm off
    dst[::17] += rng.normal(scale=2.0, size=dst[::17].shape)  # some wild frames
    fit = robust_rigid_fit(pts, dst)
    assert rotation_angle(fit.rotation @ R.T) < 0.5


def test_no_extrapolation(swings):
    tracker, mocap, _ = _pair_case(swings, offset=0.0, rate=1.0)
    t_m, table = mocap
    short = (t_m[: len(t_m) // 2 + 300], {k: v[: len(t_m) // 2 + 300] for k, v in table.items()})
    X, y, good, rep = pair_recordings(tracker, short, rate_range=1.0)
    t_rows = tracker[0][rep.rows]
    assert t_rows.max() <= short[0][-1] + rep.offset + 1e-6
    assert len(rep.rows) < len(tracker[0])


def test_default_joint_map_spellings():
    m = default_joint_map(["LSHO", "RSHO", "l_elbow", "RightElbow", "LWRIST", "WristRight", "LKNE", "pelvis", "CLUB"])
    assert m == {"LSHO": "ShoulderLeft", "RSHO": "ShoulderRight", "l_elbow": "ElbowLeft",
                 "RightElbow": "ElbowRight", "LWRIST": "WristLeft", "WristRight": "WristRight",
                 "LKNE": "KneeLeft", "pelvis": "HipCenter"}  # fmt: skip


def test_surface_offsets_and_swap_flags(swings):
    tracker, mocap, R = _pair_case(swings, offset=0.7, rate=1.0, R=np.eye(3), simulated=False)
    t_m, table = mocap
    table = dict(table)
    table["KneeLeft"] = table["KneeLeft"] + [0.0, 0.0, -0.06]  # a target 6 cm off (roughly constant)
    swapped = table["WristLeft"].copy()
    table["WristLeft"][400:440], table["WristRight"][400:440] = table["WristRight"][400:440], swapped[400:440]
    X, y, good, rep = pair_recordings(tracker, (t_m, table), surface_offsets=True, rate_range=1.0)
    assert len(rep.flagged_frames) > 0 and not good[rep.flagged_frames].any()
    assert np.linalg.norm(rep.surface_offsets["KneeLeft"]) > 0.03
    _, _, _, plain = pair_recordings(tracker, (t_m, table), rate_range=1.0)
    assert rep.residual["KneeLeft"] < 0.8 * plain.residual["KneeLeft"]


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda tr, mo: ((tr[0][::-1], tr[1]), mo), "not strictly increasing"),
        (lambda tr, mo: (tr, (mo[0] + 1000.0, mo[1])), "do not overlap"),
        (lambda tr, mo: (tr, (mo[0], {k: mo[1][k] for k in LIMBS[:2]})), "at least 3"),
        (lambda tr, mo: (tr, (mo[0], {k: np.full_like(v, np.nan) for k, v in mo[1].items()})), "NaN"),
    ],
)
def test_bad_input(swings, change, message):
    tracker, mocap, _ = _pair_case(swings)
    tr, mo = change(tracker, mocap)
    kw = {"max_offset": 10.0} if message == "do not overlap" else {}
    with pytest.raises(ValueError, match=message):
        pair_recordings(tr, mo, **kw)


def test_bad_joint_map(swings):
    tracker, mocap, _ = _pair_case(swings)
    with pytest.raises(ValueError, match="does not have"):
        pair_recordings(tracker, mocap, joint_map={n: n for n in LIMBS[:3]} | {"ElbowLeft": "Elbow"})
    with pytest.raises(ValueError, match="mocap does not have"):
        pair_recordings(tracker, mocap, joint_map={"LeftThumb": "HandLeft", **{n: n for n in LIMBS[:3]}})


# ---------------------------------------------------------------- ground truth with gaps


@pytest.fixture(scope="module")
def gaps_data():
    return make_swings(n_sequences=6, random_state=0), make_swings(n_sequences=2, random_state=1)


def _without(y, joints, rows=slice(None)):
    out = y.copy().reshape(len(y), 20, 3)
    out[np.ix_(np.arange(len(y))[rows], joints)] = np.nan
    return out.reshape(len(y), -1)


def test_unknown_joint_does_not_change_the_others(gaps_data):
    train, test = gaps_data
    head = KINECT20.index("Head")
    with_nan = _without(train.y, [head])
    # "leaving the joint out": its target carries no information (the tracker's own value)
    left_out = train.y.copy().reshape(-1, 20, 3)
    left_out[:, head] = train.X[:, :60].reshape(-1, 20, 3)[:, head]
    a = OffsetForestRegressor(8, random_state=0).fit(train.X, with_nan).predict(test.X)
    b = OffsetForestRegressor(8, random_state=0).fit(train.X, left_out.reshape(len(left_out), -1)).predict(test.X)
    others = np.ones(60, bool)
    others[3 * head : 3 * head + 3] = False
    np.testing.assert_allclose(a[:, others], b[:, others])
    # a joint that never had ground truth is returned as the tracker gave it
    np.testing.assert_allclose(a[:, ~others], test.X[:, 3 * head : 3 * head + 3])


@pytest.mark.parametrize(
    "make",
    [baselines.ksys_regressor, lambda: baselines.rfra_regressor(4, random_state=0), baselines.knn_regressor],
    ids=["ksys-exemplar", "rfra-absolute", "knn-offset"],
)
def test_never_known_joint_is_the_trackers_for_every_target_kind(gaps_data, make):
    # a filled 0 is "no correction" only for offset targets; exemplar and
    # absolute targets once put such a joint up to 50 cm from the tracker's
    train, test = gaps_data
    head = KINECT20.index("Head")
    model = make().fit(train.X[:300], _without(train.y[:300], [head]))
    assert model.unknown_joints_.tolist() == [j == head for j in range(20)]
    pred = model.predict(test.X[:40])
    np.testing.assert_array_equal(pred[:, 3 * head : 3 * head + 3], test.X[:40, 3 * head : 3 * head + 3])
    assert np.isfinite(pred).all()


def test_partly_missing_joint_not_biased_to_zero_offset(gaps_data):
    train, test = gaps_data
    legs = [KINECT20.index(n) for n in ("KneeLeft", "AnkleLeft", "KneeRight", "AnkleRight")]
    half = np.isin(train.groups, np.unique(train.groups)[::2])
    gappy = _without(train.y, legs, half)
    full = OffsetForestRegressor(8, random_state=0).fit(train.X, train.y).predict(test.X)
    part = OffsetForestRegressor(8, random_state=0).fit(train.X, gappy).predict(test.X)
    cols = np.concatenate([np.arange(3 * j, 3 * j + 3) for j in legs])
    zero_filled = train.y.copy().reshape(-1, 20, 3)
    zero_filled[np.ix_(half, legs)] = train.X[:, :60].reshape(-1, 20, 3)[np.ix_(half, legs)]
    zf = OffsetForestRegressor(8, random_state=0).fit(train.X, zero_filled.reshape(len(zero_filled), -1))
    zf = zf.predict(test.X)

    def mean_offset(pred):  # the average correction the model applies to the legs, metres
        return np.linalg.norm((pred[:, cols] - test.X[:, cols]).reshape(len(pred), -1, 3).mean(axis=0), axis=1)

    # filling the gaps with "no correction" shrinks the legs' correction toward zero; known-only leaves do not
    ratio_gaps = mean_offset(part).mean() / mean_offset(full).mean()
    ratio_zero = mean_offset(zf).mean() / mean_offset(full).mean()
    assert ratio_gaps > 0.85 and ratio_zero < ratio_gaps - 0.1


@pytest.mark.parametrize(
    "make",
    [
        lambda: CascadeRegressor(OffsetForestRegressor(4, random_state=0), n_layers=2),
        lambda: TemporalSmoother(OffsetForestRegressor(4, random_state=0)),
        baselines.ksys_regressor,
        lambda: baselines.rfra_regressor(4, random_state=0),
        lambda: baselines.knn_regressor(),
        lambda: baselines.gpr_regressor(random_state=0),
        lambda: baselines.svr_regressor(),
    ],
)
def test_estimators_accept_nan_targets(gaps_data, make):
    train, test = gaps_data
    y = _without(train.y, [0, 1, 2, 3, 7, 11, 15, 19])
    pred = make().fit(train.X[:200], y[:200]).predict(test.X[:50])
    assert pred.shape == (50, 60) and np.isfinite(pred).all()


def test_metrics_skip_unknown_joints():
    gt = np.zeros((3, 60))
    pred = np.zeros((3, 60))
    pred[:, 0] = 0.1
    gt[:, 0:3] = np.nan
    msje, n = mean_sum_joint_error(gt, pred, return_count=True)
    assert msje == 0.0 and n == 3 * 19
    mpjpe, n = mean_per_joint_position_error(gt, pred, return_count=True)
    assert mpjpe == 0.0 and n == 57
    with pytest.raises(ValueError, match="NaN everywhere"):
        mean_sum_joint_error(np.full((1, 60), np.nan), pred[:1])
    with pytest.raises(ValueError, match="y_pred"):
        mean_sum_joint_error(np.ones((1, 60)), np.full((1, 60), np.nan))
