"""Figures and the Markdown report of ``benchmarks/paper.py``, from its results dictionary.

Kept apart from the experiments; the tables can be rebuilt from a saved
``paper.json`` without re-running anything (the figures need the predictions,
which the JSON does not keep)::

    python benchmarks/paper_report.py results/paper.json
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from skpose.metrics import sum_joint_errors


def figures(results, data, out_dir, log):
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        from matplotlib.ticker import MaxNLocator

        from skpose import plotting
    except ImportError:
        log("figures   matplotlib missing: tables only (pip install 'skpose[plot]')")
        return []
    written = []

    def save(fig, name):
        path = out_dir / name
        fig.savefig(path, dpi=110, bbox_inches="tight")
        plt.close(fig)
        written.append(name)

    sk = results["skeleton"]
    paper = results["paper"]
    fig, ax = plt.subplots(figsize=(9, 4.5), layout="constrained")
    _bars(ax, sk["msJE"], paper["skeleton"], "msJE (m)", color="tab:blue", reference="Input")
    ax.set_title("Fig. 6(a): skeleton correction, generated test set")
    save(fig, "fig6a.png")

    # Fig. 6(b): four occluded test frames where RFRC helps most, one row each:
    # GT, then ST, K-SYS and RFRC each over the GT (dashed grey), with their errors
    c = data.correction
    preds = sk["_preds"]
    methods = {"GT": c.y_test, "ST": c.X_test[:, :60], "K-SYS": preds["K-SYS"], "RFRC": preds["RFRC"]}
    errors = {name: sum_joint_errors(c.y_test, rows) for name, rows in methods.items() if name != "GT"}
    gain = errors["ST"] - errors["RFRC"]
    occluded = np.flatnonzero(np.any(c.X_test[:, 60:] < 0.5, axis=1))
    chosen = []
    for i in occluded[np.argsort(gain[occluded])[::-1]]:  # distinct sequences
        if all(c.groups_test[i] != c.groups_test[j] for j in chosen):
            chosen.append(i)
        if len(chosen) == 4:
            break
    colors = {"GT": "black", "ST": "tab:red", "K-SYS": "tab:orange", "RFRC": "tab:blue"}
    fig, axes = plt.subplots(len(chosen), 4, figsize=(9, 3.3 * len(chosen)), squeeze=False, layout="constrained")
    for row, i in enumerate(chosen):
        # confidences of the input on every panel: hollow markers are the joints the tracker inferred
        frames = {name: rows[i] if name == "GT" else np.concatenate([rows[i], c.X_test[i, 60:]])
                  for name, rows in methods.items()}
        plotting.plot_skeletons(frames, overlay="GT", colors=[colors[n] for n in frames], axes=axes[row])
        for ax, name in zip(axes[row], frames):
            ax.set_title(name if name == "GT" else f"{name}: {errors[name][i]:.2f} m")
            ax.xaxis.set_major_locator(MaxNLocator(2, steps=[1, 2, 5, 10]))
            ax.tick_params(labelsize=8)
        frame = i - np.flatnonzero(c.groups_test == c.groups_test[i])[0]
        axes[row, 0].set_ylabel(f"sequence {c.groups_test[i]}, frame {frame}\n{axes[row, 0].get_ylabel()}")
    fig.suptitle("Fig. 6(b): occluded test frames where RFRC helps most (dashed: GT; title: sum of joint "
                 "errors; hollow: inferred joints)", fontsize=10)
    save(fig, "fig6b.png")

    sw = results["skeleton_sweeps"]
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.5), layout="constrained")
    plotting.plot_sweep(axes[0], sw["trees"]["x"], {k: v for k, v in sw["trees"].items() if k != "x" and v},
                        xlabel="number of trees", ylabel="msJE (m)")
    plotting.plot_sweep(axes[1], sw["leaf_size"]["x"], {k: v for k, v in sw["leaf_size"].items() if k != "x" and v},
                        xlabel="leaf size", ylabel="msJE (m)")
    fig.suptitle("Fig. 7: training parameters, skeleton correction")
    save(fig, "fig7.png")

    tg = results["tag"]
    fig, ax = plt.subplots(figsize=(8, 4), layout="constrained")
    _bars(ax, tg["rms"], paper["tag"], "tag RMS", color="tab:green")
    ax.set_title("Fig. 8(a): tag prediction, generated test set")
    save(fig, "fig8a.png")

    ts = results["tag_training_size"]
    fig, ax = plt.subplots(figsize=(5, 3.5), layout="constrained")
    plotting.plot_sweep(
        ax, ts["train_folds"], {k: [v["mean"] for v in ts[k]] for k in ("RFRT", "K-SYS")},
        xlabel="training folds N_t (of 10)", ylabel="tag RMS",
        yerr={k: [v["std"] for v in ts[k]] for k in ("RFRT", "K-SYS")},
    )
    ax.set_title("Fig. 8(b): training set size (10 trees)")
    save(fig, "fig8b.png")

    yte, gte = tg["_test"]
    seqs = [s for s in dict.fromkeys(gte)][:3]
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6), layout="constrained")
    for ax, s in zip(axes, seqs):
        rows = gte == s
        plotting.plot_tag_curves(ax, {
            "annotated": yte[rows], "K-SYS": tg["_preds"]["K-SYS"][rows],
            "RFR": tg["_preds"]["RFR"][rows], "RFRT": tg["_preds"]["RFRT"][rows],
        })
        ax.set_title(f"sequence {s}")
    fig.suptitle("Fig. 8(c): tag curves of three test sequences")
    save(fig, "fig8c.png")

    sw = results["tag_sweeps"]
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.5), layout="constrained")
    plotting.plot_sweep(axes[0], sw["trees"]["x"], {k: sw["trees"][k] for k in ("RFR", "RFRT")},
                        xlabel="number of trees", ylabel="tag RMS")
    plotting.plot_sweep(axes[1], sw["leaf_size"]["x"], {k: sw["leaf_size"][k] for k in ("RFR", "RFRT")},
                        xlabel="leaf size", ylabel="tag RMS")
    fig.suptitle("Fig. 9: training parameters, tag prediction")
    save(fig, "fig9.png")
    log(f"figures   wrote {', '.join(written)}")
    return written


def _bars(ax, scores, paper, xlabel, *, color, reference=None):
    """Horizontal bars of ``scores``, the paper's value of each method as a black tick, and
    a dashed line at ``scores[reference]`` (the input), so that a bar is read against both."""
    names = list(scores)[::-1]
    y = np.arange(len(names))
    ax.barh(y, [scores[n] for n in names], color=color, label="skpose, generated data")
    ax.set_yticks(y, names)
    known = [(k, paper[n]) for k, n in enumerate(names) if paper.get(n) is not None]
    if known:
        ax.plot([v for _, v in known], [k for k, _ in known], linestyle="none", marker="|", markersize=14,
                markeredgewidth=2.5, color="black", label="paper (its own data)")
    if reference is not None:
        ax.axvline(scores[reference], color="0.3", linestyle="--", linewidth=1,
                   label=f"{reference} ({scores[reference]:.3f})")
    ax.set_xlabel(xlabel)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)


def _fmt(v, digits=4):
    return "—" if v is None else f"{v:.{digits}f}"


def markdown(results):
    paper = results["paper"]
    cfg = results["config"]
    lines = [
        "# skpose: the paper's experiments on generated data",
        "",
        f"Command: `python benchmarks/paper.py{' --quick' if cfg['quick'] else ''} --random-state {cfg['random_state']}`"
        f" — skpose {cfg['skpose']}, scikit-learn {cfg['sklearn']}, numpy {cfg['numpy']}, Python {cfg['python']},"
        f" {cfg['machine']}; {results['elapsed_s'] / 60:.1f} min.",
        "",
        "Data: `skpose.datasets.load_paper_splits` (generated swings, simulated Kinect v1 input; train and test"
        " golfers differ). The paper's numbers are from its own (unpublished) data: compare the ratios.",
        "",
        "## Fig. 6(a): skeleton correction (msJE, metres, test set)",
        "",
        "| method | msJE | ratio to input | paper msJE | paper ratio |",
        "|---|---|---|---|---|",
    ]
    sk = results["skeleton"]
    base, pbase = sk["msJE"]["Input"], paper["skeleton"]["Input"]
    for name, v in sk["msJE"].items():
        p = paper["skeleton"].get(name)
        lines.append(f"| {name} | {v:.4f} | {v / base:.3f} | {_fmt(p)} | {'—' if p is None else f'{p / pbase:.3f}'} |")
    lines += ["", "Chosen by hold-out grid search (bandwidth in normalised units, alpha):", ""]
    for name, t in sk["tuning"].items():
        lines.append(f"- {name}: bandwidth = {t['chosen']['bandwidth']}, alpha = {t['chosen']['alpha']}")
    lines += ["", "Time of each fit on the training set (seconds; a smoother around a frozen model refits nothing:"
              " its set-up, the frozen model's own fit and the parameter search are listed apart) and of"
              " predicting the test set (ms per frame, whole batch):", "",
              "| method | fit | frozen model's fit | parameter search | predict (ms/frame) |", "|---|---|---|---|---|"]
    for name, t in sk.get("timing", {}).items():
        base = f"{t['base_fit_s']:.1f} ({t['frozen_base']})" if "base_fit_s" in t else "—"
        search = f"{t['tuning_s']:.1f}" if "tuning_s" in t else "—"
        lines.append(f"| {name} | {t['fit_s']:.1f} | {base} | {search} | {t['predict_ms_per_frame']:.3f} |")
    lines += ["", "Error reduction against the input on inferred (occluded) and tracked joints"
              " (paper: 44 % and 16 % with and without occlusion):", "",
              "| model | inferred joints | tracked joints | share of joints inferred |", "|---|---|---|---|"]
    for name, occ in sk["occlusion_reduction"].items():
        lines.append(f"| {name} | {100 * occ['with occlusion']:.1f} % | {100 * occ['without occlusion']:.1f} % |"
                     f" {100 * occ['fraction of joints inferred']:.1f} % |")
    sw = results["skeleton_sweeps"]
    lines += ["", "## Fig. 7: msJE against trees and leaf size", ""]
    for key, label in (("trees", "trees"), ("leaf_size", "leaf size")):
        names = [n for n in ("RFR", "RFRC") if sw[key][n]]
        lines += [f"| {label} | " + " | ".join(names) + " |", "|---" * (len(names) + 1) + "|"]
        lines += [f"| {x} | " + " | ".join(f"{sw[key][n][i]:.4f}" for n in names) + " |"
                  for i, x in enumerate(sw[key]["x"])]
        lines.append("")
    cov = results["exemplar_coverage"]
    lines += ["## K-SYS against training coverage (msJE; separate generated test set)", "",
              f"Input msJE {cov['Input']:.4f}.", "", "| training swings | frames | K-SYS | RFR |", "|---|---|---|---|"]
    lines += [f"| {n} | {f} | {k:.4f} | {r:.4f} |" for n, f, k, r in
              zip(cov["train_sequences"], cov["train_frames"], cov["K-SYS"], cov["RFR"])]
    lines.append("")
    tg = results["tag"]
    kb, pkb = tg["rms"]["K-SYS"], paper["tag"]["K-SYS"]
    lines += ["", "## Fig. 8(a): tag prediction (RMS, test set)", "",
              "| method | RMS | ratio to K-SYS | paper RMS | paper ratio |", "|---|---|---|---|---|"]
    for name, v in tg["rms"].items():
        p = paper["tag"].get(name)
        lines.append(f"| {name} | {v:.4f} | {v / kb:.3f} | {_fmt(p)} | {'—' if p is None else f'{p / pkb:.3f}'} |")
    ch = tg["tuning"]["RFRT"]["chosen"]
    lines += ["", f"RFRT: bandwidth = {ch['bandwidth']}, alpha = {ch['alpha']} (hold-out grid search).", ""]
    ts = results["tag_training_size"]
    lines += ["## Fig. 8(b): training on N_t of 10 folds (10 trees, mean ± std)", "",
              "| N_t | RFRT | K-SYS |", "|---|---|---|"]
    for n, a, b in zip(ts["train_folds"], ts["RFRT"], ts["K-SYS"]):
        lines.append(f"| {n} | {a['mean']:.4f} ± {a['std']:.4f} | {b['mean']:.4f} ± {b['std']:.4f} |")
    sw = results["tag_sweeps"]
    lines += ["", "## Fig. 9: tag RMS against trees and leaf size", "", "| trees | RFR | RFRT |", "|---|---|---|"]
    lines += [f"| {x} | {a:.4f} | {b:.4f} |" for x, a, b in zip(sw["trees"]["x"], sw["trees"]["RFR"], sw["trees"]["RFRT"])]
    lines += ["", "| leaf size | RFR | RFRT |", "|---|---|---|"]
    lines += [f"| {x} | {a:.4f} | {b:.4f} |" for x, a, b in
              zip(sw["leaf_size"]["x"], sw["leaf_size"]["RFR"], sw["leaf_size"]["RFRT"])]
    th = results["throw"]
    lines += ["", "## Sec. 4.2.2: football throw (tag RMS)", "", "| method | RMS | paper |", "|---|---|---|",
              f"| RFRT | {th['RFRT']:.4f} | 0.0791 |", f"| K-SYS | {th['K-SYS']:.4f} | 0.0883 |",
              f"| RFR | {th['RFR']:.4f} | — |"]
    rt = results["runtime_ms_per_frame"]
    lines += ["", "## Table 1: milliseconds per frame (one frame at a time, one core)", "",
              "| trees | RFR skeleton | paper (Xbox) | RFRT tags | paper (Xbox) |", "|---|---|---|---|---|"]
    for T in rt["RFR (skeleton)"]:
        pr = paper["runtime_ms_per_frame"]["RFR (skeleton)"].get(T)
        pt = paper["runtime_ms_per_frame"]["RFRT (tag)"].get(T)
        lines.append(f"| {T} | {rt['RFR (skeleton)'][T]:.3f} | {_fmt(pr, 1)} | {rt['RFRT (tag)'][T]:.3f} | {_fmt(pt, 1)} |")
    if results.get("step_s"):
        lines += ["", "## Run time of each step (seconds)", "", "| step | seconds |", "|---|---|"]
        lines += [f"| {name} | {sec:.0f} |" for name, sec in results["step_s"].items()]
    if results.get("figures"):
        lines += ["", "## Figures", ""] + [f"![{f}]({f})" for f in results["figures"]]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    print(markdown(json.loads(Path(sys.argv[1]).read_text())))
