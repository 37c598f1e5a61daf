import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from skpose import KINECT20, SkeletonNormalizer, bone_directions, flatten_skeleton


def test_shapes_and_names(toy):
    X = toy[0]
    norm = SkeletonNormalizer().fit(X)
    H = norm.transform(X)
    assert H.shape == (X.shape[0], 77)
    names = norm.get_feature_names_out()
    assert names[0] == "Spine_dx" and names[-1] == "FootRight_conf"
    assert "ElbowLeft_dx" in names and "HandRight_conf" in names
    assert np.array_equal(H[:, 57:], X[:, 60:])
    assert SkeletonNormalizer(include_confidence=False).fit_transform(X).shape == (X.shape[0], 57)


def test_unit_vectors_match_definition(toy):
    X = toy[0][:5]
    H = SkeletonNormalizer().fit_transform(X)
    pos = X[:, :60].reshape(-1, 20, 3)
    j = KINECT20.index("ElbowLeft")
    r = pos[:, j] - pos[:, KINECT20.parents[j]]
    r /= np.linalg.norm(r, axis=1, keepdims=True)
    assert np.allclose(H[:, 3 * (j - 1) : 3 * j], r)
    assert np.allclose(np.linalg.norm(H[:, :57].reshape(-1, 19, 3), axis=2), 1.0)


def test_sixty_columns_mean_all_tracked(toy):
    X = toy[0]
    H = SkeletonNormalizer().fit_transform(X[:, :60])
    assert H.shape[1] == 77 and np.all(H[:, 57:] == 1.0)


def test_zero_length_bone_gives_zero_vector():
    pos = KINECT20.template.copy()
    pos[KINECT20.index("HandLeft")] = pos[KINECT20.index("WristLeft")]
    H = SkeletonNormalizer().fit_transform(flatten_skeleton(pos[None]))
    j = KINECT20.index("HandLeft")
    assert np.all(H[0, 3 * (j - 1) : 3 * j] == 0.0)
    assert np.all(np.isfinite(H))
    assert np.all(bone_directions(np.ones((2, 20, 3)), KINECT20) == 0.0)


def test_reference_skeletons_are_appended(toy):
    X, y = toy[0][:10], toy[1][:10]
    stacked = np.hstack([X, y])
    norm = SkeletonNormalizer().fit(stacked)
    H = norm.transform(stacked)
    assert H.shape == (10, 57 + 57 + 20)
    assert norm.get_feature_names_out()[57] == "ref1_Spine_dx"
    assert np.allclose(H[:, 57:114], SkeletonNormalizer(include_confidence=False).fit_transform(y))


def test_errors(toy):
    X = toy[0]
    with pytest.raises(ValueError, match="79 columns.*60 columns.*80 columns"):
        SkeletonNormalizer().fit(X[:, :79])
    bad = X.copy()
    bad[2, 65] = 1.5
    with pytest.raises(ValueError, match=r"Confidences \(columns 60-79\).*1.5 in row 2 for joint ElbowLeft"):
        SkeletonNormalizer().fit(bad)
    bad[2, 65] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        SkeletonNormalizer().fit(bad)
    norm = SkeletonNormalizer().fit(X)
    with pytest.raises(ValueError, match="features"):
        norm.transform(X[:, :57])


def test_set_output_pandas(toy):
    pd = pytest.importorskip("pandas")
    out = SkeletonNormalizer().set_output(transform="pandas").fit_transform(toy[0])
    assert isinstance(out, pd.DataFrame) and out.columns[3] == "ShoulderCenter_dx"


@settings(max_examples=80, deadline=None)
@given(
    scale=st.floats(1e-2, 1e2),
    shift=st.tuples(*[st.floats(-50, 50)] * 3),
    seed=st.integers(0, 2**31 - 1),
)
def test_invariant_to_translation_and_uniform_scaling(scale, shift, seed):
    rng = np.random.default_rng(seed)
    pos = KINECT20.template[None] + rng.normal(scale=0.1, size=(4, 20, 3))
    conf = rng.integers(0, 2, size=(4, 20)).astype(float)
    X = flatten_skeleton(pos, conf)
    moved = flatten_skeleton(scale * pos + np.array(shift), conf)
    norm = SkeletonNormalizer().fit(X)
    np.testing.assert_allclose(norm.transform(moved), norm.transform(X), atol=1e-9)


def test_acceptance_translated_scaled_copy_is_identical(template_row):
    X = template_row
    moved = X.copy()
    moved[:, :60] = (1.7 * X[:, :60].reshape(-1, 20, 3) + np.array([0.4, 1.1, 2.9])).reshape(1, 60)
    norm = SkeletonNormalizer().fit(X)
    assert norm.transform(X).shape == (1, 77)
    np.testing.assert_allclose(norm.transform(moved), norm.transform(X), atol=1e-12)


def _turned(yaw, at):
    """The template turned by ``yaw`` about the vertical and its hip centre put at ``at``."""
    c, s = np.cos(yaw), np.sin(yaw)
    R = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    pos = (KINECT20.template - KINECT20.template[0]) @ R.T + np.asarray(at)
    return flatten_skeleton(pos[None], np.ones((1, 20)))


def test_sensor_features_say_where_the_person_stands_and_faces():
    norm = SkeletonNormalizer(sensor_features=True).fit(_turned(0.0, [0.0, 0.0, 2.0]))
    names = norm.get_feature_names_out()
    assert norm.sensor_groups_ == ("field_of_view", "distance", "facing", "size")
    front = dict(zip(names, norm.transform(_turned(0.0, [0.0, 0.0, 2.0]))[0]))
    assert front["sensor_distance"] == pytest.approx(2.0) and front["body_scale"] == pytest.approx(1.0)
    assert (front["facing_sin"], front["facing_cos"]) == (pytest.approx(0.0, abs=1e-12), pytest.approx(1.0))
    # a quarter turn, to the side of the field of view, 1.5x bigger: every group changes as it should
    row = _turned(np.pi / 2, [1.0, 0.5, 3.0])
    row[:, :60] = (1.5 * (row[:, :60].reshape(20, 3) - row[0, :3]) + row[0, :3]).ravel()
    side = dict(zip(names, norm.transform(row)[0]))
    assert side["sensor_azimuth"] == pytest.approx(np.arctan2(1.0, 3.0))
    assert side["sensor_elevation"] == pytest.approx(np.arctan2(0.5, 3.0))
    assert side["sensor_distance"] == pytest.approx(np.sqrt(1 + 0.25 + 9))
    assert side["body_scale"] == pytest.approx(1.5)
    assert np.hypot(side["facing_sin"], side["facing_cos"]) == pytest.approx(1.0)
    assert abs(side["facing_cos"]) < 0.4  # side-on: the hip line runs nearly along the line of sight
    # H(ST) itself is untouched, and only the chosen groups are added
    np.testing.assert_array_equal(norm.transform(row)[:, :77], SkeletonNormalizer().fit_transform(row))
    depth = SkeletonNormalizer(sensor_features=["relative_depth", "size"]).fit(row)
    assert depth.sensor_groups_ == ("size", "relative_depth")
    assert depth.get_feature_names_out()[77:79].tolist() == ["body_scale", "Spine_rel_depth"]
    assert depth.transform(row).shape == (1, 77 + 1 + 19)


def test_sensor_features_errors():
    X = _turned(0.0, [0.0, 0.0, 2.0])
    with pytest.raises(ValueError, match="sensor_features must be True, False or names"):
        SkeletonNormalizer(sensor_features=["distance", "height"]).fit(X)
    with pytest.raises(ValueError, match="sensor_features must be"):
        SkeletonNormalizer(sensor_features=[]).fit(X)
    with pytest.raises(ValueError, match="'sensor_features' parameter"):
        SkeletonNormalizer(sensor_features=3).fit(X)
