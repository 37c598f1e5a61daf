"""The ``skpose`` command line: ``demo``, ``fit``, ``correct`` and ``info`` (``docs/guide/command-line.rst``).

Exit status as in standard tools: 0 success, 1 a data error (a bad file,
named with its line), 2 a usage error (argparse's). Messages go to stderr as
``skpose <command>: error: ...``; results and summaries to stdout.
"""

from __future__ import annotations

import argparse
import os
import sys
import textwrap
import time
from pathlib import Path

__all__ = ["main", "build_parser", "ESTIMATORS"]

#: ``--estimator`` choices of ``skpose fit``.
ESTIMATORS = {
    "rfr": "random forest of offsets, per frame (OffsetForestRegressor)",
    "rfrc": "two-layer regression cascade, per frame (CascadeRegressor)",
    "rfrt": "forest + temporal consistency, streamed frame by frame (TemporalSmoother)",
    "rfrct": "cascade + temporal consistency (TemporalSmoother of a CascadeRegressor)",
}
# the correctors that are sequence models: they take groups, and they can hold bone lengths
TEMPORAL = ("rfrt", "rfrct")


class CommandError(Exception):
    """A data error: printed as ``skpose <command>: error: <message>``, exit status 1."""


def _parser(sub, name, help, description, example):
    return sub.add_parser(
        name,
        help=help,
        description=description,
        epilog="example:\n" + textwrap.indent(example.strip(), "  "),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )


def build_parser():
    """The argparse parser of the ``skpose`` command."""
    from .datasets._recordings import READERS, known_formats

    parser = argparse.ArgumentParser(
        prog="skpose",
        description="Correct depth-camera skeletons (Kinect-style trackers) and tag the stage of an action.",
        epilog=textwrap.dedent("""\
            start with:
              skpose demo                       # fit a small model, correct a recording, write files
            then:
              skpose fit --generated 20 --model model.joblib --tags
              skpose correct recording.txt --model model.joblib --out corrected/
              skpose info model.joblib
            'skpose COMMAND --help' describes each command."""),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    from . import __version__

    parser.add_argument("--version", action="version", version=f"skpose {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    demo = _parser(
        sub, "demo", "fit a small model on generated swings and correct a generated recording",
        "Generate golf swings with a simulated Kinect, fit a small corrector and tagger, correct a new\n"
        "generated recording and write everything to OUT: training.npz, model.joblib, recording.csv\n"
        "(the tracker input), recording_corrected.csv and, with matplotlib, demo.png.",
        "skpose demo --out skpose-demo",
    )  # fmt: skip
    demo.add_argument("--out", default="skpose-demo", metavar="DIR", help="folder for the files (default: %(default)s)")

    fit = _parser(
        sub, "fit", "fit a corrector (and a tagger) and save it as a model file",
        "Fit a corrector on training data, DATA.npz holding X (tracker rows), y (ground truth) and\n"
        "optionally tags and groups (see skpose.datasets.save_training_data), or on N generated swings.\n"
        "Estimators:\n" + "\n".join(f"  {k:6s} {v}" for k, v in ESTIMATORS.items()),
        "skpose fit train.npz --model model.joblib --estimator rfrt --tags\n"
        "skpose fit --generated 20 --model model.joblib",
    )  # fmt: skip
    fit.add_argument("data", nargs="?", metavar="DATA.npz", help="training data (.npz)")
    fit.add_argument("--generated", type=_positive_int, metavar="N", help="fit on N generated golf swings instead")
    fit.add_argument(
        "--model", required=True, metavar="OUT.joblib",
        help="model file to write (a name ending in .skops writes a file others can load safely)",
    )
    fit.add_argument("--estimator", choices=sorted(ESTIMATORS), default="rfrt", help="the corrector (default: %(default)s)")
    fit.add_argument("--tags", action="store_true", help="also fit a tagger on the data's tags")
    fit.add_argument("--n-estimators", type=_positive_int, default=50, metavar="T", help="trees a forest (default: %(default)s)")
    fit.add_argument("--random-state", type=int, default=0, metavar="SEED", help="seed (default: %(default)s)")
    fit.add_argument(
        "--bone-lengths", choices=["free", "sequence", "tracker"], default="free",
        help="hold each person's bone lengths (rfrt, rfrct): 'tracker' from the tracker's own steady lengths, "
             "'sequence' from the corrected ones (TemporalSmoother(bone_lengths=...); default: %(default)s)",
    )  # fmt: skip

    correct = _parser(
        sub, "correct", "correct recordings with a model file",
        "Correct every recording with MODEL and write one output file per input into DIR, named like\n"
        "the input. Lost frames (every joint zero or missing) are not corrected: they are written as\n"
        "rows of zeros (tag nan) so that the output has a row for every input row. Temporal models\n"
        "run frame by frame (restarted after lost frames); a progress bar shows on a terminal.\n"
        "Input formats (--reader, else by extension and content):\n" + known_formats(),
        "skpose correct a19_s01_e01_skeleton3D.txt joints_s01_e01.txt --model model.joblib --out corrected/\n"
        "skpose correct take.json --model azure_model.joblib --out corrected/ --format kinect-text",
    )  # fmt: skip
    correct.add_argument("recordings", nargs="+", metavar="RECORDING", help="tracker recordings")
    correct.add_argument("--model", required=True, metavar="MODEL", help="model file (skpose fit)")
    correct.add_argument("--out", required=True, metavar="DIR", help="output folder (created if needed)")
    correct.add_argument("--format", choices=["csv", "kinect-text"], default="csv", help="output format (default: %(default)s)")
    correct.add_argument("--reader", choices=sorted(READERS), help="input format, when not told by the file")
    correct.add_argument("-q", "--quiet", action="store_true", help="no summary line per file")

    info = _parser(
        sub, "info", "describe a model file",
        "Show what a model file holds: the corrector and tagger, their skeleton, the training data\n"
        "and the parameters.",
        "skpose info model.joblib",
    )  # fmt: skip
    info.add_argument("model", metavar="MODEL", help="model file")
    parser.commands = {"demo": demo, "fit": fit, "correct": correct, "info": info}
    return parser


def _positive_int(text):
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"{value} is not positive")
    return value


# ---------------------------------------------------------------- commands


def build_models(kind, *, skeleton="kinect20", tags=False, n_estimators=50, random_state=0, bone_lengths="free"):
    """The unfitted corrector named ``kind`` (:data:`ESTIMATORS`) and, with ``tags``, its tagger."""
    from . import CascadeRegressor, OffsetForestRegressor, TemporalSmoother, baselines

    temporal = kind in TEMPORAL
    if bone_lengths != "free" and not temporal:
        raise ValueError(f"bone lengths are held by the temporal correctors (rfrt, rfrct), not by {kind}.")

    forest = OffsetForestRegressor(n_estimators=n_estimators, random_state=random_state, skeleton=skeleton)
    # out-of-fold layers with shrinkage, the cascade's recommended start (CascadeRegressor docs)
    cascade = CascadeRegressor(forest, n_layers=2, cv=3, learning_rate=0.5)
    base = cascade if kind in ("rfrc", "rfrct") else forest
    corrector = TemporalSmoother(base, bone_lengths=bone_lengths) if temporal else base
    tagger = None
    if tags:
        tagger = baselines.rfr_tagger(n_estimators=n_estimators, random_state=random_state, skeleton=skeleton)
        tagger = TemporalSmoother(tagger, bounds=(0.0, 1.0)) if temporal else tagger
    return corrector, tagger


def fit_models(kind, X, y, tags, groups, *, skeleton, n_estimators=50, random_state=0, bone_lengths="free"):
    """Fit :func:`build_models` on the data; ``tags=None`` fits no tagger."""
    corrector, tagger = build_models(
        kind, skeleton=skeleton, tags=tags is not None, n_estimators=n_estimators, random_state=random_state,
        bone_lengths=bone_lengths,
    )
    sequence = {"groups": groups} if kind in ("rfrc", "rfrt", "rfrct") else {}
    corrector.fit(X, y, **sequence)
    if tagger is not None:
        tagger.fit(X, tags, **({"groups": groups} if kind in TEMPORAL else {}))
    return corrector, tagger


def _fit(args, out):
    from ._model_file import save_model
    from .datasets import load_training_data, make_swings

    if (args.data is None) == (args.generated is None):
        raise _Usage("give training data (DATA.npz) or --generated N, not both" if args.data else
                     "give training data (DATA.npz) or --generated N")  # fmt: skip
    if args.bone_lengths != "free" and args.estimator not in TEMPORAL:
        raise _Usage(f"--bone-lengths {args.bone_lengths} needs a temporal corrector (--estimator rfrt or rfrct)")
    folder = Path(args.model).resolve().parent
    if not folder.is_dir():
        raise CommandError(f"{args.model}: no folder {folder} to write the model file into")
    start = time.perf_counter()
    if args.generated is not None:
        data = make_swings(n_sequences=args.generated, random_state=args.random_state)
        X, y, tags, groups, skeleton = data.X, data.y, data.tags, data.groups, "kinect20"
        source = f"generated: make_swings(n_sequences={args.generated}, random_state={args.random_state})"
        n_sequences = args.generated
    else:
        data = load_training_data(args.data)
        X, y, tags, groups, skeleton = data.X, data.y, data.tags, data.groups, data.skeleton
        source = data.source or os.path.abspath(args.data)
        n_sequences = data.n_sequences
    if args.tags and tags is None:
        raise CommandError(f"{args.data}: --tags needs a 'tags' array in the training data (it has none).")
    try:
        corrector, tagger = fit_models(
            args.estimator, X, y, tags if args.tags else None, groups, skeleton=skeleton,
            n_estimators=args.n_estimators, random_state=args.random_state, bone_lengths=args.bone_lengths,
        )  # fmt: skip
    except ValueError as exc:  # the data, not the command: name the file
        raise CommandError(f"{args.data or 'generated data'}: {exc}") from None
    save_model(args.model, corrector, tagger, n_frames=len(X), n_sequences=int(n_sequences), source=source,
               kind=args.estimator)  # fmt: skip
    what = f"{args.estimator} corrector" + (" and tagger" if tagger is not None else "")
    print(f"fitted the {what} on {len(X)} frames, {n_sequences} sequence(s) of {skeleton} skeletons "
          f"in {time.perf_counter() - start:.1f} s -> {args.model}", file=out)  # fmt: skip


def _model_for(path):
    from ._model_file import load_model

    try:
        return load_model(path)
    except FileNotFoundError:
        raise CommandError(f"{path}: no such model file") from None


def _output_paths(recordings, out_dir, fmt):
    from ._correct import OUTPUT_FORMATS

    paths, seen = [], {}
    for recording in recordings:
        target = out_dir / (Path(recording).stem + OUTPUT_FORMATS[fmt])
        if target in seen:
            raise _Usage(f"{seen[target]} and {recording} would both be written to {target}; correct them separately")
        if target.exists() and target.resolve() == Path(recording).resolve():
            raise _Usage(f"{recording}: the output {target} would overwrite the input; choose another --out")
        seen[target] = recording
        paths.append(target)
    return paths


def _correct(args, out):
    from ._correct import RecordingWriter, correct_recording
    from ._progress import ProgressBar
    from .datasets import read_recording

    out_dir = Path(args.out)
    targets = _output_paths(args.recordings, out_dir, args.format)
    model = _model_for(args.model)
    out_dir.mkdir(parents=True, exist_ok=True)
    tags = model.tagger is not None
    if tags and args.format == "kinect-text":
        print(f"skpose correct: note: the kinect-text layout has no tag column; the tags of {args.model} are not "
              "written (use --format csv for them)", file=sys.stderr)  # fmt: skip
    failed = 0
    for recording, target in zip(args.recordings, targets, strict=True):
        start = time.perf_counter()
        try:
            data = read_recording(recording, reader=args.reader)
            if data.skeleton != model.skeleton.name:
                raise CommandError(
                    f"{recording}: a {data.skeleton} recording ({len(data.joint_names)} joints), but {args.model} "
                    f"corrects {model.skeleton.name} skeletons ({model.skeleton.n_joints} joints)"
                )
            progress = ProgressBar(len(data.X), Path(recording).name)
            try:
                with RecordingWriter(target, args.format, model.skeleton, data, tags=tags and args.format == "csv") as write:
                    n_lost = correct_recording(model, data, write, progress)
            finally:
                progress.close()
        except (CommandError, ValueError, OSError) as exc:
            _error("correct", _message(exc))
            failed += 1
            continue
        if not args.quiet:
            lost = f", {n_lost} lost" if n_lost else ""
            print(f"{recording} -> {target}: {len(data.X)} frames{lost}, {time.perf_counter() - start:.2f} s", file=out)
    if failed:
        raise _Failed(f"{failed} of {len(args.recordings)} recording(s) failed")


def _describe(estimator):
    """``Name(Inner(...))``: the nesting of meta-estimators, without their parameters."""
    params = estimator.get_params(deep=False)
    for key in ("estimator", "regressor"):
        inner = params.get(key)
        if inner is not None and hasattr(inner, "fit"):
            return f"{type(estimator).__name__}({_describe(inner)})"
    steps = getattr(estimator, "steps", None)
    if steps:
        return f"{type(estimator).__name__}({', '.join(_describe(s) for _, s in steps)})"
    return type(estimator).__name__


def _info(args, out):
    model = _model_for(args.model)
    sk = model.skeleton
    training = model.training
    size = ", ".join(
        f"{training[k]} {label}" for k, label in (("n_frames", "frames"), ("n_sequences", "sequences"))
        if training.get(k) is not None
    ) or "unknown size"  # fmt: skip
    version = f"format {model.format_version}" + (f", skpose {model.skpose_version}" if model.skpose_version else "")
    lines = [
        f"{args.model}: skpose model file ({version})",
        f"  corrector:  {_describe(model.corrector)}" + (f"  [{model.kind}]" if model.kind else ""),
        f"  tagger:     {_describe(model.tagger) if model.tagger is not None else 'none'}",
        f"  skeleton:   {sk.name}, {sk.n_joints} joints ({sk.joint_names[0]}, {sk.joint_names[1]}, ...)",
        f"  input:      fitted on {model.corrector.n_features_in_}-column rows; takes {sk.n_position_columns}- or "
        f"{sk.n_columns}-column rows and (n, {sk.n_joints}, 3 or 4) arrays",
        f"  trained on: {size}" + (f" ({training['source']})" if training.get("source") else ""),
        "  parameters:",
    ]
    for role, est in (("corrector", model.corrector), ("tagger", model.tagger)):
        if est is None:
            continue
        lines.append(f"    {role}: " + textwrap.indent(repr(est), " " * 6).lstrip())
        fitted = {k: v for k, v in vars(est).items() if k in ("bandwidth_",)}
        lines += [f"      fitted {k} = {v:.4g}" for k, v in fitted.items()]
    print("\n".join(lines), file=out)


def _demo(args, out):
    from ._demo import run_demo

    run_demo(Path(args.out), out=out)


# ---------------------------------------------------------------- main


class _Usage(Exception):
    """A usage error found after parsing: exit status 2."""


class _Failed(Exception):
    """Some inputs failed; their errors were printed already: exit status 1."""


def _message(exc):
    if isinstance(exc, FileNotFoundError):
        return f"{exc.filename}: no such file"
    if isinstance(exc, OSError) and exc.filename:
        return f"{exc.filename}: {exc.strerror}"
    return str(exc)


def _error(command, message):
    print(f"skpose {command}: error: {message}", file=sys.stderr)


_COMMANDS = {"demo": _demo, "fit": _fit, "correct": _correct, "info": _info}


def main(argv=None):
    """Run the ``skpose`` command; returns the exit status: 0 ok, 1 a data error.

    Usage errors exit with status 2 through :class:`SystemExit`, as argparse does.
    """
    parser = build_parser()
    args = parser.parse_args(argv)  # usage errors exit with status 2 here
    try:
        _COMMANDS[args.command](args, sys.stdout)
    except _Usage as exc:
        parser.commands[args.command].error(str(exc))  # usage and message, exit status 2
    except _Failed as exc:
        _error(args.command, str(exc))
        return 1
    except BrokenPipeError:
        # the reader of our output went away (``skpose info m.joblib | head``): stop quietly, as cat does
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except (CommandError, ValueError, OSError) as exc:
        _error(args.command, _message(exc))
        return 1
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    return 0
