"""The two forests on the paper's generated splits: correction msJE and tag RMS (docs/results.rst, "Ensemble").

    python benchmarks/ensembles.py            # 30 trees, random_state 0 and 1 of load_paper_splits

The real-tracker-like side of the comparison is ``benchmarks/_real_like.py``
(rows "RFR", "extra-trees", "extra-trees, bootstrap" and their "+ mirror images").
"""

from __future__ import annotations

import argparse
import json

from skpose import OffsetForestRegressor, baselines
from skpose.datasets import load_paper_splits
from skpose.metrics import mean_sum_joint_error, tag_rms_error

#: name -> the forest's keywords
FORESTS = {
    "random forest (the paper's)": {"ensemble": "random-forest", "bootstrap": True},
    "extra-trees, bootstrap (the default)": {"ensemble": "extra-trees", "bootstrap": True},
    "extra-trees, whole training set": {"ensemble": "extra-trees", "bootstrap": False},
}


def run(n_estimators=30, seeds=(0, 1)):
    """Per split and forest: the corrector's msJE without and with mirror images, the tagger's RMS."""
    out = {}
    for rs in seeds:
        c, t = (s := load_paper_splits(random_state=rs)).correction, s.tagging
        out[f"input, splits {rs}"] = {"msJE": mean_sum_joint_error(c.y_test, c.X_test[:, :60])}
        for name, kw in FORESTS.items():
            row = out[f"{name}, splits {rs}"] = {}
            for mirror, key in ((False, "msJE"), (True, "msJE, mirror images")):
                # H(ST) alone: the table compares ensembles and images (the joint pairs have their own)
                rfr = OffsetForestRegressor(n_estimators, random_state=0, mirror=mirror, joint_pairs=False, **kw)
                row[key] = mean_sum_joint_error(c.y_test, rfr.fit(c.X_train, c.y_train).predict(c.X_test))
            tagger = baselines.rfr_tagger(n_estimators, random_state=0, **kw).fit(t.X_train, t.tags_train)
            row["tag RMS"] = tag_rms_error(t.tags_test, tagger.predict(t.X_test))
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--trees", type=int, default=30)
    args = parser.parse_args(argv)
    print(json.dumps(run(args.trees), indent=1))


if __name__ == "__main__":
    main()
