"""Pairing a tracker with motion capture: generated sessions with a known clock and frame, and KERAAL.

Usage::

    python benchmarks/paired.py [--trials 40] [--takes 4] [--tracker kinect-sdk-v1] [--quick] [--no-keraal]

Each trial builds one recording session: ``--takes`` golf swings of one
subject (``make_swings(frame_rate=120)``) played back to back as the
"mocap", in a lab frame (a random rigid transform of the person's world
frame), keeping only the 12 limb joints; the same motion as a 30 Hz tracker
(``simulate_kinect``) filmed by one camera, on a clock offset by a random
±5 s (and a rate off by up to ±200 ppm), starting and stopping up to 1 s
inside the mocap. :func:`skpose.datasets.pair_recordings` must find the
clock and the frame. Reported: the offset error (tracker frames), the
rotation error (degrees) beside its floor (the same fit between the exact
truth and the tracker, both in sensor space: the tracker's own rotation-like
bias), and the msJE over the 12 joints, on held-out
sessions with exact ground truth, of an ``OffsetForestRegressor`` trained
on the paired data vs on the exact pairs (same rows, same 12 joints). Then
the cost of ground truth with gaps: the legs' ground truth removed from half
of the training sessions, msJE on the legs against the full training set.
Everything is run for the chosen tracker profile and, when it has a depth
bias, for the same profile with ``depth_bias={}``.

Then the real pairs in ``../shared/data/keraal`` (Kinect v2 + 17 optical
surface targets, no timestamps, optical rate about twice the Kinect's): rate
ratio, offset, each target's residual distance to its Kinect joint, and the
figure ``<out>/pairing_keraal.png`` (the guide's copy is
``docs/_static/pairing_keraal.png``).

Results: ``results/paired.json`` and ``results/paired.md``.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

import numpy as np

from skpose import KINECT20, OffsetForestRegressor
from skpose._offset import known_mean
from skpose.datasets import Camera, make_swings, pair_recordings, simulate_kinect
from skpose.datasets._rigid import robust_rigid_fit, rotation_angle
from skpose.datasets._trackers import check_tracker

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _output import write_results  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
KERAAL = ROOT.parent / "shared" / "data" / "keraal"
LIMBS = ["ShoulderLeft", "ElbowLeft", "WristLeft", "ShoulderRight", "ElbowRight", "WristRight",
         "HipLeft", "KneeLeft", "AnkleLeft", "HipRight", "KneeRight", "AnkleRight"]  # fmt: skip
LIMB_IDX = np.array([KINECT20.index(n) for n in LIMBS])
LEGS = ["HipLeft", "KneeLeft", "AnkleLeft", "HipRight", "KneeRight", "AnkleRight"]
LEG_IDX = np.array([KINECT20.index(n) for n in LEGS])
MOCAP_RATE, TRACKER_RATE = 120.0, 30.0


def random_rotation(rng):
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])  # fmt: skip


def session(seed, takes, tracker):
    """One generated session: the mocap (lab frame, 120 Hz), the tracker (30 Hz), the truth."""
    rng = np.random.default_rng(seed)
    data = make_swings(n_sequences=takes, n_subjects=1, frame_rate=MOCAP_RATE, random_state=seed)
    world = [data.cameras[k].from_sensor(data.y[data.groups == g].reshape(-1, 20, 3))
             for k, g in enumerate(np.unique(data.groups))]  # fmt: skip
    world = np.concatenate(world)
    t_m = np.arange(len(world)) / MOCAP_RATE
    R_lab, t_lab = random_rotation(rng), rng.uniform(-3, 3, size=3)
    lab = world @ R_lab.T + t_lab + rng.normal(scale=0.001, size=world.shape)
    offset, rate = rng.uniform(-5, 5), 1.0 + rng.uniform(-2e-4, 2e-4)
    start, stop = rng.uniform(0, 1), t_m[-1] - rng.uniform(0, 1)
    t_tr = np.arange(offset + rate * start, offset + rate * stop, 1.0 / TRACKER_RATE)
    at = (t_tr - offset) / rate
    gt_world = np.stack([np.interp(at, t_m, world[:, j, a]) for j in range(20) for a in range(3)], 1)
    gt_world = gt_world.reshape(-1, 20, 3)
    camera = data.cameras[0]
    X = simulate_kinect(gt_world, camera, frame_rate=TRACKER_RATE, tracker=tracker, random_state=seed)
    y = camera.to_sensor(gt_world).reshape(len(at), -1)
    mocap = (t_m, {n: lab[:, KINECT20.index(n)] for n in LIMBS})
    R_true = camera.rotation @ R_lab.T
    return dict(t=t_tr, X=X, y=y, mocap=mocap, offset=offset, rate=rate, R=R_true)


def only_limbs(y, joints=LIMB_IDX):
    out = np.full_like(y, np.nan).reshape(len(y), 20, 3)
    out[:, joints] = y.reshape(len(y), 20, 3)[:, joints]
    return out.reshape(len(y), -1)


def msje_on(y_true, y_pred, joints):
    d = np.linalg.norm(y_true.reshape(-1, 20, 3)[:, joints] - y_pred.reshape(-1, 20, 3)[:, joints], axis=2)
    return float(d.sum(axis=1).mean())


def rotation_floor(s):
    """The rotation the same robust fit finds between the exact truth and the tracker, both in sensor space.

    The true rotation is the identity here, with a perfect clock and perfect
    correspondences: what is left is the tracker's own rotation-like bias, a
    floor for any registration that sees only the tracker's output.
    """
    limbs = lambda rows: rows[:, :60].reshape(-1, 20, 3)[:, LIMB_IDX]  # noqa: E731
    fit = robust_rigid_fit(limbs(s["y"]), limbs(s["X"]), weights=s["X"][:, 60:][:, LIMB_IDX])
    return rotation_angle(fit.rotation)


def run_profile(profile, trials, takes, seeds_test, trees, fit_models):
    rows, pairs = [], []
    t0 = time.perf_counter()
    for k in range(trials):
        s = session(1000 + k, takes, profile)
        X, y, good, rep = pair_recordings((s["t"], s["X"]), s["mocap"], rate_range=(0.99, 1.01))
        exact_y = s["y"][rep.rows]
        rows.append({
            "offset_error_frames": abs(rep.offset - s["offset"]) * TRACKER_RATE,
            "rate_error_ppm": abs(rep.rate - s["rate"]) * 1e6,
            "rotation_error_deg": rotation_angle(rep.rotation @ s["R"].T),
            "rotation_floor_deg": rotation_floor(s),
            "confidence": rep.confidence, "margin": rep.margin,
            "y_error_cm": float(np.nanmean(np.linalg.norm((y - exact_y).reshape(-1, 20, 3)[:, LIMB_IDX], axis=2))) * 100,
            "good": float(good.mean()),
        })  # fmt: skip
        pairs.append((X[good], y[good], only_limbs(exact_y)[good], k))
    elapsed = time.perf_counter() - t0
    off = np.array([r["offset_error_frames"] for r in rows])
    rot = np.array([r["rotation_error_deg"] for r in rows])
    floor = np.array([r["rotation_floor_deg"] for r in rows])
    out = {
        "profile": profile.name,
        "depth_bias": profile.depth_bias,
        "trials": trials,
        "takes": takes,
        "pairing_seconds_per_trial": elapsed / trials,
        "offset_within_1_frame": float(np.mean(off <= 1.0)),
        "offset_error_frames_median": float(np.median(off)),
        "offset_error_frames_max": float(off.max()),
        "rotation_within_1_deg": float(np.mean(rot <= 1.0)),
        "rotation_error_deg_median": float(np.median(rot)),
        "rotation_error_deg_max": float(rot.max()),
        "rotation_floor_within_1_deg": float(np.mean(floor <= 1.0)),
        "rotation_floor_deg_median": float(np.median(floor)),
        "y_error_cm_median": float(np.median([r["y_error_cm"] for r in rows])),
        "per_trial": rows,
    }
    if fit_models:
        out.update(train_and_score(pairs, profile, takes, seeds_test, trees))
    return out


def train_and_score(pairs, profile, takes, seeds_test, trees):
    test = [session(s, takes, profile) for s in seeds_test]
    X_test = np.concatenate([s["X"] for s in test])
    y_test = np.concatenate([s["y"] for s in test])
    X = np.concatenate([p[0] for p in pairs])
    y_pair = np.concatenate([p[1] for p in pairs])
    y_exact = np.concatenate([p[2] for p in pairs])
    sess = np.concatenate([np.full(len(p[0]), p[3]) for p in pairs])

    def score(y_train, joints):
        model = OffsetForestRegressor(n_estimators=trees, random_state=0).fit(X, y_train)
        return msje_on(y_test, model.predict(X_test), joints)

    gaps = y_exact.copy().reshape(len(y_exact), 20, 3)
    half = np.isin(sess, np.unique(sess)[::2])
    gaps[np.ix_(half, LEG_IDX)] = np.nan
    exact = score(y_exact, LIMB_IDX)
    paired = score(y_pair, LIMB_IDX)
    legs_full = score(y_exact, LEG_IDX)
    legs_gaps = score(gaps.reshape(len(gaps), -1), LEG_IDX)
    raw = msje_on(y_test, X_test[:, :60], LIMB_IDX)
    return {
        "train_rows": int(len(X)), "test_rows": int(len(X_test)), "trees": trees,
        "msje_tracker_12_joints": raw,
        "msje_exact_12_joints": exact, "msje_paired_12_joints": paired,
        "paired_vs_exact": paired / exact - 1.0,
        "msje_legs_full_gt": legs_full, "msje_legs_half_gaps": legs_gaps,
        "legs_gap_cost": legs_gaps / legs_full - 1.0,
    }  # fmt: skip


# ----------------------------------------------------------------------------- KERAAL

KERAAL_MAP = {
    "LeftShoulder": "ShoulderLeft", "LeftArm": "ElbowLeft", "LeftForearm": "WristLeft", "LeftHand": "HandLeft",
    "RightShoulder": "ShoulderRight", "RightArm": "ElbowRight", "RightForearm": "WristRight",
    "RightHand": "HandRight", "Hips": "SpineBase", "Chest": "SpineShoulder", "Head": "Head",
    "LeftThigh": "KneeLeft", "LeftTibia": "AnkleLeft", "LeftFoot": "FootLeft",
    "RightThigh": "KneeRight", "RightTibia": "AnkleRight", "RightFoot": "FootRight",
}  # fmt: skip
KERAAL_TARGETS = ["RightForearm", "LeftForearm", "RightArm", "LeftArm", "Chest", "RightThigh", "LeftThigh",
                  "RightShoulder", "LeftShoulder", "RightHand", "LeftHand", "RightFoot", "LeftFoot", "Hips",
                  "Head", "RightTibia", "LeftTibia"]  # fmt: skip


def read_keraal_optical(path, frame_rate=60.0):
    """The optical file as (timestamps at a nominal rate, {target: (n, 3) mm})."""
    rows = np.loadtxt(path)
    pos = rows.reshape(len(rows), 17, 7)[:, :, :3]
    return np.arange(len(rows)) / frame_rate, {n: pos[:, k] for k, n in enumerate(KERAAL_TARGETS)}


def keraal(figure, out_dir):
    from skpose.datasets import read_kinect_v2_text

    out = {}
    reports, pairs = {}, {}
    for kin in sorted(KERAAL.glob("G3-Kinect-*.txt")):
        name = kin.name.split("-")[2]
        opt = kin.with_name(kin.name.replace("Kinect", "Vicon"))
        tracker = read_kinect_v2_text(kin)
        # nominal 60 Hz; the true ratio is found from the motion
        mocap = read_keraal_optical(opt)
        X, y, good, rep = pair_recordings(tracker, mocap, joint_map=KERAAL_MAP, mocap_units="mm",
                                          rate_range=(0.8, 1.25), surface_offsets=True)  # fmt: skip
        reports[name] = rep
        pairs[name] = (X[good], y[good])
        out[name] = {
            "tracker_frames": len(tracker.X), "optical_frames": len(mocap[0]),
            "rate_ratio": rep.rate, "optical_rate_hz": 60.0 / rep.rate * 1.0,
            "offset_s": rep.offset, "confidence": rep.confidence, "margin": rep.margin,
            "rotation_deg": rep.rotation_deg, "rows": len(rep.rows), "good": int(good.sum()),
            "residual_cm": {j: 100 * v for j, v in rep.residual.items()},
            "surface_offset_cm": {j: float(100 * np.linalg.norm(v)) for j, v in rep.surface_offsets.items()},
            "trimmed_joints": rep.trimmed_joints,
        }  # fmt: skip
        print(f"KERAAL {name}:\n{rep}\n")
    if len(pairs) > 1:
        out["correction"] = keraal_correction(pairs, tracker.skeleton)
    if figure and reports:
        from skpose.plotting import plot_pairing

        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(len(reports), 1, figsize=(8, 2.4 * len(reports)), squeeze=False)
        for ax, (name, rep) in zip(axes[:, 0], reports.items()):
            plot_pairing(rep, ax=ax)
            ax.set_title(f"KERAAL {name}: rate ratio {rep.rate:.3f}, offset {rep.offset:+.2f} s, "
                         f"r = {rep.confidence:.2f}", fontsize=9)  # fmt: skip
        fig.tight_layout()
        path = Path(out_dir) / "pairing_keraal.png"
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=110)
        out["figure"] = str(path)
    return out


#: The forests of the KERAAL table, by column.
KERAAL_FORESTS = {
    "mirror=False": {"mirror": False, "joint_pairs": False},
    "mirror=True": {"mirror": True, "joint_pairs": False},
    "joint_pairs=True": {"joint_pairs": True},
}


def keraal_correction(pairs, skeleton, trees=30, seeds=3):
    """Each recording corrected by forests trained on the other two: H(ST) alone without and with
    mirror images (the latter is the default forest here: ``joint_pairs="auto"`` leaves the pairs
    out of a training set under 2,000 rows), then with the joint pairs forced on.

    Mean distance (cm) of the mapped joints to the paired optical ones over
    the good rows; each forest averaged over ``seeds`` random states. Beside
    them, the per-joint mean offset of the other two recordings (a
    constant), which tells whether the tracker's bias carries over between
    recordings at all.
    """
    def error(y, P):
        return 100 * float(np.nanmean(np.linalg.norm((P - y).reshape(len(y), -1, 3), axis=2)))

    out = {}
    for test, (X_test, y_test) in pairs.items():
        X_train = np.vstack([X for name, (X, _) in pairs.items() if name != test])
        y_train = np.vstack([y for name, (_, y) in pairs.items() if name != test])
        p = y_test.shape[1]
        constant = known_mean(y_train - X_train[:, :p])
        row = {"input": error(y_test, X_test[:, :p]), "constant": error(y_test, X_test[:, :p] + constant)}
        for name, kw in KERAAL_FORESTS.items():
            row[name] = float(np.mean([
                error(y_test, OffsetForestRegressor(trees, skeleton=skeleton, random_state=seed, **kw)
                      .fit(X_train, y_train).predict(X_test))
                for seed in range(seeds)
            ]))  # fmt: skip
        out[test] = row
        print(f"KERAAL correction of {test} (trained on the others): " + ", ".join(f"{k} {v:.2f} cm" for k, v in row.items()))
    return out


def markdown(res):
    lines = ["# Pairing a tracker with motion capture (benchmarks/paired.py)", ""]
    lines.append(f"Command: `{res['command']}`")
    lines.append("")
    lines.append("| profile | trials | offset ≤ 1 frame | rotation ≤ 1° | median rot. err. | floor ≤ 1° | "
                 "median floor | msJE exact | msJE paired | paired vs exact | legs gap cost |")  # fmt: skip
    lines.append("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in res["generated"]:
        lines.append(
            f"| {r['profile']} (depth_bias {'on' if r['depth_bias'] else 'off'}) | {r['trials']} | "
            f"{r['offset_within_1_frame']:.0%} | {r['rotation_within_1_deg']:.0%} | "
            f"{r['rotation_error_deg_median']:.2f}° | {r['rotation_floor_within_1_deg']:.0%} | "
            f"{r['rotation_floor_deg_median']:.2f}° | {r.get('msje_exact_12_joints', float('nan')):.3f} | "
            f"{r.get('msje_paired_12_joints', float('nan')):.3f} | {r.get('paired_vs_exact', float('nan')):+.1%} | "
            f"{r.get('legs_gap_cost', float('nan')):+.1%} |"
        )
    if res.get("keraal"):
        lines += ["", "## KERAAL (Kinect v2 + optical surface targets)", ""]
        for name, r in res["keraal"].items():
            if name in ("figure", "correction"):
                continue
            lines.append(f"- {name}: rate ratio {r['rate_ratio']:.4f} (optical ≈ {r['optical_rate_hz']:.1f} Hz if the "
                         f"Kinect runs at 30), offset {r['offset_s']:+.3f} s, r = {r['confidence']:.3f} "
                         f"(margin {r['margin']:.3f}), {r['good']}/{r['rows']} good rows; residual (cm): "
                         + ", ".join(f"{j} {v:.1f}" for j, v in r["residual_cm"].items()))  # fmt: skip
        if res["keraal"].get("correction"):
            lines += ["", "Each recording corrected by a 30-tree forest trained on the other two (cm, 3 seeds):", "",
                      "| held out | input | per-joint constant | H(ST) | H(ST), mirror images (the default) | + joint pairs |",
                      "|---|---|---|---|---|---|"]
            for name, r in res["keraal"]["correction"].items():
                lines.append(f"| {name} | {r['input']:.2f} | {r['constant']:.2f} | {r['mirror=False']:.2f} "
                             f"| {r['mirror=True']:.2f} | {r['joint_pairs=True']:.2f} |")
    return "\n".join(lines) + "\n"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--trials", type=int, default=40)
    parser.add_argument("--takes", type=int, default=4, help="swings concatenated into one session")
    parser.add_argument("--tracker", default="kinect-sdk-v1")
    parser.add_argument("--trees", type=int, default=20)
    parser.add_argument("--quick", action="store_true", help="8 trials, 10 trees, no model on the no-bias profile")
    parser.add_argument("--no-keraal", action="store_true")
    parser.add_argument("--no-figure", action="store_true")
    parser.add_argument("--out", default="results")
    args = parser.parse_args(argv)
    trials, trees = (8, 10) if args.quick else (args.trials, args.trees)
    profile = check_tracker(args.tracker)
    profiles = [profile]
    if profile.depth_bias:  # and the same without it, when it has one
        profiles.append(dataclasses.replace(profile, name=profile.name + "-no-depth-bias", depth_bias={}))
    results = {"command": "python benchmarks/paired.py " + " ".join(argv if argv is not None else sys.argv[1:]),
               "generated": []}  # fmt: skip
    for p in profiles:
        results["generated"].append(run_profile(p, trials, args.takes, [9001, 9002, 9003], trees, True))
        print({k: v for k, v in results["generated"][-1].items() if k != "per_trial"})
    if not args.no_keraal and KERAAL.is_dir():
        results["keraal"] = keraal(not args.no_figure, args.out)
    return write_results(args.out, "paired", results, markdown)


if __name__ == "__main__":
    main()
