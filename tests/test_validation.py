import numpy as np
import pytest

from skpose._validation import check_groups, sequence_indices, skeleton_layout


def test_layouts():
    assert skeleton_layout(60, "kinect20") == (False, 0)
    assert skeleton_layout(80, "kinect20") == (True, 0)
    assert skeleton_layout(140, "kinect20", allow_references=True) == (True, 1)
    assert skeleton_layout(120, "kinect20", allow_references=True) == (False, 1)
    with pytest.raises(ValueError, match="140 columns"):
        skeleton_layout(140, "kinect20")
    with pytest.raises(ValueError, match="63 columns.*21 joints given"):
        skeleton_layout(63, "kinect20")


def test_sequences_keep_row_order_and_allow_interleaving():
    g = np.array(["b", "a", "b", "a", "c", "b"])
    seqs = sequence_indices(g)
    assert [s.tolist() for s in seqs] == [[0, 2, 5], [1, 3], [4]]
    assert sequence_indices(np.array([])) == []


def test_groups_errors():
    with pytest.raises(ValueError, match="groups has 3 entries but X has 4 rows"):
        check_groups([1, 2, 3], 4)
    with pytest.raises(ValueError, match="1-D"):
        check_groups(np.zeros((4, 1)), 4)
    with pytest.raises(ValueError, match="NaN"):
        check_groups([1.0, np.nan], 2)
    assert check_groups(None, 3).tolist() == [0, 0, 0]
