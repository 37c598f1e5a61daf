"""Generated pairs whose tracker error is shaped like a real tracker's, and the models on them.

    python benchmarks/_real_like.py            # 8 subjects, 4 subject-disjoint folds
    python benchmarks/_real_like.py --quick    # 6 subjects, 3 folds, fewer models

Real Kinect SDK v1 recordings made together with a marker system (a lifting
study, 4 subjects, 12 limb joints, 15 Hz; issue 17) have about 7.1 cm of error
per limb joint, smooth over time, of which a constant per-joint offset
learned on the other subjects removes 13 % (6.19 cm left), and every subject
is tracked a little differently. The default ``kinect-sdk-v1`` profile on
lifts seen from the front gives 6.3 cm, of which the constant removes 1 %:
it lacks the pairs' per-joint constant (UTKinect, its calibration target,
has no ground truth to show one). :data:`REAL_LIKE` gives the knees, ankles and feet a depth bias (0.7 x the
one the SDK profile had before its UTKinect calibration took the sensor's
tilt into account) and scales the slow wander by 0.7, which gives 7.1 cm
and 13 % (measured by :func:`error_shape`, printed with the table), keeping
the per-person spread. Every model is scored
subject-disjoint (``GroupKFold`` over subjects), as on the real pairs.

The paper benchmark prints this table (``benchmarks/paper.py``, section
"Real-tracker-like pairs"); ``docs/results.rst`` quotes it.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.frozen import FrozenEstimator
from sklearn.model_selection import GroupKFold

from skpose._bones import bone_lengths
from skpose import KINECT20, CascadeRegressor, OffsetForestRegressor, PersonCalibration, TemporalSmoother
from skpose.datasets import TRACKERS, make_swings

_SDK = TRACKERS["kinect-sdk-v1"]

#: The SDK profile with the error of the paired lifting recordings: 0.7 x its depth bias and wander.
REAL_LIKE = dataclasses.replace(
    _SDK,
    name="kinect-sdk-v1-paired",
    description="kinect-sdk-v1 with the error size and constant share of the paired lifting recordings",
    # the paired recordings' constant share needs a per-joint constant: 0.7 x the knee/ankle/foot
    # depth bias the SDK profile had before the sensor tilt explained UTKinect's deep legs
    depth_bias={"Knee*": 0.7 * 0.085, "Ankle*": 0.7 * 0.095, "Foot*": 0.7 * 0.095},
    wander={k: 0.7 * v for k, v in _SDK.wander.items()},
)

#: The 12 limb joints the real pairs are scored on.
LIMB_JOINTS = [KINECT20.index(n) for n in KINECT20.joint_names
               if n.startswith(("Elbow", "Wrist", "Hand", "Knee", "Ankle", "Foot"))]


def real_like_pairs(n_subjects=8, takes=4, random_state=0, tracker=REAL_LIKE):
    """Lifts seen from the front half (yaw within 45 degrees) at 15 Hz, ``takes`` per subject."""
    return make_swings(n_sequences=n_subjects * takes, action="lift", n_subjects=n_subjects,
                       view_range=(-45.0, 45.0), frame_rate=15.0, tracker=tracker, random_state=random_state)


def limb_error(y, pred):
    """Mean Euclidean error over the 12 limb joints, metres."""
    d = (np.asarray(pred)[:, :60] - y).reshape(-1, 20, 3)[:, LIMB_JOINTS]
    return float(np.linalg.norm(d, axis=-1).mean())


def error_shape(data):
    """Size, constant share (leave-one-subject-out) and frame-to-frame correlation of the input error."""
    E = (data.X[:, :60] - data.y).reshape(-1, 20, 3)[:, LIMB_JOINTS]
    left = []
    for s in np.unique(data.subject):
        test = data.subject == s
        left.append(np.linalg.norm(E[test] - E[~test].mean(0), axis=-1).mean() / np.linalg.norm(E[test], axis=-1).mean())
    same = data.groups[1:] == data.groups[:-1]
    e = E.reshape(len(E), -1) - E.reshape(len(E), -1).mean(0)
    lag1 = np.sum(e[1:][same] * e[:-1][same]) / np.sum(e[:-1][same] ** 2)
    return {"limb_error_cm": 100 * float(np.linalg.norm(E, axis=-1).mean()),
            "constant_share": 1.0 - float(np.mean(left)), "lag1_correlation": float(lag1)}


class JointMeanOffset(RegressorMixin, BaseEstimator):
    """The constant baseline: ST plus each joint coordinate's mean training error."""

    def fit(self, X, y):
        self.offset_ = np.mean(y - X[:, :60], axis=0)
        return self

    def predict(self, X):
        return X[:, :60] + self.offset_


#: Every sensor-relative feature group, "relative_depth" included.
SENSOR_ALL = ["field_of_view", "distance", "facing", "size", "relative_depth"]


def _forest(T, rs, **kw):
    """The ensemble and feature rows: learning from the training pairs alone, as when they were chosen."""
    return OffsetForestRegressor(T, random_state=rs, **{"mirror": False, "joint_pairs": False, **kw})


def _default(T, rs, **kw):
    return OffsetForestRegressor(T, random_state=rs, **kw)


def _rfr(T, rs, **kw):
    """Today's RFR, pinned: the paper's random forest whatever the defaults become."""
    return _forest(T, rs, ensemble="random-forest", bootstrap=True, **kw)


def models(T=30, rs=0, quick=False):
    """``name -> (make, groups)``: ``groups`` is what the model's fit gets ("take", "subject" or None)."""
    m = {
        "per-joint mean offset (a constant)": (JointMeanOffset, None),
        "RFR": (lambda: _rfr(T, rs), None),
        "RFRC (paper: in-sample)": (lambda: CascadeRegressor(_rfr(T, rs)), None),
        "RFRC (out-of-fold by take, no check)": (
            lambda: CascadeRegressor(_rfr(T, rs), cv=3, learning_rate=0.5, check_layers=False), "take"),
        "RFRC (out-of-fold by subject, no check)": (
            lambda: CascadeRegressor(_rfr(T, rs), cv=3, learning_rate=0.5, check_layers=False), "subject"),
        "RFRC (out-of-fold by take, checked)": (
            lambda: CascadeRegressor(_rfr(T, rs), cv=3, learning_rate=0.5), "take"),
        "RFRC (out-of-fold by subject, checked)": (
            lambda: CascadeRegressor(_rfr(T, rs), cv=3, learning_rate=0.5), "subject"),
        "RFRCT (out-of-fold by take, checked)": (
            lambda: TemporalSmoother(CascadeRegressor(_rfr(T, rs), cv=3, learning_rate=0.5)), "take"),
        "RFRT (defaults)": (lambda: TemporalSmoother(_rfr(T, rs)), "take"),
        "RFRCT (paper cascade, defaults)": (lambda: TemporalSmoother(CascadeRegressor(_rfr(T, rs))), "take"),
        "extra-trees": (lambda: _forest(T, rs, ensemble="extra-trees", bootstrap=None), None),
        "extra-trees, bootstrap": (lambda: _forest(T, rs, ensemble="extra-trees", bootstrap=True), None),
        "RFR + sensor features": (lambda: _rfr(T, rs, sensor_features=True), None),
        "extra-trees + sensor features": (
            lambda: _forest(T, rs, ensemble="extra-trees", bootstrap=None, sensor_features=True), None),
        "extra-trees + sensor + relative depth": (
            lambda: _forest(T, rs, ensemble="extra-trees", bootstrap=None,
                            sensor_features=SENSOR_ALL), None),
        "extra-trees + sensor, 100 trees": (
            lambda: _forest(100, rs, ensemble="extra-trees", bootstrap=None, sensor_features=True), None),
        "extra-trees RFRC (out-of-fold by subject, checked)": (
            lambda: CascadeRegressor(_forest(T, rs, bootstrap=None), cv=3, learning_rate=0.5), "subject"),
        "extra-trees + sensor + relative depth, RFRT": (
            lambda: TemporalSmoother(_forest(T, rs, bootstrap=None, sensor_features=SENSOR_ALL)), "take"),
        "RFR + mirror images": (lambda: _rfr(T, rs, mirror=True), None),
        "extra-trees, bootstrap + mirror images": (
            lambda: _forest(T, rs, ensemble="extra-trees", bootstrap=True, mirror=True), None),
        "default OffsetForestRegressor": (lambda: _default(T, rs), None),
        "default RFRC": (lambda: CascadeRegressor(_default(T, rs)), "subject"),
        "default RFRT": (lambda: TemporalSmoother(_default(T, rs)), "take"),
        "default RFRCT": (lambda: TemporalSmoother(CascadeRegressor(_default(T, rs))), "take"),
        "default without joint pairs": (lambda: _default(T, rs, joint_pairs=False), None),
        "default RFRCT without joint pairs": (
            lambda: TemporalSmoother(CascadeRegressor(_default(T, rs, joint_pairs=False))), "take"),
    }
    if quick:
        for name in ("extra-trees, bootstrap", "extra-trees + sensor + relative depth",
                     "RFRC (out-of-fold by take, no check)"):
            m.pop(name)
    return m


def _fit_predict(model, Xtr, ytr, gtr, Xte, gte, fit_groups):
    if isinstance(model, TemporalSmoother):
        model.fit(Xtr, ytr, groups=gtr["take"])
        return model.predict(Xte, groups=gte)
    if fit_groups is not None:
        model.fit(Xtr, ytr, groups=gtr[fit_groups])
    else:
        model.fit(Xtr, ytr)
    return model.predict(Xte)


#: Calibration variants: name -> (PersonCalibration parameters, paired (fit gets y), seconds).
CALIBRATIONS = {
    "offset (paired)": ({"bone_lengths": "free"}, True, (1.0, 3.0, 10.0)),
    "bone lengths (tracked frames alone)": ({"bone_lengths": "corrected"}, False, (1.0, 3.0, 10.0)),
    "bone lengths (tracked frames alone), tree projection": (
        {"bone_lengths": "corrected", "projection": "tree"}, False, (10.0,)),
    "bone lengths, the tracker's own (tracked frames alone)": ({"bone_lengths": "tracked"}, False, (10.0,)),
    "offset + bone lengths of the output (paired)": ({"bone_lengths": "corrected"}, True, (1.0, 3.0, 10.0)),
    "offset + bone lengths of the output (paired), tree projection": (
        {"bone_lengths": "corrected", "projection": "tree"}, True, (10.0,)),
    "offset + bone lengths of the ground truth (paired)": ({"bone_lengths": "ground-truth"}, True, (10.0,)),
}


def bone_length_error(y, pred):
    """Mean absolute difference between predicted and true bone lengths, metres (every bone, every frame)."""
    return float(np.abs(bone_lengths(np.asarray(pred)[:, :60].reshape(-1, 20, 3), KINECT20)
                        - bone_lengths(y.reshape(-1, 20, 3), KINECT20)).mean())


def calibration(data, folds, makers, variants=None, frame_rate=15.0):
    """Per-subject calibration on a new person's first seconds: a per-joint offset and/or bone lengths.

    For every held-out subject, :class:`~skpose.PersonCalibration` on the
    frozen model learns from the first ``s`` seconds of the subject's first
    take (paired frames: the mean residual, and the bone lengths if asked;
    tracked frames alone: the bone lengths); the subject's *other* takes are
    scored, with and without. Returns ``{model: {variant: {s: (limb error cm,
    bone-length error cm)}}}``, variant ``"none"`` (0 s) being the frozen model itself.
    """
    variants = CALIBRATIONS if variants is None else variants
    keys = [("none", 0.0)] + [(v, s) for v, (_, _, secs) in variants.items() for s in secs]
    out = {}
    for name, make in makers.items():
        rows = {k: [] for k in keys}
        for tr, te in folds:
            model = make().fit(data.X[tr], data.y[tr])
            for subject in np.unique(data.subject[te]):
                mine = te[data.subject[te] == subject]
                takes = list(dict.fromkeys(data.groups[mine].tolist()))
                first, rest = mine[data.groups[mine] == takes[0]], mine[data.groups[mine] != takes[0]]
                for variant, s in keys:
                    if variant == "none":
                        pred = model.predict(data.X[rest])
                    else:
                        params, paired, _ = variants[variant]
                        cal = first[: int(round(s * frame_rate))]
                        pred = PersonCalibration(FrozenEstimator(model), **params).fit(
                            data.X[cal], data.y[cal] if paired else None).predict(data.X[rest])
                    rows[variant, s].append((len(rest), limb_error(data.y[rest], pred),
                                             bone_length_error(data.y[rest], pred)))
        out[name] = {}
        for (variant, s), v in rows.items():
            out[name].setdefault(variant, {})[s] = tuple(
                100 * float(np.average([r[i] for r in v], weights=[r[0] for r in v])) for i in (1, 2))
    return out


def run(n_subjects=8, takes=4, n_folds=4, T=30, random_state=0, quick=False, log=None, names=None):
    """Every model's subject-disjoint limb-joint error; returns a dict for the report."""
    log = log or (lambda msg: print(msg, file=sys.stderr, flush=True))
    data = real_like_pairs(n_subjects, takes, random_state)
    shape = error_shape(data)
    log(f"real-like  {len(data.y)} frames, {n_subjects} subjects: input {shape['limb_error_cm']:.2f} cm a limb "
        f"joint, constant share {shape['constant_share']:.1%}, lag-1 correlation {shape['lag1_correlation']:.3f}")
    folds = list(GroupKFold(n_folds).split(data.X, data.y, data.subject))
    table = {"Input": [limb_error(data.y[te], data.X[te]) for _, te in folds]}
    seconds, extra, smoothers = {}, {}, {}
    chosen = models(T, random_state, quick)
    for name, (make, fit_groups) in chosen.items():
        if names is not None and name not in names:
            continue
        start = time.perf_counter()
        errs, kept, smoothing = [], [], []
        for tr, te in folds:
            model = make()
            pred = _fit_predict(model, data.X[tr], data.y[tr],
                                {"take": data.groups[tr], "subject": data.subject[tr]}, data.X[te],
                                data.groups[te], fit_groups)
            errs.append(limb_error(data.y[te], pred))
            if isinstance(model, TemporalSmoother):
                smoothing.append((round(model.bandwidth_, 3), bool(model.alpha_ == 1.0)))
            cascade = getattr(model, "estimator_", model)
            if isinstance(cascade, CascadeRegressor) and getattr(cascade, "layer_errors_", None) is not None:
                kept.append((len(cascade.estimators_), [round(100 * float(e), 3) for e in cascade.layer_errors_]))
        table[name] = errs
        seconds[name] = time.perf_counter() - start
        if kept:
            extra[name] = kept
        if smoothing:
            smoothers[name] = smoothing
        log(f"real-like  {name:45s} {100 * np.mean(errs):.3f} cm  ({seconds[name]:.0f}s)")
    start = time.perf_counter()
    calibrated = calibration(data, folds, {
        "RFR": lambda: _rfr(T, random_state),
        "default": lambda: _default(T, random_state),
    }) if names is None or "calibration" in names else {}
    log(f"real-like  per-subject calibration {calibrated}  ({time.perf_counter() - start:.0f}s)")
    return {"shape": shape, "cm": {k: 100 * float(np.mean(v)) for k, v in table.items()},
            "calibration_cm": calibrated,
            "cm_per_fold": {k: [100 * e for e in v] for k, v in table.items()},
            "seconds": seconds, "cascade_layers": extra, "smoothers": smoothers,
            "config": {"n_subjects": n_subjects, "takes": takes, "n_folds": n_folds, "n_estimators": T,
                       "random_state": random_state, "n_frames": int(len(data.y))}}


def markdown(result):
    """The table of :func:`run` as Markdown, each model against the input and against RFR."""
    cm, shape = result["cm"], result["shape"]
    cfg = result["config"]
    lines = [
        "## Real-tracker-like pairs",
        "",
        f"Generated lifts with the `kinect-sdk-v1-paired` error ({cfg['n_frames']} frames, {cfg['n_subjects']} "
        f"subjects, {cfg['n_folds']} subject-disjoint folds, {cfg['n_estimators']} trees unless said, 15 Hz): "
        f"input {shape['limb_error_cm']:.2f} cm a limb joint, {shape['constant_share']:.0%} of it a constant "
        f"per-joint offset, lag-1 correlation {shape['lag1_correlation']:.3f}. Error per limb joint (12 joints).",
        "",
        "| model | error per joint (cm) | vs input | vs RFR |",
        "|---|---|---|---|",
    ]
    for name, value in cm.items():
        lines.append(f"| {name} | {value:.3f} | {value / cm['Input']:.3f} | {value / cm.get('RFR', np.nan):.3f} |")
    if result.get("cascade_layers"):
        lines += ["", "Cascade layers kept per fold, with each layer's out-of-fold error (cm):", ""]
        for name, kept in result["cascade_layers"].items():
            lines.append(f"- {name}: " + "; ".join(f"{n} kept, {errs}" for n, errs in kept))
    if result.get("smoothers"):
        lines += ["", "Smoothers per fold: (bandwidth_, fell back), fell back = alpha_ is 1: smoothing did not help out of fold:", ""]
        for name, runs in result["smoothers"].items():
            lines.append(f"- {name}: " + "; ".join(f"{h}, {p}" for h, p in runs))
    if result.get("calibration_cm"):
        lines += ["", "Per-subject calibration on a held-out subject's first seconds (first take): paired frames "
                  "give a per-joint offset (and bone lengths if asked), tracked frames alone bone lengths; "
                  "scored on the subject's other takes (cm a limb joint; bone-length error: mean |predicted - "
                  "true| length over every bone and frame, cm):", "",
                  "| model | calibration | seconds | error per joint | vs none | bone-length error |",
                  "|---|---|---|---|---|---|"]
        for name, row in result["calibration_cm"].items():
            none = row["none"][0.0][0]
            for variant, by_seconds in row.items():
                for s, (err, bone) in by_seconds.items():
                    lines.append(f"| {name} | {variant} | {s:g} | {err:.3f} | {err / none - 1:+.1%} | {bone:.3f} |")
    return "\n".join(lines) + "\n"


def paper_config(quick, random_state=0):
    """The arguments of :func:`run` for ``benchmarks/paper.py`` (``--quick`` or not)."""
    size = dict(n_subjects=6, takes=4, n_folds=3, quick=True) if quick else {}
    return {**size, "random_state": random_state}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--only", nargs="*", help="model names to run")
    args = parser.parse_args(argv)
    result = run(**paper_config(args.quick), names=args.only)
    print(markdown(result))
    return result


if __name__ == "__main__":
    main()
