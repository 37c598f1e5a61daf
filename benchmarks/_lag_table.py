"""Lag and jitter of the temporal models (issue 15): a table and a lag-vs-jitter figure.

    python benchmarks/_lag_table.py --quick   # on its own: fits what it needs (a few minutes)

``benchmarks/paper.py`` calls :func:`lag_jitter` after its tag experiments and
reuses their fitted models and predictions; on its own this module fits them.
For every model it reports the accuracy (msJE, or RMS for tags), the
acceleration error and the jitter (``skpose.metrics``, per test sequence) and
the lag in frames (``lag_frames``: the shift that best aligns the output's
velocity with the ground truth's; positive means behind).

Both priors of ``TemporalSmoother`` are tuned the same way (a grid over h and
alpha, alpha = 1 included so that the per-frame model is reachable, on a
hold-out split of the training golfers; the motion prior also over its
damping). The One Euro and Holt filters learn nothing; their parameters are
tuned on the training sequences: the smoothest (lowest acceleration error)
of the grid points that cost no msJE, which on the raw input is the point of
lowest msJE. Filters smooth skeletons, so the tag
table has none.

The skeleton table also has skpose's default RFRCT (extra-trees with mirror
images and joint pairs, the paper's size and leaf, its smoother tuned as in
paper.py) and that model with the Kinect SDK's Holt filter on its output
(``HoltFilter(estimator=...)``, which runs the smoother inside the filter, frame by
frame). Its Holt parameters are tuned by the same rule on held-out training
golfers (3 folds by person: the model is fitted on the others and its causal
output on the held-out people filtered by every grid point), because a
model's output on its own training rows is far better than on new people:
once for the smoother as tuned (no worse than it alone), and once with the
smoother's grid and the filter's tuned together (no worse than the best
smoother alone; a smoother without the filter may win).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
from sklearn.frozen import FrozenEstimator
from sklearn.model_selection import ParameterGrid

from skpose import CascadeRegressor, HoltFilter, OffsetForestRegressor, OneEuroFilter, TemporalSmoother, baselines
from skpose.metrics import acceleration_error, jitter, lag_frames, mean_sum_joint_error, tag_rms_error

GRID = {"bandwidth": [0.01, 0.03, 0.1, 0.3, 1.0], "alpha": [0.3, 0.5, 0.7, 0.9, 1.0]}
QUICK_GRID = {"bandwidth": [0.03, 0.3, 1.0], "alpha": [0.3, 0.5, 0.9, 1.0]}
DAMPING = [0.5, 0.8, 1.0]
QUICK_DAMPING = [0.5, 1.0]
ONE_EURO_GRID = {"min_cutoff": [0.3, 1.0, 3.0], "beta": [0.0, 0.05, 0.5, 5.0]}
# frames searched either way by lag_frames (a heavily smoothed tag trails by 10)
MAX_LAG = 20
# the lag-jitter trade-off of each prior: alpha swept at a broad kernel (nearly quadratic energy)
FRONTIER_ALPHAS = [0.1, 0.2, 0.3, 0.5, 0.7, 0.9]
FRONTIER = {"paper prior": {"prior": "paper"}, "motion prior": {"prior": "velocity", "damping": 0.5}}
# one grid for Holt on ST and on a model's output; a corrected skeleton moves more between frames
# than the SDK's defaults expect, so larger jitter radii and a longer forecast are in it
HOLT_GRID = {
    "smoothing": [0.25, 0.4, 0.5, 0.6, 0.75], "correction": [0.25, 0.5], "prediction": [0.25, 0.5, 1.0],
    "jitter_radius": [0.03, 0.1, 0.3], "max_deviation_radius": [0.04, 0.1, 0.3],
}


def _grids(quick):
    base = QUICK_GRID if quick else GRID
    return {"paper": {**base, "prior": ["paper"]},
            "velocity": {**base, "prior": ["velocity"], "damping": QUICK_DAMPING if quick else DAMPING}}


def _row(y, pred, groups, accuracy, unit):
    return {
        "accuracy": float(accuracy(y, pred)),
        "acceleration": unit * acceleration_error(y, pred, groups=groups),
        "jitter": unit * jitter(pred, groups=groups),
        "lag": lag_frames(y, pred, groups=groups, max_lag=MAX_LAG),
    }


def _frontier(base, Xtr, ytr, gtr, Xte, yte, gte, accuracy, unit, bounds=None):
    """Rows of the alpha sweep of both priors at h = 1, for the lag-jitter figure."""
    out = {}
    for label, kw in FRONTIER.items():
        out[label] = []
        for alpha in FRONTIER_ALPHAS:
            model = TemporalSmoother(FrozenEstimator(base), alpha=alpha, bandwidth=1.0, bounds=bounds, **kw)
            pred = model.fit(Xtr, ytr, groups=gtr).predict(Xte, groups=gte)
            out[label].append({"alpha": alpha, **_row(yte, pred, gte, accuracy, unit)})
    return out


def _scored(make_filter, grid, rows, truth, groups):
    """(msJE, acceleration error, params) of every grid point of the filter on ``rows``.

    ``rows`` are what the filter smooths: skeleton rows, positions then the
    input's confidences.
    """
    out = []
    for params in ParameterGrid(grid):
        pred = make_filter(**params).fit(rows).predict(rows, groups=groups)
        out.append((mean_sum_joint_error(truth, pred), acceleration_error(truth, pred, groups=groups), params))
    return out


def _smoothest(scored, reference):
    """The scored point of lowest acceleration error among those of msJE at most ``reference``.

    When none is kept, the point of lowest msJE.
    """
    kept = [s for s in scored if s[0] <= reference]
    return min(kept, key=lambda s: s[1]) if kept else min(scored, key=lambda s: s[0])


def _smoothest_filter(make_filter, grid, rows, truth, groups):
    """Filter parameters that cost no msJE against the unfiltered rows, of lowest acceleration error.

    On the raw input this is the filter of lowest msJE: stronger smoothing
    costs accuracy there.
    """
    reference = mean_sum_joint_error(truth, rows[:, : truth.shape[1]])
    return _smoothest(_scored(make_filter, grid, rows, truth, groups), reference)[2]


def _pair_scores(make_base, smoother_points, make_filter, filter_grid, X, y, groups, subjects, n_folds=3):
    """(msJE, acceleration error, (smoother params, filter params or None)) on held-out people.

    For each fold by person the base model is fitted on the others (once) and
    every smoother point predicts the held-out people; every filter grid point
    then filters each of those outputs. A smoother alone has filter None.
    """
    from sklearn.model_selection import GroupKFold

    outputs, truths, seqs, confs = [[] for _ in smoother_points], [], [], []
    for fit_rows, val_rows in GroupKFold(n_splits=n_folds).split(X, y, subjects):
        base = make_base().fit(X[fit_rows], y[fit_rows])
        for k, params in enumerate(smoother_points):
            smoother = TemporalSmoother(FrozenEstimator(base), **params).fit(X[fit_rows], y[fit_rows],
                                                                            groups=groups[fit_rows])
            outputs[k].append(smoother.predict(X[val_rows], groups=groups[val_rows]))
        truths.append(y[val_rows])
        seqs.append(groups[val_rows])
        confs.append(X[val_rows, y.shape[1]:])
    truth, seq, conf = np.vstack(truths), np.concatenate(seqs), np.vstack(confs)
    scored = []
    for params, parts in zip(smoother_points, outputs):
        pred = np.vstack(parts)
        scored.append((mean_sum_joint_error(truth, pred), acceleration_error(truth, pred, groups=seq), (params, None)))
        scored += [(m, a, (params, f)) for m, a, f in _scored(make_filter, filter_grid, np.hstack([pred, conf]),
                                                               truth, seq)]
    return scored


def _smoothest_pair(scored, smoother=None):
    """The pair of lowest acceleration error that costs no msJE against the best smoother alone.

    With ``smoother`` only its pairs compete, against it alone.
    """
    if smoother is not None:
        scored = [s for s in scored if s[2][0] == smoother]
    reference = min(s[0] for s in scored if s[2][1] is None)
    return _smoothest(scored, reference)[2]


def _tuned_smoother(tune, make_base, base, X, y, groups, grid, subjects, bounds=None):
    params, _, seconds = tune(make_base, X, y, groups, grid, subjects=subjects, bounds=bounds)
    return TemporalSmoother(FrozenEstimator(base), bounds=bounds, **params), params, seconds


def skeleton_table(data, cfg, log, tune, models=None, preds=None, tuning=None):
    """Rows for the skeleton test set; ``models``/``preds``/``tuning`` of paper.py are reused when given."""
    c = data.correction
    Xtr, ytr, gtr, Xte, yte, gte = c.X_train, c.y_train, c.groups_train, c.X_test, c.y_test, c.groups_test
    T, leaf, rs, nj = cfg["n_estimators"], cfg["min_samples_leaf"], cfg["random_state"], cfg["n_jobs"]
    forest = lambda: OffsetForestRegressor(T, min_samples_leaf=leaf, random_state=rs, n_jobs=nj, **cfg["corrector"])
    models = dict(models or {})
    preds = dict(preds or {})
    if "RFR" not in models:
        models["RFR"] = forest().fit(Xtr, ytr)
    if "RFRC" not in models:
        models["RFRC"] = CascadeRegressor(forest(), n_layers=cfg["n_layers"]).fit(Xtr, ytr)
    rows, chosen = {}, {}
    row = lambda name, pred: rows.__setitem__(name, _row(yte, pred, gte, mean_sum_joint_error, 1e3))
    row("Input", Xte[:, :60])
    row("RFR", preds.get("RFR", models["RFR"].predict(Xte)))
    for prior, grid in _grids(cfg["quick"]).items():
        label = "paper prior" if prior == "paper" else "motion prior"
        model, params, seconds = _tuned_smoother(tune, forest, models["RFR"], Xtr, ytr, gtr, grid, c.subject_train)
        chosen[f"RFRT ({label})"] = params
        log(f"lag       RFRT ({label}): chose {params} ({seconds:.0f} s)")
        row(f"RFRT ({label})", model.fit(Xtr, ytr, groups=gtr).predict(Xte, groups=gte))
        # the cascades take the forest's choice, as paper.py --quick does
        cascade = TemporalSmoother(FrozenEstimator(models["RFRC"]), **params).fit(Xtr, ytr, groups=gtr)
        chosen[f"RFRCT ({label})"] = params
        row(f"RFRCT ({label})", cascade.predict(Xte, groups=gte))
    offline = TemporalSmoother(FrozenEstimator(models["RFR"]), mode="offline", **chosen["RFRT (paper prior)"])
    row("RFRT offline", offline.fit(Xtr, ytr, groups=gtr).predict(Xte, groups=gte))
    for name, make, grid in (("One Euro", OneEuroFilter, ONE_EURO_GRID), ("Holt", HoltFilter, HOLT_GRID)):
        params = _smoothest_filter(make, grid, Xtr, ytr, gtr)
        chosen[f"{name} (tuned)"] = params
        log(f"lag       {name}: chose {params}")
        row(f"{name} (tuned, on ST)", make(**params).fit(Xtr).predict(Xte, groups=gte))
    _default_rows(cfg, log, tune, c, models, tuning or {}, row, chosen)
    frontier = _frontier(models["RFR"], Xtr, ytr, gtr, Xte, yte, gte, mean_sum_joint_error, 1e3)
    return {"rows": rows, "chosen": chosen, "frontier": frontier,
            "units": "msJE m; acceleration mm/frame^2; jitter mm/frame^3"}


def _default_rows(cfg, log, tune, c, models, tuning, row, chosen):
    """skpose's default RFRCT, and the same with the Holt filter on its output."""
    Xtr, ytr, gtr, Xte, gte = c.X_train, c.y_train, c.groups_train, c.X_test, c.groups_test
    T, leaf, rs, nj = cfg["n_estimators"], cfg["min_samples_leaf"], cfg["random_state"], cfg["n_jobs"]
    cascade = lambda: CascadeRegressor(OffsetForestRegressor(T, min_samples_leaf=leaf, random_state=rs, n_jobs=nj),
                                       n_layers=cfg["n_layers"])
    name = "RFRCT (skpose defaults)"
    params = tuning.get(name, {}).get("chosen")
    if params is None:
        # paper.py's grid for this row, which it passes in when it runs the table
        params, _, seconds = tune(cascade, Xtr, ytr, gtr, cfg["skeleton_grid"], subjects=c.subject_train)
        log(f"lag       {name}: chose {params} ({seconds:.0f} s)")
    chosen[name] = params
    fitted = models.get("RFRC (skpose defaults)") or cascade().fit(Xtr, ytr)
    smoother = TemporalSmoother(FrozenEstimator(fitted), **params).fit(Xtr, ytr, groups=gtr)
    row(name, smoother.predict(Xte, groups=gte))
    start = time.perf_counter()
    points = list(ParameterGrid(cfg["skeleton_grid"]))
    points += [] if params in points else [params]
    scored = _pair_scores(cascade, points, HoltFilter, HOLT_GRID, Xtr, ytr, gtr, c.subject_train)
    log(f"lag       {name} + Holt: {len(scored)} pairs on held-out golfers ({time.perf_counter() - start:.0f} s)")
    # the filter for the model as tuned, then the smoother and the filter tuned together
    for label, pair in ((f"{name} + Holt", _smoothest_pair(scored, params)),
                        (f"{name} + Holt, tuned together", _smoothest_pair(scored))):
        chosen[label] = {"smoother": pair[0], "Holt": pair[1]}
        log(f"lag       {label}: chose {chosen[label]}")
        model = TemporalSmoother(FrozenEstimator(fitted), **pair[0]).fit(Xtr, ytr, groups=gtr)
        if pair[1] is not None:
            model = HoltFilter(estimator=FrozenEstimator(model), **pair[1]).fit(Xtr, ytr, groups=gtr)
        row(label, model.predict(Xte, groups=gte))


def tag_table(data, cfg, log, tune, preds=None):
    """Rows for the tag test set; the baselines' predictions of paper.py are reused when given."""
    t = data.tagging
    Xtr, ytr, gtr, Xte, yte, gte = t.X_train, t.tags_train, t.groups_train, t.X_test, t.tags_test, t.groups_test
    rs = cfg["random_state"]
    make = lambda: baselines.rfr_tagger(cfg["n_estimators"], cfg["min_samples_leaf"], random_state=rs, **cfg["forest"])
    preds = dict(preds or {})
    rfr = make().fit(Xtr, ytr)
    rows, chosen = {}, {}
    row = lambda name, pred: rows.__setitem__(name, _row(yte, pred, gte, tag_rms_error, 1.0))
    if "K-SYS" not in preds:
        preds["K-SYS"] = baselines.ksys_tagger().fit(Xtr, ytr).predict(Xte)
    if "KNNS" not in preds:
        knns, params, _ = _tuned_smoother(tune, baselines.knn_tagger, baselines.knn_tagger().fit(Xtr, ytr), Xtr, ytr,
                                          gtr, QUICK_GRID if cfg["quick"] else GRID, t.subject_train, bounds=(0.0, 1.0))
        chosen["KNNS"] = params
        preds["KNNS"] = knns.fit(Xtr, ytr, groups=gtr).predict(Xte, groups=gte)
    for name in ("K-SYS", "KNNS"):
        row(name, preds[name])
    row("RFR", rfr.predict(Xte))
    for prior, grid in _grids(cfg["quick"]).items():
        label = "paper prior" if prior == "paper" else "motion prior"
        model, params, seconds = _tuned_smoother(tune, make, rfr, Xtr, ytr, gtr, grid, t.subject_train,
                                                 bounds=(0.0, 1.0))
        chosen[f"RFRT ({label})"] = params
        log(f"lag       tags RFRT ({label}): chose {params} ({seconds:.0f} s)")
        row(f"RFRT ({label})", model.fit(Xtr, ytr, groups=gtr).predict(Xte, groups=gte))
    offline = TemporalSmoother(FrozenEstimator(rfr), bounds=(0.0, 1.0), mode="offline", **chosen["RFRT (paper prior)"])
    row("RFRT offline", offline.fit(Xtr, ytr, groups=gtr).predict(Xte, groups=gte))
    frontier = _frontier(rfr, Xtr, ytr, gtr, Xte, yte, gte, tag_rms_error, 1.0, bounds=(0.0, 1.0))
    return {"rows": rows, "chosen": chosen, "frontier": frontier,
            "units": "RMS; acceleration and jitter in tag units per frame^2 / ^3"}


def lag_jitter(data, cfg, log, tune, results=None):
    """Both tables; ``results`` of paper.py (its skeleton and tag entries) are reused when given."""
    results = results or {}
    sk, tg = results.get("skeleton", {}), results.get("tag", {})
    log("lag       lag and jitter of the temporal models ...")
    return {
        "skeleton": skeleton_table(data, cfg, log, tune, sk.get("_models"), sk.get("_preds"), sk.get("tuning")),
        "tag": tag_table(data, cfg, log, tune, tg.get("_preds")),
    }


def markdown(table):
    """The two tables as markdown, with the Done-when checks of issue 15."""
    lines = ["## Lag and jitter (issue 15)", ""]
    for key, title, acc, fmt in (("skeleton", "Skeletons", "msJE", ".3f"), ("tag", "Tags", "RMS", ".4f")):
        part = table[key]
        lines += [f"### {title} ({part['units']})", "",
                  f"| model | {acc} | acceleration error | jitter | lag (frames) |", "|---|---|---|---|---|"]
        for name, r in part["rows"].items():
            lines.append(f"| {name} | {r['accuracy']:.4f} | {r['acceleration']:{fmt}} | {r['jitter']:{fmt}} | "
                         f"{r['lag']:+.2f} |")
        lines += ["", "Chosen parameters: " + "; ".join(f"{k}: {v}" for k, v in part["chosen"].items()), ""]
        if key == "skeleton":
            lines += [_skeleton_check(part["rows"]), ""]
        lines += [f"RFRT with h = 1 and alpha swept ({acc}, acceleration error, jitter, lag):", "",
                  "| prior | " + " | ".join(f"alpha {a}" for a in FRONTIER_ALPHAS) + " |",
                  "|---|" + "---|" * len(FRONTIER_ALPHAS)]
        for label, points in part["frontier"].items():
            cells = [f"{r['accuracy']:.4f}, {r['acceleration']:{fmt}}, {r['jitter']:{fmt}}, {r['lag']:+.2f}"
                     for r in points]
            lines.append(f"| {label} | " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines) + "\n"


def _skeleton_check(rows):
    """Issue 15's skeleton target over the rows: msJE, acceleration error against the filters', lag."""
    limit = 0.60 * rows["Input"]["accuracy"]
    filters = {n: r["acceleration"] for n, r in rows.items() if n.endswith("on ST)")}
    lowest = min(filters.values())
    met = [n for n, r in rows.items()
           if r["accuracy"] <= limit and r["acceleration"] < lowest and abs(r["lag"]) <= 1.0]
    return (f"Issue 15's skeleton target (msJE at most 0.60 of the input's, {limit:.4f}; acceleration error "
            f"below every filter's, {lowest:.3f}; lag within one frame): met by "
            + (", ".join(met) if met else "no row") + ".")


def figure(table, path):
    """Lag against jitter, one point per model, skeletons and tags side by side."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5), layout="constrained")
    for ax, key, unit in zip(axes, ("skeleton", "tag"), ("mm / frame³", "tag / frame³")):
        for label, points in table[key]["frontier"].items():
            ax.plot([r["jitter"] for r in points], [r["lag"] for r in points], "-", lw=1, alpha=0.6,
                    label=f"RFRT, {label}, alpha {FRONTIER_ALPHAS[0]}-{FRONTIER_ALPHAS[-1]} (h = 1)")
        for name, r in table[key]["rows"].items():
            ax.scatter(r["jitter"], r["lag"], s=40)
            ax.annotate(name, (r["jitter"], r["lag"]), fontsize=8, xytext=(4, 3), textcoords="offset points")
        ax.legend(fontsize=7, loc="best")
        ax.axhline(0.0, color="grey", lw=0.8)
        ax.axhline(1.0, color="grey", lw=0.8, ls="--")
        ax.set_xscale("log")
        ax.set_xlabel(f"jitter, mean ||Δ³ŷ|| ({unit})")
        ax.set_ylabel("lag (frames, positive = behind)")
        ax.set_title(f"{'Skeletons' if key == 'skeleton' else 'Tags'}: lag against jitter (lower left is better)")
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path


def main(argv=None):
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import paper

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="a quarter of the test data, lighter grids")
    parser.add_argument("--out", default="results", help="output folder (default: results/)")
    parser.add_argument("--n-jobs", type=int, default=2)
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    cfg = paper._config(args.quick, 0, args.n_jobs)
    log = paper.Progress()
    from skpose.datasets import load_paper_splits

    start = time.perf_counter()
    data = paper._thin_tests(load_paper_splits(random_state=0), cfg["test_fraction"])
    tune = lambda *a, **kw: paper.tune_smoother(*a, random_state=0, fraction=cfg["validation_fraction"], **kw)
    table = lag_jitter(data, cfg, log, tune)
    text = markdown(table)
    (out / "lag_jitter.md").write_text(text)
    try:
        figure(table, out / "lag_jitter.png")
    except ImportError:
        log("figures   matplotlib missing: table only")
    print(text)
    log(f"done in {time.perf_counter() - start:.0f} s: {out / 'lag_jitter.md'}")


if __name__ == "__main__":
    main()
