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
tuned on the training sequences by msJE. Filters smooth skeletons, so the tag
table has none.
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
HOLT_GRID = {
    "smoothing": [0.25, 0.5, 0.75], "correction": [0.25, 0.5], "prediction": [0.25, 0.5],
    "jitter_radius": [0.03, 0.1], "max_deviation_radius": [0.04, 0.1],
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


def _tune_filter(make, grid, X, y, groups):
    """The filter parameters of lowest msJE on the training sequences."""
    scores = [(mean_sum_joint_error(y, make(**p).fit(X).predict(X, groups=groups)), p) for p in ParameterGrid(grid)]
    return min(scores, key=lambda s: s[0])[1]


def _tuned_smoother(tune, make_base, base, X, y, groups, grid, subjects, bounds=None):
    params, _, seconds = tune(make_base, X, y, groups, grid, subjects=subjects, bounds=bounds)
    return TemporalSmoother(FrozenEstimator(base), bounds=bounds, **params), params, seconds


def skeleton_table(data, cfg, log, tune, models=None, preds=None):
    """Rows for the skeleton test set; ``models``/``preds`` of paper.py are reused when given."""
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
        params = _tune_filter(make, grid, Xtr, ytr, gtr)
        chosen[f"{name} (tuned)"] = params
        log(f"lag       {name}: chose {params}")
        row(f"{name} (tuned, on ST)", make(**params).fit(Xtr).predict(Xte, groups=gte))
    frontier = _frontier(models["RFR"], Xtr, ytr, gtr, Xte, yte, gte, mean_sum_joint_error, 1e3)
    return {"rows": rows, "chosen": chosen, "frontier": frontier,
            "units": "msJE m; acceleration mm/frame^2; jitter mm/frame^3"}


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
        "skeleton": skeleton_table(data, cfg, log, tune, sk.get("_models"), sk.get("_preds")),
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
        lines += [f"RFRT with h = 1 and alpha swept ({acc}, acceleration error, jitter, lag):", "",
                  "| prior | " + " | ".join(f"alpha {a}" for a in FRONTIER_ALPHAS) + " |",
                  "|---|" + "---|" * len(FRONTIER_ALPHAS)]
        for label, points in part["frontier"].items():
            cells = [f"{r['accuracy']:.4f}, {r['acceleration']:{fmt}}, {r['jitter']:{fmt}}, {r['lag']:+.2f}"
                     for r in points]
            lines.append(f"| {label} | " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines) + "\n"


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
