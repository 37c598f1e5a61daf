"""Scaling of OffsetForestRegressor: fit time and memory against training size, locally and on Dask.

    python benchmarks/scale.py              # 10k and 100k frames, growth sweeps (10 min on 2 busy cores)
    python benchmarks/scale.py --quick      # 10k frames, small sweeps (1.5 min)
    python benchmarks/scale.py --million    # adds 1M frames with 2 trees (25 more min, 3.2 GB peak)

Writes ``results/scale.json`` and ``results/scale.md``. Needs the ``dask`` extra
for the cluster column (``pip install -e ".[dask]"``); without it only the
local fits run.

Training sets are generated swings (:func:`skpose.datasets.make_swings`) in
chunks of 50 sequences with their own seeds, so the generator's working
memory stays at one chunk's worth (one call for a million frames would need
about 8 GB), cached as ``.npy`` files and cut to exactly 10k, 100k, 1M frames;
2,000 further frames are the prediction batch. Every size point runs in its
own process; its peak RSS in the fit is Linux's high-water mark (VmHWM),
reset when the fit starts, in the client and in every worker:

* ``local``: ``OffsetForestRegressor(T, n_jobs=-1)``, scikit-learn's threads
  over the machine's cores;
* ``cluster``: the same estimator under ``joblib.parallel_config(backend="dask")``
  on a ``LocalCluster`` of 2 worker processes with 1 thread each (n_jobs is then
  ignored); worker CPU time and peak RSS are read on the workers.

CPU time (all threads, or all workers) is the figure to trust on a shared
machine; wall time includes other users' load. Fewer trees are fitted at the
larger sizes (trees are independent: fit time and sizes per tree are what
scale) -- the table says how many. The sweeps fit with ``n_jobs=1`` in one
process and give the growth exponents b of cost ~ size**b by least squares on
log-log axes, over frames (at fixed trees) and over trees (at fixed frames).
The report ends with 1M frames x 100 trees: per-tree figures of the largest
local point, grown to 1M frames by those exponents where 1M was not run
(labelled so), times 100 trees.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import pickle
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from _output import write_results

CHUNK_SEQUENCES = 50
N_WORKERS = 2
TIMEOUT = "300s"
FULL = {"points": [(10_000, 50), (100_000, 10)], "million": (1_000_000, 2),
        "sweep_frames": ([2_500, 5_000, 10_000, 20_000, 40_000], 10), "sweep_trees": ([5, 10, 20, 40], 10_000)}
QUICK = {"points": [(10_000, 20)], "million": (1_000_000, 2),
         "sweep_frames": ([2_500, 5_000, 10_000], 5), "sweep_trees": ([4, 8, 16], 5_000)}
TARGET = (1_000_000, 100)  # the configuration the docs' memory model is about


def log(msg, start=time.perf_counter()):
    print(f"[{time.perf_counter() - start:7.1f}s] {msg}", file=sys.stderr, flush=True)


def _status_mb(field):
    # /proc/self/status, Linux: VmRSS now, VmHWM its peak. Not ru_maxrss: that survives
    # fork + exec, so a worker process would report its parent's size.
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(field + ":"):
                return int(line.split()[1]) / 1024  # kB
    raise KeyError(field)


def rss_mb():
    return _status_mb("VmRSS")


def peak_rss_mb():
    return _status_mb("VmHWM")


def reset_peak_rss():
    """Start VmHWM afresh from the current RSS (Linux >= 4.0), so the next peak is the fit's."""
    with open("/proc/self/clear_refs", "w") as f:
        f.write("5")


# ----------------------------------------------------------------------------- data
def generate(cache, n_frames, random_state=0):
    """Write ``X.npy``, ``y.npy`` with at least ``n_frames`` rows, 50 sequences at a time."""
    from skpose.datasets import make_swings

    cache.mkdir(parents=True, exist_ok=True)
    meta = cache / "meta.json"
    if meta.exists() and json.loads(meta.read_text())["n_frames"] >= n_frames:
        return json.loads(meta.read_text())
    t0 = time.perf_counter()
    X, y, total, k = [], [], 0, 0
    while total < n_frames:
        chunk = make_swings(n_sequences=CHUNK_SEQUENCES, random_state=random_state * 100_003 + k)
        X.append(chunk.X)
        y.append(chunk.y)
        total += chunk.X.shape[0]
        k += 1
    np.save(cache / "X.npy", np.concatenate(X))
    np.save(cache / "y.npy", np.concatenate(y))
    info = {"n_frames": total, "n_sequences": k * CHUNK_SEQUENCES, "generate_s": time.perf_counter() - t0,
            "frames_per_sequence": total / (k * CHUNK_SEQUENCES)}
    meta.write_text(json.dumps(info))
    return info


PREDICT_FRAMES = 2000


def load(cache, n_frames):
    """The first ``n_frames`` rows as in-memory copies, and the last 2000 rows (never trained on) to predict."""
    X = np.load(cache / "X.npy", mmap_mode="r")
    y = np.load(cache / "y.npy", mmap_mode="r")
    return np.array(X[:n_frames]), np.array(y[:n_frames]), np.array(X[-PREDICT_FRAMES:])


# ----------------------------------------------------------------------------- one model
def leaf_table_bytes(table):
    # the table and the traversal arrays; the forest it points to is counted apart
    return table.values.nbytes + sum(a.nbytes for a in table._stacked) + sum(r.nbytes for r in table._node_rows)


def describe(model, X_predict, repeats=5):
    """Sizes of a fitted OffsetForestRegressor and its batch predict time."""
    trees = [e.tree_ for e in model.forest_.estimators_]
    node_bytes = trees[0].__getstate__()["nodes"].itemsize
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "model.pkl"
        with open(path, "wb") as f:
            pickle.dump(model, f, protocol=pickle.HIGHEST_PROTOCOL)
        disk = path.stat().st_size
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        model.predict(X_predict)
        best = min(best, time.perf_counter() - t0)
    return {
        "leaves_per_tree": float(np.mean([t.n_leaves for t in trees])),
        "nodes_per_tree": float(np.mean([t.node_count for t in trees])),
        "max_depth": int(max(t.max_depth for t in trees)),
        "forest_MB": sum(t.value.nbytes + t.node_count * node_bytes for t in trees) / 1e6,
        "leaf_table_MB": leaf_table_bytes(model.leaf_table_) / 1e6,
        "disk_MB": disk / 1e6,
        "predict_us_per_frame": 1e6 * best / X_predict.shape[0],
    }


def _worker_stats():
    return {"cpu_s": time.process_time(), "rss_MB": rss_mb(), "peak_rss_MB": peak_rss_mb()}


def _worker_ready():
    import skpose  # noqa: F401  # workers import skpose and scikit-learn before the clock starts

    reset_peak_rss()
    return _worker_stats()


def point(cache, kind, n_frames, n_trees):
    """One size point in this process: load, fit, measure. Returns a dict."""
    import joblib

    from skpose import OffsetForestRegressor

    X, y, X_predict = load(cache, n_frames)
    out = {"kind": kind, "n_frames": n_frames, "n_trees": n_trees, "rss_data_MB": rss_mb()}
    model = OffsetForestRegressor(n_trees, n_jobs=-1, random_state=0)
    if kind == "local":
        reset_peak_rss()
        t0, c0 = time.perf_counter(), time.process_time()
        model.fit(X, y)
        out["fit_s"], out["fit_cpu_s"] = time.perf_counter() - t0, time.process_time() - c0
    else:
        import dask
        from distributed import Client, LocalCluster

        t0 = time.perf_counter()
        with dask.config.set({"distributed.comm.timeouts.connect": TIMEOUT, "distributed.comm.timeouts.tcp": TIMEOUT}):
            cluster = LocalCluster(n_workers=N_WORKERS, threads_per_worker=1, processes=True,
                                   dashboard_address=None, silence_logs=logging.ERROR, memory_limit=0,
                                   scheduler_kwargs={"dashboard_address": ":0"})  # no clash on port 8787
            client = Client(cluster, timeout=TIMEOUT)
            client.wait_for_workers(N_WORKERS, timeout=300)
            before = client.run(_worker_ready)
            out["cluster_start_s"] = time.perf_counter() - t0
            out["rss_data_MB"] = rss_mb()  # the driver's, now with the client
            reset_peak_rss()
            t0, c0 = time.perf_counter(), time.process_time()
            with joblib.parallel_config(backend="dask"):
                model.fit(X, y)
            out["fit_s"], out["driver_cpu_s"] = time.perf_counter() - t0, time.process_time() - c0
            after = client.run(_worker_stats)
            client.close()
            cluster.close()
        out["worker_cpu_s"] = [after[w]["cpu_s"] - before[w]["cpu_s"] for w in sorted(after)]
        out["fit_cpu_s"] = out["driver_cpu_s"] + sum(out["worker_cpu_s"])
        out["worker_peak_rss_MB"] = [after[w]["peak_rss_MB"] for w in sorted(after)]
        out["worker_idle_rss_MB"] = [before[w]["rss_MB"] for w in sorted(before)]
    out["peak_rss_MB"] = peak_rss_mb()
    out["fit_cpu_s_per_tree"] = out["fit_cpu_s"] / n_trees
    model.set_params(n_jobs=1)
    out.update(describe(model, X_predict))
    return out


def sweep(cache, frames, trees_at, trees, frames_at):
    """Growth with frames (at ``trees_at`` trees) and with trees (at ``frames_at`` frames), n_jobs=1."""
    from skpose import OffsetForestRegressor

    X_all, y_all, X_predict = load(cache, max(max(frames), frames_at))
    rows = []
    for axis, configs in (("frames", [(n, trees_at) for n in frames]), ("trees", [(frames_at, T) for T in trees])):
        for n, T in configs:
            c0 = time.process_time()
            model = OffsetForestRegressor(T, n_jobs=1, random_state=0).fit(X_all[:n], y_all[:n])
            row = {"axis": axis, "n_frames": n, "n_trees": T, "fit_cpu_s": time.process_time() - c0}
            row.update(describe(model, X_predict))
            rows.append(row)
            log(f"sweep {axis}: {n:>7,} frames {T:>3} trees  fit {row['fit_cpu_s']:6.2f} s CPU  "
                f"leaf table {row['leaf_table_MB']:6.2f} MB  predict {row['predict_us_per_frame']:5.2f} us/frame")
    return rows


# ----------------------------------------------------------------------------- analysis
COSTS = ("fit_cpu_s", "predict_us_per_frame", "leaf_table_MB", "forest_MB", "disk_MB", "leaves_per_tree")


def exponents(rows):
    """b of cost ~ size**b (least squares on log-log), per axis and cost."""
    out = {}
    for axis, size in (("frames", "n_frames"), ("trees", "n_trees")):
        sel = [r for r in rows if r["axis"] == axis]
        x = np.log([r[size] for r in sel])
        out[axis] = {c: float(np.polyfit(x, np.log([r[c] for r in sel]), 1)[0]) for c in COSTS}
    return out


def points_exponent(points):
    """b of fit CPU per tree ~ frames**b over the local size points (None with fewer than two)."""
    local = [p for p in points if p["kind"] == "local"]
    if len(local) < 2:
        return None
    x = np.log([p["n_frames"] for p in local])
    return float(np.polyfit(x, np.log([p["fit_cpu_s_per_tree"] for p in local]), 1)[0])


def extrapolate(points, growth, target=TARGET):
    """The target (frames, trees) from the largest measured local point, by the measured exponents.

    Sizes and fit time are per tree times trees (trees are independent); the
    per-tree figures grow with frames by the frames exponents -- for the fit
    time the one over the size points when there are two, as the sweeps span
    small sizes only. Worker memory: the largest cluster point's part above
    idle grows linearly with frames.
    """
    n, T = target
    local = max((p for p in points if p["kind"] == "local"), key=lambda p: p["n_frames"])
    f = n / local["n_frames"]
    g = growth["frames"]
    b_fit = points_exponent(points)
    b_fit, b_from = (g["fit_cpu_s"], "the frames sweep") if b_fit is None else (b_fit, "the size points")
    per_tree = {k: local[k] * f ** g[k] for k in ("leaf_table_MB", "forest_MB", "disk_MB")}
    per_tree = {k: v / local["n_trees"] for k, v in per_tree.items()}
    est = {
        "from": {"n_frames": local["n_frames"], "n_trees": local["n_trees"]},
        "n_frames": n, "n_trees": T, "fit_exponent": b_fit, "fit_exponent_from": b_from,
        "fit_cpu_s_per_tree": local["fit_cpu_s_per_tree"] * f ** b_fit,
        "leaves_per_tree": local["leaves_per_tree"] * f ** g["leaves_per_tree"],
        **{k: v * T for k, v in per_tree.items()},
        # X (80 float64 columns) and y (60) of the training set, on the driver
        "training_data_MB": n * (80 + 60) * 8 / 1e6,
    }
    est["fit_cpu_h"] = est["fit_cpu_s_per_tree"] * T / 3600
    clusters = [p for p in points if p["kind"] == "cluster"]
    if clusters:
        c = max(clusters, key=lambda p: p["n_frames"])
        grown = [(peak - idle) * n / c["n_frames"] for peak, idle in zip(c["worker_peak_rss_MB"], c["worker_idle_rss_MB"])]
        est["worker_peak_rss_MB_above_idle"] = max(grown)
        est["worker_from"] = {"n_frames": c["n_frames"], "n_trees": c["n_trees"]}
    return est


# ----------------------------------------------------------------------------- report
def markdown(r):
    cfg = r["config"]
    cmd = "python benchmarks/scale.py" + (" --quick" if cfg["quick"] else "") + (" --million" if cfg["million"] else "")
    lines = [
        "# skpose scaling: OffsetForestRegressor against training size", "",
        f"`{cmd}` — {cfg['n_cpus']} CPUs, load average {cfg['load_before']} before the run; skpose {cfg['skpose']}, "
        f"scikit-learn {cfg['sklearn']}, dask {cfg['dask']}, numpy {cfg['numpy']}, {cfg['machine']}. "
        f"Generated swings, {cfg['frames_per_sequence']:.1f} frames per sequence. Forest: "
        "`OffsetForestRegressor(T, min_samples_leaf=5, max_features=0.5)`; local = threads "
        f"(`n_jobs=-1`), cluster = `LocalCluster({N_WORKERS} processes x 1 thread)` through "
        "`joblib.parallel_config(backend='dask')`. CPU time counts all threads / workers; wall time "
        "includes other users of the machine.", "",
        "## Fit time and memory against training size", "",
        "| frames | trees | where | fit wall (s) | fit CPU (s) | CPU per tree (s) | driver RSS before fit (MB) "
        "| driver peak in fit (MB) | worker RSS before fit (MB) | worker peak in fit (MB) | forest_ RAM (MB) "
        "| leaf table (MB) | on disk (MB) |",
        "|---" * 13 + "|",
    ]
    for p in r["points"]:
        idle, peak = ("/".join(f"{v:,.0f}" for v in p[k]) if p["kind"] == "cluster" else "—"
                      for k in ("worker_idle_rss_MB", "worker_peak_rss_MB"))
        lines.append(
            f"| {p['n_frames']:,} | {p['n_trees']} | {p['kind']} | {p['fit_s']:.1f} | {p['fit_cpu_s']:.1f} | "
            f"{p['fit_cpu_s_per_tree']:.2f} | {p['rss_data_MB']:,.0f} | {p['peak_rss_MB']:,.0f} | {idle} | {peak} | "
            f"{p['forest_MB']:.1f} | {p['leaf_table_MB']:.1f} | {p['disk_MB']:.1f} |")
    clusters = [p for p in r["points"] if p["kind"] == "cluster"]
    if clusters:
        lines += ["", "Cluster start-up (2 worker processes, skpose imported on them), not in the fit time: "
                  + ", ".join(f"{p['cluster_start_s']:.1f} s" for p in clusters) + ". Worker figures are per "
                  "worker process (2); the driver's include the training data X, y and the client."]
    lines += ["", f"## Growth with frames ({r['sweep'][0]['n_trees']} trees) and trees "
              f"({[s for s in r['sweep'] if s['axis'] == 'trees'][0]['n_frames']:,} frames), n_jobs=1", "",
              "| axis | frames | trees | fit CPU (s) | predict (µs/frame, batch 2000) | leaves/tree | depth "
              "| leaf table (MB) | forest_ RAM (MB) | on disk (MB) |", "|---" * 10 + "|"]
    for s in r["sweep"]:
        lines.append(f"| {s['axis']} | {s['n_frames']:,} | {s['n_trees']} | {s['fit_cpu_s']:.2f} | "
                     f"{s['predict_us_per_frame']:.2f} | {s['leaves_per_tree']:,.0f} | {s['max_depth']} | "
                     f"{s['leaf_table_MB']:.2f} | {s['forest_MB']:.2f} | {s['disk_MB']:.2f} |")
    g = r["growth"]
    lines += ["", "Fitted exponents b of cost ∝ size^b:", "", "| cost | with frames | with trees |", "|---|---|---|"]
    for c in COSTS:
        lines.append(f"| {c} | {g['frames'][c]:.2f} | {g['trees'][c]:.2f} |")
    b = points_exponent(r["points"])
    if b is not None:
        sizes = ", ".join(f"{p['n_frames']:,}" for p in r["points"] if p["kind"] == "local")
        lines += ["", f"Fit CPU per tree over the size points ({sizes} frames, local): exponent {b:.2f}."]
    e = r["extrapolated"]
    src = e["from"]
    how = ("frames measured, trees scaled linearly" if src["n_frames"] == e["n_frames"]
           else "not run: extrapolated by the exponents above")
    lines += ["", f"## {e['n_frames']:,} frames x {e['n_trees']} trees ({how})", "",
              f"From the local point of {src['n_frames']:,} frames and {src['n_trees']} trees; per-tree figures "
              "grow with frames by the exponents, totals are per tree times trees (trees are independent):", "",
              f"* fit: {e['fit_cpu_s_per_tree']:.0f} s CPU per tree (exponent {e['fit_exponent']:.2f}, from "
              f"{e['fit_exponent_from']}), {e['fit_cpu_h']:.1f} CPU-hours in all "
              f"({e['fit_cpu_h'] / 2:.1f} h on 2 cores, {60 * e['fit_cpu_h'] / 50:.0f} min on 50 worker cores);",
              f"* leaves per tree {e['leaves_per_tree']:,.0f}; forest_ in RAM {e['forest_MB'] / 1e3:.1f} GB, "
              f"leaf table {e['leaf_table_MB'] / 1e3:.1f} GB, on disk {e['disk_MB'] / 1e3:.1f} GB;",
              f"* training data X and y on the driver: {e['training_data_MB'] / 1e3:.2f} GB."]
    if "worker_peak_rss_MB_above_idle" in e:
        w = e["worker_from"]
        lines.append(f"* per worker, above its idle RSS: {e['worker_peak_rss_MB_above_idle'] / 1e3:.1f} GB (the "
                     f"{w['n_frames']:,}-frame cluster point with {w['n_trees']} trees, scaled linearly with frames), "
                     "plus the trees it is building.")
    lines += ["", f"Run time: {r['run_s'] / 60:.1f} min."]
    return "\n".join(lines) + "\n"


# ----------------------------------------------------------------------------- driver
def child(args_list):
    """Run this script in a fresh process for one measurement; its last stdout line is JSON."""
    cmd = [sys.executable, __file__, *map(str, args_list)]
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        sys.stderr.write(done.stderr)
        raise RuntimeError(f"{' '.join(cmd)} failed with exit code {done.returncode}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def _version(name):
    from importlib.metadata import version

    return version(name)


def has_dask():
    try:
        import dask  # noqa: F401
        import distributed  # noqa: F401
    except ImportError:
        return False
    return True


def run(quick=False, million=False, cache=None, cluster=True):
    import sklearn

    import skpose

    t_start = time.perf_counter()
    plan = QUICK if quick else FULL
    points = list(plan["points"]) + ([plan["million"]] if million else [])
    kinds = ["local"] + (["cluster"] if cluster else [])
    sweep_frames, sweep_trees_at = plan["sweep_frames"]
    sweep_trees, sweep_frames_at = plan["sweep_trees"]
    largest = max(max(n for n, _ in points), max(sweep_frames), sweep_frames_at)
    info = child(["--generate", cache, largest + PREDICT_FRAMES])
    log(f"data: {info['n_frames']:,} frames in {info['n_sequences']} sequences ({info['generate_s']:.0f} s to generate)")
    results = []
    for n, T in points:
        for kind in kinds:
            p = child(["--point", cache, kind, n, T])
            results.append(p)
            log(f"{kind:>7}: {n:>9,} frames {T:>3} trees  fit {p['fit_s']:7.1f} s wall {p['fit_cpu_s']:7.1f} s CPU  "
                f"peak RSS {p['peak_rss_MB']:,.0f} MB  on disk {p['disk_MB']:.1f} MB")
    rows = child(["--sweep", cache, ",".join(map(str, sweep_frames)), sweep_trees_at,
                  ",".join(map(str, sweep_trees)), sweep_frames_at])
    growth = exponents(rows)
    return {
        "points": results,
        "sweep": rows,
        "growth": growth,
        "extrapolated": extrapolate(results, growth),
        "run_s": time.perf_counter() - t_start,
        "config": {
            "quick": quick, "million": million, "n_cpus": os.cpu_count(), "load_before": LOAD_BEFORE,
            "frames_per_sequence": info["frames_per_sequence"], "generate_s": info["generate_s"],
            "skpose": skpose.__version__, "sklearn": sklearn.__version__, "numpy": np.__version__,
            "dask": _version("dask") if cluster else None,
            "python": platform.python_version(), "machine": platform.platform(),
        },
    }


LOAD_BEFORE = ", ".join(f"{v:.1f}" for v in os.getloadavg())


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    # the three child modes: print one JSON line
    if argv and argv[0] == "--generate":
        print(json.dumps(generate(Path(argv[1]), int(argv[2]))))
        return None
    if argv and argv[0] == "--point":
        print(json.dumps(point(Path(argv[1]), argv[2], int(argv[3]), int(argv[4]))))
        return None
    if argv and argv[0] == "--sweep":
        frames = [int(v) for v in argv[2].split(",")]
        trees = [int(v) for v in argv[4].split(",")]
        print(json.dumps(sweep(Path(argv[1]), frames, int(argv[3]), trees, int(argv[5]))))
        return None
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="10k frames only and small sweeps")
    parser.add_argument("--million", action="store_true", help="add the 1M-frame point (2 trees)")
    parser.add_argument("--no-cluster", action="store_true", help="local fits only")
    parser.add_argument("--cache", default=None, help="directory for the generated data (default: a temporary one)")
    parser.add_argument("--out", default="results")
    args = parser.parse_args(argv)
    cluster = not args.no_cluster and has_dask()
    if not cluster and not args.no_cluster:
        log("dask/distributed not installed: local fits only (pip install -e '.[dask]')")
    with tempfile.TemporaryDirectory(prefix="skpose_scale_") as tmp:
        results = run(args.quick, args.million, str(Path(args.cache or tmp)), cluster)
    return write_results(args.out, "scale", results, markdown)


if __name__ == "__main__":
    main()
