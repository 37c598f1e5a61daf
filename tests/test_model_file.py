"""Training-data .npz files and model files: the two files of ``skpose fit``."""

import joblib
import numpy as np
import pytest

from helpers import toy_skeletons
from skpose import OffsetForestRegressor, SkeletonNormalizer, TemporalSmoother, load_model, save_model
from skpose.datasets import load_training_data, save_training_data

X, Y, TAGS, G = toy_skeletons(n_frames=10, n_sequences=3, random_state=0)


@pytest.fixture(autouse=True)
def _numpy_minimiser(monkeypatch):
    # the compiled twin gives the same numbers; skipping its compilation keeps this module fast
    monkeypatch.setenv("SKPOSE_DISABLE_NUMBA", "1")


def test_training_data_round_trip(tmp_path):
    path = tmp_path / "train.npz"
    y = Y.copy()
    y[2, :3] = np.nan  # unknown ground truth is allowed (pairing with motion capture leaves gaps)
    save_training_data(path, X, y, TAGS, np.array(["a", "b", "c"])[G], source="toy")
    back = load_training_data(path)
    np.testing.assert_array_equal(back.X, X)
    np.testing.assert_array_equal(back.y, y)
    np.testing.assert_array_equal(back.tags, TAGS)
    assert back.groups.tolist() == np.array(["a", "b", "c"])[G].tolist()
    assert (back.skeleton, back.source, back.n_frames, back.n_sequences) == ("kinect20", "toy", 30, 3)
    save_training_data(path, X[:, :60].reshape(-1, 20, 3), Y.reshape(-1, 20, 3))  # joint arrays
    back = load_training_data(path)
    assert back.X.shape == (30, 60) and back.tags is None and back.groups is None and back.n_sequences == 1


def test_training_data_from_other_programs(tmp_path):
    """A plain np.savez with X and y is training data too (kinect20 when no skeleton is named)."""
    np.savez(tmp_path / "plain.npz", X=X, y=Y)
    assert load_training_data(tmp_path / "plain.npz").skeleton == "kinect20"


@pytest.mark.parametrize(
    "arrays, message",
    [
        ({"X": X}, r"no 'y' array \(it has \['X'\]\); training data need X"),
        ({"X": X, "y": Y[:, :59]}, r"'y' has shape \(30, 59\); expected \(30, 60\)"),
        ({"X": X[:, :70], "y": Y}, r"X has 70 columns"),
        ({"X": X, "y": Y, "tags": TAGS[:5]}, r"'tags' has shape \(5,\); expected \(30,\)"),
        ({"X": X, "y": Y, "skeleton": np.array("kinect99")}, r"Unknown skeleton 'kinect99'"),
    ],
)
def test_training_data_errors_name_the_file_and_array(tmp_path, arrays, message):
    path = tmp_path / "bad.npz"
    np.savez(path, **arrays)
    with pytest.raises(ValueError, match="bad.npz: .*" + message):
        load_training_data(path)


def test_training_data_not_an_archive(tmp_path):
    (tmp_path / "text.npz").write_text("X, y\n")
    with pytest.raises(ValueError, match=r"text.npz: not a NumPy .npz archive"):
        load_training_data(tmp_path / "text.npz")


def test_model_file_round_trip_and_plain_joblib(tmp_path):
    corrector = TemporalSmoother(OffsetForestRegressor(n_estimators=3, random_state=0), bandwidth=0.5)
    corrector.fit(X, Y, groups=G)
    from skpose.baselines import rfr_tagger

    tagger = rfr_tagger(n_estimators=3, random_state=0).fit(X, TAGS)
    path = tmp_path / "m.joblib"
    save_model(path, corrector, tagger, n_frames=30, n_sequences=3, source="toy", kind="rfrt")
    model = load_model(path)
    assert model.skeleton.name == "kinect20" and model.kind == "rfrt" and model.format_version == 1
    assert model.training == {"n_frames": 30, "n_sequences": 3, "source": "toy"}
    np.testing.assert_array_equal(model.corrector.predict(X, groups=G), corrector.predict(X, groups=G))
    plain = joblib.load(path)
    assert plain["format"] == "skpose-model" and plain["skeleton"] == "kinect20" and plain["tagger"] is not None


def test_a_bare_estimator_file_is_a_model(tmp_path):
    joblib.dump(OffsetForestRegressor(n_estimators=2, random_state=0).fit(X, Y), tmp_path / "bare.joblib")
    model = load_model(tmp_path / "bare.joblib")
    assert model.tagger is None and model.training["n_frames"] is None and model.format_version == 0


def test_model_file_errors(tmp_path):
    with pytest.raises(ValueError, match="does not take skeleton rows"):
        from sklearn.linear_model import LinearRegression

        save_model(tmp_path / "x.joblib", LinearRegression().fit(X, Y))
    from sklearn.exceptions import NotFittedError

    with pytest.raises(NotFittedError):
        save_model(tmp_path / "x.joblib", OffsetForestRegressor())
    joblib.dump({"format": "skpose-model", "format_version": 99, "corrector": None}, tmp_path / "new.joblib")
    with pytest.raises(ValueError, match=r"new.joblib: model file format 99 was written by a newer skpose"):
        load_model(tmp_path / "new.joblib")
    joblib.dump({"weights": [1, 2]}, tmp_path / "dict.joblib")
    with pytest.raises(ValueError, match=r"dict.joblib: not a skpose model file"):
        load_model(tmp_path / "dict.joblib")
    joblib.dump(SkeletonNormalizer(), tmp_path / "transformer.joblib")
    with pytest.raises(ValueError, match=r"transformer.joblib: not a skpose model file"):
        load_model(tmp_path / "transformer.joblib")
    (tmp_path / "text.joblib").write_text("hello")
    with pytest.raises(ValueError, match=r"text.joblib: not a joblib model file"):
        load_model(tmp_path / "text.joblib")


def test_model_file_as_skops(tmp_path):
    """A .skops model file holds the same dict and loads without running code (skpose.load's trust rules)."""
    pytest.importorskip("skops")
    rfr = OffsetForestRegressor(n_estimators=3, random_state=0).fit(X, Y)
    path = tmp_path / "model.skops"
    save_model(path, rfr, n_frames=len(X), n_sequences=3, source="toy", kind="rfr")
    model = load_model(path)
    np.testing.assert_array_equal(model.corrector.predict(X), rfr.predict(X))
    assert (model.kind, model.training["n_frames"], model.skeleton.name) == ("rfr", len(X), "kinect20")
