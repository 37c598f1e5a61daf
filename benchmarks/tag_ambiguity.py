"""Why tagging the generated golf swings is hard: the motion, not the tracker.

Usage::

    python benchmarks/tag_ambiguity.py [--trees 30] [--seed 0]

About one minute of CPU time (measured: 56 s; 4.7 min of wall time on a busy
2-core machine). A per-frame tagger (``baselines.rfr_tagger``, the
paper's random forest) is trained on generated swings and scored by tag RMS
on swings of other performers, four ways:

* on the tracker's skeletons (what every model of the paper benchmark sees)
  and on the exact skeletons (no tracker error at all): if the two are close,
  the error is in the motion, where poses of different stages look alike;
* split by the performers' handedness (a quarter of the generated golfers are
  left-handed, the right-handed motion mirrored: a left-hander's backswing
  looks like a right-hander's follow-through);
* trained on right-handers only and scored on right-handers;
* split by the true tag (before, within and after the swing).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from skpose import baselines
from skpose.datasets import make_swings
from skpose.metrics import tag_rms_error


def _tagger(trees, seed):
    return baselines.rfr_tagger(trees, 5, random_state=seed, n_jobs=2)


def run(trees=30, seed=0):
    # takes from address to finish, as load_paper_splits draws them; other performers in the test set
    train = make_swings(n_sequences=40, n_subjects=10, from_standing=0.0, random_state=seed + 1)
    test = make_swings(n_sequences=40, n_subjects=10, from_standing=0.0, random_state=seed + 2)
    rows = {}
    tracked = _tagger(trees, seed).fit(train.X, train.tags).predict(test.X)
    rows["tracker skeletons"] = tag_rms_error(test.tags, tracked)
    # the exact skeletons as input, all joints tracked: the same features without tracker error
    exact = lambda y: np.hstack([y, np.ones((len(y), 20))])  # noqa: E731
    rows["exact skeletons"] = tag_rms_error(test.tags, _tagger(trees, seed).fit(exact(train.y), train.tags)
                                            .predict(exact(test.y)))  # fmt: skip
    for left in (False, True):
        m = test.left_handed == left
        rows[f"{'left' if left else 'right'}-handed test performers"] = tag_rms_error(test.tags[m], tracked[m])
    right_tr, right_te = ~train.left_handed, ~test.left_handed
    only = _tagger(trees, seed).fit(train.X[right_tr], train.tags[right_tr]).predict(test.X[right_te])
    rows["right-handers only (train and test)"] = tag_rms_error(test.tags[right_te], only)
    for name, m in (("before the swing (tag 0)", test.tags <= 0.0), ("within", (test.tags > 0) & (test.tags < 1)),
                    ("after (tag 1)", test.tags >= 1.0)):  # fmt: skip
        rows[f"true tag {name}: RMS (mean tag)"] = (tag_rms_error(test.tags[m], tracked[m]), float(tracked[m].mean()))
    return {"left-handed share (train, test)": (float(train.left_handed.mean()), float(test.left_handed.mean())),
            "rms": rows}  # fmt: skip


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--trees", type=int, default=30)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    start = time.perf_counter()
    out = run(args.trees, args.seed)
    print("left-handed share of frames (train, test): %.2f, %.2f" % out["left-handed share (train, test)"])
    for name, value in out["rms"].items():
        print(f"{name:50s} " + (f"{value[0]:.4f}  ({value[1]:.2f})" if isinstance(value, tuple) else f"{value:.4f}"))
    print(f"done in {time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()
