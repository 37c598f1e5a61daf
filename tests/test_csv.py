"""Skeleton CSV files: write_csv and read_csv round-trip; header names decide; errors name file and line."""

import numpy as np
import pytest

from helpers import toy_skeletons
from skpose import KINECT20, KINECT25
from skpose.datasets import read_csv, write_csv
from skpose.datasets._csv import csv_columns

X, Y, TAGS, G = toy_skeletons(n_frames=12, n_sequences=2, random_state=0)


def test_round_trip_to_a_micrometre(tmp_path):
    path = tmp_path / "take.csv"
    lost = X.copy()
    lost[3, :60] = 0.0  # a lost frame, as trackers write it
    lost[3, 60:] = 0.0
    lost[5, 6:9] = np.nan  # a missing joint
    ids, time = np.arange(100, 100 + len(X)), np.arange(len(X)) / 30.0
    write_csv(path, lost, frame_ids=ids, time=time, tags=TAGS)
    back = read_csv(path)
    np.testing.assert_allclose(back.X, lost, atol=1e-6, rtol=0)  # NaN where NaN
    assert back.has_confidence and back.skeleton == "kinect20"
    assert back.frame_ids.tolist() == ids.tolist() and back.frame_ids.dtype.kind == "i"
    np.testing.assert_allclose(back.time, time, atol=1e-6)
    np.testing.assert_allclose(back.tags, TAGS, atol=1e-6)
    assert back.frame_rate == pytest.approx(30.0, rel=1e-4)
    assert back.tracked.tolist() == [k != 3 for k in range(len(X))]


def test_positions_only_and_joint_arrays(tmp_path):
    path = tmp_path / "p.csv"
    write_csv(path, X[:, :60].reshape(-1, 20, 3))
    back = read_csv(path)
    assert not back.has_confidence and np.all(back.X[:, 60:] == 1.0)
    assert back.time is None and back.tags is None and back.frame_rate is None
    assert back.frame_ids.tolist() == list(range(len(X)))
    header = path.read_text().splitlines()[0].split(",")
    assert header == csv_columns(KINECT20) and header[:3] == ["HipCenter_x", "HipCenter_y", "HipCenter_z"]


def test_header_names_decide(tmp_path):
    """A file from another program: shuffled columns, extra text columns, blank and nan fields."""
    names = csv_columns(KINECT20, confidences=True, time=True)
    order = np.random.default_rng(0).permutation(len(names))
    rows = np.column_stack([np.arange(len(X)) / 15.0, X])
    lines = ["comment," + ",".join(names[k] for k in order)]
    for i, row in enumerate(rows):
        fields = [f"{v:.9f}" for v in row[order]]
        if i == 2:
            fields[list(order).index(names.index("Spine_y"))] = ""  # empty field: missing
        lines.append(f"take {i}," + ",".join(fields))
    path = tmp_path / "other.csv"
    path.write_text("\n".join(lines) + "\n")
    back = read_csv(path)
    expected = X.copy()
    expected[2, 4] = np.nan
    np.testing.assert_allclose(back.X, expected, atol=1e-8)
    assert back.ignored_columns == ["comment"] and back.frame_rate == pytest.approx(15.0)


def test_other_skeletons_are_found_by_their_joint_names(tmp_path):
    X25, *_ = toy_skeletons(n_frames=4, n_sequences=1, skeleton=KINECT25)
    path = tmp_path / "v2.csv"
    write_csv(path, X25, skeleton="kinect25")
    back = read_csv(path)
    assert back.skeleton == "kinect25" and back.joint_names[2] == "SpineShoulder"
    np.testing.assert_allclose(back.X, X25, atol=1e-6)
    with pytest.raises(ValueError, match=r"v2.csv, line 1: no position columns .* skeleton 'kinect20'"):
        read_csv(path, skeleton="kinect20")


@pytest.mark.parametrize(
    "text, message",
    [
        ("", r"empty file"),
        ("a,b\n1,2\n", r"line 1: no registered skeleton has all its joints in the header"),
        ("{h}\n{r}\n{r},7\n", r"line 3: expected 60 comma-separated fields"),
        ("{h}\n{r}\n{bad}\n", r"line 3: column 'HipCenter_x': 'abc' is not a number"),
        ("{h}\n{inf}\n", r"line 2: column 'HipCenter_x': non-finite value 'inf'"),
        ("{h},HipCenter_conf\n{r},1\n", r"line 1: confidence columns for some joints only"),
        ("{h},HipCenter_x\n{r},1\n", r"line 1: repeated column names \['HipCenter_x'\]"),
        ("frame,{h}\n1.5,{r}\n", r"line 2: frame id 1.5 is not a whole number"),
    ],
)
def test_errors_name_the_file_and_line(tmp_path, text, message):
    header = ",".join(csv_columns(KINECT20))
    row = ",".join(["1.0"] * 60)
    path = tmp_path / "bad.csv"
    path.write_text(text.format(h=header, r=row, bad="abc" + row[3:], inf="inf" + row[3:]))
    with pytest.raises(ValueError, match="bad.csv" + (", " if "line" in message else ": ") + message):
        read_csv(path)


def test_writer_errors(tmp_path):
    with pytest.raises(ValueError, match="expected 60 or 80 columns"):
        write_csv(tmp_path / "x.csv", X[:, :59])
    with pytest.raises(ValueError, match="tags has shape"):
        write_csv(tmp_path / "x.csv", X, tags=TAGS[:3])
    with pytest.raises(ValueError, match="frame_ids must be whole numbers"):
        write_csv(tmp_path / "x.csv", X, frame_ids=np.arange(len(X)) + 0.5)
