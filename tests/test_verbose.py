"""``verbose``: scikit-learn-style progress lines on stdout, silent by default."""

import re

import pytest

from helpers import toy_skeletons
from skpose import CascadeRegressor, OffsetForestRegressor, TemporalSmoother, _verbose

X, Y, TAGS, G = toy_skeletons(n_frames=30, n_sequences=3, random_state=0)


def test_silent_by_default(capsys):
    TemporalSmoother(CascadeRegressor(OffsetForestRegressor(2, random_state=0)), bandwidth=1.0).fit(X, Y, groups=G)
    assert capsys.readouterr().out == ""


def test_forest_cascade_and_smoother_report_their_steps(capsys, monkeypatch):
    layer = OffsetForestRegressor(2, random_state=0, verbose=2)
    model = TemporalSmoother(CascadeRegressor(layer, cv=2, check_layers=False, verbose=1), bandwidth=1.0, verbose=1)
    model.fit(X, Y, groups=G)
    assert model.estimator_.estimators_[0].forest_.verbose == 2
    out = capsys.readouterr().out
    assert "building tree 1 of 2" in out  # scikit-learn's forest
    lines = [line for line in out.splitlines() if line.startswith("[")]
    assert re.fullmatch(r"\[CascadeRegressor\] \.+ \(layer 1 of 2\) fit, total= +\d+\.\ds", lines[0])
    assert "(layer 1 of 2) out-of-fold predictions" in lines[1]
    assert "[TemporalSmoother]" in lines[-2] and "(step 1 of 2) fit CascadeRegressor" in lines[-2]
    assert "(step 2 of 2) candidate tables" in lines[-1]
    monkeypatch.setattr(_verbose, "_PROGRESS_MIN_FRAMES", 50)  # long predicts only, else silent
    model.predict(X, groups=G)
    progress = [line for line in capsys.readouterr().out.splitlines() if "predict" in line]
    assert len(progress) == 10 and "frame 90 of 90 (100%)" in progress[-1]
    assert progress[-1].endswith("about 0.0 s left")
    model.stream().update(X[0])
    assert capsys.readouterr().out == ""


@pytest.mark.parametrize("verbose", [-1, "yes"])
def test_a_bad_verbose_is_refused(verbose):
    with pytest.raises(ValueError, match="'verbose' parameter of TemporalSmoother"):
        TemporalSmoother(verbose=verbose).fit(X, Y)
