"""One model for pose and tag (issue 15): the joint forest against separate ones, per frame and in time.

    python benchmarks/pose_tag.py                       # both splits, a quarter of their test sequences
    python benchmarks/pose_tag.py --split correction    # one split
    python benchmarks/pose_tag.py --test-fraction 1     # every test sequence
    python benchmarks/pose_tag.py --from-json results/pose_tag_correction.json results/pose_tag_tagging.json

On ``skpose.datasets.load_paper_splits(random_state=0)`` (both of its parts
have ground-truth skeletons and tags), with the paper's forest (random
forest on bootstrap samples, T = 50, leaf size 5, ``random_state=0``) for
every model, it compares

* per frame: the separate RFR corrector (``baselines.rfr_regressor``) and RFR
  tagger (``baselines.rfr_tagger``) against :class:`~skpose.PoseTagRegressor`
  (several ``tag_weight``), with and without ``tag_feature`` (the correction
  conditioned on a predicted tag);
* in time: RFRT on the corrector plus RFRT on the tagger against one
  :class:`~skpose.TemporalSmoother` over the joint model.

Reported: msJE of the skeleton (``mean_sum_joint_error``), tag RMS
(``tag_rms_error``) and the tag's lag in frames (``lag_frames``, per test
sequence, positive = behind). Every smoother is tuned the same way, on a
hold-out of 30 % of the training golfers (the forests fitted on the others' takes):
``bandwidth`` x ``alpha`` over the lag table's quick grid, by msJE for the
corrector and the joint model, by tag RMS for the tagger; then the joint
model's ``tag_bandwidth`` by tag RMS at its chosen pair. The same models
also run at one broad setting (``alpha`` 0.7, ``bandwidth`` 1, and
``tag_bandwidth`` 1 for the joint ones), and at the paper's values. The
smoothers of the table run on the forests fitted on all training sequences.

Run time: 6.6 min for both splits (a quarter of their test sequences) on the
shared 2-core development machine (3.6 min correction, 2.9 min tagging). Prints a reStructuredText table
(``docs/results.rst``, "One model for pose and tag") and writes
``--out/pose_tag.json``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
from sklearn.frozen import FrozenEstimator
from sklearn.model_selection import GroupShuffleSplit, ParameterGrid

from sklearn.ensemble import RandomForestRegressor
from sklearn.pipeline import make_pipeline

from skpose import PoseTagRegressor, SkeletonNormalizer, TemporalSmoother, baselines
from skpose.datasets import load_paper_splits
from skpose.metrics import lag_frames, mean_sum_joint_error, tag_rms_error

GRID = {"bandwidth": [0.03, 0.3, 1.0], "alpha": [0.3, 0.5, 0.9, 1.0]}
TAG_BANDWIDTHS = [0.03, 0.1, 0.3, 1.0]
TAG_WEIGHTS = [0.03, 0.1, 0.3, 1.0, "balanced", 10.0]
# the joint models run in time (with and without the tag feature)
JOINT_WEIGHTS = [PoseTagRegressor().tag_weight, "balanced"]
MAX_LAG = 20  # as the lag table: a smoothed tag can trail by 10 frames


def log(message, start=time.perf_counter()):
    print(f"[{time.perf_counter() - start:7.1f}s] {message}", file=sys.stderr, flush=True)


def thin(part, fraction):
    """The first ``fraction`` of the test sequences (as ``paper.py --quick``)."""
    seqs = list(dict.fromkeys(part.groups_test))
    keep = np.isin(part.groups_test, seqs[: max(1, round(fraction * len(seqs)))])
    for key in [k for k in part if k.endswith("_test")]:
        part[key] = part[key][keep]
    return part


def forest_args(rs):
    return dict(n_estimators=50, min_samples_leaf=5, random_state=rs)


def joint_model(rs, **kw):
    return PoseTagRegressor(**forest_args(rs), ensemble="random-forest", bootstrap=True, **kw)


def parts(pred, kind):
    """(skeleton, tag) of a prediction; None for what the model does not predict."""
    if kind == "pose":
        return pred, None
    if kind == "tag":
        return None, pred
    return pred[:, :60], pred[:, 60]


def scores(y, tags, groups, pose=None, tag=None):
    out = {}
    if pose is not None:
        out["msJE"] = mean_sum_joint_error(y, pose)
    if tag is not None:
        out["tag RMS"] = tag_rms_error(tags, tag)
        out["tag lag"] = lag_frames(tags, tag, groups=groups, max_lag=MAX_LAG)
    return out


def fit_groups(model, groups):
    # the joint model's out-of-fold tags (tag_feature) keep sequences whole
    return {"groups": groups} if isinstance(model, PoseTagRegressor) else {}


def smooth(base, X_fit, y_fit, g_fit, X, g, **params):
    model = TemporalSmoother(FrozenEstimator(base), **params).fit(X_fit, y_fit, groups=g_fit)
    return model.predict(X, groups=g)


def tune(make, X, y, groups, subjects, rate, grid, **fixed):
    """The grid point of lowest ``rate(prediction, rows)`` on the takes of 30 % of the training golfers.

    Held-out golfers, not only held-out takes: the test golfers are new, and a
    hold-out of takes by golfers seen in training rewards narrow kernels
    (``docs/results.rst``, "Lag and jitter").
    """
    fit_rows, val_rows = next(GroupShuffleSplit(1, test_size=0.3, random_state=0).split(X, y, subjects))
    base = make()
    base.fit(X[fit_rows], y[fit_rows], **fit_groups(base, groups[fit_rows]))
    best = None
    for params in ParameterGrid(grid):
        pred = smooth(base, X[fit_rows], y[fit_rows], groups[fit_rows], X[val_rows], groups[val_rows],
                      **fixed, **params)
        score = rate(pred, val_rows)
        if best is None or score < best[0]:
            best = (score, params)
    return best[1]


def run(split="correction", test_fraction=0.25, random_state=0, scale=1.0):
    data = load_paper_splits(scale=scale, random_state=random_state)[split]
    part = thin(data, test_fraction)
    Xtr, ytr, ttr, gtr, str_ = part.X_train, part.y_train, part.tags_train, part.groups_train, part.subject_train
    Xte, yte, tte, gte = part.X_test, part.y_test, part.tags_test, part.groups_test
    Ytr = np.column_stack([ytr, ttr])
    rs = random_state
    log(f"{split}: {len(Xtr)} training frames, {len(Xte)} test frames ({len(set(gte))} sequences)")
    rows, fitted = {}, {}

    def per_frame(name, model, X, y, kind):
        t0 = time.perf_counter()
        model.fit(X, y, **fit_groups(model, gtr))
        fit_s = time.perf_counter() - t0
        pred = model.predict(Xte)
        pose, tag = parts(pred, kind)
        rows[name] = {**scores(yte, tte, gte, pose, tag), "fit_s": fit_s}
        fitted[name] = model
        log(f"{name}: {rows[name]}")
        return model

    rfr = per_frame("RFR corrector", baselines.rfr_regressor(**forest_args(rs)), Xtr, ytr, "pose")
    tagger = per_frame("RFR tagger", baselines.rfr_tagger(**forest_args(rs)), Xtr, ttr, "tag")
    # the control: the joint forest tries half of the features at a split (as RFR), rfr_tagger all
    half = make_pipeline(SkeletonNormalizer(), RandomForestRegressor(max_features=0.5, **forest_args(rs)))
    per_frame("RFR tagger, max_features=0.5", half, Xtr, ttr, "tag")
    for w in TAG_WEIGHTS:
        per_frame(f"joint (tag_weight={w})", joint_model(rs, tag_weight=w), Xtr, Ytr, "joint")
    for w in JOINT_WEIGHTS:
        per_frame(f"joint + tag feature (tag_weight={w})", joint_model(rs, tag_weight=w, tag_feature=True),
                  Xtr, Ytr, "joint")
    weight = fitted["joint (tag_weight=balanced)"].tag_weight_
    log(f"balanced tag_weight = {weight:.3f}")

    # smoother parameters, each model tuned alike on held-out training golfers
    msje = lambda pred, r: mean_sum_joint_error(ytr[r], pred[:, :60])
    rms = lambda pred, r: tag_rms_error(ttr[r], pred if pred.ndim == 1 else pred[:, 60])
    chosen = {
        "RFRT corrector": tune(lambda: baselines.rfr_regressor(**forest_args(rs)), Xtr, ytr, gtr, str_, msje, GRID),
        "RFRT tagger": tune(lambda: baselines.rfr_tagger(**forest_args(rs)), Xtr, ttr, gtr, str_, rms, GRID,
                            bounds=(0.0, 1.0)),
    }
    joint_names = {}
    for w in JOINT_WEIGHTS:
        for feature in (False, True):
            name = f"joint{' + tag feature' if feature else ''} (tag_weight={w})"
            make = lambda w=w, feature=feature: joint_model(rs, tag_weight=w, tag_feature=feature)
            pair = tune(make, Xtr, Ytr, gtr, str_, msje, GRID, tag_bandwidth=0.1)
            chosen[f"{name} RFRT"] = {
                **pair, **tune(make, Xtr, Ytr, gtr, str_, rms, {"tag_bandwidth": TAG_BANDWIDTHS}, **pair)
            }
            joint_names[name] = f"{name} RFRT"
    log(f"chosen: {chosen}")

    def temporal(name, base, y, kind, params):
        pred = smooth(base, Xtr, y, gtr, Xte, gte, **params)
        pose, tag = parts(pred, kind)
        rows[name] = {**scores(yte, tte, gte, pose, tag), "params": params}
        log(f"{name}: {rows[name]}")

    paper = {"alpha": 0.5}
    temporal("RFRT corrector (paper h_D=0.01)", rfr, ytr, "pose", {**paper, "bandwidth": 0.01})
    temporal("RFRT tagger (paper h_Y=0.03)", tagger, ttr, "tag", {**paper, "bandwidth": 0.03, "bounds": (0.0, 1.0)})
    for w in JOINT_WEIGHTS:
        temporal(f"joint RFRT (tag_weight={w}, paper h_D, h_Y)", fitted[f"joint (tag_weight={w})"], Ytr, "joint",
                 {**paper, "bandwidth": 0.01, "tag_bandwidth": 0.03})
    # one broad setting for every model (the regime paper.py's grid search chose, docs/results.rst)
    broad = {"alpha": 0.7, "bandwidth": 1.0}
    temporal("RFRT corrector (broad)", rfr, ytr, "pose", broad)
    temporal("RFRT tagger (broad)", tagger, ttr, "tag", {**broad, "bounds": (0.0, 1.0)})
    for name in joint_names:
        temporal(f"{name} RFRT (broad)", fitted[name], Ytr, "joint", {**broad, "tag_bandwidth": 1.0})
    temporal("RFRT corrector (tuned)", rfr, ytr, "pose", chosen["RFRT corrector"])
    temporal("RFRT tagger (tuned)", tagger, ttr, "tag", {**chosen["RFRT tagger"], "bounds": (0.0, 1.0)})
    for name, key in joint_names.items():
        temporal(f"{name} RFRT (tuned)", fitted[name], Ytr, "joint", chosen[key])
    return {"split": split, "test_fraction": test_fraction, "scale": scale, "random_state": rs, "balanced_tag_weight": weight,
            "chosen": chosen, "rows": rows}


def table_rows(rows):
    """(label, row of the skeleton, row of the tag): the two-forest lines join a corrector and a tagger."""
    out = [("RFR + RFR tagger (two forests)", "RFR corrector", "RFR tagger"),
           ("RFR + tag forest with max_features=0.5", "RFR corrector", "RFR tagger, max_features=0.5")]
    out += [(name, name, name) for name in rows if name.startswith("joint") and "RFRT" not in name]
    for setting in ("paper", "broad", "tuned"):
        corrector = next(n for n in rows if n.startswith("RFRT corrector (" + setting))
        tagger = next(n for n in rows if n.startswith("RFRT tagger (" + setting))
        out.append((f"RFRT + RFRT tagger ({setting})", corrector, tagger))
        out += [(n, n, n) for n in rows if n.startswith("joint") and "RFRT" in n and setting in n]
    return out


def table(results):
    """A reStructuredText table, three columns (msJE, tag RMS, tag lag) per split."""
    header = ["model"] + [f"{r['split']}: {c}" for r in results for c in ("msJE", "tag RMS", "tag lag")]
    lines = [".. list-table:: One model for pose and tag", "   :header-rows: 1", ""]
    lines += [f"   * - {header[0]}"] + [f"     - {h}" for h in header[1:]]
    for label, pose, tag in table_rows(results[0]["rows"]):
        cells = []
        for r in results:
            p, t = r["rows"][pose], r["rows"][tag]
            cells += [f"{p['msJE']:.4f}", f"{t['tag RMS']:.4f}", f"{t['tag lag']:+.2f}"]
        lines += [f"   * - {label}"] + [f"     - {c}" for c in cells]
    return "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--split", choices=["correction", "tagging", "both"], default="both")
    parser.add_argument("--test-fraction", type=float, default=0.25)
    parser.add_argument("--random-state", type=int, default=0)
    parser.add_argument("--scale", type=float, default=1.0, help="data size relative to the paper's")
    parser.add_argument("--out", default="results")
    parser.add_argument("--from-json", nargs="+", help="print the table of earlier runs' JSON files instead")
    args = parser.parse_args(argv)
    if args.from_json:
        print(table([json.loads(Path(f).read_text()) for f in args.from_json]))
        return
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    results = []
    for split in ("correction", "tagging") if args.split == "both" else (args.split,):
        start = time.perf_counter()
        result = run(split, args.test_fraction, args.random_state, args.scale)
        result["seconds"] = time.perf_counter() - start
        (out / f"pose_tag_{split}.json").write_text(json.dumps(result, indent=2, default=str))
        log(f"{split}: {result['seconds']:.0f} s")
        results.append(result)
    print(table(results))


if __name__ == "__main__":
    main()
