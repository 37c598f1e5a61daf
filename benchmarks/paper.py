"""Reproduce the experiments of Shen et al. (CVPR 2012) on skpose's generated data.

    python benchmarks/paper.py            # paper-sized data: 23.5 min on 2 cores (shared, see below)
    python benchmarks/paper.py --quick    # a quarter of the test data, lighter sweeps: 9.2 min (shared)

Writes ``DIR/paper.md`` (tables beside the paper's numbers), ``DIR/paper.json``
and PNG figures (with matplotlib, ``pip install 'skpose[plot]'``) to ``--out``
(default ``results/``), and prints the tables. Every figure of the paper's
Sec. 4 is rebuilt: Fig. 6(a)-(b), 7, 8(a)-(c), 9, the throw action of
Sec. 4.2.2 and Table 1 (run time on this machine).

Run times were measured on the 2-core development machine while other jobs
shared it (load average 4-10): the full run took 23.5 min of wall time and
15.6 min of CPU time, the quick one 9.2 min of wall time and 2.7 min of CPU
time. On a machine of its own a run needs less wall time, down to about its
CPU time (less where the two jobs of a forest fit overlap). Progress goes to
stderr: step k of 10, the time elapsed and an estimate of the time left (from
each step's share of the runs above, kept in ``STEP_SHARE``), and the real time
of every fit.

The smoother's bandwidth h and weight alpha are chosen as in the paper: by
grid search on a hold-out validation split of the training sequences, here
whole training golfers, since the test golfers are new people (the forest is
fitted once on the other golfers and frozen, ``sklearn.frozen.FrozenEstimator``).
"""

from __future__ import annotations

import argparse
import inspect
import json
import platform
import sys
import time
from pathlib import Path

import numpy as np
import sklearn
from sklearn.frozen import FrozenEstimator
from sklearn.model_selection import GridSearchCV, GroupKFold, GroupShuffleSplit, PredefinedSplit

import skpose
from skpose import (
    CascadeRegressor,
    HoltFilter,
    OffsetForestRegressor,
    OneEuroFilter,
    TemporalSmoother,
    baselines,
)
from skpose.datasets import load_paper_splits, make_swings
from skpose.metrics import mean_sum_joint_error, per_joint_error, tag_rms_error

import _lag_table
from paper_report import figures, markdown
import _real_like

# The paper's numbers (Sec. 4.1.2, 4.2.2, Table 1). RFRA is shown only as a bar.
PAPER = {
    "skeleton": {
        "Input": 2.3039, "K-SYS": 2.0716, "RFRA": None, "GPR": 1.7498, "SVR": 1.6084,
        "RFR": 1.5866, "RFRT": 1.5831, "RFRC": 1.5766, "RFRCT": 1.5757,
    },
    "occlusion_reduction": {"with occlusion": 0.44, "without occlusion": 0.16},
    "tag": {
        "K-SYS": 0.1376, "KNNS": 0.1451, "GPR": 0.1563, "SVR": 0.1426, "LR": 0.1806,
        "RFR": 0.1406, "RFRT": 0.1164,
    },
    "throw": {"K-SYS": 0.0883, "RFRT": 0.0791},
    "runtime_ms_per_frame": {
        "RFR (skeleton)": {"10": 6.6, "20": 11.8, "30": 17.2},
        "RFRT (tag)": {"10": 5.9, "20": 8.8, "30": 11.8},
    },
    "hyperparameters": {"h_D": 0.01, "h_tag": 0.03, "alpha": 0.5},
}

# "auto" is not in the grids: with a frozen base it would measure the residual on
# the base's own training rows; it is evaluated on its own (cross-fitted) instead.
# alpha = 1 (no temporal term) keeps the per-frame model within reach of every search
SKELETON_GRID = {"bandwidth": [0.01, 0.03, 0.1, 0.3, 0.5, 1.0, 2.0], "alpha": [0.3, 0.5, 0.7, 1.0]}
TAG_GRID = {"bandwidth": [0.01, 0.03, 0.1, 0.3, 1.0], "alpha": [0.3, 0.5, 0.7, 0.9, 1.0]}
QUICK_GRID = {"bandwidth": [0.03, 0.3, 1.0], "alpha": [0.3, 0.5, 1.0]}


# Share of the run time of each step, measured by the runs quoted in the module
# docstring (results/paper.json keeps "step_s" of every run); they turn the
# time spent so far into an estimate of the time left.
STEP_SHARE = {
    "quick": {"data": 0.016, "skeleton": 0.593, "skeleton sweeps": 0.046, "exemplar coverage": 0.117, "tags": 0.077,
              "tag training size": 0.019, "tag sweeps": 0.041, "throw": 0.017, "runtime": 0.054, "figures": 0.021},
    "full": {"data": 0.005, "skeleton": 0.63, "skeleton sweeps": 0.135, "exemplar coverage": 0.118, "tags": 0.026,
             "tag training size": 0.042, "tag sweeps": 0.022, "throw": 0.005, "runtime": 0.013, "figures": 0.004},
}


# The paper's forest (a random forest on bootstrap samples) in every experiment here, whatever
# OffsetForestRegressor's default ensemble: the tables reproduce the paper's method. The
# ensemble table of docs/results.rst compares the two forests. The paper's corrector also
# learns from the training pairs alone, without their mirror images.
PAPER_FOREST = {"ensemble": "random-forest", "bootstrap": True}
PAPER_RFR = {**PAPER_FOREST, "mirror": False, "joint_pairs": False}


# The real-tracker-like table (benchmarks/_real_like.py) runs after the paper's steps;
# its share is an estimate, not yet measured by a whole run.
STEP_SHARE["quick"]["real-like"] = STEP_SHARE["full"]["real-like"] = 0.1


def _clock(seconds):
    return f"{seconds / 60:.1f} min" if seconds >= 60 else f"{seconds:.0f} s"


class Progress:
    """Timestamped progress lines on stderr; ``step`` starts step k of n with the time left."""

    def __init__(self, shares=None):
        self.start = time.perf_counter()
        self.shares = shares or {}
        self.steps = {}  # name -> seconds, of the finished steps
        self._current = None

    def __call__(self, message):
        print(f"[{time.perf_counter() - self.start:7.1f}s] {message}", file=sys.stderr, flush=True)

    def step(self, name):
        """Close the running step (its time goes to ``steps``) and start ``name``."""
        now = time.perf_counter()
        if self._current is not None:
            self.steps[self._current[0]] = now - self._current[1]
        if name is None:
            return
        self._current = (name, now)
        names = list(self.shares)
        done = sum(self.shares.get(n, 0.0) for n in self.steps)
        elapsed = now - self.start
        left = f", about {_clock(elapsed * (1 - done) / done)} left" if done > 0 else ""
        self(f"step {names.index(name) + 1} of {len(names)}: {name} (elapsed {_clock(elapsed)}{left})")


def _config(quick, random_state, n_jobs):
    return {
        "quick": quick,
        "random_state": random_state,
        "n_jobs": n_jobs,
        # quick: the paper's training sets, a quarter of the test sequences
        "test_fraction": 0.25 if quick else 1.0,
        "n_estimators": 50,
        "min_samples_leaf": 5,
        "n_layers": 2,
        # every "RFR" of the report, the lag table's too, is the paper's forest
        "forest": PAPER_FOREST,
        "corrector": PAPER_RFR,
        "gpr_max_train": 300 if quick else 1000,
        "svr_max_train": 800 if quick else 3720,
        "trees_sweep": [1, 10, 50] if quick else [1, 5, 10, 20, 30, 50],
        "leaf_sweep": [5, 20] if quick else [1, 2, 5, 10, 20, 40],
        "sweep_cascade": not quick,
        "fold_repeats": 1 if quick else 5,
        "train_folds": [4, 6, 8],
        "throw_scale": 0.25 if quick else 0.5,
        "skeleton_grid": QUICK_GRID if quick else SKELETON_GRID,
        "tag_grid": QUICK_GRID if quick else TAG_GRID,
        "runtime_frames": 100 if quick else 400,
        "coverage_sizes": [19, 38] if quick else [19, 76, 304],
        "coverage_test": 10 if quick else 40,
        "validation_fraction": 0.3,
        "skpose": skpose.__version__,
        "sklearn": sklearn.__version__,
        "numpy": np.__version__,
        "python": platform.python_version(),
        "machine": platform.platform(),
    }


def _subsample_sequences(X, y, groups, max_rows, random_state):
    """Whole training sequences, drawn until about max_rows frames (GPR is O(n^3))."""
    if len(X) <= max_rows:
        return X, y, groups
    rng = np.random.default_rng(random_state)
    keep, total = [], 0
    for g in rng.permutation(np.unique(groups)):
        if total >= max_rows:
            break
        keep.append(g)
        total += int(np.sum(groups == g))
    mask = np.isin(groups, keep)
    return X[mask], y[mask], groups[mask]


def _subjects_of(groups, part):
    """The person of each row of a subsample of ``part``'s training sequences."""
    person = dict(zip(part.groups_train, part.subject_train))
    return np.array([person[g] for g in groups])


def _takes_groups(method):
    return "groups" in inspect.signature(method).parameters


def _fit_kwargs(model, groups):
    return {"groups": groups} if _takes_groups(model.fit) else {}


def _predict(model, X, groups):
    return model.predict(X, groups=groups) if _takes_groups(model.predict) else model.predict(X)


def tune_smoother(make_base, X, y, groups, grid, *, subjects=None, bounds=None, random_state=0, fraction=0.3,
                  n_folds=3):
    """Grid search of (bandwidth, alpha) on held-out training sequences, the base model frozen.

    With ``subjects`` (one person id per row) the validation sequences are
    whole people, as the test set's are, over ``n_folds`` folds by person: for
    each fold the base model is fitted once on the other people and frozen,
    and every grid point only re-runs the smoother on the held-out people; the
    grid point of best mean score wins. Held-out takes of people the base model
    was trained on favour a sharper density that does not carry over to new
    people (the acceptance test's forest: h = 0.3 on held-out takes, h = 1 on
    held-out golfers), and one split of a few golfers is too noisy to choose
    by. Without ``subjects``, one hold-out split of ``fraction`` of the
    sequences. Returns the chosen parameters, the grid's scores and the
    seconds it took.
    """
    start = time.perf_counter()
    if subjects is None:
        splits = GroupShuffleSplit(n_splits=1, test_size=fraction, random_state=random_state).split(X, y, groups)
    else:
        splits = GroupKFold(n_splits=min(n_folds, len(np.unique(subjects)))).split(X, y, subjects)
    scores, params_list = [], None
    for fit_rows, val_rows in splits:
        base = make_base()
        base.fit(X[fit_rows], y[fit_rows], **_fit_kwargs(base, groups[fit_rows]))
        fold = np.full(len(X), -1)
        fold[val_rows] = 0
        with sklearn.config_context(enable_metadata_routing=True):
            search = GridSearchCV(
                TemporalSmoother(FrozenEstimator(base), bounds=bounds), grid, cv=PredefinedSplit(fold), refit=False
            ).fit(X, y, groups=groups)
        params_list = search.cv_results_["params"]
        scores.append(search.cv_results_["mean_test_score"])
    mean = np.mean(scores, axis=0)
    params = params_list[int(np.argmax(mean))]
    table = [{**p, "score": float(v)} for p, v in zip(params_list, mean)]
    return params, table, time.perf_counter() - start


class _Runner:
    """Fit, predict and score models on one split; logs the real time of every fit.

    A smoother or filter around a ``FrozenEstimator`` refits nothing: its own
    fit time is the smoother's set-up alone, and the frozen model's fit (an
    earlier run) and the grid search that chose the smoother's parameters are
    reported beside it.
    """

    def __init__(self, label, metric, score, train, test, log, scores=None):
        self.label, self.metric, self.score, self.log = label, metric, score, log
        self.train, self.test = train, test
        self.scores, self.preds, self.timing = dict(scores or {}), {}, {}
        self._fit_s = {}  # id(model) -> (name, fit seconds)

    def __call__(self, name, model, train=None, tuning_s=None):
        X_fit, y_fit, g_fit = train or self.train
        X_test, y_test, g_test = self.test
        self.log(f"{self.label:<9s} {name:<22s} fitting on {len(X_fit)} frames ...")
        t0 = time.perf_counter()
        model.fit(X_fit, y_fit, **_fit_kwargs(model, g_fit))
        t1 = time.perf_counter()
        self.preds[name] = _predict(model, X_test, g_test)
        t2 = time.perf_counter()
        self.scores[name] = self.score(y_test, self.preds[name])
        timing = {"fit_s": t1 - t0, "predict_ms_per_frame": 1e3 * (t2 - t1) / len(X_test)}
        note = f"fit {t1 - t0:.1f}s"
        frozen = getattr(model, "estimator", None)
        if isinstance(frozen, FrozenEstimator) and id(frozen.estimator) in self._fit_s:
            base, base_s = self._fit_s[id(frozen.estimator)]
            timing["frozen_base"], timing["base_fit_s"] = base, base_s
            note = f"smoother set-up {t1 - t0:.1f}s on the frozen {base} (its fit {base_s:.1f}s)"
        if tuning_s is not None:
            timing["tuning_s"] = tuning_s
            note += f", parameter search {tuning_s:.1f}s"
        self.timing[name] = timing
        self._fit_s[id(model)] = (name, t1 - t0)
        self.log(f"{self.label:<9s} {name:<22s} {self.metric} {self.scores[name]:.4f}  ({note}; "
                 f"predict {t2 - t1:.1f}s)")
        return model


def _occlusion_reduction(y, X, pred):
    """Error reduction on inferred (occluded) joints and on tracked ones.

    Per joint: nearly every simulated frame has some inferred joint, so a split
    of whole frames would leave no "without occlusion" set.
    """
    occluded = X[:, 60:80] < 0.5
    base = per_joint_error(y, X[:, :60])
    err = per_joint_error(y, pred)
    out = {}
    for name, mask in (("with occlusion", occluded), ("without occlusion", ~occluded)):
        out[name] = float(1.0 - err[mask].mean() / base[mask].mean()) if mask.any() else None
    out["fraction of joints inferred"] = float(occluded.mean())
    return out


# ----------------------------------------------------------------------------- skeletons


def skeleton_experiments(data, cfg, log):
    c = data.correction
    Xtr, ytr, gtr, Xte, yte, gte = c.X_train, c.y_train, c.groups_train, c.X_test, c.y_test, c.groups_test
    rs, nj = cfg["random_state"], cfg["n_jobs"]
    T, leaf = cfg["n_estimators"], cfg["min_samples_leaf"]
    forest = lambda **kw: OffsetForestRegressor(T, min_samples_leaf=leaf, random_state=rs, n_jobs=nj, **{**PAPER_RFR, **kw})
    paper_cascade = lambda: CascadeRegressor(forest(), n_layers=cfg["n_layers"])
    oof_cascade = lambda: CascadeRegressor(forest(), n_layers=cfg["n_layers"], cv=3, learning_rate=0.5)
    run = _Runner("skeleton", "msJE", mean_sum_joint_error, (Xtr, ytr, gtr), (Xte, yte, gte), log,
                  scores={"Input": mean_sum_joint_error(yte, Xte[:, :60])})
    msje, preds, timing = run.scores, run.preds, run.timing

    log(f"skeleton  Input                  msJE {msje['Input']:.4f}  ({len(Xtr)} train / {len(Xte)} test frames)")
    run("K-SYS", baselines.ksys_regressor())
    run("RFRA", forest(target="absolute"))
    gpr_train = _subsample_sequences(Xtr, ytr, gtr, cfg["gpr_max_train"], rs)
    run("GPR", baselines.gpr_regressor(random_state=rs), gpr_train)
    svr_train = _subsample_sequences(Xtr, ytr, gtr, cfg["svr_max_train"], rs)
    svr = run("SVR", baselines.svr_regressor(n_jobs=nj), svr_train)
    run("KNN", baselines.knn_regressor())
    rfr = run("RFR", forest())
    rfrc = run("RFRC", paper_cascade())
    rfrc_oof = run("RFRC (out-of-fold)", oof_cascade())

    log("skeleton  tuning h_D and alpha on a hold-out split of the training golfers ...")
    tuned = {}
    makers = (("RFRT", forest), ("RFRCT", paper_cascade), ("RFRCT (out-of-fold)", oof_cascade))
    for name, make in makers[:1] if cfg["quick"] else makers:
        params, table, seconds = tune_smoother(make, Xtr, ytr, gtr, cfg["skeleton_grid"], subjects=c.subject_train,
                                               random_state=rs, fraction=cfg["validation_fraction"])
        tuned[name] = {"chosen": params, "grid": table, "tuning_s": seconds}
        log(f"skeleton  {name}: chose bandwidth={params['bandwidth']}, alpha={params['alpha']} ({seconds:.1f}s)")
    for name, _ in makers:  # quick mode: the RFRT choice serves the cascades too
        tuned.setdefault(name, {"chosen": tuned["RFRT"]["chosen"], "grid": "same as RFRT (--quick)"})
    bases = {"RFRT": rfr, "RFRCT": rfrc, "RFRCT (out-of-fold)": rfrc_oof}
    for name, base in bases.items():
        run(name, TemporalSmoother(FrozenEstimator(base), **tuned[name]["chosen"]),
            tuning_s=tuned[name].get("tuning_s"))
    run("RFRT (paper h=0.01, a=0.5)", TemporalSmoother(FrozenEstimator(rfr), bandwidth=0.01, alpha=0.5))
    run("RFRT (auto h)", TemporalSmoother(forest(), alpha=0.5))
    run("RFRT offline", TemporalSmoother(FrozenEstimator(rfr), mode="offline", **tuned["RFRT"]["chosen"]))
    if not cfg["quick"]:
        run("RFRCT offline (out-of-fold)", TemporalSmoother(
            FrozenEstimator(rfrc_oof), mode="offline", **tuned["RFRCT (out-of-fold)"]["chosen"]))
    # SVR has one candidate per frame: the energy is robust exponential smoothing of it
    if cfg["quick"]:
        tuned["SVRT (SVR + temporal)"] = {"chosen": tuned["RFRT"]["chosen"], "grid": "same as RFRT (--quick)"}
    else:
        params, table, seconds = tune_smoother(lambda: baselines.svr_regressor(n_jobs=nj), *svr_train,
                                               cfg["skeleton_grid"], subjects=_subjects_of(svr_train[2], c),
                                               random_state=rs,
                                               fraction=cfg["validation_fraction"])
        tuned["SVRT (SVR + temporal)"] = {"chosen": params, "grid": table, "tuning_s": seconds}
    params = tuned["SVRT (SVR + temporal)"]["chosen"]
    run("SVRT (SVR + temporal)", TemporalSmoother(FrozenEstimator(svr), **params),
        tuning_s=tuned["SVRT (SVR + temporal)"].get("tuning_s"))
    run("One Euro (on ST)", OneEuroFilter())
    run("Holt / Kinect SDK (on ST)", HoltFilter())
    run("RFR + One Euro", OneEuroFilter(estimator=FrozenEstimator(rfr)))
    # skpose's own defaults (extra-trees on bootstrap samples that learn from mirror images too),
    # the paper's size and leaf, the smoother tuned the same way
    default_forest = lambda: OffsetForestRegressor(T, min_samples_leaf=leaf, random_state=rs, n_jobs=nj)
    default_cascade = lambda: CascadeRegressor(default_forest(), n_layers=cfg["n_layers"])
    run("RFR (skpose defaults)", default_forest())
    default_rfrc = run("RFRC (skpose defaults)", default_cascade())
    name = "RFRCT (skpose defaults)"
    if cfg["quick"]:
        tuned[name] = {"chosen": tuned["RFRT"]["chosen"], "grid": "same as RFRT (--quick)"}
    else:
        params, table, seconds = tune_smoother(default_cascade, Xtr, ytr, gtr, cfg["skeleton_grid"],
                                               subjects=c.subject_train, random_state=rs,
                                               fraction=cfg["validation_fraction"])
        tuned[name] = {"chosen": params, "grid": table, "tuning_s": seconds}
    run(name, TemporalSmoother(FrozenEstimator(default_rfrc), **tuned[name]["chosen"]),
        tuning_s=tuned[name].get("tuning_s"))

    occlusion = {name: _occlusion_reduction(yte, Xte, preds[name]) for name in ("RFR", "RFRCT", "RFRCT (out-of-fold)")}
    return {
        "msJE": msje, "timing": timing, "tuning": tuned, "occlusion_reduction": occlusion,
        "_preds": preds, "_models": {"RFR": rfr, "RFRC": rfrc, "RFRC (skpose defaults)": default_rfrc},
    }


def _sweep_table(cfg, names):
    return {key: {"x": cfg["leaf_sweep" if key == "leaf_size" else "trees_sweep"], **{n: [] for n in names}}
            for key in ("trees", "leaf_size")}


def _sweep_points(cfg):
    """(key, value, n_trees, leaf_size) of Fig. 7/9: vary one, keep the other at its default."""
    for v in cfg["trees_sweep"]:
        yield "trees", v, v, cfg["min_samples_leaf"]
    for v in cfg["leaf_sweep"]:
        yield "leaf_size", v, cfg["n_estimators"], v


def _sweep(cfg, names, evaluate, log, label):
    """Fill a sweep table, evaluating each distinct (trees, leaf size) once.

    ``evaluate(n_trees, leaf_size)`` returns one score per name; the default
    configuration appears in both sweeps and is fitted only once.
    """
    out = _sweep_table(cfg, names)
    done = {}
    for key, v, T, leaf in _sweep_points(cfg):
        if (T, leaf) not in done:
            done[T, leaf] = evaluate(T, leaf)
        for name, score in zip(names, done[T, leaf]):
            out[key][name].append(score)
        log(f"{label} {key}={v}: " + "  ".join(f"{n} {out[key][n][-1]:.4f}" for n in names))
    return out


def skeleton_sweeps(data, cfg, log):
    """Fig. 7: msJE against the number of trees and the leaf size, RFR and RFRC."""
    c = data.correction
    rs, nj = cfg["random_state"], cfg["n_jobs"]
    names = ("RFR", "RFRC") if cfg["sweep_cascade"] else ("RFR",)

    def evaluate(T, leaf):
        base = OffsetForestRegressor(T, min_samples_leaf=leaf, random_state=rs, n_jobs=nj, **PAPER_RFR)
        models = [base, CascadeRegressor(base, n_layers=cfg["n_layers"])][: len(names)]
        return [mean_sum_joint_error(c.y_test, m.fit(c.X_train, c.y_train).predict(c.X_test)) for m in models]

    out = _sweep(cfg, names, evaluate, log, "fig 7    ")
    out["trees"].setdefault("RFRC", [])
    out["leaf_size"].setdefault("RFRC", [])
    return out


def exemplar_coverage(cfg, log):
    """Why K-SYS trails the input here: its error against the number of training swings.

    K-SYS copies the nearest exemplar's ground truth; it needs training poses
    close to every test pose. RFR regresses offsets and needs far fewer.
    """
    rs, nj = cfg["random_state"], cfg["n_jobs"]
    test = make_swings(cfg["coverage_test"], random_state=rs + 1000)
    out = {"train_sequences": cfg["coverage_sizes"], "Input": mean_sum_joint_error(test.y, test.X[:, :60]),
           "K-SYS": [], "RFR": [], "train_frames": []}
    for n in cfg["coverage_sizes"]:
        train = make_swings(n, random_state=rs + n)
        out["train_frames"].append(int(len(train.X)))
        out["K-SYS"].append(mean_sum_joint_error(test.y, baselines.ksys_regressor().fit(train.X, train.y).predict(test.X)))
        rfr = OffsetForestRegressor(cfg["n_estimators"], min_samples_leaf=cfg["min_samples_leaf"], random_state=rs, n_jobs=nj, **PAPER_RFR)
        out["RFR"].append(mean_sum_joint_error(test.y, rfr.fit(train.X, train.y).predict(test.X)))
        log(f"coverage  {n} training swings: K-SYS {out['K-SYS'][-1]:.4f}  RFR {out['RFR'][-1]:.4f}"
            f"  (input {out['Input']:.4f})")
    return out


# ---------------------------------------------------------------------------------- tags


def tag_experiments(data, cfg, log):
    t = data.tagging
    Xtr, ytr, gtr, Xte, yte, gte = t.X_train, t.tags_train, t.groups_train, t.X_test, t.tags_test, t.groups_test
    rs = cfg["random_state"]
    rfr_tag = lambda: baselines.rfr_tagger(cfg["n_estimators"], cfg["min_samples_leaf"], random_state=rs, **PAPER_FOREST)
    run = _Runner("tags", "RMS", tag_rms_error, (Xtr, ytr, gtr), (Xte, yte, gte), log)

    run("K-SYS", baselines.ksys_tagger())
    knn = baselines.knn_tagger()
    params, _, seconds = tune_smoother(lambda: baselines.knn_tagger(), Xtr, ytr, gtr, cfg["tag_grid"],
                                       subjects=t.subject_train, bounds=(0.0, 1.0), random_state=rs, fraction=cfg["validation_fraction"])
    run("KNNS", TemporalSmoother(knn, bounds=(0.0, 1.0), **params), tuning_s=seconds)
    run("GPR", baselines.gpr_tagger(random_state=rs), _subsample_sequences(Xtr, ytr, gtr, cfg["gpr_max_train"], rs))
    run("SVR", baselines.svr_tagger())
    run("LR", baselines.lr_tagger())
    rfr = run("RFR", rfr_tag())
    log("tags      tuning h_tag and alpha on a hold-out split of the training golfers ...")
    params, table, seconds = tune_smoother(rfr_tag, Xtr, ytr, gtr, cfg["tag_grid"], subjects=t.subject_train,
                                           bounds=(0.0, 1.0),
                                           random_state=rs, fraction=cfg["validation_fraction"])
    log(f"tags      RFRT: chose bandwidth={params['bandwidth']}, alpha={params['alpha']} ({seconds:.1f}s)")
    run("RFRT", TemporalSmoother(FrozenEstimator(rfr), bounds=(0.0, 1.0), **params), tuning_s=seconds)
    run("RFRT (paper h=0.03, a=0.5)", TemporalSmoother(FrozenEstimator(rfr), bounds=(0.0, 1.0), bandwidth=0.03))
    run("RFRT offline", TemporalSmoother(FrozenEstimator(rfr), bounds=(0.0, 1.0), mode="offline", **params),
        tuning_s=seconds)
    return {"rms": run.scores, "timing": run.timing, "tuning": {"RFRT": {"chosen": params, "grid": table,
                                                                          "tuning_s": seconds}},
            "_preds": run.preds, "_test": (yte, gte)}


def tag_training_size(data, cfg, log, tag_params):
    """Fig. 8(b): RFRT vs K-SYS training on N_t of 10 folds (10 trees), mean and std of 5 repeats."""
    t = data.tagging
    X = np.vstack([t.X_train, t.X_test])
    y = np.concatenate([t.tags_train, t.tags_test])
    g = np.concatenate([t.groups_train, t.groups_test])
    seqs = np.unique(g)
    rng = np.random.default_rng(cfg["random_state"])
    folds = np.array_split(rng.permutation(seqs), 10)
    out = {"train_folds": cfg["train_folds"], "RFRT": [], "K-SYS": []}
    for n_t in cfg["train_folds"]:
        scores = {"RFRT": [], "K-SYS": []}
        for rep in range(cfg["fold_repeats"]):
            chosen = rng.choice(10, size=n_t, replace=False)
            train_seqs = np.concatenate([folds[i] for i in chosen])
            tr = np.isin(g, train_seqs)
            te = ~tr
            forest = baselines.rfr_tagger(10, cfg["min_samples_leaf"], random_state=cfg["random_state"] + rep, **PAPER_FOREST)
            rfrt = TemporalSmoother(forest, bounds=(0.0, 1.0), **tag_params).fit(X[tr], y[tr], groups=g[tr])
            scores["RFRT"].append(tag_rms_error(y[te], rfrt.predict(X[te], groups=g[te])))
            ksys = baselines.ksys_tagger().fit(X[tr], y[tr])
            scores["K-SYS"].append(tag_rms_error(y[te], ksys.predict(X[te])))
        for name in scores:
            out[name].append({"mean": float(np.mean(scores[name])), "std": float(np.std(scores[name]))})
        log(f"fig 8(b)  N_t={n_t}: RFRT {out['RFRT'][-1]['mean']:.4f}  K-SYS {out['K-SYS'][-1]['mean']:.4f}")
    return out


def tag_sweeps(data, cfg, log, tag_params):
    """Fig. 9: tag RMS against trees and leaf size, RFR and RFRT."""
    t = data.tagging
    rs = cfg["random_state"]

    def evaluate(T, leaf):
        forest = baselines.rfr_tagger(T, leaf, random_state=rs, **PAPER_FOREST).fit(t.X_train, t.tags_train)
        rfrt = TemporalSmoother(FrozenEstimator(forest), bounds=(0.0, 1.0), **tag_params)
        rfrt.fit(t.X_train, t.tags_train, groups=t.groups_train)
        return [tag_rms_error(t.tags_test, forest.predict(t.X_test)),
                tag_rms_error(t.tags_test, rfrt.predict(t.X_test, groups=t.groups_test))]

    return _sweep(cfg, ("RFR", "RFRT"), evaluate, log, "fig 9    ")


def throw_experiment(cfg, log):
    """Sec. 4.2.2: the football throw, RFRT vs K-SYS (tags)."""
    rs = cfg["random_state"]
    t = load_paper_splits(scale=cfg["throw_scale"], action="throw", random_state=rs).tagging
    forest = lambda: baselines.rfr_tagger(cfg["n_estimators"], cfg["min_samples_leaf"], random_state=rs, **PAPER_FOREST)
    params, _, _ = tune_smoother(forest, t.X_train, t.tags_train, t.groups_train, cfg["tag_grid"],
                                 subjects=t.subject_train, bounds=(0.0, 1.0), random_state=rs, fraction=cfg["validation_fraction"])
    rfrt = TemporalSmoother(forest(), bounds=(0.0, 1.0), **params).fit(t.X_train, t.tags_train, groups=t.groups_train)
    ksys = baselines.ksys_tagger().fit(t.X_train, t.tags_train)
    rfr = forest().fit(t.X_train, t.tags_train)
    out = {
        "RFRT": tag_rms_error(t.tags_test, rfrt.predict(t.X_test, groups=t.groups_test)),
        "K-SYS": tag_rms_error(t.tags_test, ksys.predict(t.X_test)),
        "RFR": tag_rms_error(t.tags_test, rfr.predict(t.X_test)),
        "chosen": params,
        "frames": {"train": int(len(t.X_train)), "test": int(len(t.X_test))},
    }
    log(f"throw     RFRT {out['RFRT']:.4f}  K-SYS {out['K-SYS']:.4f}  RFR {out['RFR']:.4f}")
    return out


# ------------------------------------------------------------------------------- runtime


def runtime(data, cfg, log, tag_params):
    """Table 1: milliseconds per frame, one frame at a time, on this machine (n_jobs=1)."""
    c, t = data.correction, data.tagging
    rs = cfg["random_state"]
    frames_c = c.X_test[: cfg["runtime_frames"]]
    frames_t = t.X_test[: cfg["runtime_frames"]]

    def per_frame(fn, frames):
        for x in frames[:20]:
            fn(x)
        times = []
        for x in frames:
            t0 = time.perf_counter()
            fn(x)
            times.append(time.perf_counter() - t0)
        return 1e3 * float(np.median(times))

    out = {"RFR (skeleton)": {}, "RFRT (tag)": {}}
    for T in (10, 20, 30) if cfg["quick"] else (10, 20, 30, 50):
        rfr = OffsetForestRegressor(T, min_samples_leaf=cfg["min_samples_leaf"], random_state=rs, n_jobs=1, **PAPER_RFR)
        rfr.fit(c.X_train, c.y_train)
        out["RFR (skeleton)"][str(T)] = per_frame(lambda x: rfr.predict(x[None]), frames_c)
        rfrt = TemporalSmoother(baselines.rfr_tagger(T, cfg["min_samples_leaf"], random_state=rs, **PAPER_FOREST),
                                bounds=(0.0, 1.0), **tag_params).fit(t.X_train, t.tags_train, groups=t.groups_train)
        stream = rfrt.stream()
        out["RFRT (tag)"][str(T)] = per_frame(stream.update, frames_t)
        log(f"table 1   {T} trees: RFR {out['RFR (skeleton)'][str(T)]:.3f} ms  RFRT {out['RFRT (tag)'][str(T)]:.3f} ms")
    return out


def _public(obj):
    """Drop private entries (predictions, models) and make the rest JSON-safe."""
    if isinstance(obj, dict):
        return {k: _public(v) for k, v in obj.items() if not str(k).startswith("_")}
    if isinstance(obj, (list, tuple)):
        return [_public(v) for v in obj]
    if isinstance(obj, (np.floating, np.integer)):
        return obj.item()
    return obj


def _thin_tests(data, fraction):
    """Keep the first ``fraction`` of each test set's sequences (quick mode)."""
    if fraction >= 1.0:
        return data
    for part in (data.correction, data.tagging):
        seqs = list(dict.fromkeys(part.groups_test))
        keep = np.isin(part.groups_test, seqs[: max(1, round(fraction * len(seqs)))])
        for key in [k for k in part if k.endswith("_test")]:
            part[key] = part[key][keep]
    return data


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="a quarter of the test data, lighter sweeps")
    parser.add_argument("--out", default="results", help="output folder (default: results/)")
    parser.add_argument("--random-state", type=int, default=0)
    parser.add_argument("--n-jobs", type=int, default=2, help="jobs for fitting forests (default 2)")
    args = parser.parse_args(argv)
    log = Progress(STEP_SHARE["quick" if args.quick else "full"])
    out_dir = Path(args.out)
    out_dir.mkdir(parents=True, exist_ok=True)
    cfg = _config(args.quick, args.random_state, args.n_jobs)
    log.step("data")
    log("data      load_paper_splits() ...")
    data = _thin_tests(load_paper_splits(random_state=args.random_state), cfg["test_fraction"])
    results = {"config": cfg, "paper": PAPER}
    log.step("skeleton")
    results["skeleton"] = skeleton_experiments(data, cfg, log)
    log.step("skeleton sweeps")
    results["skeleton_sweeps"] = skeleton_sweeps(data, cfg, log)
    log.step("exemplar coverage")
    results["exemplar_coverage"] = exemplar_coverage(cfg, log)
    log.step("tags")
    results["tag"] = tag_experiments(data, cfg, log)
    tag_params = results["tag"]["tuning"]["RFRT"]["chosen"]
    tune = lambda *a, **kw: tune_smoother(*a, random_state=args.random_state, fraction=cfg["validation_fraction"], **kw)
    results["lag_jitter"] = _lag_table.lag_jitter(data, cfg, log, tune, results)
    log.step("tag training size")
    results["tag_training_size"] = tag_training_size(data, cfg, log, tag_params)
    log.step("tag sweeps")
    results["tag_sweeps"] = tag_sweeps(data, cfg, log, tag_params)
    log.step("throw")
    results["throw"] = throw_experiment(cfg, log)
    log.step("runtime")
    results["runtime_ms_per_frame"] = runtime(data, cfg, log, tag_params)
    log.step("figures")
    results["figures"] = figures(results, data, out_dir, log)
    log.step("real-like")
    results["real_like"] = _real_like.run(**_real_like.paper_config(args.quick, args.random_state), log=log)
    log.step(None)
    results["step_s"] = log.steps
    results["elapsed_s"] = time.perf_counter() - log.start
    if results["figures"]:
        results["figures"].append(_lag_table.figure(results["lag_jitter"], out_dir / "lag_jitter.png").name)
    report = (markdown(results) + "\n" + _lag_table.markdown(results["lag_jitter"]) + "\n"
              + _real_like.markdown(results["real_like"]))
    (out_dir / "paper.md").write_text(report)
    (out_dir / "paper.json").write_text(json.dumps(_public(results), indent=2))
    print(report)
    log(f"done      wrote {out_dir / 'paper.md'} and {out_dir / 'paper.json'}")
    return results


if __name__ == "__main__":
    main()
