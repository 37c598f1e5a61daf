"""Speed of skpose on one core: streaming latency, batch throughput, fit and size overheads.

    python benchmarks/speed.py            # writes results/speed.json and results/speed.md
    python benchmarks/speed.py --quick    # fewer frames and repeats

Every model runs with ``n_jobs=1`` and BLAS limited to one thread. Streaming
latency is ``stream().update(frame)`` for the smoothers and ``predict`` of a
single frame for the per-frame models, after a warm-up, over consecutive
frames of test sequences. scikit-learn's own ``RandomForestRegressor.predict``
of the very same forest is measured in the same run as the reference.
"""

from __future__ import annotations

import argparse
import pickle
import platform
import sys
import time

import numpy as np
import sklearn
from sklearn.ensemble import RandomForestRegressor
from threadpoolctl import threadpool_limits

import skpose
from skpose import CascadeRegressor, OffsetForestRegressor, SkeletonNormalizer, TemporalSmoother, baselines
from skpose.datasets import load_paper_splits

from _output import write_results

# Parameters the hold-out grid search of benchmarks/paper.py picks on this data.
SKELETON_SMOOTHING = {"bandwidth": 1.0, "alpha": 0.5}
TAG_SMOOTHING = {"bandwidth": 1.0, "alpha": 0.3, "bounds": (0.0, 1.0)}
TARGETS = {
    "stream RFRCT-50 p50 <= 0.3 ms": lambda r: r["stream_ms"]["RFRCT"]["50"]["p50"] <= 0.3,
    "stream RFRCT-50 p99 <= 1 ms": lambda r: r["stream_ms"]["RFRCT"]["50"]["p99"] <= 1.0,
    "stream RFR-50 >= 10x faster than sklearn single frame": lambda r: r["stream_speedup_vs_sklearn"]["50"] >= 10,
    "batch RFR fps >= sklearn predict fps": lambda r: r["batch_fps"]["RFR"]["50"] >= r["sklearn_batch_fps"]["50"],
    "batch RFRCT-50 >= 20,000 fps": lambda r: r["batch_fps"]["RFRCT"]["50"] >= 20000,
    "fit overhead <= 1.2x plain forest": lambda r: r["fit_ratio"] <= 1.2,
    "pickled size <= 1.0x plain forest": lambda r: r["size_ratio"] <= 1.0,
}


def log(msg, start=time.perf_counter()):
    print(f"[{time.perf_counter() - start:7.1f}s] {msg}", file=sys.stderr, flush=True)


def _latency(fn, frames, starts, warmup):
    """Median and 99th percentile of ``fn(frame)`` in ms; ``starts`` marks new sequences."""
    for x in frames[:warmup]:
        fn(x, False)
    times = []
    for x, new in zip(frames, starts):
        t0 = time.perf_counter()
        fn(x, new)
        times.append(time.perf_counter() - t0)
    ms = 1e3 * np.asarray(times)
    return {"p50": float(np.median(ms)), "p99": float(np.percentile(ms, 99))}


def _best_time(fn, repeats):
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _streamer(model, sequence_model):
    if sequence_model:
        stream = model.stream()

        def update(x, new):
            if new:
                stream.reset()
            stream.update(x)

        return update
    return lambda x, new: model.predict(x[None])


def run(quick=False, random_state=0, trees=(10, 20, 30, 50)):
    data = load_paper_splits(random_state=random_state)
    c, t = data.correction, data.tagging
    n_frames = 300 if quick else 2000
    repeats = 2 if quick else 3
    frames_c, starts_c = c.X_test[:n_frames], np.r_[True, np.diff(c.groups_test[:n_frames]) != 0]
    frames_t, starts_t = t.X_test[:n_frames], np.r_[True, np.diff(t.groups_test[:n_frames]) != 0]
    out = {"stream_ms": {}, "batch_fps": {}, "sklearn_single_frame_ms": {}, "sklearn_batch_fps": {},
           "stream_speedup_vs_sklearn": {}, "batch_ratio_vs_sklearn": {}}
    features = SkeletonNormalizer().fit(c.X_train)
    F_train, F_test = features.transform(c.X_train), features.transform(c.X_test)
    scale = skpose.skeleton_scale(c.X_train)
    D = (c.y_train - c.X_train[:, :60]) / scale[:, None]
    for T in trees:
        key = str(T)
        rfr = OffsetForestRegressor(T, random_state=random_state, n_jobs=1)
        t0 = time.perf_counter()
        rfr.fit(c.X_train, c.y_train)
        fit_ours = time.perf_counter() - t0
        plain = RandomForestRegressor(T, min_samples_leaf=5, max_features=0.5, random_state=random_state, n_jobs=1)
        t0 = time.perf_counter()
        plain.fit(F_train, D)
        fit_plain = time.perf_counter() - t0
        rfrc = CascadeRegressor(OffsetForestRegressor(T, random_state=random_state, n_jobs=1)).fit(c.X_train, c.y_train)
        models = {
            "RFR": (rfr, False, c),
            "RFRC": (rfrc, False, c),
            "RFRT": (TemporalSmoother(rfr, **SKELETON_SMOOTHING).fit(c.X_train, c.y_train, groups=c.groups_train), True, c),
            "RFRCT": (TemporalSmoother(rfrc, **SKELETON_SMOOTHING).fit(c.X_train, c.y_train, groups=c.groups_train), True, c),
            "RFRT (tags)": (TemporalSmoother(baselines.rfr_tagger(T, random_state=random_state), **TAG_SMOOTHING)
                            .fit(t.X_train, t.tags_train, groups=t.groups_train), True, t),
        }
        for name, (model, seq, part) in models.items():
            frames, starts = (frames_c, starts_c) if part is c else (frames_t, starts_t)
            out["stream_ms"].setdefault(name, {})[key] = _latency(_streamer(model, seq), frames, starts, 50)
            if seq:
                call = lambda m=model, p=part: m.predict(p.X_test, groups=p.groups_test)
            else:
                call = lambda m=model, p=part: m.predict(p.X_test)
            out["batch_fps"].setdefault(name, {})[key] = len(part.X_test) / _best_time(call, repeats)
            s = out["stream_ms"][name][key]
            log(f"{T:>2} trees  {name:<12s} stream p50 {s['p50']:.3f} ms  p99 {s['p99']:.3f} ms"
                f"  batch {out['batch_fps'][name][key]:,.0f} fps")
        # scikit-learn's predict of the very forest inside rfr, features precomputed
        forest = rfr.forest_
        sk_single = _latency(lambda x, new: forest.predict(x[None]), F_test[:n_frames], starts_c, 50)
        out["sklearn_single_frame_ms"][key] = sk_single
        out["sklearn_batch_fps"][key] = len(F_test) / _best_time(lambda: forest.predict(F_test), repeats)

        def sklearn_pipeline(X=c.X_test, f=forest, norm=rfr.normalizer_):
            # the same work as RFR.predict, with scikit-learn's predict for the forest
            lam = skpose.skeleton_scale(X)
            return X[:, :60] + lam[:, None] * f.predict(norm.transform(X))

        out.setdefault("sklearn_pipeline_batch_fps", {})[key] = len(c.X_test) / _best_time(sklearn_pipeline, repeats)
        out["stream_speedup_vs_sklearn"][key] = sk_single["p50"] / out["stream_ms"]["RFR"][key]["p50"]
        out["batch_ratio_vs_sklearn"][key] = out["batch_fps"]["RFR"][key] / out["sklearn_batch_fps"][key]
        log(f"{T:>2} trees  sklearn      single {sk_single['p50']:.3f} ms  batch {out['sklearn_batch_fps'][key]:,.0f} fps")
        if T == max(trees):
            out["fit_s"] = {"OffsetForestRegressor": fit_ours, "RandomForestRegressor": fit_plain}
            out["fit_ratio"] = fit_ours / fit_plain
            out["pickle_bytes"] = {"OffsetForestRegressor": len(pickle.dumps(rfr)),
                                   "RandomForestRegressor": len(pickle.dumps(plain))}
            out["size_ratio"] = out["pickle_bytes"]["OffsetForestRegressor"] / out["pickle_bytes"]["RandomForestRegressor"]
    out["config"] = {
        "quick": quick, "trees": list(trees), "stream_frames": n_frames, "batch_frames": int(len(c.X_test)),
        "skeleton_smoothing": SKELETON_SMOOTHING, "tag_smoothing": {k: v for k, v in TAG_SMOOTHING.items()},
        "numba": skpose.show_versions(as_dict=True)["compiled_kernels"], "skpose": skpose.__version__, "sklearn": sklearn.__version__,
        "numpy": np.__version__, "python": platform.python_version(), "machine": platform.platform(),
    }
    out["targets"] = {name: bool(check(out)) for name, check in TARGETS.items()} if 50 in trees else {}
    return out


def markdown(r):
    cfg = r["config"]
    lines = ["# skpose speed (one core)", "",
             f"`python benchmarks/speed.py{' --quick' if cfg['quick'] else ''}` — numba: {cfg['numba']}; "
             f"skpose {cfg['skpose']}, scikit-learn {cfg['sklearn']}, numpy {cfg['numpy']}, {cfg['machine']}.",
             f"Smoothing: skeletons {cfg['skeleton_smoothing']}, tags {cfg['tag_smoothing']}.", "",
             "## Streaming latency per frame (ms, median / 99th percentile)", "",
             "| model | " + " | ".join(f"{T} trees" for T in cfg["trees"]) + " |",
             "|---" * (len(cfg["trees"]) + 1) + "|"]
    for name, row in r["stream_ms"].items():
        lines.append(f"| {name} | " + " | ".join(f"{row[str(T)]['p50']:.3f} / {row[str(T)]['p99']:.3f}" for T in cfg["trees"]) + " |")
    lines.append("| sklearn forest.predict (1 frame) | " + " | ".join(
        f"{r['sklearn_single_frame_ms'][str(T)]['p50']:.3f} / {r['sklearn_single_frame_ms'][str(T)]['p99']:.3f}"
        for T in cfg["trees"]) + " |")
    lines += ["", f"## Batch throughput (frames per second, {cfg['batch_frames']} test frames)", "",
              "| model | " + " | ".join(f"{T} trees" for T in cfg["trees"]) + " |",
              "|---" * (len(cfg["trees"]) + 1) + "|"]
    for name, row in r["batch_fps"].items():
        lines.append(f"| {name} | " + " | ".join(f"{row[str(T)]:,.0f}" for T in cfg["trees"]) + " |")
    lines.append("| sklearn forest.predict (features given) | " + " | ".join(f"{r['sklearn_batch_fps'][str(T)]:,.0f}" for T in cfg["trees"]) + " |")
    lines.append("| H(ST) + sklearn forest.predict + Eq. 6 | " + " | ".join(
        f"{r['sklearn_pipeline_batch_fps'][str(T)]:,.0f}" for T in cfg["trees"]) + " |")
    lines += ["", "## Against scikit-learn", "",
              "| trees | RFR single-frame speed-up | RFR batch ratio |", "|---|---|---|"]
    for T in cfg["trees"]:
        lines.append(f"| {T} | {r['stream_speedup_vs_sklearn'][str(T)]:.1f}x | {r['batch_ratio_vs_sklearn'][str(T)]:.2f}x |")
    if "fit_ratio" in r:
        lines += ["", f"Fit: OffsetForestRegressor {r['fit_s']['OffsetForestRegressor']:.2f} s vs RandomForestRegressor "
                  f"{r['fit_s']['RandomForestRegressor']:.2f} s (ratio {r['fit_ratio']:.2f}). Pickle: "
                  f"{r['pickle_bytes']['OffsetForestRegressor']:,} vs {r['pickle_bytes']['RandomForestRegressor']:,} bytes "
                  f"(ratio {r['size_ratio']:.2f})."]
    if r["targets"]:
        lines += ["", "## Targets", "", "| target | met |", "|---|---|"]
        lines += [f"| {k} | {'yes' if v else 'NO'} |" for k, v in r["targets"].items()]
    return "\n".join(lines) + "\n"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--out", default="results")
    parser.add_argument("--random-state", type=int, default=0)
    args = parser.parse_args(argv)
    with threadpool_limits(1):
        results = run(args.quick, args.random_state)
    return write_results(args.out, "speed", results, markdown)


if __name__ == "__main__":
    main()
