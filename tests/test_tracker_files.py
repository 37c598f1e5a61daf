"""Kinect v2 text and Azure Kinect JSON readers, the Kinect SDK text writer, read_recording."""

import json

import numpy as np
import pytest

from helpers import shared_data, toy_skeletons
from skpose import AZURE32, KINECT25
from skpose.datasets import (
    KINECT_V2_JOINT_ORDER,
    READERS,
    read_azure_kinect_json,
    read_kinect_sdk_text,
    read_kinect_v2_text,
    read_recording,
    write_csv,
    write_kinect_sdk_text,
)

# --------------------------------------------------------------------------- Kinect v2 text


def test_kinect_v2_real_files():
    files = sorted(shared_data("keraal").glob("G3-Kinect-*.txt"))
    assert len(files) == 3
    for f in files:
        raw = np.loadtxt(f).reshape(-1, 25, 7)
        data = read_kinect_v2_text(f)
        assert data.X.shape == (len(raw), 100) and data.skeleton == "kinect25"
        assert 190 <= len(raw) <= 200 and data.tracked.all()
        pos = data.X[:, :75].reshape(-1, 25, 3)
        for name in ("SpineBase", "SpineShoulder", "Head", "ThumbRight"):
            np.testing.assert_array_equal(pos[:, KINECT25.index(name)], raw[:, KINECT_V2_JOINT_ORDER.index(name), :3])
        # real camera space: the person stands 2.5-3.5 m away, head above the hips, left side at smaller x
        assert np.all((pos[:, 0, 2] > 2.0) & (pos[:, 0, 2] < 4.0))
        assert np.all(pos[:, KINECT25.index("Head"), 1] > pos[:, 0, 1])
        assert np.median(pos[:, KINECT25.index("ShoulderLeft"), 0] - pos[:, KINECT25.index("ShoulderRight"), 0]) < 0
        quat = data.orientations[:, KINECT25.index("SpineMid")]
        np.testing.assert_allclose(np.linalg.norm(quat, axis=1), 1.0, atol=1e-3)
        assert data.time[1] == pytest.approx(1 / 30)


def test_kinect_v2_errors(tmp_path):
    path = tmp_path / "short.txt"
    path.write_text(" ".join(["1.0"] * 175) + "\n" + " ".join(["1.0"] * 174) + "\n")
    with pytest.raises(ValueError, match=r"short.txt, line 2: expected 175 numbers, got 174"):
        read_kinect_v2_text(path)


# --------------------------------------------------------------------------- Kinect SDK text writer


@pytest.mark.parametrize("skeleton", ["kinect20", "kinect25"])
def test_kinect_sdk_text_round_trip(tmp_path, skeleton):
    X, *_ = toy_skeletons(n_frames=10, n_sequences=1, skeleton=skeleton)
    X[4, :3] = np.nan  # missing joint: the layout's zeros
    path = tmp_path / "joints.txt"
    write_kinect_sdk_text(path, X, frame_ids=np.arange(10) * 3, skeleton=skeleton)
    back = read_recording(path)
    assert back.reader == "kinect-sdk-text" and back.skeleton == skeleton
    p = X.shape[1] * 3 // 4
    expected = np.nan_to_num(X[:, :p], nan=0.0)
    np.testing.assert_allclose(back.X[:, :p], expected, atol=1e-6, rtol=0)
    assert back.frame_ids.tolist() == list(range(0, 30, 3))
    np.testing.assert_allclose(read_kinect_sdk_text(path, skeleton=skeleton).X, back.X)


# --------------------------------------------------------------------------- Azure Kinect JSON


def _azure_body(body_id, pose, levels=None):
    mm = (pose * [-1000.0, -1000.0, 1000.0]).tolist()  # Kinect skeleton space -> depth camera mm
    body = {"body_id": body_id, "joint_positions": mm, "joint_orientations": [[1.0, 0.0, 0.0, 0.0]] * 32}
    if levels is not None:
        body["joint_confidences"] = levels
    return body


def _azure_file(path, frames, joint_names=AZURE32.joint_names):
    doc = {"k4abt_sdk_version": "1.1.2", "source_file": "take.mkv", "joint_names": list(joint_names),
           "bone_list": [], "frames": frames}  # fmt: skip
    path.write_text(json.dumps(doc, indent=4))
    return path


def test_azure_layout_units_axes_and_confidences(tmp_path):
    pose = AZURE32.template + [0.1, 0.0, 2.5]
    levels = [2] * 32
    levels[AZURE32.index("HAND_LEFT")] = 1  # LOW: occluded, predicted
    levels[AZURE32.index("FOOT_LEFT")] = "NONE"
    frames = [
        {"frame_id": k, "timestamp_usec": 1_000_000 + 33_333 * k, "num_bodies": 1,
         "bodies": [_azure_body(1, pose + [0.01 * k, 0, 0], levels)]}
        for k in range(4)
    ]  # fmt: skip
    data = read_azure_kinect_json(_azure_file(tmp_path / "take.json", frames))
    pos = data.X[:, :96].reshape(-1, 32, 3)
    np.testing.assert_allclose(pos[0], pose, atol=1e-12)  # metres, y up, x to the sensor's left
    assert pos[0, AZURE32.index("HEAD"), 1] > pos[0, 0, 1]
    conf = data.X[0, 96:]
    assert conf[AZURE32.index("HAND_LEFT")] == 0 and conf[AZURE32.index("FOOT_LEFT")] == 0 and conf.sum() == 30
    assert data.confidence_levels[0, AZURE32.index("FOOT_LEFT")] == 0
    assert data.frame_rate == pytest.approx(30.0, rel=1e-3) and data.time[0] == pytest.approx(1.0)


def test_azure_bodies_are_picked_by_id(tmp_path):
    a, b = AZURE32.template + [0.0, 0.0, 2.0], AZURE32.template + [1.0, 0.0, 3.0]
    frames = [{"frame_id": 0, "bodies": [_azure_body(7, b)]}]
    frames += [{"frame_id": k, "bodies": [_azure_body(7, b), _azure_body(2, a)]} for k in (1, 2)]
    frames += [{"frame_id": k, "bodies": [_azure_body(2, a)]} for k in (3, 4, 5)]
    frames += [{"frame_id": 6, "bodies": []}]
    path = _azure_file(tmp_path / "two.json", frames)
    data = read_azure_kinect_json(path)  # body 2 is in 5 frames, body 7 in 3
    assert data.body_id == 2 and data.body_ids == [2, 7]
    assert data.tracked.tolist() == [False, True, True, True, True, True, False]
    assert np.all(data.X[~data.tracked] == 0)
    seven = read_azure_kinect_json(path, body_id=7)
    np.testing.assert_allclose(seven.X[0, :96].reshape(32, 3), b, atol=1e-12)
    assert seven.tracked.sum() == 3
    with pytest.raises(ValueError, match=r"two.json: no body with body_id 4; the file has \[2, 7\]"):
        read_azure_kinect_json(path, body_id=4)


def test_azure_joint_names_map_the_file_order(tmp_path):
    pose = AZURE32.template + [0.0, 0.0, 2.0]
    order = np.random.default_rng(1).permutation(32)
    body = _azure_body(1, pose[order])
    data = read_azure_kinect_json(_azure_file(tmp_path / "shuffled.json", [{"bodies": [body]}],
                                              np.array(AZURE32.joint_names)[order]))  # fmt: skip
    np.testing.assert_allclose(data.X[0, :96].reshape(32, 3), pose, atol=1e-12)
    assert data.time is None and data.frame_ids.tolist() == [0]


@pytest.mark.parametrize(
    "text, message",
    [
        ('{"frames": [\n{"bodies": [}\n]}', r"bad.json, line 2: not valid JSON"),
        ("[1, 2]", r"bad.json: expected a JSON object with a 'frames' list"),
        ('{"frames": [{"frame_id": 5, "bodies": [{"body_id": 1, "joint_positions": [[1, 2, 3]]}]}]}',
         r"bad.json, frame 0 \(frame_id 5\), body 1: 'joint_positions' has shape \(1, 3\); expected 32"),
        ('{"frames": [{"bodies": [{"joint_positions": []}]}]}', r"bad.json, frame 0: every body needs an integer"),
        ('{"joint_names": ["PELVIS"], "frames": []}', r"bad.json: 'joint_names' must list the 32"),
    ],
)
def test_azure_errors(tmp_path, text, message):
    path = tmp_path / "bad.json"
    path.write_text(text)
    with pytest.raises(ValueError, match=message):
        read_azure_kinect_json(path)


def test_azure_confidence_level_errors(tmp_path):
    body = _azure_body(1, AZURE32.template + 2.0, levels=[5] * 32)
    with pytest.raises(ValueError, match=r"frame 0, body 1: 'joint_confidences' must be 32 confidence levels"):
        read_azure_kinect_json(_azure_file(tmp_path / "c.json", [{"bodies": [body]}]))


# --------------------------------------------------------------------------- read_recording


def test_read_recording_tells_the_format(tmp_path):
    X, *_ = toy_skeletons(n_frames=3, n_sequences=1)
    write_csv(tmp_path / "a.csv", X)
    write_kinect_sdk_text(tmp_path / "b.txt", X)
    (tmp_path / "c_skeleton3D.txt").write_text("0.1 0.2 2.5 1\n" * 20)
    _azure_file(tmp_path / "d.json", [{"bodies": [_azure_body(1, AZURE32.template + 2.0)]}])
    found = {p.name: read_recording(p).reader for p in sorted(tmp_path.iterdir())}
    assert found == {"a.csv": "csv", "b.txt": "kinect-sdk-text", "c_skeleton3D.txt": "msr-action3d",
                     "d.json": "azure-json"}  # fmt: skip
    assert read_recording(tmp_path / "b.txt", reader="kinect-sdk-text").skeleton == "kinect20"
    assert set(READERS) == {"csv", "azure-json", "kinect-sdk-text", "kinect-v2-text", "msr-action3d"}


def test_read_recording_lists_the_known_formats(tmp_path):
    (tmp_path / "x.bvh").write_text("HIERARCHY\n")
    (tmp_path / "y.txt").write_text("1 2 3\n")
    for name, where in (("x.bvh", "x.bvh: unknown file type '.bvh'"), ("y.txt", "y.txt, line 1: 3 numbers")):
        with pytest.raises(ValueError, match=where) as info:
            read_recording(tmp_path / name)
        assert all(reader in str(info.value) for reader in READERS)
    with pytest.raises(ValueError, match="Unknown reader 'bvh'; known formats"):
        read_recording(tmp_path / "x.bvh", reader="bvh")


def test_read_recording_real_files():
    for folder, reader in (("utkinect", "kinect-sdk-text"), ("msr_action3d", "msr-action3d"),
                           ("keraal", "kinect-v2-text")):  # fmt: skip
        path = sorted(shared_data(folder).glob("*.txt"))[-1 if folder == "utkinect" else 0]
        assert read_recording(path).reader == reader, path
