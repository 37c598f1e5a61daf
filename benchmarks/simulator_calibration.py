"""Calibration of the Kinect v1 simulator: the tables of docs/simulator.rst.

Usage::

    python benchmarks/simulator_calibration.py [--seed 0] [--plot simulator.png] [--no-learn]
    python benchmarks/simulator_calibration.py --gap-only [--gap-plot gap.png]

Prints reStructuredText tables: generation time, error by view angle and by
joint, confidence rates, bone-length wobble of the simulated tracker against
real Kinect recordings (read from ../shared/data when present), the
learnability check (random forest on H(ST) against nearest-neighbour
exemplars, paper Sec. 4.1), and the gap report of each tracker profile
against its own real files (:func:`skpose.datasets.tracker_gap`):

* ``msr-action3d`` against the 15 MSR Action3D golf swings (a19_s01..s05,
  e01..e03), generated golf at their 15 fps, facing the sensor (+/-30 degrees);
* the sensor tilt of every real file (:func:`skpose.datasets.camera_tilt`),
  and the UTKinect placement measures after levelling (the profile describes
  the tracker, not the sensor);
* ``kinect-sdk-v1`` against the UTKinect-Action3D segments labelled
  ``pickUp`` and ``throw`` in all 20 files (the generated actions closest to
  them: the box lift and the throw; ``carry`` is mostly walking, which the
  generator does not do), generated at 30 fps and thinned to every 4th frame
  as the UTKinect files keep them, views +/-60 degrees (the UTKinect
  performers face the sensor within about 60 degrees in those segments);

plus the shape of the kinect-sdk-v1 error in frontal views (after rigid
alignment, as in a marker study).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from sklearn.ensemble import RandomForestRegressor
from sklearn.neighbors import NearestNeighbors

from skpose import KINECT20, SkeletonNormalizer, skeleton_scale
from skpose.datasets import (
    load_paper_splits,
    make_swings,
    read_kinect_sdk_text,
    read_msr_action3d,
    camera_tilt,
    level_sensor,
    read_utkinect_labels,
    tracker_gap,
    tracker_geometry,
)
from skpose.metrics import bone_length_cv, mean_sum_joint_error, per_joint_error

REAL_DATA = Path(__file__).resolve().parents[2] / "shared" / "data"
BONES = [KINECT20.joint_names[j] for j in KINECT20.bones]
# UTKinect segments compared with generated actions, and those actions.
UTK_SEGMENTS = ("pickUp", "throw")
UTK_ACTIONS = ("lift", "throw")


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


def _tracked(reader, paths):
    """(name, tracked rows, reader output) of each file; frames the tracker lost are dropped."""
    for path in paths:
        data = reader(path)
        yield path.name, data.X[data.tracked], data


def read_real():
    """Per-sequence bone-length CV of the real recordings (None when absent)."""
    msr_dir, utk_dir = REAL_DATA / "msr_action3d", REAL_DATA / "utkinect"
    if not msr_dir.exists() or not utk_dir.exists():
        return None
    msr = [X for _, X, _ in _tracked(read_msr_action3d, sorted(msr_dir.glob("*_skeleton3D.txt"))) if len(X) > 1]
    utk = [X for _, X, _ in _tracked(read_kinect_sdk_text, sorted(utk_dir.glob("joints_*.txt")))]
    return {
        "msr": np.array([bone_length_cv(X, average=False)[0] for X in msr]),
        "utk": np.array([bone_length_cv(X, average=False)[0] for X in utk]),
        "msr_conf": np.concatenate([X[:, 60:] for X in msr]),
    }


def msr_golf():
    """The 15 real golf swings (rows, sequence ids)."""
    paths = sorted((REAL_DATA / "msr_action3d").glob("a19_s0[1-5]_e0[1-3]_skeleton3D.txt"))
    rows = [X for _, X, _ in _tracked(read_msr_action3d, paths)]
    return np.concatenate(rows), np.repeat(np.arange(len(rows)), [len(r) for r in rows])


def utk_segments(with_subjects=False):
    """UTKinect rows of the UTK_SEGMENTS (rows, segment ids, the files' usual frame-id step[, subject ids])."""
    folder = REAL_DATA / "utkinect"
    labels = read_utkinect_labels(folder / "actionLabel.txt")
    rows, steps, subjects = [], [], []
    for _, _, data in _tracked(read_kinect_sdk_text, sorted(folder.glob("joints_*.txt"))):
        step = np.diff(data.frame_ids)
        steps.append(step[step > 0])
        for action in UTK_SEGMENTS:
            span = labels[data.sequence].get(action)
            if span is not None:
                keep = data.tracked & (data.frame_ids >= span[0]) & (data.frame_ids <= span[1])
                rows.append(data.X[keep])
                subjects.append(np.full(int(keep.sum()), int(data.sequence[1:3])))
    step = int(np.median(np.concatenate(steps)))
    out = np.concatenate(rows), np.repeat(np.arange(len(rows)), [len(r) for r in rows]), step
    return out + (np.concatenate(subjects),) if with_subjects else out


# UTKinect segments in which the person stands upright (camera_tilt's frames) and walks.
UTK_STANDING = ("waveHands", "clapHands")
UTK_WALKING = ("walk", "carry")


def _segments(data, labels, actions):
    keep = np.zeros(len(data.X), dtype=bool)
    for action in actions:
        span = labels[data.sequence].get(action)
        if span is not None:
            keep |= (data.frame_ids >= span[0]) & (data.frame_ids <= span[1])
    return keep & data.tracked


def _walk_slope(hip):
    """Tilt (deg, as Camera.tilt) from the plane of the hip centre's track: robust fit of height on depth and x."""
    A = np.c_[np.ones(len(hip)), hip[:, 2], hip[:, 0]]
    w = np.ones(len(hip))
    for _ in range(30):
        coef = np.linalg.lstsq(A * w[:, None], hip[:, 1] * w, rcond=None)[0]
        r = hip[:, 1] - A @ coef
        w = np.sqrt(1.0 / np.maximum(1.0, np.abs(r) / (1.5 * (1.4826 * np.median(np.abs(r)) + 1e-4))))
    # A sensor looking down sees the floor (and a walking person's hips) rise with depth.
    return -float(np.degrees(np.arctan(coef[1])))


def sensor_tilts():
    """Each real file's sensor tilt and roll, and the UTKinect frames levelled (rows, segment ids).

    UTKinect: :func:`camera_tilt` over the standing segments, checked against
    the slope of the hip centre's track while walking; MSR Action3D: over the
    first and last tenth of each take (standing before and after the action).
    """
    folder = REAL_DATA / "utkinect"
    labels = read_utkinect_labels(folder / "actionLabel.txt")
    rows, utk = [], {}
    for name, _, data in _tracked(read_kinect_sdk_text, sorted(folder.glob("joints_*.txt"))):
        t = camera_tilt(data.X, frames=_segments(data, labels, UTK_STANDING))
        walk = data.X[_segments(data, labels, UTK_WALKING), :60].reshape(-1, 20, 3)[:, KINECT20.index("HipCenter")]
        utk[data.sequence] = t
        rows.append([data.sequence, t.tilt, t.roll, _walk_slope(walk), np.ptp(walk[:, 2])])
    msr = {}
    for name, X, _ in _tracked(read_msr_action3d, sorted((REAL_DATA / "msr_action3d").glob("*_skeleton3D.txt"))):
        k = max(3, len(X) // 10)
        msr[name[:11]] = camera_tilt(np.vstack([X[:k], X[-k:]])).tilt
    tilt = np.array([r[1] for r in rows])
    walk = np.array([r[3] for r in rows])
    by_action = [[a, len(v), np.median(v), np.min(v), np.max(v)] for a in ("a06", "a17", "a18", "a19", "a20")
                 for v in [np.array([t for n, t in msr.items() if n.startswith(a)])]]
    every = np.array(list(msr.values()))
    by_action.append(["all", len(every), np.median(every), np.min(every), np.max(every)])
    text = "\n\n".join([
        table(["UTKinect file", "tilt standing (deg)", "roll (deg)", "tilt from walking", "walk depth range (m)"],
              rows, ["{}", "{:+.1f}", "{:+.1f}", "{:+.1f}", "{:.2f}"]),
        f"UTKinect: median tilt {np.median(tilt):+.1f} deg standing ({tilt.min():+.1f} to {tilt.max():+.1f}), "
        f"{np.median(walk):+.1f} from walking; median abs(roll) "
        f"{np.median(np.abs([r[2] for r in rows])):.1f} deg",
        table(["MSR Action3D action", "takes", "median tilt (deg)", "min", "max"], by_action,
              ["{}", "{:d}", "{:+.1f}", "{:+.1f}", "{:+.1f}"]),
    ])
    return text, utk, msr


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def placement(X):
    """Pose-level placement measures of levelled frames: head ahead of the thorax, thigh and shank lean (deg)."""
    P = X[:, :60].reshape(-1, 20, 3)
    j = KINECT20.index
    right = _unit(P[:, j("ShoulderRight")] - P[:, j("ShoulderLeft")])
    up = P[:, j("ShoulderCenter")] - P[:, j("Spine")]
    up = _unit(up - np.sum(up * right, axis=-1, keepdims=True) * right)
    head = P[:, j("Head")] - P[:, j("ShoulderCenter")]
    ahead = -np.sum(head * np.cross(right, up), axis=-1)
    out = [np.median(np.degrees(np.arctan2(ahead, np.sum(head * up, axis=-1)))), 100 * np.median(ahead)]
    # toward the sensor (-z) positive, in the levelled sensor's frame
    for a, b in (("Hip", "Knee"), ("Knee", "Ankle")):
        v = np.concatenate([P[:, j(b + s)] - P[:, j(a + s)] for s in ("Left", "Right")])
        out.append(np.median(np.degrees(np.arctan2(-v[:, 2], -v[:, 1]))))
    return out


def levelled_placement(utk_tilts, n_sequences, seed):
    """UTKinect levelled by each file's tilt against generated takes levelled by their cameras' tilt.

    The numbers a tracker profile's offsets are fitted to once the sensor's
    tilt is taken out: trunk geometry (body frame), the Head's place ahead
    of the thorax (thorax frame) and the lean of the thigh and shank.
    """
    folder = REAL_DATA / "utkinect"
    labels = read_utkinect_labels(folder / "actionLabel.txt")
    real = {"standing": [], "walk": [], "pickUp": [], "throw": []}
    for _, _, data in _tracked(read_kinect_sdk_text, sorted(folder.glob("joints_*.txt"))):
        t = utk_tilts[data.sequence]
        for key in real:
            rows = _segments(data, labels, UTK_STANDING if key == "standing" else (key,))
            real[key].append(level_sensor(data.X[rows], t.tilt, t.roll))
    rows = [[f"UTKinect {k}", *placement(np.vstack(v))] for k, v in real.items()]
    geometry_real = tracker_geometry(np.vstack(real["pickUp"] + real["throw"]))
    gen_rows = []
    for action in UTK_ACTIONS:
        data = make_swings(n_sequences, action, view_range=(-30, 30), random_state=seed)
        level = np.vstack([level_sensor(data.X[data.groups == g], data.cameras[g].tilt)
                           for g in np.unique(data.groups)])
        gen_rows.append(level)
        rows.append([f"kinect-sdk-v1 {action}", *placement(level)])
    geometry_gen = tracker_geometry(np.vstack(gen_rows))
    geo = [[k, geometry_real[k], geometry_gen[k], 100 * (geometry_gen[k] - geometry_real[k])] for k in geometry_real]
    return "\n\n".join([
        table(["levelled frames", "Head ahead of thorax (deg)", "(cm)", "thigh lean (deg)", "shank lean (deg)"],
              rows, ["{}", "{:+.1f}", "{:+.1f}", "{:+.1f}", "{:+.1f}"]),
        table(["geometry (m): UTKinect pickUp+throw vs generated lift+throw", "real", "kinect-sdk-v1",
               "diff (cm)"], geo, ["{}", "{:.3f}", "{:.3f}", "{:+.1f}"]),
    ])


def generated_like(profile, n_sequences, seed, step=1):
    """Generated rows for a profile's comparison: (X, sequence ids, performer ids)."""
    if profile == "msr-action3d":
        parts = [make_swings(n_sequences, tracker=profile, frame_rate=15, view_range=(-30, 30), random_state=seed)]
    else:
        parts = [make_swings(n_sequences, action, tracker=profile, view_range=(-60, 60), random_state=seed)
                 for action in UTK_ACTIONS]
    X, groups, subjects = [], [], []
    for k, data in enumerate(parts):
        keep = data.frame % step == 0
        X.append(data.X[keep])
        groups.append(data.groups[keep] + 100000 * k)
        subjects.append(data.subject[keep] + 100000 * k)
    return np.concatenate(X), np.concatenate(groups), np.concatenate(subjects)


def _real_reference(R, Rg, subject):
    """The same report for real frames of half the subjects against the other half's (the floor a gap can reach)."""
    half = subject < np.median(np.unique(subject))
    return tracker_gap(R[half], R[~half], generated_groups=Rg[~half], generated_subjects=subject[~half],
                       real_groups=Rg[half])


def gap_reports(n_sequences, seed):
    """The gap report of each profile against its real files, with the real-to-real reference."""
    out = {}
    R, Rg = msr_golf()
    X, g, s = generated_like("msr-action3d", n_sequences, seed)
    out["msr-action3d"] = tracker_gap(R, X, generated_groups=g, generated_subjects=s, real_groups=Rg)
    out["msr-action3d"].confidences = _rates(R[:, 60:]), _rates(X[:, 60:])
    # 15 takes, three per golfer
    out["msr-action3d"].reference = _real_reference(R, Rg, Rg // 3)
    R, Rg, step, subject = utk_segments(with_subjects=True)
    X, g, s = generated_like("kinect-sdk-v1", n_sequences // 2, seed, step)
    out["kinect-sdk-v1"] = tracker_gap(R, X, generated_groups=g, generated_subjects=s, real_groups=Rg)
    out["kinect-sdk-v1"].reference = _real_reference(R, Rg, subject)
    return out


def _rates(conf):
    return [(conf == 1).mean(), (conf == 0).mean(), ((conf > 0) & (conf < 1)).mean(), conf.mean()]


def gap_tables(name, gap):
    """reStructuredText tables of one profile's gap report."""
    ref = gap.reference
    head = (f"{name}: {gap.n_real} real frames, {gap.n_generated} generated. Nearest-neighbour distance in "
            f"H(ST): real->generated {gap.nn_real:.3f}, generated->generated (other performers) "
            f"{gap.nn_generated:.3f}, ratio {gap.nn_ratio:.2f}; angle gaps {gap.angle_gap.min():.1f}-"
            f"{gap.angle_gap.max():.1f} deg (worst {gap.bones[int(np.argmax(gap.angle_gap))]}). "
            f"Reference, real frames of half the subjects against the other half's: ratio {ref.nn_ratio:.2f}, "
            f"angle gaps {ref.angle_gap.min():.1f}-{ref.angle_gap.max():.1f} deg.")
    bones = table(
        ["bone (to joint)", "angle gap (deg)", "real->real (deg)", "length real (m)", "length gen.", "CV real",
         "CV gen."],
        [[b, a, r, lr, lg, cr, cg] for b, a, r, lr, lg, cr, cg in zip(
            gap.bones, gap.angle_gap, ref.angle_gap, gap.length_real, gap.length_generated, gap.cv_real,
            gap.cv_generated)],
        ["{}", "{:.1f}", "{:.1f}", "{:.3f}", "{:.3f}", "{:.3f}", "{:.3f}"],
    )
    jitter = table(["joint", "jitter real (cm)", "jitter gen. (cm)"],
                   [[j, 100 * a, 100 * b] for j, a, b in zip(gap.joints, gap.jitter_real, gap.jitter_generated)],
                   ["{}", "{:.2f}", "{:.2f}"])
    geometry = table(["geometry (m)", "real", "generated"],
                     [[k, gap.geometry_real[k], gap.geometry_generated[k]] for k in gap.geometry_real],
                     ["{}", "{:.3f}", "{:.3f}"])
    parts = [head, bones, jitter, geometry]
    if "confidences" in gap:
        real, gen = gap.confidences
        parts.append(table(["confidences", "exactly 1", "exactly 0", "fractional", "mean"],
                           [["real", *real], ["generated", *gen]], ["{}"] + ["{:.3f}"] * 4))
    return "\n\n".join(parts)


def gap_figure(path, gaps):
    """Per-bone angle gap, bone steadiness and jitter of each profile against its real files."""
    import matplotlib  # noqa: PLC0415  (plotting is optional)

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    fig, axes = plt.subplots(len(gaps), 3, figsize=(17, 4.2 * len(gaps)))
    for row, (name, gap) in zip(axes, gaps.items()):
        x = np.arange(len(gap.bones))
        row[0].bar(x, gap.angle_gap, color="tab:blue")
        row[0].axhline(15, color="k", ls="--", lw=1)
        row[0].set_title(f"{name}: median angle to the nearest generated frame (NN ratio {gap.nn_ratio:.2f})")
        row[0].set_ylabel("degrees")
        for ax, real, gen, what in ((row[1], gap.cv_real, gap.cv_generated, "bone-length CV within a sequence"),):
            ax.bar(x - 0.2, real, 0.4, label="real", color="0.5")
            ax.bar(x + 0.2, gen, 0.4, label="generated", color="tab:orange")
            ax.set_title(f"{name}: {what}")
            ax.legend()
        for ax in row[:2]:
            ax.set_xticks(x, gap.bones, rotation=70, fontsize=8)
        xj = np.arange(len(gap.joints))
        row[2].bar(xj - 0.2, 100 * gap.jitter_real, 0.4, label="real", color="0.5")
        row[2].bar(xj + 0.2, 100 * gap.jitter_generated, 0.4, label="generated", color="tab:orange")
        row[2].set_xticks(xj, gap.joints, rotation=70, fontsize=8)
        row[2].set_title(f"{name}: jitter (median second difference, cm)")
        row[2].legend()
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    return f"figure written to {path}"


_LIMBS = [KINECT20.index(f"{part}{side}") for side in ("Left", "Right")
          for part in ("Shoulder", "Elbow", "Wrist", "Hip", "Knee", "Ankle")]


def _rigid_fit(A, B):
    """A (points, 3) moved by the rotation and translation that best fit it onto B (Kabsch)."""
    ca, cb = A.mean(axis=0), B.mean(axis=0)
    U, _, Vt = np.linalg.svd((A - ca).T @ (B - cb))
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(Vt.T @ U.T))])
    return (A - ca) @ (Vt.T @ D @ U.T).T + cb


def error_shape(n_sequences, seed):
    """The kinect-sdk-v1 limb-joint error in frontal lifts, after each take's best rigid alignment."""
    data = make_swings(n_sequences, "lift", view_range=(-15, 15), random_state=seed)
    errors, subjects, groups, tracked = [], [], [], []
    for g in np.unique(data.groups):
        rows = np.flatnonzero(data.groups == g)
        st = data.X[rows, :60].reshape(-1, 20, 3)[:, _LIMBS]
        gt = data.y[rows].reshape(-1, 20, 3)[:, _LIMBS]
        errors.append(_rigid_fit(st.reshape(-1, 3), gt.reshape(-1, 3)).reshape(st.shape) - gt)
        subjects.append(np.full(len(rows), data.subject[rows[0]]))
        groups.append(np.full(len(rows), g))
        tracked.append(data.X[rows, 60:][:, _LIMBS] == 1)
    E, S, G, T = (np.concatenate(a) for a in (errors, subjects, groups, tracked))
    size = np.linalg.norm(E, axis=-1)
    total = np.mean(np.sum(E**2, axis=-1))
    constant = np.mean(np.sum(E.mean(axis=0) ** 2, axis=-1))
    person = np.mean([np.mean(S == s) * np.sum((E[S == s].mean(axis=0) - E.mean(axis=0)) ** 2, axis=-1).mean()
                      for s in np.unique(S)])
    same = G[1:] == G[:-1]
    step = np.linalg.norm(np.diff(E, axis=0), axis=-1)[same]
    rows = [
        ["mean limb-joint error (cm)", 100 * size.mean(), "7.1 (marker study)"],
        ["... of tracked joints (cm)", 100 * size[T].mean(), ""],
        ["constant per-joint share of the squared error", constant / total, "0.13"],
        ["per-person share", person / total, "'per-subject differences'"],
        ["median frame-to-frame change / median error", np.median(step) / np.median(size), "'smooth over time'"],
    ]
    return table(["kinect-sdk-v1, frontal lifts, 12 limb joints", "simulated", "real (issue 14)"], rows,
                 ["{}", "{:.3f}", "{}"])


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
    parser.add_argument("--gap-only", action="store_true", help="only the gap reports against the real trackers")
    parser.add_argument("--gap-plot", type=Path, default=None, help="write a PNG of the gap reports")
    parser.add_argument("--gap-sequences", type=int, default=200, help="generated sequences for the gap reports")
    args = parser.parse_args(argv)
    if not args.gap_only:
        paper_calibration(args)
    if not (REAL_DATA / "msr_action3d").exists() or not (REAL_DATA / "utkinect").exists():
        print(f"\nNo real recordings at {REAL_DATA}: gap reports skipped.")
        return
    print("\nSensor tilt of the real files (negative: looking down)\n")
    text, utk_tilts, _ = sensor_tilts()
    print(text)
    print()
    print("\nWhat the kinect-sdk-v1 offsets are fitted to, with the tilt taken out\n")
    print(levelled_placement(utk_tilts, 30, args.seed))
    start = time.perf_counter()
    gaps = gap_reports(args.gap_sequences, args.seed)
    print(f"\nGap reports against the real trackers ({time.perf_counter() - start:.0f} s)")
    for name, gap in gaps.items():
        print()
        print(gap_tables(name, gap))
    print("\nThe shape of the kinect-sdk-v1 error (frontal lifts)\n")
    print(error_shape(40, args.seed))
    if args.gap_plot is not None:
        print(gap_figure(args.gap_plot, gaps))


def paper_calibration(args):
    """The simulator tables of the paper protocol (error by view and joint, confidences, bones, learnability)."""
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
