"""The issues' acceptance claims on generated swings (held-out sequences).

Paper-sized training sets, a quarter of the test sequences, 20 trees: about
half a minute. h and alpha are chosen on held-out training golfers (the base model
frozen), as the paper chose them on held-out data.
"""

import numpy as np
import pytest
from sklearn.frozen import FrozenEstimator
from sklearn.model_selection import GroupKFold, ParameterGrid

from skpose import CascadeRegressor, NearestExemplarRegressor, OffsetForestRegressor, TemporalSmoother, baselines
from skpose.datasets import load_paper_splits
from skpose.metrics import mean_sum_joint_error, tag_rms_error

GRID = {"bandwidth": [0.03, 0.3, 1.0], "alpha": [0.3, 0.5]}
# The paper's corrector, as benchmarks/paper.py grows it whatever the defaults (ensemble, mirror images, joint pairs)
PAPER_FOREST = {"ensemble": "random-forest", "bootstrap": True, "mirror": False, "joint_pairs": False}


@pytest.fixture(scope="module")
def data():
    splits = load_paper_splits(random_state=0)
    for part in (splits.correction, splits.tagging):
        seqs = list(dict.fromkeys(part.groups_test))
        keep = np.isin(part.groups_test, seqs[: len(seqs) // 4])
        for key in [k for k in part if k.endswith("_test")]:
            part[key] = part[key][keep]
    return splits


def _tuned(make_base, X, y, groups, subjects, bounds=None):
    """h and alpha with the lowest msJE (tag RMS) over 3 folds by golfer (the test golfers are new ones).

    Each fold's base model is fitted once on the other golfers and frozen;
    folds by sequence would let a golfer's other takes into the base model
    and favour narrow kernels that do not carry over to new golfers.
    """
    grid = list(ParameterGrid(GRID))
    metric = mean_sum_joint_error if bounds is None else tag_rms_error
    error = np.zeros(len(grid))
    for fit_rows, val_rows in GroupKFold(3).split(X, y, subjects):
        base = FrozenEstimator(make_base().fit(X[fit_rows], y[fit_rows]))
        for k, params in enumerate(grid):
            smoother = TemporalSmoother(base, bounds=bounds, **params).fit(X[fit_rows], y[fit_rows],
                                                                          groups=groups[fit_rows])
            pred = smoother.predict(X[val_rows], groups=groups[val_rows])
            error[k] += metric(y[val_rows], pred) * len(val_rows)
    return grid[int(np.argmin(error))]


def test_rfr_beats_the_input_and_ksys(data):
    c = data.correction
    rfr = OffsetForestRegressor(20, random_state=0).fit(c.X_train, c.y_train)
    e_rfr = mean_sum_joint_error(c.y_test, rfr.predict(c.X_test))
    e_in = mean_sum_joint_error(c.y_test, c.X_test[:, :60])
    e_ksys = mean_sum_joint_error(c.y_test, NearestExemplarRegressor().fit(c.X_train, c.y_train).predict(c.X_test))
    assert e_rfr < 0.8 * e_in and e_rfr < e_ksys


def test_temporal_constraint_improves_forest_and_cascade(data):
    c = data.correction
    make_rfr = lambda: OffsetForestRegressor(20, random_state=0, **PAPER_FOREST)
    make_rfrc = lambda: CascadeRegressor(OffsetForestRegressor(20, random_state=0, **PAPER_FOREST))
    results = {}
    for name, make in (("RFR", make_rfr), ("RFRC", make_rfrc)):
        params = _tuned(make, c.X_train, c.y_train, c.groups_train, c.subject_train)
        base = make().fit(c.X_train, c.y_train)
        smoothed = TemporalSmoother(FrozenEstimator(base), **params).fit(c.X_train, c.y_train, groups=c.groups_train)
        results[name] = mean_sum_joint_error(c.y_test, base.predict(c.X_test))
        results[name + "T"] = mean_sum_joint_error(c.y_test, smoothed.predict(c.X_test, groups=c.groups_test))
    assert results["RFRT"] < results["RFR"]
    assert results["RFRCT"] < results["RFRC"]


def test_auto_smoothing_of_the_default_forest_never_loses(data):
    # bandwidth="auto" checks its choice on out-of-fold candidates (two halves of the training
    # sequences); measured here, it finds no gain and falls back to the per-frame forest
    # (alpha_ = 1): RFRT == RFR (1.761). Which ensemble is better is benchmarks/ensembles.py's
    # question (docs/results.rst, "Ensemble"): on this quarter of the test set the margin
    # (1.761 against the paper forest's 1.764) is too small for a test.
    c = data.correction
    default = OffsetForestRegressor(20, random_state=0).fit(c.X_train, c.y_train)
    smoothed = TemporalSmoother(OffsetForestRegressor(20, random_state=0)).fit(c.X_train, c.y_train, groups=c.groups_train)
    e_default = mean_sum_joint_error(c.y_test, default.predict(c.X_test))
    e_smoothed = mean_sum_joint_error(c.y_test, smoothed.predict(c.X_test, groups=c.groups_test))
    assert e_smoothed <= e_default + 1e-6


def test_temporal_tags_beat_forest_and_ksys(data):
    t = data.tagging
    make = lambda: baselines.rfr_tagger(20, random_state=0)
    params = _tuned(make, t.X_train, t.tags_train, t.groups_train, t.subject_train, bounds=(0.0, 1.0))
    forest = make().fit(t.X_train, t.tags_train)
    rfrt = TemporalSmoother(FrozenEstimator(forest), bounds=(0.0, 1.0), **params)
    rfrt.fit(t.X_train, t.tags_train, groups=t.groups_train)
    rms_rfrt = tag_rms_error(t.tags_test, rfrt.predict(t.X_test, groups=t.groups_test))
    rms_rfr = tag_rms_error(t.tags_test, forest.predict(t.X_test))
    rms_ksys = tag_rms_error(t.tags_test, baselines.ksys_tagger().fit(t.X_train, t.tags_train).predict(t.X_test))
    assert rms_rfrt < rms_rfr and rms_rfrt < rms_ksys
