"""Calibration of the Kinect v1 simulator: the tables of docs/simulator.rst.

Usage::

    python benchmarks/simulator_calibration.py [--seed 0] [--plot simulator.png] [--no-learn]

Prints reStructuredText tables: generation time, error by view angle and by
joint, confidence rates, bone-length wobble of the simulated tracker against
real Kinect recordings (read from ../shared/data when present), and the
learnability check (random forest on H(ST) against nearest-neighbour
exemplars, paper Sec. 4.1).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from sklearn.ensemble import RandomForestRegressor
from sklearn.neighbors import NearestNeighbors

from skpose import KINECT20, SkeletonNormalizer, skeleton_scale
from skpose.datasets import load_paper_splits, make_swings
from skpose.metrics import bone_length_cv, mean_sum_joint_error, per_joint_error

REAL_DATA = Path(__file__).resolve().parents[2] / "shared" / "data"
MSR_ORDER = (
    "ShoulderLeft ShoulderRight ShoulderCenter Spine HipLeft HipRight HipCenter ElbowLeft ElbowRight "
    "WristLeft WristRight HandLeft HandRight KneeLeft KneeRight AnkleLeft AnkleRight FootLeft FootRight Head"
).split()
BONES = [KINECT20.joint_names[j] for j in KINECT20.bones]


def table(header, rows, fmt="{:.3f}"):
    """A reStructuredText simple table; ``fmt`` is one format or one per column."""
    fmts = [fmt] * len(header) if isinstance(fmt, str) else list(fmt)
    cells = [list(header)] + [
        [r if isinstance(r, str) else f.format(r) for r, f in zip(row, fmts)] for row in rows
    ]
    width = [max(len(c[i]) for c in cells) for i in range(len(header))]
    rule = "  ".join("=" * w for w in width)
    line = lambda c: "  ".join(s.ljust(w) for s, w in zip(c, width)).rstrip()  # noqa: E731
    return "\n".join([rule, line(cells[0]), rule, *(line(c) for c in cells[1:]), rule])


def timing():
    start = time.perf_counter()
    data = make_swings(81, random_state=0)
    elapsed = time.perf_counter() - start
    return f"make_swings(81): {len(data.tags)} frames generated and simulated in {elapsed:.1f} s"


def across_seeds(n_seeds):
    """Mean joint error of paper-sized sets drawn with other seeds: how much one set varies."""
    rows = []
    for seed in range(1, n_seeds + 1):
        data = make_swings(81, random_state=seed)
        err = per_joint_error(data.y, data.X).mean(axis=1)
        view = np.abs(data.view_angle)
        bins = [err[(view >= lo) & (view < hi)].mean() for lo, hi in ((0, 30), (30, 60), (60, 90), (90, 121))]
        rows.append([100 * err.mean(), *(100 * b for b in bins)])
    rows = np.array(rows)
    summary = [["mean", *rows.mean(axis=0)], ["standard deviation", *rows.std(axis=0)]]
    return table(["make_swings(81), seeds 1-%d" % n_seeds, "all (cm)", "abs(view) 0-30", "30-60", "60-90", "90-120"],
                 summary, ["{}"] + ["{:.1f}"] * 5)


def by_view(y, X, view):
    err = per_joint_error(y, X)
    conf = X[:, 60:]
    rows = []
    edges = np.arange(-120, 121, 30)
    for lo, hi in zip(edges[:-1], edges[1:]):
        m = (view >= lo) & (view < hi) if hi < 120 else (view >= lo) & (view <= hi)
        rows.append([f"[{lo:+d}, {hi:+d})", 100 * err[m].mean(), err[m].sum(axis=1).mean(), 1 - conf[m].mean()])
    for lo, hi in ((0, 30), (30, 60), (60, 90), (90, 121)):
        m = (np.abs(view) >= lo) & (np.abs(view) < hi)
        rows.append([f"abs(view) {lo}-{min(hi, 120)}", 100 * err[m].mean(), err[m].sum(axis=1).mean(), 1 - conf[m].mean()])
    rows.append(["all", 100 * err.mean(), err.sum(axis=1).mean(), 1 - conf.mean()])
    return table(["view angle (deg)", "mean joint error (cm)", "msJE (m)", "inferred share"], rows,
                 ["{}", "{:.1f}", "{:.2f}", "{:.2f}"])


def by_joint(y, X):
    err = per_joint_error(y, X)
    conf = X[:, 60:]
    rows = []
    for j, name in enumerate(KINECT20.joint_names):
        tracked, inferred = conf[:, j] == 1, conf[:, j] == 0
        rows.append([
            name, 100 * err[:, j].mean(),
            100 * err[tracked, j].mean() if tracked.any() else float("nan"),
            100 * err[inferred, j].mean() if inferred.any() else float("nan"),
            inferred.mean(),
        ])
    return table(["joint", "error (cm)", "tracked (cm)", "inferred (cm)", "inferred share"], rows,
                 ["{}", "{:.1f}", "{:.1f}", "{:.1f}", "{:.2f}"])


def confidence_rates(X, real):
    conf = X[:, 60:]
    rows = [["simulated (correction set)", (conf == 1).mean(), (conf == 0).mean(), ((conf > 0) & (conf < 1)).mean()]]
    if real is not None:
        c = real["msr_conf"]
        rows.append(["MSR Action3D (real)", (c == 1).mean(), (c == 0).mean(), ((c > 0) & (c < 1)).mean()])
    return table(["data", "exactly 1", "exactly 0", "fractional"], rows, "{:.3f}")


def read_real():
    """Per-sequence bone-length CV of the real recordings (None when absent)."""
    msr_dir, utk_dir = REAL_DATA / "msr_action3d", REAL_DATA / "utkinect"
    if not msr_dir.exists() or not utk_dir.exists():
        return None
    perm = [MSR_ORDER.index(n) for n in KINECT20.joint_names]
    msr_cv, msr_conf = [], []
    for f in sorted(msr_dir.glob("*_skeleton3D.txt")):
        frames = np.loadtxt(f).reshape(-1, 20, 4)[:, perm]
        # Frames where the tracker lost the person are all zeros: not a skeleton.
        frames = frames[np.any(frames[..., :3] != 0, axis=(1, 2))]
        if len(frames) > 1:
            msr_cv.append(bone_length_cv(frames[..., :3], average=False)[0])
            msr_conf.append(frames[..., 3])
    utk_cv = []
    for f in sorted(utk_dir.glob("joints_*.txt")):
        rows = np.loadtxt(f)
        utk_cv.append(bone_length_cv(rows[:, 1:].reshape(-1, 20, 3), average=False)[0])
    return {"msr": np.array(msr_cv), "utk": np.array(utk_cv), "msr_conf": np.concatenate(msr_conf)}


def bone_wobble(X, y, groups, view, real):
    st = bone_length_cv(X, groups, average=False)
    gt = bone_length_cv(y, groups, average=False)
    seq_view = np.array([view[groups == g][0] for g in np.unique(groups)])
    frontal = st[np.abs(seq_view) < 30]
    header = ["bone (to joint)", "GT", "ST", "ST frontal"]
    cols = [gt.mean(0), st.mean(0), frontal.mean(0)]
    if real is not None:
        header += ["UTKinect", "MSR Action3D"]
        cols += [real["utk"].mean(0), real["msr"].mean(0)]
    rows = [[name, *(c[k] for c in cols)] for k, name in enumerate(BONES)]
    rows.append(["mean", *(c.mean() for c in cols)])
    return table(header, rows)


def learnability(splits):
    c = splits.correction
    norm = SkeletonNormalizer().fit(c.X_train)
    H_train, H_test = norm.transform(c.X_train), norm.transform(c.X_test)
    lam_train, lam_test = skeleton_scale(c.X_train), skeleton_scale(c.X_test)
    D = (c.y_train - c.X_train[:, :60]) / lam_train[:, None]
    st_test = c.X_test[:, :60]
    rf = RandomForestRegressor(n_estimators=50, min_samples_leaf=5, n_jobs=-1, random_state=0).fit(H_train, D)
    rfr = st_test + lam_test[:, None] * rf.predict(H_test)
    nn = NearestNeighbors(n_neighbors=1).fit(H_train).kneighbors(H_test, return_distance=False)[:, 0]
    offset_nn = st_test + lam_test[:, None] * D[nn]
    # K-SYS (paper Sec. 4.1.2): the nearest training skeleton's ground truth, scaled to ST at its hip centre.
    gt_nn = c.y_train[nn].reshape(-1, 20, 3)
    hip_nn = c.X_train[nn, :3][:, None]
    ksys = (gt_nn - hip_nn) * (lam_test / lam_train[nn])[:, None, None] + st_test[:, :3][:, None]
    base = mean_sum_joint_error(c.y_test, st_test)
    rows = [["input ST", base, "", 2.3039]]
    for name, ct, paper in (("RFR (forest on H(ST) -> offsets)", rfr, 1.5866),
                            ("1-NN offset (nearest H(ST), its offset)", offset_nn, float("nan")),
                            ("K-SYS (nearest H(ST), its ground truth)", ksys.reshape(-1, 60), 2.0716)):
        e = mean_sum_joint_error(c.y_test, ct)
        rows.append([name, e, 100 * (e / base - 1), "" if np.isnan(paper) else paper])
    view = np.abs(c.view_angle_test)
    per_view = []
    for lo, hi in ((0, 30), (30, 60), (60, 90), (90, 121)):
        m = (view >= lo) & (view < hi)
        e0, e1 = mean_sum_joint_error(c.y_test[m], st_test[m]), mean_sum_joint_error(c.y_test[m], rfr[m])
        per_view.append([f"abs(view) {lo}-{min(hi, 120)}", e0, e1, 100 * (e1 / e0 - 1)])
    return (table(["method (held-out test sequences)", "msJE (m)", "change (%)", "paper msJE"], rows,
                  ["{}", "{:.3f}", "{:+.0f}", "{:.3f}"]),
            table(["test views", "input msJE", "RFR msJE", "change (%)"], per_view,
                  ["{}", "{:.3f}", "{:.3f}", "{:+.0f}"]))


def plot(path, seed):
    import matplotlib  # noqa: PLC0415  (plotting is optional)

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    data = make_swings(1, hold_before=0.3, hold_after=0.3, view_range=(0, 0), random_state=seed)
    from skpose.datasets import Camera, simulate_kinect  # noqa: PLC0415

    world = data.cameras[0].from_sensor(data.y.reshape(-1, 20, 3))
    tags = data.tags
    keys = [int(np.argmin(np.abs(tags - t))) for t in (0.0, 0.5, 0.8, 0.95, 1.0)]
    views = (0.0, 60.0, 90.0)
    fig, axes = plt.subplots(len(views), len(keys), figsize=(2.6 * len(keys), 3.0 * len(views)))
    parents = KINECT20.parent_index
    for r, view in enumerate(views):
        cam = Camera(view_angle=view, distance=2.8, height=1.0)
        st = simulate_kinect(world, cam, random_state=seed)
        est, conf = st[:, :60].reshape(-1, 20, 3), st[:, 60:]
        gt = cam.to_sensor(world)
        for c, k in enumerate(keys):
            ax = axes[r, c]
            for j in range(1, 20):
                p = parents[j]
                ax.plot(-gt[k, [p, j], 0], gt[k, [p, j], 1], color="0.6", lw=3)
                ax.plot(-est[k, [p, j], 0], est[k, [p, j], 1], color="tab:red", lw=1.2)
            hidden = conf[k] == 0
            ax.plot(-est[k, hidden, 0], est[k, hidden, 1], "o", mfc="none", mec="tab:blue", ms=6)
            ax.set_aspect("equal")
            ax.set_xticks([]), ax.set_yticks([])
            if r == 0:
                ax.set_title(f"tag {tags[k]:.2f}")
            if c == 0:
                ax.set_ylabel(f"view {view:+.0f} deg")
    fig.suptitle("ground truth (grey), simulated Kinect (red), inferred joints (blue circles); sensor's view")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    return f"figure written to {path}"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seed", type=int, default=0, help="random_state of load_paper_splits")
    parser.add_argument("--plot", type=Path, default=None, help="write a PNG of example skeletons")
    parser.add_argument("--no-learn", action="store_true", help="skip the random-forest check")
    parser.add_argument("--seeds", type=int, default=0, help="also average the error over this many other seeds")
    args = parser.parse_args(argv)

    print(timing())
    start = time.perf_counter()
    splits = load_paper_splits(random_state=args.seed)
    print(f"load_paper_splits(random_state={args.seed}): {time.perf_counter() - start:.1f} s")
    c = splits.correction
    X = np.vstack([c.X_train, c.X_test])
    y = np.vstack([c.y_train, c.y_test])
    groups = np.concatenate([c.groups_train, c.groups_test])
    view = np.concatenate([c.view_angle_train, c.view_angle_test])
    real = read_real()

    print("\nError by view angle (correction set, all 81 sequences)\n")
    print(by_view(y, X, view))
    print("\nError by joint\n")
    print(by_joint(y, X))
    print("\nConfidence rates\n")
    print(confidence_rates(X, real))
    print("\nBone-length coefficient of variation within a sequence\n")
    print(bone_wobble(X, y, groups, view, real))
    if args.seeds:
        print("\nThe same over other random draws of a paper-sized set\n")
        print(across_seeds(args.seeds))
    if not args.no_learn:
        overall, per_view = learnability(splits)
        print("\nLearnability: 19 training sequences, 62 test sequences of other subjects\n")
        print(overall)
        print()
        print(per_view)
    if args.plot is not None:
        print(plot(args.plot, args.seed))


if __name__ == "__main__":
    main()
