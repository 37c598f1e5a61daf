"""Readers of real recordings: MSR Action3D, Kinect SDK text, C3D (GEARS), BVH."""

import io
import re
import sys
import warnings

import numpy as np
import pytest
from helpers import shared_data

from skpose import KINECT20
from skpose.datasets import (
    CMU_JOINT_MAP,
    GEARS_REQUIRED_MARKERS,
    MSR_JOINT_ORDER,
    _gears,
    gears_joint_centers,
    read_bvh,
    read_c3d,
    read_kinect_sdk_text,
    read_msr_action3d,
    read_utkinect_labels,
    resample,
    to_sensor_space,
)
from skpose.metrics import bone_length_cv

J = KINECT20.index
T = KINECT20.template


def _write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return path


def _positions(X):
    return np.asarray(X)[:, :60].reshape(-1, 20, 3)


def _yaw(angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


# --------------------------------------------------------------------------- MSR Action3D


def _msr_text(frames, confidences):
    """Frames (n, 20, 3) in KINECT20 order written in the MSR joint order."""
    order = [J(name) for name in MSR_JOINT_ORDER]
    lines = [
        f"{x:.6f} {y:.6f} {z:.6f} {c:.6f}"
        for pos, conf in zip(frames, confidences, strict=True)
        for (x, y, z), c in zip(pos[order], conf[order], strict=True)
    ]
    return "\n".join(lines) + "\n"


def test_msr_reorders_to_kinect20(tmp_path):
    frames = np.stack([T + [0.0, 0.0, 2.5], T + [0.1, 0.0, 2.6]])
    conf = np.tile(np.linspace(0.0, 1.0, 20), (2, 1))
    path = _write(tmp_path, "a19_s03_e02_skeleton3D.txt", _msr_text(frames, conf))
    data = read_msr_action3d(path)
    assert data.X.shape == (2, 80)
    np.testing.assert_allclose(_positions(data.X), frames, atol=1e-6)
    np.testing.assert_allclose(data.X[:, 60:], conf, atol=1e-6)
    assert data.frame_rate == 15.0
    np.testing.assert_allclose(data.time, [0.0, 1 / 15])
    assert (data.action, data.subject, data.take, data.action_name) == (19, 3, 2, "golf swing")
    assert data.joint_names == list(KINECT20.joint_names)
    assert data.tracked.all() and str(path) == data.filename


def test_msr_real_file_layout():
    path = shared_data("msr_action3d", "a19_s01_e01_skeleton3D.txt")
    n_lines = sum(1 for line in path.read_text().splitlines() if line.strip())
    data = read_msr_action3d(path)
    assert data.X.shape == (n_lines // 20, 80) and n_lines % 20 == 0
    conf = data.X[:, 60:]
    assert conf.min() >= 0 and conf.max() <= 1
    pos = _positions(data.X).mean(axis=0)
    assert pos[J("Head"), 1] > pos[J("ShoulderCenter"), 1] > pos[J("Spine"), 1] > pos[J("HipCenter"), 1]
    assert pos[J("ShoulderLeft"), 0] < pos[J("ShoulderRight"), 0]
    assert pos[J("HandLeft"), 0] < pos[J("HandRight"), 0]
    assert 2.0 < pos[J("HipCenter"), 2] < 3.2  # about 2.5 m from the camera


def test_msr_all_real_files():
    folder = shared_data("msr_action3d")
    files = sorted(folder.glob("*_skeleton3D.txt"))
    assert files
    hands, fractional = [], 0
    for path in files:
        data = read_msr_action3d(path)
        n_lines = sum(1 for line in path.read_text().splitlines() if line.strip())
        assert data.X.shape == (n_lines // 20, 80), path.name
        conf = data.X[:, 60:]
        assert conf.min() >= 0 and conf.max() <= 1
        fractional += int(np.sum((conf > 0) & (conf < 1)))
        # lost frames: all-zero positions with zero confidences
        assert np.all(conf[~data.tracked] == 0)
        pos = _positions(data.X)[data.tracked].mean(axis=0)
        assert pos[J("ShoulderLeft"), 0] < pos[J("ShoulderRight"), 0], path.name
        assert pos[J("Head"), 1] > pos[J("ShoulderCenter"), 1] > pos[J("HipCenter"), 1], path.name
        hands.append(pos[J("HandLeft"), 0] - pos[J("HandRight"), 0])
    assert np.mean(hands) < 0
    assert fractional > 0  # the README says 0/1; the files also hold fractional confidences


def test_msr_lost_frames_are_flagged():
    data = read_msr_action3d(shared_data("msr_action3d", "a20_s02_e01_skeleton3D.txt"))
    assert 0 < (~data.tracked).sum() < len(data.tracked)
    assert np.all(data.X[~data.tracked] == 0)


def _msr_lines(n_frames=2):
    return _msr_text(np.repeat(T[None] + [0, 0, 2.5], n_frames, axis=0), np.ones((n_frames, 20))).splitlines()


@pytest.mark.parametrize(
    "edit, message",
    [
        (lambda ls: ls[:40] + ["0.1 0.2 0.3"] + ls[41:], r"line 41: expected 4 numbers, got 3"),
        (lambda ls: ls[:6] + ["0.1 abc 0.3 1"] + ls[7:], r"line 7: 'abc' is not a number"),
        (lambda ls: ls[:25], r"line 21: incomplete last frame: 5 of 20 joint lines"),
        (lambda ls: ls[:2] + ["0.1 0.2 0.3 1.5"] + ls[3:], r"line 3: confidence 1.5 is outside \[0, 1\]"),
        (lambda ls: ls[:9] + ["0.1 nan 0.3 1"] + ls[10:], r"line 10: non-finite value 'nan'"),
        (lambda ls: [], r"no skeleton lines"),
    ],
)
def test_msr_malformed_files_name_file_and_line(tmp_path, edit, message):
    path = _write(tmp_path, "a19_s01_e01_skeleton3D.txt", "\n".join(edit(_msr_lines())) + "\n")
    with pytest.raises(ValueError, match=re.escape(str(path)) + ".*" + message):
        read_msr_action3d(path)


def test_msr_blank_lines_keep_true_line_numbers(tmp_path):
    lines = _msr_lines()
    text = "\n".join(["", ""] + lines[:30] + ["1 2"] + lines[31:]) + "\n"
    with pytest.raises(ValueError, match=r"line 33: expected 4 numbers, got 2"):
        read_msr_action3d(_write(tmp_path, "blank.txt", text))


def test_binary_file_gives_a_line_numbered_error(tmp_path):
    path = tmp_path / "a01_s01_e01_skeleton3D.txt"
    path.write_bytes(b"0.1 0.2 0.3 1\n\xff\xfe\x00\x01 2 3 4\n")
    with pytest.raises(ValueError, match=r"skeleton3D\.txt, line 2: .* is not a number"):
        read_msr_action3d(path)


def test_byte_order_mark_is_ignored(tmp_path):
    path = tmp_path / "bom.bvh"
    path.write_bytes(b"\xef\xbb\xbf" + _CHAIN.encode())
    assert read_bvh(path, facing=[0, 0, -1]).bvh_positions.shape == (2, 4, 3)


def test_readers_raise_file_not_found(tmp_path):
    missing = tmp_path / "nope.txt"
    for reader in (read_msr_action3d, read_kinect_sdk_text, read_utkinect_labels, read_bvh, read_c3d):
        with pytest.raises(FileNotFoundError):
            reader(missing)


# --------------------------------------------------------------------------- Kinect SDK text


def _sdk_line(frame_id, positions):
    return " ".join([str(frame_id)] + [f"{v:.6f}" for v in np.ravel(positions)])


def test_kinect_sdk_text_keeps_file_order(tmp_path):
    ids = [190, 194, 194, 196, 210]
    frames = [T + [0.01 * k, 0.0, 2.0] for k in range(len(ids))]
    text = "\n".join(_sdk_line(i, f) for i, f in zip(ids, frames, strict=True)) + "\n"
    data = read_kinect_sdk_text(_write(tmp_path, "joints_s07_e02.txt", text))
    assert data.X.shape == (5, 80)
    np.testing.assert_allclose(_positions(data.X), frames, atol=1e-6)
    assert np.all(data.X[:, 60:] == 1.0)
    assert data.frame_ids.tolist() == ids and data.frame_ids.dtype.kind == "i"
    np.testing.assert_allclose(data.time, np.array(ids) / 30.0)
    assert data.sequence == "s07_e02" and data.frame_rate == 30.0


def test_utkinect_real_files():
    for name, n_rows, repeats in (("joints_s01_e01.txt", 560, 15), ("joints_s02_e01.txt", 597, 10)):
        data = read_kinect_sdk_text(shared_data("utkinect", name))
        assert data.X.shape == (n_rows, 80)
        steps = np.diff(data.frame_ids)
        assert steps.min() >= 0 and (steps == 0).sum() == repeats  # ids repeat, and skip
        assert steps.max() > 1
        pos = _positions(data.X)
        assert np.all(pos[:, J("ShoulderLeft"), 0] < pos[:, J("ShoulderRight"), 0])
        mean = pos.mean(axis=0)
        assert mean[J("Head"), 1] > mean[J("ShoulderCenter"), 1] > mean[J("HipCenter"), 1]
        assert mean[J("HandLeft"), 0] < mean[J("HandRight"), 0]


def test_utkinect_labels(tmp_path):
    text = "s01_e01\nwalk: 252 390\nstandUp: 704 752 \n\ns02_e01\ncarry:  NaN NaN\n"
    labels = read_utkinect_labels(_write(tmp_path, "actionLabel.txt", text))
    assert labels == {"s01_e01": {"walk": (252, 390), "standUp": (704, 752)}, "s02_e01": {"carry": None}}


def test_utkinect_real_labels_match_the_joint_files():
    labels = read_utkinect_labels(shared_data("utkinect", "actionLabel.txt"))
    assert len(labels) == 20 and all(len(v) == 10 for v in labels.values())
    assert labels["s10_e02"]["carry"] is None
    data = read_kinect_sdk_text(shared_data("utkinect", "joints_s01_e01.txt"))
    first, last = labels[data.sequence]["walk"]
    assert data.frame_ids.min() <= first < last <= data.frame_ids.max()


@pytest.mark.parametrize(
    "bad_line, message",
    [
        (_sdk_line(200, T[:19]) + " 0 0", r"line 2: expected 61 numbers, got 60"),
        (_sdk_line(200, T).replace("200", "200.5", 1), r"line 2: frame id 200.5 is not a whole number"),
        (_sdk_line(200, T).replace("200", "x1", 1), r"line 2: 'x1' is not a number"),
    ],
)
def test_kinect_sdk_text_malformed(tmp_path, bad_line, message):
    text = "\n".join([_sdk_line(190, T), bad_line, _sdk_line(210, T)]) + "\n"
    path = _write(tmp_path, "joints_s01_e01.txt", text)
    with pytest.raises(ValueError, match=re.escape(str(path)) + ".*" + message):
        read_kinect_sdk_text(path)


@pytest.mark.parametrize(
    "text, message",
    [
        ("walk: 1 2\n", r"line 1: action line before any sequence name"),
        ("s01_e01\nwalk: 1\n", r"line 2: expected 2 frame ids after ':', got 1"),
        ("s01_e01\nwalk: 1 b\n", r"line 2: frame ids must be whole numbers"),
        ("s01 e01\n", r"line 1: expected a sequence name"),
    ],
)
def test_utkinect_labels_malformed(tmp_path, text, message):
    with pytest.raises(ValueError, match=r"actionLabel\.txt, " + message):
        read_utkinect_labels(_write(tmp_path, "actionLabel.txt", text))


# --------------------------------------------------------------------------- C3D


def _c3d_bytes(labels, frames, rate=120.0, units="mm  "):
    """A float C3D file; ``frames`` (n, k, 3) with NaN for missing markers."""
    c3d = pytest.importorskip("c3d")
    writer = c3d.Writer(point_rate=rate, point_scale=-1.0, point_units=units)
    writer.set_point_labels(labels)
    rows = []
    for frame in frames:
        points = np.zeros((len(labels), 5), np.float32)
        missing = np.isnan(frame).any(axis=1)
        points[:, :3] = np.nan_to_num(frame)
        points[missing, 3] = -1.0
        rows.append((points, np.zeros((0, 0))))
    writer.add_frames(rows)
    buffer = io.BytesIO()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the package notes that there is no analog data
        writer.write(buffer)
    return buffer.getvalue()


def test_c3d_markers_units_and_missing(tmp_path):
    frames = np.array([[[1000.0, 2000.0, 3000.0], [np.nan] * 3], [[1010.0, 2000.0, 3000.0], [5.0, 6.0, 7.0]]])
    path = tmp_path / "two.c3d"
    path.write_bytes(_c3d_bytes(["A", "B"], frames, rate=200.0))
    data = read_c3d(path, marker_set=None)
    assert data.marker_names == ["A", "B"] and data.frame_rate == 200.0
    np.testing.assert_allclose(data.markers[:, 0], [[1.0, 2.0, 3.0], [1.01, 2.0, 3.0]], rtol=1e-6)
    assert np.isnan(data.markers[0, 1]).all()
    np.testing.assert_allclose(data.markers[1, 1], [0.005, 0.006, 0.007], rtol=1e-5)
    assert "y" not in data


def test_c3d_truncated_and_garbage_files(tmp_path):
    frames = np.ones((40, 3, 3))
    raw = _c3d_bytes(["A", "B", "C"], frames)
    truncated = tmp_path / "cut.c3d"
    truncated.write_bytes(raw[: len(raw) - 1024])
    with pytest.raises(
        ValueError, match=r"cut\.c3d, frame \d+: file truncated, the header announces 40 frames"
    ):
        read_c3d(truncated, marker_set=None)
    garbage = tmp_path / "garbage.c3d"
    garbage.write_bytes(b"not a c3d file" * 10)
    with pytest.raises(ValueError, match=r"garbage\.c3d: not a readable C3D file"):
        read_c3d(garbage, marker_set=None)


def test_c3d_without_the_package(monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "c3d", None)  # makes "import c3d" raise ImportError
    with pytest.raises(
        ImportError,
        match=re.escape("read_c3d needs the optional dependency 'c3d': pip install 'skpose[c3d]'"),
    ):
        read_c3d(tmp_path / "any.c3d")


def test_c3d_lacking_gears_markers_lists_them(tmp_path):
    path = tmp_path / "few.c3d"
    path.write_bytes(_c3d_bytes(["WaistLeft", "HeadTop"], np.ones((3, 2, 3))))
    with pytest.raises(
        ValueError,
        match=r"few\.c3d: the GEARS marker set needs markers that are missing: WaistRight, WaistLBack",
    ):
        read_c3d(path)
    with pytest.raises(ValueError, match="marker_set"):
        read_c3d(path, marker_set="vicon")


# --------------------------------------------------------------------------- GEARS mapping


def _synthetic_gears(n_frames=5):
    """GEARS markers around the template, placed so that the formulas are exact.

    Limbs are straight, so the lateral markers sit a joint half-width from
    the joint perpendicular to the limb; the waist markers give Harrington's
    regression the template's hip joints. Frames turn and shift the body.
    """
    left = np.array([-1.0, 0.0, 0.0])  # the template faces -z, its left is -x
    fwd, up = np.array([0.0, 0.0, -1.0]), np.array([0.0, 1.0, 0.0])
    width, depth = (0.085 - 0.0073) / 0.33, 0.12  # Harrington: lateral 0.33 * width + 7.3 mm
    front_y = -0.06 + 0.30 * width + 0.0109
    front_z = -(0.24 * depth + 0.0099)
    m = {
        "WaistLeft": [-width / 2, front_y, front_z],
        "WaistRight": [width / 2, front_y, front_z],
        "WaistLBack": [-0.05, front_y, front_z + depth],
        "WaistRBack": [0.05, front_y, front_z + depth],
        "BackTop": [0.0, 0.47, 0.08],
    }
    head = T[J("Head")]
    m.update(HeadTop=head + 0.1 * up, HeadFront=head + 0.1 * fwd, HeadSide=head + 0.1 * left)
    for s, side, sx in (("L", "Left", 1.0), ("R", "Right", -1.0)):
        lateral = sx * left
        shoulder, elbow, wrist = (T[J(f"{k}{side}")] for k in ("Shoulder", "Elbow", "Wrist"))
        arm = (wrist - shoulder) / np.linalg.norm(wrist - shoulder)
        arm_lateral = lateral - arm * (lateral @ arm)
        arm_lateral /= np.linalg.norm(arm_lateral)
        foot, ankle, knee = (T[J(f"{k}{side}")] for k in ("Foot", "Ankle", "Knee"))
        m.update(
            {
                f"{s}ShoulderTop": shoulder + [0.0, 0.03, -0.06],
                f"{s}ShoulderBack": shoulder + [0.0, -0.03, 0.06],
                f"{s}ElbowOut": elbow + _gears.ELBOW_OFFSET * arm_lateral,
                f"{s}WristTop": wrist,
                f"{s}KneeOut": knee + _gears.KNEE_OFFSET * lateral,
                f"{s}AnkleOut": ankle + _gears.ANKLE_OFFSET * lateral,
                f"{s}ToeIn": foot - 0.04 * lateral,
                f"{s}ToeOut": foot + 0.04 * lateral,
            }
        )
    out = {}
    for k, v in m.items():
        frames = []
        for f in range(n_frames):
            frames.append(np.asarray(v) @ _yaw(0.3 * f).T + [0.1 * f, 0.0, 2.0])
        out[k] = np.array(frames)
    truth = np.array([T @ _yaw(0.3 * f).T + [0.1 * f, 0.0, 2.0] for f in range(n_frames)])
    return out, truth


def test_gears_mapping_recovers_a_synthetic_body():
    markers, truth = _synthetic_gears()
    result = gears_joint_centers(markers, hip="harrington")
    exact = [J(n) for n in ("Head", "HipLeft", "HipRight", "FootLeft", "FootRight")]
    exact += [J(f"{k}{side}") for k in ("Shoulder", "Elbow", "Wrist") for side in ("Left", "Right")]
    np.testing.assert_allclose(result.joints[:, exact], truth[:, exact], atol=1e-6)
    # the shank axis runs between the lateral markers, tilted by their 13 mm offset difference
    legs = [J(f"{k}{side}") for k in ("Knee", "Ankle") for side in ("Left", "Right")]
    np.testing.assert_allclose(result.joints[:, legs], truth[:, legs], atol=2e-3)
    # no club: the hand extends the forearm by 8 cm (template: 7.5 cm), flagged as fallback
    assert np.abs(result.joints[:, [J("HandLeft"), J("HandRight")]] - truth[:, [7, 11]]).max() < 0.01
    assert result.fallback[:, [7, 11]].all() and not result.missing.any()
    # ShoulderCenter is the shoulders' midpoint, 3 cm below the template's
    sc = result.joints[:, J("ShoulderCenter")] - truth[:, J("ShoulderCenter")]
    np.testing.assert_allclose(sc, np.tile([0.0, -0.03, 0.0], (len(sc), 1)), atol=1e-6)
    # a rigid motion leaves the functional hip fit at the regression
    functional = gears_joint_centers(markers)
    np.testing.assert_allclose(functional.joints, result.joints, atol=1e-9)


def test_gears_missing_markers_nan_or_fallback():
    markers, truth = _synthetic_gears()
    markers["HeadTop"][2] = np.nan  # no fallback for the head
    markers["WaistRight"][1] = np.nan  # rigid pelvis: filled from the other three
    markers["RShoulderTop"][:3] = np.nan  # pattern-filled from RShoulderBack
    result = gears_joint_centers(markers, hip="harrington")
    assert result.missing[:, J("Head")].tolist() == [False, False, True, False, False]
    assert result.missing.sum() == 1
    assert result.fallback[1, J("HipLeft")] and not result.fallback[0, J("HipLeft")]
    assert result.fallback[:, J("ShoulderRight")].tolist() == [True, True, True, False, False]
    np.testing.assert_allclose(result.joints[:, J("HipRight")], truth[:, J("HipRight")], atol=1e-6)
    np.testing.assert_allclose(result.joints[:, J("ShoulderRight")], truth[:, J("ShoulderRight")], atol=1e-6)
    # without any ShoulderTop the other side's ShoulderBack offset is borrowed
    del markers["RShoulderTop"]
    result = gears_joint_centers(markers, hip="harrington")
    np.testing.assert_allclose(result.joints[:, J("ShoulderRight")], truth[:, J("ShoulderRight")], atol=1e-6)


def test_gears_required_markers_and_array_input():
    markers, _ = _synthetic_gears(3)
    names = list(markers)
    arr = np.stack([markers[k] for k in names], axis=1)
    from_array = gears_joint_centers(arr, names)
    np.testing.assert_allclose(from_array.joints, gears_joint_centers(markers).joints)
    del markers["LKneeOut"], markers["HeadSide"]
    with pytest.raises(ValueError, match="missing: HeadSide, LKneeOut"):
        gears_joint_centers(markers)
    with pytest.raises(ValueError, match="marker_names"):
        gears_joint_centers(arr)
    assert set(GEARS_REQUIRED_MARKERS) <= set(names)


@pytest.mark.parametrize("flexion_sign, side", [(1.0, -1.0), (-1.0, 1.0)])
def test_chord_centre_picks_the_anatomical_solution_of_a_bent_elbow(flexion_sign, side):
    # elbow at the origin, upper arm up, forearm forward (-z); lateral is -x on the left
    elbow = np.zeros((1, 3))
    shoulder, wrist = elbow + [0.0, 0.3, 0.0], elbow + [0.0, 0.0, -0.25]
    marker = elbow + [side * 0.04, 0.0, 0.0]
    got = _gears.chord_joint_centre(shoulder, wrist, marker, 0.04, flexion_sign)
    np.testing.assert_allclose(got, elbow, atol=1e-9)
    wrong = _gears.chord_joint_centre(shoulder, wrist, marker, 0.04, -flexion_sign)
    assert np.linalg.norm(wrong - elbow) > 0.02


def test_chord_centre_of_a_bent_knee():
    knee = np.zeros((1, 3))
    hip, ankle = knee + [0.0, 0.4, 0.0], knee + [0.0, -0.4, 0.2]  # shank swings back (+z)
    got = _gears.chord_joint_centre(hip, ankle, knee + [-0.055, 0.0, 0.0], 0.055, -1.0)  # left knee
    np.testing.assert_allclose(got, knee, atol=1e-9)


def test_fill_rigid_recovers_a_marker():
    rng = np.random.default_rng(0)
    shape = rng.normal(size=(4, 3)) * 0.1
    frames = np.array([shape @ _yaw(0.2 * f).T + [f * 0.1, 0.0, 1.0] for f in range(6)])
    markers = {f"m{k}": frames[:, k].copy() for k in range(4)}
    markers["m2"][[1, 4]] = np.nan
    filled = _gears.fill_rigid(markers, list(markers))
    np.testing.assert_allclose(markers["m2"], frames[:, 2], atol=1e-9)
    assert filled["m2"].tolist() == [False, True, False, False, True, False]


def test_functional_hip_finds_the_centre_of_rotation():
    rng = np.random.default_rng(1)
    centre = np.array([0.09, -0.03, -0.13])
    angles = rng.uniform(-0.6, 0.6, size=(80, 2))
    knees = []
    for a, b in angles:
        ca, sa, cb, sb = np.cos(a), np.sin(a), np.cos(b), np.sin(b)
        femur = np.array([sa * cb, -ca * cb, sb]) * 0.42
        knees.append(centre + femur)
    got = _gears._functional_centre(centre + [0.02, 0.02, -0.02], np.array(knees))
    np.testing.assert_allclose(got, centre, atol=1e-4)
    # too far from the regression: the regression stands
    far = centre + [0.2, 0.0, 0.0]
    assert np.all(_gears._functional_centre(far, np.array(knees)) == far)


# --------------------------------------------------------------------------- real GEARS swing


@pytest.fixture(scope="module")
def golf():
    return read_c3d(shared_data("gears", "tour_average_driver.c3d"))


def test_gears_real_file_layout(golf):
    assert golf.y.shape == (654, 60) and golf.frame_rate == 360.0
    assert golf.markers.shape == (654, 38, 3) and len(golf.marker_names) == 38
    assert golf.joint_names == list(KINECT20.joint_names)
    # every joint is computed: RShoulderTop is missing in 526 frames, the grip in 21
    assert np.all(np.isfinite(golf.y)) and not golf.missing.any()
    r_top = np.isnan(golf.markers[:, golf.marker_names.index("RShoulderTop"), 0])
    assert r_top.sum() == 526
    assert np.array_equal(golf.fallback[:, J("ShoulderRight")], r_top)
    grip = np.isnan(golf.markers[:, golf.marker_names.index("Marker_3:3:1"), 0])
    assert np.array_equal(golf.fallback[:, J("HandRight")], grip)


def test_gears_skeleton_is_plausible(golf):
    cv = bone_length_cv(golf.y, average=False)[0]
    assert cv.max() < 0.1
    rigid = [
        "ElbowLeft",
        "ElbowRight",
        "WristLeft",
        "WristRight",
        "KneeLeft",
        "KneeRight",
        "AnkleLeft",
        "AnkleRight",
    ]
    assert all(cv[J(name) - 1] < 0.05 for name in rigid)
    pos = _positions(golf.y)
    length = lambda a, b: np.linalg.norm(pos[:, J(a)] - pos[:, J(b)], axis=1).mean()  # noqa: E731
    # stature from Winter's segment fractions (thigh, shank, upper arm, forearm)
    stature = np.mean(
        [
            length("HipLeft", "KneeLeft") / 0.245,
            length("KneeLeft", "AnkleLeft") / 0.246,
            length("ShoulderLeft", "ElbowLeft") / 0.186,
            length("ElbowLeft", "WristLeft") / 0.146,
        ]
    )
    assert 1.7 < stature < 1.9
    # both hands on the grip, a hand's length from the wrist
    hands = np.linalg.norm(pos[:, J("HandLeft")] - pos[:, J("HandRight")], axis=1)
    assert hands.max() < 0.15
    for side in ("Left", "Right"):
        reach = np.linalg.norm(pos[:, J(f"Hand{side}")] - pos[:, J(f"Wrist{side}")], axis=1)
        assert 0.05 < reach.min() and reach.max() < 0.16


def test_gears_placed_in_front_of_the_sensor(golf):
    pos = _positions(golf.y)
    np.testing.assert_allclose(pos[:, J("HipCenter")].mean(axis=0)[[0, 2]], [0.0, 2.5], atol=1e-9)
    feet = pos[:, [J("FootLeft"), J("FootRight")], 1]
    assert -1.0 < feet.min() < -0.9  # toe markers a few cm above the floor at y = -1
    address = pos[0]  # at address the golfer faces the sensor: left side at smaller x
    assert address[J("ShoulderLeft"), 0] < address[J("ShoulderRight"), 0]
    assert address[J("HipLeft"), 0] < address[J("HipRight"), 0]
    assert address[J("Head"), 1] > address[J("ShoulderCenter"), 1] > address[J("HipCenter"), 1]
    lab = golf.joints_lab.reshape(-1, 3)
    np.testing.assert_allclose(
        lab @ golf.transform.rotation.T + golf.transform.translation, pos.reshape(-1, 3)
    )
    side = read_c3d(shared_data("gears", "tour_average_driver.c3d"), view_angle=90.0)
    side_pos = _positions(side.y)[0]
    assert side_pos[J("ShoulderLeft"), 2] > side_pos[J("ShoulderRight"), 2]  # the sensor sees the right side


def test_gears_resampled_to_kinect_rate():
    data = read_c3d(shared_data("gears", "tour_average_driver.c3d"), frame_rate=30)
    assert data.frame_rate == 30.0 and data.original_frame_rate == 360.0
    assert data.y.shape == (55, 60) and data.markers.shape == (55, 38, 3)  # 653 / 12 + 1 frames
    np.testing.assert_allclose(np.diff(data.time), 1 / 30)
    full = read_c3d(shared_data("gears", "tour_average_driver.c3d"))
    np.testing.assert_allclose(data.joints_lab, full.joints_lab[::12])


# --------------------------------------------------------------------------- BVH

_CHAIN = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT LeftUpLeg
  {
    OFFSET 10 0 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    JOINT LeftLeg
    {
      OFFSET 0 -40 0
      CHANNELS 3 Xrotation Yrotation Zrotation
      End Site
      {
        OFFSET 0 -40 0
      }
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.008333
1 2 3 0 0 90 90 0 0 90 0 0
0 0 0 0 0 0 90 90 0 0 0 0
"""


def test_bvh_forward_kinematics_by_hand(tmp_path):
    data = read_bvh(_write(tmp_path, "chain.bvh", _CHAIN), facing=[0, 0, -1])
    assert data.bvh_joint_names == ["Hips", "LeftUpLeg", "LeftLeg", "LeftLeg_End"]
    assert data.bvh_parents == [-1, 0, 1, 2]
    assert data.frame_rate == pytest.approx(120.0, rel=1e-3)
    cm = data.bvh_positions * 100
    # frame 1: root at (1, 2, 3) turned 90 deg about y (x -> -z); hip turned 90 about z; knee 90 about x
    np.testing.assert_allclose(cm[0], [[1, 2, 3], [1, 2, -7], [1, 2, -47], [-39, 2, -47]], atol=1e-9)
    # frame 2: Zrotation then Xrotation (Rz @ Rx): the shin ends along -z; the other order gives +x
    np.testing.assert_allclose(cm[1], [[0, 0, 0], [10, 0, 0], [10, 0, -40], [10, 0, -80]], atol=1e-9)
    swapped = _CHAIN.replace(
        "OFFSET 10 0 0\n    CHANNELS 3 Zrotation Xrotation",
        "OFFSET 10 0 0\n    CHANNELS 3 Xrotation Zrotation",
    )
    assert swapped != _CHAIN
    other = read_bvh(_write(tmp_path, "swapped.bvh", swapped), facing=[0, 0, -1])
    np.testing.assert_allclose(other.bvh_positions[1, 2] * 100, [50, 0, 0], atol=1e-9)
    assert data.joint_sources["HipLeft"] == "LeftUpLeg" and data.joint_sources["KneeLeft"] == "LeftLeg"
    assert not data.missing[:, [J("HipCenter"), J("HipLeft"), J("KneeLeft")]].any()
    assert data.missing.sum(axis=1).tolist() == [17, 17]
    placed = data.joints_lab.reshape(-1, 3) @ data.transform.rotation.T + data.transform.translation
    np.testing.assert_allclose(placed.reshape(-1, 60), data.y, equal_nan=True)


def _cmu_bvh(n_frames=2):
    """A CMU-named T-pose hierarchy (cgspeed layout), zero rotations, in cm."""
    joints = [
        ("Hips", None, (0, 95, 0)),
        ("LowerBack", "Hips", (0, 0, 0)),
        ("Spine", "LowerBack", (0, 10, 0)),
        ("Spine1", "Spine", (0, 20, 0)),
        ("Neck", "Spine1", (0, 18, 0)),
        ("Neck1", "Neck", (0, 5, 0)),
        ("Head", "Neck1", (0, 5, 0)),
    ]
    for side, sx in (("Left", -1), ("Right", 1)):
        s = side[0]
        joints += [
            (f"{s}HipJoint", "Hips", (0, 0, 0)),
            (f"{side}UpLeg", f"{s}HipJoint", (sx * 9, -8, 0)),
            (f"{side}Leg", f"{side}UpLeg", (0, -42, 0)),
            (f"{side}Foot", f"{side}Leg", (0, -43, 0)),
            (f"{side}ToeBase", f"{side}Foot", (0, -5, -13)),
            (f"{side}Shoulder", "Spine1", (sx * 3, 2, 0)),
            (f"{side}Arm", f"{side}Shoulder", (sx * 15, 0, 0)),
            (f"{side}ForeArm", f"{side}Arm", (sx * 30, 0, 0)),
            (f"{side}Hand", f"{side}ForeArm", (sx * 26, 0, 0)),
            (f"{side}FingerBase", f"{side}Hand", (sx * 3, 0, 0)),
            (f"{side}HandIndex1", f"{side}FingerBase", (sx * 5, 0, 0)),
            (f"{s}Thumb", f"{side}Hand", (sx * 2, 0, -2)),
        ]
    children, offsets = {}, {}
    for name, parent, offset in joints:
        children.setdefault(parent, []).append(name)
        offsets[name] = offset
    lines = ["HIERARCHY"]

    def emit(name, depth):
        pad = "  " * depth
        position = "6 Xposition Yposition Zposition" if depth == 0 else "3"
        lines.extend(
            [
                f"{pad}{'ROOT' if depth == 0 else 'JOINT'} {name}",
                pad + "{",
                f"{pad}  OFFSET {offsets[name][0]} {offsets[name][1]} {offsets[name][2]}",
                f"{pad}  CHANNELS {position} Zrotation Xrotation Yrotation",
            ]
        )
        for child in children.get(name, []):
            emit(child, depth + 1)
        if name not in children:
            lines.extend([f"{pad}  End Site", pad + "  {", f"{pad}    OFFSET 0 10 0", pad + "  }"])
        lines.append(pad + "}")

    emit("Hips", 0)
    n_channels = 6 + 3 * (len(joints) - 1)
    lines += ["MOTION", f"Frames: {n_frames}", "Frame Time: 0.033333"]
    lines += [" ".join(["0"] * n_channels)] * n_frames
    return "\n".join(lines) + "\n"


def test_bvh_cmu_naming_maps_all_joints(tmp_path):
    data = read_bvh(_write(tmp_path, "cmu.bvh", _cmu_bvh()), frame_rate=None)
    assert not data.missing.any()
    names = data.bvh_joint_names
    lab = data.bvh_positions[0]
    at = lambda name: lab[names.index(name)]  # noqa: E731
    kin = data.joints_lab[0]
    np.testing.assert_allclose(kin[J("HipLeft")], at("LeftUpLeg"))  # not LHipJoint (at the root)
    np.testing.assert_allclose(kin[J("Head")], (at("Head") + at("Head_End")) / 2)
    np.testing.assert_allclose(kin[J("HandRight")], (at("RightHand") + at("RightHandIndex1")) / 2)
    np.testing.assert_allclose(kin[J("Spine")], at("Spine"))
    np.testing.assert_allclose(kin[J("FootLeft")], at("LeftToeBase"))
    assert data.joint_sources["ShoulderCenter"] == "Neck"
    # the T-pose faces -z with its left at -x: placed as is, in front of the sensor
    pos = _positions(data.y)[0]
    assert pos[J("HandLeft"), 0] < pos[J("HandRight"), 0]
    np.testing.assert_allclose(pos[J("HipCenter")], [0.0, 0.95 - 1.0, 2.5], atol=1e-9)


def test_bvh_joint_map_overrides_and_names(tmp_path):
    path = _write(tmp_path, "cmu.bvh", _cmu_bvh().replace("JOINT Spine1", "JOINT mixamorig:SPINE1"))
    data = read_bvh(
        path, joint_map={"Spine": "Spine1", "HandLeft": None, "FootRight": ["Nope", "RightToeBase_End"]}
    )
    assert data.joint_sources["Spine"] == "Spine1"  # case and namespace ignored
    assert data.missing[:, J("HandLeft")].all() and data.missing.sum() == 2
    assert np.isnan(data.y[:, 3 * J("HandLeft")]).all()
    assert data.joint_sources["FootRight"] == "RightToeBase_End"
    assert CMU_JOINT_MAP["HipLeft"][0] == "LeftUpLeg"


def test_bvh_units(tmp_path):
    path = _write(tmp_path, "cmu.bvh", _cmu_bvh())
    cm = read_bvh(path)
    with pytest.warns(UserWarning, match="4.22 m tall"):
        inches = read_bvh(path, units="in")
    np.testing.assert_allclose(inches.bvh_positions, cm.bvh_positions * 2.54)
    np.testing.assert_allclose(read_bvh(path, units=0.01).bvh_positions, cm.bvh_positions)
    with pytest.warns(UserWarning, match="check the units argument"):
        read_bvh(path, units="m")  # a 170 m tall skeleton
    with pytest.raises(ValueError, match="units"):
        read_bvh(path, units="furlong")


def test_bvh_resampling(tmp_path):
    data = read_bvh(_write(tmp_path, "cmu.bvh", _cmu_bvh(n_frames=31)), frame_rate=15)
    assert data.y.shape == (16, 60) and data.original_frame_rate == pytest.approx(30.0, rel=1e-4)


def _edit_chain(old, new, count=1):
    assert old in _CHAIN
    return _CHAIN.replace(old, new, count)


@pytest.mark.parametrize(
    "text, message",
    [
        (
            _edit_chain("ROOT Hips\n{", "ROOT Hips\n"),
            r"line 4: expected '\{' after joint 'Hips', got 'OFFSET'",
        ),
        (
            _edit_chain("Xrotation Yrotation Zrotation", "Xrotation Qrotation Zrotation"),
            r"line 13: unknown channel 'Qrotation'",
        ),
        (
            _edit_chain("OFFSET 10 0 0", "OFFSET 10 zero 0"),
            r"line 8: expected a number for the OFFSET of 'LeftUpLeg', got 'zero'",
        ),
        (_edit_chain("End Site", "End Sight"), r"line 14: expected 'Site' after 'End', got 'Sight'"),
        (
            _edit_chain("  JOINT LeftUpLeg", "  BONE LeftUpLeg"),
            r"line 6: expected 'JOINT', 'End Site' or '\}' in joint 'Hips', got 'BONE'",
        ),
        (
            _edit_chain("Frames: 2", "Frames: 3"),
            r"line 26: 'Frames: 3' \(line 22\) but 2 frame lines follow \(file truncated\?\)",
        ),
        (
            _edit_chain("0 0 0 0 0 0 90 90 0 0 0 0", "0 0 0 0 0 0 90 90 0 0 0"),
            r"line 25: expected 12 numbers, got 11",
        ),
        (
            _edit_chain("Frame Time: 0.008333", "Frame Time: soon"),
            r"line 23: expected a number after 'Frame Time:'",
        ),
        (_CHAIN.split("MOTION")[0], r"line 20: no MOTION section \(file truncated\?\)"),
        ("\n".join(_CHAIN.splitlines()[:15]) + "\n", r"line 15: no MOTION section"),
        (_CHAIN.replace("HIERARCHY", "HIERARCHIE"), r"line 1: expected 'HIERARCHY', got 'HIERARCHIE'"),
    ],
)
def test_bvh_syntax_errors_name_file_and_line(tmp_path, text, message):
    path = _write(tmp_path, "broken.bvh", text)
    with pytest.raises(ValueError, match=re.escape(str(path)) + ", " + message):
        read_bvh(path, facing=[0, 0, -1])


# --------------------------------------------------------------------------- placement, resampling


def test_to_sensor_space_faces_the_sensor_from_any_heading():
    for heading in np.linspace(-3.0, 3.0, 7):
        lab = np.stack([T @ _yaw(heading).T + [2.0, 0.9, -1.0]] * 2)
        placed = to_sensor_space(lab, floor=None, distance=3.0, sensor_height=0.8)
        # facing the sensor again: the template itself, HipCenter at (0, ., 3), feet on y = -0.8
        np.testing.assert_allclose(placed[0], T + placed[0, J("HipCenter")], atol=1e-9)
        np.testing.assert_allclose(placed[0, J("HipCenter"), [0, 2]], [0.0, 3.0], atol=1e-9)
        assert placed[..., 1].min() == pytest.approx(-0.8)


def test_to_sensor_space_view_angle_up_axis_and_layout():
    lab = T[None] + [0.0, 1.0, 0.0]
    turned = to_sensor_space(lab, view_angle=90.0)
    # turned toward their left: the left shoulder now points away from the sensor (+z)
    assert turned[0, J("ShoulderLeft"), 2] > turned[0, J("ShoulderRight"), 2] + 0.3
    z_up = lab[..., [0, 2, 1]] * [1.0, -1.0, 1.0]  # (x, -z, y): right-handed with z up
    np.testing.assert_allclose(to_sensor_space(z_up, up="z"), to_sensor_space(lab), atol=1e-12)
    flat = to_sensor_space(lab.reshape(1, 60), floor=None)
    assert flat.shape == (1, 60)
    with pytest.raises(ValueError, match="facing direction"):
        to_sensor_space(np.where(np.arange(20)[None, :, None] == 0, lab, np.nan))
    with pytest.raises(ValueError, match="shape"):
        to_sensor_space(np.zeros((2, 19, 3)))


def test_resample():
    t = np.arange(13) / 360.0
    values = np.stack([t, 2 * t], axis=1)
    out = resample(values, 360.0, 30.0)
    np.testing.assert_allclose(out, [[0.0, 0.0], [12 / 360, 24 / 360]])
    nan = np.array([0.0, np.nan, 2.0, 3.0])
    np.testing.assert_allclose(resample(nan, 4.0, 8.0), [0, np.nan, np.nan, np.nan, 2.0, 2.5, 3.0])
    mask = np.array([False, True, False, False])
    assert resample(mask, 4.0, 8.0).tolist() == [False, True, True, True, False, False, False]
    with pytest.raises(ValueError, match=r"'frame_rate' parameter of resample must be a float in the range \(0"):
        resample(values, 0.0, 30.0)
