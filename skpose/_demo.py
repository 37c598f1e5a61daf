"""``skpose demo``: the whole path from training data to a corrected file, on generated swings, in seconds.

Writes into one folder: ``training.npz`` (the training set, as ``skpose fit``
reads it), ``model.joblib`` (a small RFRT corrector and tagger, as ``skpose
fit`` writes it), ``recording.csv`` (a new generated take, the tracker's
input), ``recording_corrected.csv`` (what ``skpose correct`` writes for it)
and, with matplotlib, ``demo.png``.
"""

from __future__ import annotations

import time

import numpy as np

__all__ = ["run_demo"]

_TRAIN_SEQUENCES, _TREES, _SEED = 6, 20, 0


def run_demo(out_dir, out):
    """Run the demo, writing into ``out_dir`` and reporting on ``out``; returns the paths written."""
    from ._cli import fit_models
    from ._correct import RecordingWriter, correct_recording
    from ._model_file import load_model, save_model
    from .datasets import make_swings, read_csv, save_training_data, write_csv
    from .metrics import mean_sum_joint_error, tag_rms_error

    start = time.perf_counter()
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = {k: out_dir / v for k, v in (
        ("training", "training.npz"), ("model", "model.joblib"), ("recording", "recording.csv"),
        ("corrected", "recording_corrected.csv"), ("figure", "demo.png"), ("tags_figure", "demo_tags.png"),
    )}  # fmt: skip

    def say(text):
        print(f"[{time.perf_counter() - start:5.1f} s] {text}", file=out, flush=True)

    train = make_swings(n_sequences=_TRAIN_SEQUENCES, random_state=_SEED)
    source = f"generated: make_swings(n_sequences={_TRAIN_SEQUENCES}, random_state={_SEED})"
    save_training_data(paths["training"], train.X, train.y, train.tags, train.groups, source=source)
    say(f"generated {_TRAIN_SEQUENCES} golf swings seen by a simulated Kinect ({len(train.X)} frames) -> {paths['training']}")

    corrector, tagger = fit_models(
        "rfrt", train.X, train.y, train.tags, train.groups, skeleton="kinect20", n_estimators=_TREES, random_state=_SEED
    )
    save_model(paths["model"], corrector, tagger, n_frames=len(train.X), n_sequences=_TRAIN_SEQUENCES,
               source=source, kind="rfrt")  # fmt: skip
    say(f"fitted a corrector and a tagger (RFRT, {_TREES} trees) -> {paths['model']}")

    take = make_swings(n_sequences=1, random_state=_SEED + 100)
    time_s = take.frame / take.frame_rate
    write_csv(paths["recording"], take.X, frame_ids=take.frame, time=time_s)
    recording = read_csv(paths["recording"])
    model = load_model(paths["model"])
    with RecordingWriter(paths["corrected"], "csv", model.skeleton, recording, tags=True) as write:
        correct_recording(model, recording, write)
    corrected = read_csv(paths["corrected"])
    say(f"corrected a new take ({len(take.X)} frames) {paths['recording']} -> {paths['corrected']}")

    before = mean_sum_joint_error(take.y, take.X)
    after = mean_sum_joint_error(take.y, corrected.X)
    say(f"error against the generator's ground truth: {before:.2f} m summed over the 20 joints (input) -> "
        f"{after:.2f} m (corrected); tags within {tag_rms_error(take.tags, corrected.tags):.2f} (RMS) of the truth")  # fmt: skip

    if _figures(paths["figure"], paths["tags_figure"], take, corrected):
        say(f"figures -> {paths['figure']}, {paths['tags_figure']}")
    else:
        say("matplotlib is not installed: no figures (pip install 'skpose[plot]' for them)")
        del paths["figure"], paths["tags_figure"]
    say("next: skpose info " + str(paths["model"]))
    say(f"      skpose correct {paths['recording']} --model {paths['model']} --out {out_dir / 'corrected'}")
    return paths


def _figures(path, tags_path, take, corrected):
    """Ground truth, input and correction at the top of the backswing, and the tags; False without matplotlib."""
    try:
        import matplotlib
    except ImportError:
        return False
    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    from .plotting import plot_skeletons, plot_tag_curves

    i = int(np.argmin(np.abs(take.tags - take.keyframes["top"])))
    fig = plot_skeletons(
        {"ground truth": take.y[i], "tracker input": take.X[i], "corrected": corrected.X[i]},
        overlay="ground truth", view="front", panel_size=(3.2, 3.6),
    )  # fmt: skip
    fig.suptitle(f"frame {i}, top of the backswing")
    fig.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(6, 3))
    plot_tag_curves(ax, {"generated (truth)": take.tags, "predicted": corrected.tags}, frame_rate=take.frame_rate)
    ax.set_title("stage of the swing (tag)")
    fig.savefig(tags_path, dpi=100, bbox_inches="tight")
    plt.close(fig)
    return True
