"""Bad and extreme input, persistence across processes, determinism."""

import subprocess
import sys
import textwrap

import joblib
import numpy as np
import pytest

from helpers import toy_skeletons
from skpose import (
    CascadeRegressor,
    KINECT20,
    NearestExemplarRegressor,
    OffsetForestRegressor,
    SkeletonNormalizer,
    TemporalSmoother,
    flatten_skeleton,
)

X, Y, TAGS, G = toy_skeletons(n_frames=20, n_sequences=4, random_state=9)


def _models():
    forest = OffsetForestRegressor(n_estimators=6, random_state=0)
    return [
        forest,
        NearestExemplarRegressor(),
        CascadeRegressor(OffsetForestRegressor(n_estimators=4, random_state=0)),
        TemporalSmoother(OffsetForestRegressor(n_estimators=4, random_state=0), bandwidth=0.5),
        TemporalSmoother(OffsetForestRegressor(n_estimators=4, random_state=0), bandwidth=0.01, mode="offline"),
    ]


def _predict(model, X_):
    if isinstance(model, TemporalSmoother):
        return model.predict(X_, groups=np.zeros(len(X_)))
    return model.predict(X_)


@pytest.mark.parametrize("model", _models(), ids=lambda m: type(m).__name__)
def test_extreme_and_degenerate_inputs_give_finite_answers(model):
    model.fit(X, Y, **({"groups": G} if isinstance(model, TemporalSmoother) else {}))
    far = X[:6].copy()
    far[:, :60] += 1e6  # a million metres away
    huge = X[:6].copy()
    huge[:, :60] *= 1e6  # a giant
    point = X[:6].copy()
    point[:, :60] = 1.5  # every joint at one point: lambda = 0
    for Xb in (far, huge, point):
        out = _predict(model, Xb)
        assert np.all(np.isfinite(out))
    # translation far away changes nothing but the translation (to float precision)
    moved = _predict(model, far) - 1e6
    np.testing.assert_allclose(moved, _predict(model, X[:6]), atol=1e-6)


def test_degenerate_training_rows_are_refused():
    bad = X.copy()
    bad[4, :60] = np.tile(bad[4, :3], 20)  # every joint at one point
    with pytest.raises(ValueError, match="zero scale"):
        OffsetForestRegressor(n_estimators=2).fit(bad, Y)
    bad[4, :60] = 0.0  # every joint at (0, 0, 0): a lost frame
    with pytest.raises(ValueError, match="lost frames"):
        OffsetForestRegressor(n_estimators=2).fit(bad, Y)


def test_saved_model_predicts_identically_in_another_process(tmp_path):
    model = TemporalSmoother(OffsetForestRegressor(n_estimators=5, random_state=0), bandwidth=0.3).fit(X, Y, groups=G)
    path = tmp_path / "model.joblib"
    joblib.dump(model, path)
    np.save(tmp_path / "X.npy", X)
    np.save(tmp_path / "G.npy", G)
    np.save(tmp_path / "expected.npy", model.predict(X, groups=G))
    script = textwrap.dedent(
        f"""
        import joblib, numpy as np
        model = joblib.load({str(path)!r})
        X = np.load({str(tmp_path / 'X.npy')!r}); G = np.load({str(tmp_path / 'G.npy')!r})
        out = model.predict(X, groups=G)
        assert np.array_equal(out, np.load({str(tmp_path / 'expected.npy')!r})), "differs"
        print("same")
        """
    )
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "same"


def test_same_seed_is_bit_identical_with_one_or_two_jobs():
    a = OffsetForestRegressor(n_estimators=8, random_state=3, n_jobs=1).fit(X, Y).predict(X)
    b = OffsetForestRegressor(n_estimators=8, random_state=3, n_jobs=2).fit(X, Y).predict(X)
    c = OffsetForestRegressor(n_estimators=8, random_state=3, n_jobs=2).fit(X, Y).predict(X)
    assert np.array_equal(a, b) and np.array_equal(b, c)
    d = OffsetForestRegressor(n_estimators=8, random_state=4).fit(X, Y).predict(X)
    assert not np.array_equal(a, d)


def test_bad_input_messages():
    model = OffsetForestRegressor(n_estimators=2, random_state=0).fit(X, Y)
    with pytest.raises(ValueError, match="77 features.*expecting 80"):
        model.predict(X[:, :77])
    with pytest.raises(ValueError, match="0 sample"):
        model.predict(X[:0])
    with pytest.raises(ValueError, match=r"Confidences \(columns 60-79\)"):
        Xb = X.copy()
        Xb[0, 70] = -0.5
        model.predict(Xb)
    with pytest.raises(ValueError, match="2D|2-D"):
        model.predict(X[0])
    smoother = TemporalSmoother(OffsetForestRegressor(n_estimators=2, random_state=0), bandwidth=0.5).fit(X, Y)
    with pytest.raises(ValueError, match="groups has 5 entries but X has 80 rows"):
        smoother.predict(X, groups=G[:5])
    with pytest.raises(TypeError):
        SkeletonNormalizer(skeleton=3).fit(X)
    with pytest.raises(ValueError, match="update\\(\\) takes one frame"):
        smoother.stream().update(X[:2])


def test_template_row_round_trip():
    X1 = flatten_skeleton(KINECT20.template[None], np.ones((1, 20)))
    assert SkeletonNormalizer().fit_transform(X1).shape == (1, 77)
