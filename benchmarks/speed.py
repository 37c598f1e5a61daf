"""Speed of skpose on one core: start-up, streaming latency, batch throughput, ONNX, fit and size.

    python benchmarks/speed.py            # writes results/speed.json and results/speed.md
    python benchmarks/speed.py --quick    # fewer frames, repeats and processes

Every model runs with ``n_jobs=1`` and BLAS limited to one thread. Streaming
latency is ``stream().update(frame)`` for the smoothers and ``predict`` of a
single frame for the per-frame models, after a warm-up, over consecutive
frames of test sequences. scikit-learn's own ``predict`` of the very same
forest (extra-trees on bootstrap samples, the default) is measured in the same run as the reference, batch
against batch in turns.

Start-up is measured in new processes, as an application starts: ``import
skpose`` against ``import sklearn.ensemble``, and the cold start of
``benchmarks/cold_start.py`` (import, load a saved RFRCT-50, correct two
frames) with numba (its cache warmed by one run first) against
``SKPOSE_DISABLE_NUMBA=1``, the two in turns; wall and CPU time (user + system)
of each child process, medians and the median of the pairwise ratios.
"""

from __future__ import annotations

import argparse
import json
import os
import pickle
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import sklearn
from sklearn.base import clone
from threadpoolctl import threadpool_limits

import skpose
from skpose import CascadeRegressor, OffsetForestRegressor, TemporalSmoother, baselines
from skpose.datasets import load_paper_splits

from _output import write_results

# Parameters the hold-out grid search of benchmarks/paper.py picks on this data.
SKELETON_SMOOTHING = {"bandwidth": 1.0, "alpha": 0.5}
TAG_SMOOTHING = {"bandwidth": 1.0, "alpha": 0.3, "bounds": (0.0, 1.0)}
TARGETS = {
    "stream RFRCT-50 p50 <= 0.3 ms": lambda r: r["stream_ms"]["RFRCT"]["50"]["p50"] <= 0.3,
    "stream RFRCT-50 p99 <= 1 ms": lambda r: r["stream_ms"]["RFRCT"]["50"]["p99"] <= 1.0,
    "stream RFR-50 >= 10x faster than sklearn single frame": lambda r: r["stream_speedup_vs_sklearn"]["50"] >= 10,
    "batch RFR-50 time <= 1.0x sklearn predict (features given)": lambda r: r["batch_time_ratio_vs_sklearn"]["50"] <= 1.0,
    "batch RFRCT-50 >= 20,000 fps": lambda r: r["batch_fps"]["RFRCT"]["50"] >= 20000,
    "fit overhead <= 1.2x plain forest": lambda r: r["fit_ratio"] <= 1.2,
    "pickled size <= 1.0x plain forest": lambda r: r["size_ratio"] <= 1.0,
    "import skpose <= import sklearn.ensemble + 0.15 s (CPU)": lambda r: r["import"]["extra_s"]["cpu"] <= 0.15,
    "import skpose <= import sklearn.ensemble + 0.15 s (wall)": lambda r: r["import"]["extra_s"]["wall"] <= 0.15,
    "cold start with numba <= 1.2x without (wall)": lambda r: r["cold_start"]["ratio"]["wall"] <= 1.2,
    "cold start with numba <= 1.2x without (CPU)": lambda r: r["cold_start"]["ratio"]["cpu"] <= 1.2,
    "ONNX parity with predict <= 1e-4 m": lambda r: max(m["max_abs_diff"] for m in r["onnx"].values()) <= 1e-4,
}
HERE = Path(__file__).resolve().parent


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


def _child(args, env=None):
    """Wall and CPU (user + system) seconds of one new Python process."""
    before = os.times()
    t0 = time.perf_counter()
    subprocess.run([sys.executable, *args], check=True, env=env, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    after = os.times()
    return wall, (after.children_user - before.children_user) + (after.children_system - before.children_system)


def _pairs(a, b, n, env_a=None, env_b=None):
    """A and B in turns, n times each after one warm-up of each: medians and pairwise ratios."""
    _child(a, env_a), _child(b, env_b)
    runs = [(_child(a, env_a), _child(b, env_b)) for _ in range(n)]
    out = {"n_pairs": n}
    for k, key in enumerate(("wall", "cpu")):
        A, B = np.array([r[0][k] for r in runs]), np.array([r[1][k] for r in runs])
        out.setdefault("a_s", {})[key] = float(np.median(A))
        out.setdefault("b_s", {})[key] = float(np.median(B))
        out.setdefault("ratio", {})[key] = float(np.median(A / B))
        out.setdefault("difference_s", {})[key] = float(np.median(A - B))
        out.setdefault("ratio_range", {})[key] = [float(np.min(A / B)), float(np.max(A / B))]
    return out


def _env(**changes):
    env = {**os.environ, **changes}
    return {k: v for k, v in env.items() if v is not None}


def import_time(n):
    """``import skpose`` against ``import sklearn.ensemble`` (what skpose needs), new processes."""
    out = _pairs(["-c", "import skpose"], ["-c", "import sklearn.ensemble"], n)
    out["extra_s"] = out.pop("difference_s")
    return out


def cold_start(model, frames, n):
    """A new process imports skpose, joblib-loads ``model`` and corrects two frames."""
    import joblib

    with tempfile.TemporaryDirectory() as tmp:
        path, rows = os.path.join(tmp, "rfrct50.joblib"), os.path.join(tmp, "frames.npy")
        joblib.dump(model, path)
        np.save(rows, frames[:10])
        args = [str(HERE / "cold_start.py"), path, rows]
        numba_env, numpy_env = _env(SKPOSE_DISABLE_NUMBA=None), _env(SKPOSE_DISABLE_NUMBA="1")
        _child(args, numba_env)  # numba's first-ever run compiles and caches the kernels
        out = _pairs(args, args, n, numba_env, numpy_env)
        # where the time goes, in one more process of each (wall and CPU seconds of each phase)
        out["phases"] = {
            name: json.loads(subprocess.run([sys.executable, *args, "--phases"], env=env, check=True,
                                            capture_output=True, text=True).stdout)
            for name, env in (("with numba", numba_env), ("without numba", numpy_env))
        }
    out["with_numba_s"], out["without_numba_s"] = out.pop("a_s"), out.pop("b_s")
    return out


def model_files(model, frames):
    """Size, save and load time of one model with joblib and with skops (skpose.save / load)."""
    import joblib

    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, save, load in (("joblib", joblib.dump, joblib.load), ("skops", skpose.save, skpose.load)):
            path = os.path.join(tmp, f"model.{name}")
            t0 = time.perf_counter()
            save(model, path)
            t1 = time.perf_counter()
            loaded = load(path)
            t2 = time.perf_counter()
            same = bool(np.array_equal(loaded.predict(frames), model.predict(frames)))
            out[name] = {"bytes": os.path.getsize(path), "save_s": t1 - t0, "load_s": t2 - t1, "identical": same}
    return out


def onnx_export(models, X, frames, starts):
    """Parity of the exported graph with ``predict`` on the test set, and its single-frame latency."""
    import onnxruntime as ort

    from skpose.export import to_onnx

    options = ort.SessionOptions()
    options.intra_op_num_threads = options.inter_op_num_threads = 1
    X32 = X.astype(np.float32)
    out = {}
    for name, model in models.items():
        t0 = time.perf_counter()
        proto = to_onnx(model)
        export_s = time.perf_counter() - t0
        session = ort.InferenceSession(proto.SerializeToString(), options, providers=["CPUExecutionProvider"])
        (pred,) = session.run(None, {"X": X32})
        # the graph takes float32 rows: compare with predict of the same rows
        diff = np.abs(pred.reshape(len(X), -1) - np.asarray(model.predict(X32.astype(np.float64))).reshape(len(X), -1))
        single = _latency(lambda x, new: session.run(None, {"X": x[None].astype(np.float32)}), frames, starts, 50)
        batch_s = _best_time(lambda: session.run(None, {"X": X32}), 3)
        out[name] = {"max_abs_diff": float(diff.max()), "frames_over_1e-4": int(np.sum(diff.max(axis=1) > 1e-4)),
                     "single_frame_ms": single, "batch_fps": len(X) / batch_s, "export_s": export_s,
                     "bytes": len(proto.SerializeToString()), "test_frames": int(len(X))}
        log(f"onnx     {name:<12s} max |diff| {diff.max():.2e}  single frame p50 {single['p50']:.3f} ms"
            f"  p99 {single['p99']:.3f} ms  batch {out[name]['batch_fps']:,.0f} fps")
    return out


def _side_by_side(ours, theirs, repeats):
    """Best times of two batch calls measured in turns, and the median of their pairwise ratio."""
    pairs = []
    for _ in range(repeats):
        pairs.append((_best_time(ours, 1), _best_time(theirs, 1)))
    a, b = np.array(pairs).T
    return float(a.min()), float(b.min()), float(np.median(a / b))


def _streamer(model, sequence_model):
    if sequence_model:
        stream = model.stream()

        def update(x, new):
            if new:
                stream.reset()
            stream.update(x)

        return update
    return lambda x, new: model.predict(x[None])


def _tag_parity(tagger, X_tags):
    """The tagger's parity on its own (tagging) test set, besides the correction rows."""
    import onnxruntime as ort

    from skpose.export import to_onnx

    session = ort.InferenceSession(to_onnx(tagger).SerializeToString(), providers=["CPUExecutionProvider"])
    X32 = X_tags.astype(np.float32)
    (tags,) = session.run(None, {"X": X32})
    return {"max_abs_diff_tag_test_set": float(np.abs(tags[:, 0] - tagger.predict(X32.astype(np.float64))).max())}


def run(quick=False, random_state=0, trees=(10, 20, 30, 50)):
    out_import = import_time(3 if quick else 11)
    log(f"import skpose {out_import['a_s']['wall']:.2f} s, sklearn.ensemble {out_import['b_s']['wall']:.2f} s: "
        f"+{out_import['extra_s']['wall']:.3f} s wall, +{out_import['extra_s']['cpu']:.3f} s CPU")
    data = load_paper_splits(random_state=random_state)
    c, t = data.correction, data.tagging
    n_frames = 300 if quick else 2000
    repeats = 2 if quick else 3
    frames_c, starts_c = c.X_test[:n_frames], np.r_[True, np.diff(c.groups_test[:n_frames]) != 0]
    frames_t, starts_t = t.X_test[:n_frames], np.r_[True, np.diff(t.groups_test[:n_frames]) != 0]
    out = {"stream_ms": {}, "batch_fps": {}, "sklearn_single_frame_ms": {}, "sklearn_batch_fps": {},
           "stream_speedup_vs_sklearn": {}, "batch_ratio_vs_sklearn": {}}
    # what the model learns from: the training rows and their mirror images (mirror=True, the default)
    X_fit = np.vstack([c.X_train, skpose.mirror_skeletons(c.X_train)])
    y_fit = np.vstack([c.y_train, skpose.mirror_skeletons(c.y_train)])
    D = (y_fit - X_fit[:, :60]) / skpose.skeleton_scale(X_fit)[:, None]
    for T in trees:
        key = str(T)
        rfr = OffsetForestRegressor(T, random_state=random_state, n_jobs=1)
        t0 = time.perf_counter()
        rfr.fit(c.X_train, c.y_train)
        fit_ours = time.perf_counter() - t0
        # the model's own features (H(ST) and, by default, the joint pairs), computed beforehand
        F_test, F_fit = rfr.normalizer_.transform(c.X_test), rfr.normalizer_.transform(X_fit)
        # the same scikit-learn forest (ensemble, parameters) on the same features and offsets, unwrapped
        plain = clone(rfr.forest_)
        t0 = time.perf_counter()
        plain.fit(F_fit, D)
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
        ours_s, sk_s, ratio = _side_by_side(lambda: rfr.predict(c.X_test), lambda: forest.predict(F_test),
                                            3 * repeats)
        out["batch_fps"]["RFR"][key] = len(c.X_test) / ours_s
        out["sklearn_batch_fps"][key] = len(F_test) / sk_s
        out.setdefault("batch_time_ratio_vs_sklearn", {})[key] = ratio

        def sklearn_pipeline(X=c.X_test, f=forest, norm=rfr.normalizer_):
            # the same work as RFR.predict, with scikit-learn's predict for the forest
            lam = skpose.skeleton_scale(X)
            return X[:, :60] + lam[:, None] * f.predict(norm.transform(X))

        out.setdefault("sklearn_pipeline_batch_fps", {})[key] = len(c.X_test) / _best_time(sklearn_pipeline, repeats)
        out["stream_speedup_vs_sklearn"][key] = sk_single["p50"] / out["stream_ms"]["RFR"][key]["p50"]
        out["batch_ratio_vs_sklearn"][key] = out["batch_fps"]["RFR"][key] / out["sklearn_batch_fps"][key]
        log(f"{T:>2} trees  sklearn      single {sk_single['p50']:.3f} ms  batch {out['sklearn_batch_fps'][key]:,.0f} fps")
        log(f"{T:>2} trees  batch RFR / sklearn time {ratio:.3f} (median of {3 * repeats} pairs)")
        if T == max(trees):
            rfrct, tagger = models["RFRCT"][0], models["RFRT (tags)"][0].estimator_
            out["model_files_RFRCT"] = model_files(rfrct, c.X_test[:200])
            out["onnx"] = onnx_export({"RFR": rfr, "RFRC": rfrc, "RFR tagger": tagger}, c.X_test, frames_c,
                                      starts_c)
            out["onnx"]["RFR tagger"].update(_tag_parity(tagger, t.X_test))
            out["cold_start"] = cold_start(rfrct, c.X_test, 3 if quick else 11)
            cs = out["cold_start"]
            log(f"cold start (RFRCT-{T}): numba {cs['with_numba_s']['wall']:.2f} s wall, "
                f"{cs['with_numba_s']['cpu']:.2f} s CPU; without {cs['without_numba_s']['wall']:.2f} s, "
                f"{cs['without_numba_s']['cpu']:.2f} s; ratio {cs['ratio']['wall']:.2f} wall, {cs['ratio']['cpu']:.2f} CPU")
            out["plain_forest"] = type(plain).__name__
            out["fit_s"] = {"OffsetForestRegressor": fit_ours, "plain forest": fit_plain}
            out["fit_ratio"] = fit_ours / fit_plain
            out["pickle_bytes"] = {"OffsetForestRegressor": len(pickle.dumps(rfr)),
                                   "plain forest": len(pickle.dumps(plain))}
            out["size_ratio"] = out["pickle_bytes"]["OffsetForestRegressor"] / out["pickle_bytes"]["plain forest"]
    out["import"] = out_import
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
              "Batch time ratio: RFR `predict` (features, lambda, forest, Eq. 6) over scikit-learn's `predict` of the"
              " same forest on precomputed features, measured in turns (median of the pairwise ratios; below 1 is"
              " faster).", "",
              "| trees | RFR single-frame speed-up | RFR batch fps ratio | RFR batch time ratio |", "|---|---|---|---|"]
    for T in cfg["trees"]:
        lines.append(f"| {T} | {r['stream_speedup_vs_sklearn'][str(T)]:.1f}x | {r['batch_ratio_vs_sklearn'][str(T)]:.2f}x"
                     f" | {r['batch_time_ratio_vs_sklearn'][str(T)]:.3f} |")
    imp, cs = r["import"], r.get("cold_start")
    lines += ["", "## Start-up (new processes, medians)", "",
              f"`import skpose` {imp['a_s']['wall']:.3f} s wall / {imp['a_s']['cpu']:.3f} s CPU against "
              f"`import sklearn.ensemble` {imp['b_s']['wall']:.3f} s / {imp['b_s']['cpu']:.3f} s: "
              f"+{imp['extra_s']['wall']:.3f} s wall, +{imp['extra_s']['cpu']:.3f} s CPU ({imp['n_pairs']} pairs)."]
    if cs:
        lines += ["", "Cold start: `python benchmarks/cold_start.py` (import skpose, load RFRCT-50 with joblib, correct"
                  f" two frames), {cs['n_pairs']} pairs after a warm-up:", "",
                  "| | wall (s) | CPU (s) |", "|---|---|---|",
                  f"| with numba (cache warm) | {cs['with_numba_s']['wall']:.3f} | {cs['with_numba_s']['cpu']:.3f} |",
                  f"| SKPOSE_DISABLE_NUMBA=1 | {cs['without_numba_s']['wall']:.3f} | {cs['without_numba_s']['cpu']:.3f} |",
                  f"| ratio (median of pairs) | {cs['ratio']['wall']:.3f} | {cs['ratio']['cpu']:.3f} |",
                  f"| difference (median of pairs) | {cs['difference_s']['wall']:+.3f} | {cs['difference_s']['cpu']:+.3f} |"]
    if r.get("onnx"):
        lines += ["", "## ONNX export (onnxruntime, one thread; parity on the correction test set)", "",
                  "| model | max abs diff vs predict | single frame p50 / p99 (ms) | batch fps | file (MB) |",
                  "|---|---|---|---|---|"]
        for name, o in r["onnx"].items():
            lines.append(f"| {name} | {o['max_abs_diff']:.1e} | {o['single_frame_ms']['p50']:.3f} / "
                         f"{o['single_frame_ms']['p99']:.3f} | {o['batch_fps']:,.0f} | {o['bytes'] / 1e6:.1f} |")
    if r.get("model_files_RFRCT"):
        lines += ["", "## RFRCT-50 model files", "", "| format | MB | save (s) | load (s) | same predictions |",
                  "|---|---|---|---|---|"]
        for name, f in r["model_files_RFRCT"].items():
            lines.append(f"| {name} | {f['bytes'] / 1e6:.1f} | {f['save_s']:.2f} | {f['load_s']:.2f} | {f['identical']} |")
    if "fit_ratio" in r:
        plain = r.get("plain_forest", "the plain forest")
        lines += ["", f"Fit: OffsetForestRegressor {r['fit_s']['OffsetForestRegressor']:.2f} s vs {plain} (same "
                  f"parameters, features and offsets) {r['fit_s']['plain forest']:.2f} s (ratio {r['fit_ratio']:.2f}). "
                  f"Pickle: {r['pickle_bytes']['OffsetForestRegressor']:,} vs {r['pickle_bytes']['plain forest']:,} bytes "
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
