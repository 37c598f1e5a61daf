"""Models trained on generated swings, applied to the real MSR Action3D golf swings.

Usage::

    python benchmarks/real_golf.py [--sequences 120] [--trees 30] [--seed 0]

Trains on ``make_swings(..., tracker="msr-action3d", frame_rate=15)`` (the
real files' tracker and rate, facing the sensor) and runs on every real golf
swing in ``../shared/data/msr_action3d`` (``a19_s01..s05``, takes e01-e03,
frames the tracker lost dropped):

* a corrector, ``TemporalSmoother(OffsetForestRegressor(...), bone_lengths="tracker")``
  (``--bone-lengths sequence`` for the running mean of the corrected lengths):
  the corrected skeleton's bone-length CV against the input's, and the mean
  joint displacement (there is no ground truth: the question is whether the
  output stays a plausible body);
* a tagger, ``TemporalSmoother(rfr_tagger(...), bounds=(0, 1))``, its
  bandwidth, weight and leaf size chosen on held-out *generated* swings
  (lowest tag RMS; the real swings play no part in the choice): the tag's
  Spearman correlation with time and its start and end (median tag of the
  first and last 10 % of the frames).

Prints one row per real swing and the summary against the targets of issue 14.
With ``--calibrate`` it also corrects every swing as a user who calibrates
each person would: ``PersonCalibration(FrozenEstimator(corrector))`` fitted
on the person's first take (e01, tracked frames alone: their bone lengths)
corrects all three of their takes (e01 in-sample, e02 and e03 new), and the
rows gain the calibrated CV ratio and displacement. With ``--keepers`` it
compares causal length estimates in the keeper of a corrector fitted with
``bone_lengths="sequence"`` (the running mean
of the corrected lengths, the running median, the running mean seeded with
the training ground truth's median lengths, the running mean with the
balanced projection, and the tracker's own lengths rescaled).
With ``--held-bones`` it first measures what ``bone_lengths="sequence"`` and
``"tracker"`` cost on held-out generated data (msJE with and without, both
tracker profiles, ``load_paper_splits(scale=0.5)``), the measurement behind
the default, and what ``"sequence"`` costs with the balanced projection in
the smoother's keeper.
"""

from __future__ import annotations

import argparse
import itertools
import time
from pathlib import Path

import numpy as np
from scipy.stats import spearmanr
from sklearn.frozen import FrozenEstimator

from skpose import KINECT20, OffsetForestRegressor, PersonCalibration, TemporalSmoother, baselines
from skpose._bones import RunningLengths, TrackerLengths, bone_lengths, length_ratios, project_to_lengths
from skpose.datasets import TRACKERS, load_paper_splits, make_swings, read_msr_action3d
from skpose.metrics import bone_length_cv, mean_sum_joint_error, tag_rms_error

REAL_DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "msr_action3d"
# Facing the sensor as the MSR performers do, at their 15 fps. Every take starts
# standing; the relaxation after the finish is short, so a standing frame is
# more often "before" than "after" and the causal tagger starts at 0.
GENERATED = dict(tracker="msr-action3d", frame_rate=15, view_range=(-30, 30), from_standing=1.0,
                 hold_after=(0.1, 0.6))
TAG_GRID = {"bandwidth": [0.03, 0.1, 0.3], "alpha": [0.3, 0.5], "min_samples_leaf": [1, 5]}


def real_swings():
    paths = sorted(REAL_DATA.glob("a19_s0[1-5]_e0[1-3]_skeleton3D.txt"))
    if len(paths) != 15:
        raise SystemExit(f"expected the 15 golf swings a19_s01..s05 e01..e03 in {REAL_DATA}, found {len(paths)}")
    out = []
    for path in paths:
        data = read_msr_action3d(path)
        out.append((path.name[:11], data.X[data.tracked]))
    return out


def start_end(tags, share=0.1):
    """Median tag of the first and the last ``share`` of the frames."""
    k = max(1, int(round(share * len(tags))))
    return float(np.median(tags[:k])), float(np.median(tags[-k:]))


def displacement(corrected, X):
    """Mean distance a joint moved from the tracker's position, metres."""
    return float(np.linalg.norm((corrected - X[:, :60]).reshape(-1, 20, 3), axis=-1).mean())


class RunningMedian(RunningLengths):
    """The median of the lengths so far (the state keeps them all: for this comparison, not a stream)."""

    def update(self, rows, state=None, observed=None):
        positions = rows.reshape(len(rows), self.skeleton.n_joints, 3)
        seen = bone_lengths(positions, self.skeleton)[:, None]
        seen = seen if state is None else np.concatenate([state[0], seen], axis=1)
        return project_to_lengths(positions, np.median(seen, axis=1), self.skeleton).reshape(rows.shape), (seen,)


class SeededMean(RunningLengths):
    """The running mean started from ``prior`` lengths counted as ``weight`` frames."""

    def __init__(self, skeleton, prior, weight):
        super().__init__(skeleton)
        self.prior, self.weight = prior, weight

    def start(self, positions):
        lengths = bone_lengths(positions, self.skeleton)
        return self._project(positions, self.weight * self.prior + lengths, np.full((len(positions), 1), self.weight + 1.0))


class BalancedMean(RunningLengths):
    """The running mean, each frame put at it with ``project_to_lengths(method="balanced")``."""

    def _project(self, positions, total, count):
        return project_to_lengths(positions, total / count, self.skeleton, method="balanced"), (total, count)


def compare_keepers(corrector, swings, train):
    """Worst CV ratio, swings within 2x and worst displacement of each causal length estimate.

    ``corrector`` is fitted with ``bone_lengths="sequence"``; each estimate is put in its keeper's
    place, so every row has the same forest and bandwidth.
    """
    prior = np.median(bone_lengths(train.y.reshape(-1, 20, 3), KINECT20), axis=0)
    keepers = {"running mean (bone_lengths='sequence')": RunningLengths(KINECT20),
               "running median": RunningMedian(KINECT20),
               "running mean seeded with the training lengths, weight 10": SeededMean(KINECT20, prior, 10),
               "running mean seeded with the training lengths, weight 30": SeededMean(KINECT20, prior, 30),
               "running mean, balanced projection": BalancedMean(KINECT20),
               "the tracker's running mean, rescaled (bone_lengths='tracker')": TrackerLengths(
                   KINECT20, length_ratios(train.X[:, :60].reshape(-1, 20, 3), train.y.reshape(-1, 20, 3), KINECT20))}
    kept = corrector._keeper
    print(f"{'causal length estimate in the corrector':62s} worst ratio  within 2x  worst displacement (m)")
    try:
        for name, keeper in keepers.items():
            # the smoother's own keeper swapped: the projected frame feeds the next one as it does in the library
            corrector._keeper = keeper
            r = np.array([(bone_length_cv(ct) / bone_length_cv(X), displacement(ct, X))
                          for X in (X for _, X in swings) for ct in [corrector.predict(X)]])
            print(f"{name:62s} {r[:, 0].max():11.2f}  {np.sum(r[:, 0] <= 2):6d}/15  {r[:, 1].max():22.4f}")
    finally:
        corrector._keeper = kept
    print()


def choose_tagger(train, valid, trees, seed):
    """The (bandwidth, alpha, leaf size) with the lowest tag RMS on held-out generated swings."""
    scores = []
    for leaf in TAG_GRID["min_samples_leaf"]:
        forest = baselines.rfr_tagger(trees, leaf, random_state=seed).fit(train.X, train.tags)
        for h, a in itertools.product(TAG_GRID["bandwidth"], TAG_GRID["alpha"]):
            model = TemporalSmoother(FrozenEstimator(forest), bandwidth=h, alpha=a, bounds=(0.0, 1.0))
            model.fit(train.X, train.tags, groups=train.groups)
            rms = tag_rms_error(valid.tags, model.predict(valid.X, groups=valid.groups))
            scores.append((rms, h, a, leaf))
    return min(scores), sorted(scores)


def held_bones_on_generated(trees, seed):
    """msJE and bone CV of RFRT with and without held bone lengths, on held-out generated sequences."""
    print("bone_lengths on held-out generated data (load_paper_splits(scale=0.5), correction set)")
    print("tracker        bandwidth  bone_lengths        msJE (m)  bone CV")
    for tracker in TRACKERS:
        c = load_paper_splits(scale=0.5, tracker=tracker, random_state=seed + 1).correction
        forest = OffsetForestRegressor(n_estimators=trees, random_state=seed).fit(c.X_train, c.y_train)
        for h in (0.01, 0.3):
            for option in ("free", "sequence", "sequence, balanced", "tracker"):
                model = TemporalSmoother(FrozenEstimator(forest), bandwidth=h, bone_lengths=option.split(",")[0])
                model.fit(c.X_train, c.y_train, groups=c.groups_train)
                if option.endswith("balanced"):
                    model._keeper = BalancedMean(KINECT20)  # the library's smoother projects with the tree walk
                pred = model.predict(c.X_test, groups=c.groups_test)
                print(f"{tracker:13s}  {h:9g}  {option:18s}  {mean_sum_joint_error(c.y_test, pred):8.4f}  "
                      f"{bone_length_cv(pred, c.groups_test):7.4f}")
    print()


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--sequences", type=int, default=120, help="generated training swings")
    parser.add_argument("--trees", type=int, default=30)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--held-bones", action="store_true", help="first measure bone_lengths on generated data")
    parser.add_argument("--keepers", action="store_true", help="also compare causal bone-length estimates")
    parser.add_argument("--bone-lengths", choices=["tracker", "sequence"], default="tracker",
                        help="the corrector's TemporalSmoother(bone_lengths=...) (default: tracker)")
    parser.add_argument("--calibrate", action="store_true",
                        help="also correct with each person's bone lengths, calibrated on their take e01")
    args = parser.parse_args()
    start = time.perf_counter()
    if args.held_bones:
        held_bones_on_generated(args.trees, args.seed)
    swings = real_swings()
    train = make_swings(args.sequences, random_state=args.seed, **GENERATED)
    valid = make_swings(max(10, args.sequences // 4), random_state=args.seed + 1000, **GENERATED)
    print(f"make_swings({args.sequences}, {GENERATED}): {len(train.X)} frames; "
          f"validation {len(valid.X)} frames")

    corrector = TemporalSmoother(
        OffsetForestRegressor(n_estimators=args.trees, random_state=args.seed), bone_lengths=args.bone_lengths
    ).fit(train.X, train.y, groups=train.groups)
    if args.keepers:
        held = corrector if args.bone_lengths == "sequence" else TemporalSmoother(
            OffsetForestRegressor(n_estimators=args.trees, random_state=args.seed), bone_lengths="sequence"
        ).fit(train.X, train.y, groups=train.groups)
        compare_keepers(held, swings, train)
    (rms, h, a, leaf), table = choose_tagger(train, valid, args.trees, args.seed)
    print("tagger grid (generated validation RMS, bandwidth, alpha, leaf):")
    for row in table:
        print("  %.4f  h=%-5g alpha=%-4g leaf=%d" % row)
    forest = baselines.rfr_tagger(args.trees, leaf, random_state=args.seed).fit(train.X, train.tags)
    tagger = TemporalSmoother(FrozenEstimator(forest), bandwidth=h, alpha=a, bounds=(0.0, 1.0))
    tagger.fit(train.X, train.tags, groups=train.groups)
    print(f"chosen: bandwidth {h}, alpha {a}, leaf {leaf}; corrector bandwidth {corrector.bandwidth_:.3g} "
          f"({time.perf_counter() - start:.0f} s)\n")

    # one calibration per person, from their first take's tracked frames alone (no ground truth)
    people = {name[:7]: PersonCalibration(FrozenEstimator(corrector)).fit(X)
              for name, X in swings if name.endswith("e01")} if args.calibrate else {}
    print("swing        frames  CV in  CV out  ratio  displacement (m)  Spearman  start   end"
          + ("  | calibrated on e01: ratio  displacement (m)" if people else ""))
    rows, calibrated = [], []
    for name, X in swings:
        ct = corrector.predict(X)
        cv_in = bone_length_cv(X)
        tags = tagger.predict(X)
        rho = float(spearmanr(np.arange(len(tags)), tags)[0])
        first, last = start_end(tags)
        rows.append((bone_length_cv(ct) / cv_in, displacement(ct, X), rho, first, last))
        line = (f"{name}  {len(X):6d}  {cv_in:.3f}  {bone_length_cv(ct):.3f}  {rows[-1][0]:5.2f}  {rows[-1][1]:16.4f}  "
                f"{rho:8.2f}  {first:5.2f}  {last:4.2f}")
        if people:
            cal = people[name[:7]].predict(X)
            calibrated.append((bone_length_cv(cal) / cv_in, displacement(cal, X), name.endswith("e01")))
            line += f"  |                    {calibrated[-1][0]:5.2f}  {calibrated[-1][1]:16.4f}"
        print(line)
    r = np.array(rows)
    print(f"\ncorrector: worst CV ratio {r[:, 0].max():.2f} (target <= 2), swings within: {np.sum(r[:, 0] <= 2)}/15; "
          f"worst mean displacement {r[:, 1].max():.4f} m (target <= 0.10)")
    if people:
        c = np.array(calibrated)
        new_takes = c[c[:, 2] == 0]
        print(f"calibrated on e01: worst CV ratio {c[:, 0].max():.2f}, swings within 2x: {np.sum(c[:, 0] <= 2)}/15; "
              f"worst mean displacement {c[:, 1].max():.4f} m, on the other takes (e02, e03) "
              f"{new_takes[:, 1].max():.4f} m; within both targets: {np.sum((c[:, 0] <= 2) & (c[:, 1] <= 0.10))}/15")
    print(f"tagger: median Spearman {np.median(r[:, 2]):.2f} (target >= 0.8), median start {np.median(r[:, 3]):.2f} "
          f"(<= 0.2), median end {np.median(r[:, 4]):.2f} (>= 0.8)")
    print(f"total {time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()
