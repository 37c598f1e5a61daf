"""The ``skpose`` command line, driven through subprocess as a user runs it (and in-process where cheaper)."""

import io
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import skpose
from helpers import shared_data, toy_skeletons
from skpose import load_model
from skpose._cli import main
from skpose._correct import _runs
from skpose._progress import ProgressBar
from skpose.datasets import read_csv, read_kinect_sdk_text, read_recording, save_training_data, write_csv

X, Y, TAGS, G = toy_skeletons(n_frames=20, n_sequences=3, random_state=4)
ROOT = Path(skpose.__file__).resolve().parents[1]
# The numpy minimiser gives the compiled one's results; compiling it in every subprocess would take 20 s.
ENV = {**os.environ, "SKPOSE_DISABLE_NUMBA": "1", "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}


def skpose_cmd(*args, cwd):
    return subprocess.run([sys.executable, "-m", "skpose", *map(str, args)], cwd=cwd, env=ENV, capture_output=True,
                          text=True, timeout=300)  # fmt: skip


@pytest.fixture(autouse=True)
def _numpy_minimiser(monkeypatch):
    monkeypatch.setenv("SKPOSE_DISABLE_NUMBA", "1")


@pytest.fixture(scope="module")
def fitted(tmp_path_factory):
    """A tiny RFRT corrector and tagger fitted by ``skpose fit`` on a training .npz."""
    tmp = tmp_path_factory.mktemp("cli")
    save_training_data(tmp / "train.npz", X, Y, TAGS, G, source="toy")
    run = skpose_cmd("fit", "train.npz", "--model", "model.joblib", "--estimator", "rfrt", "--tags",
                     "--n-estimators", "3", cwd=tmp)  # fmt: skip
    assert run.returncode == 0, run.stderr
    assert "fitted the rfrt corrector and tagger on 60 frames, 3 sequence(s)" in run.stdout
    return tmp, load_model(tmp / "model.joblib")


def expected_output(model, data):
    """What correct must write: predictions on each run of tracked frames, zeros on lost frames."""
    p = model.skeleton.n_position_columns
    out, tags = np.zeros((len(data.X), p)), np.full(len(data.X), np.nan)
    for a, b, tracked in _runs(data.tracked):
        if tracked:
            out[a:b] = model.corrector.predict(data.X[a:b])  # one sequence: predict == streaming
            tags[a:b] = model.tagger.predict(data.X[a:b])
    return out, tags


def test_fit_info_correct(fitted, capsys):
    tmp, model = fitted
    take = X[G == 1].copy()
    take[5, :60] = 0.0  # a lost frame, the Kinect way
    take[5, 60:] = 0.0
    take[9, 21:24] = 0.0  # an untracked joint
    take[12, 30:33] = np.nan  # a missing joint
    write_csv(tmp / "take.csv", take, frame_ids=np.arange(200, 220), time=np.arange(20) / 30)
    (tmp / "joints_s01_e01.txt").write_text("".join(f"{i} " + " ".join(f"{v:.6f}" for v in row[:60]) + "\n"
                                                    for i, row in enumerate(X[G == 2])))  # fmt: skip
    assert main(["info", str(tmp / "model.joblib")]) == 0
    info = capsys.readouterr().out
    for text in ("corrector:  TemporalSmoother(OffsetForestRegressor)  [rfrt]", "skeleton:   kinect20, 20 joints",
                 "trained on: 60 frames, 3 sequences (toy)", "fitted bandwidth_"):  # fmt: skip
        assert text in info
    run = skpose_cmd("correct", "take.csv", "joints_s01_e01.txt", "--model", "model.joblib", "--out", "out", cwd=tmp)
    assert run.returncode == 0, run.stderr
    assert run.stderr == ""  # no progress bar when stderr is not a terminal
    assert "take.csv -> out/take.csv: 20 frames, 1 lost" in run.stdout
    for name in ("take", "joints_s01_e01"):
        data = read_recording(next(tmp.glob(f"{name}.*")))
        back = read_csv(tmp / "out" / f"{name}.csv")
        positions, tags = expected_output(model, data)
        np.testing.assert_allclose(back.X[:, :60], positions, atol=1e-6, rtol=0)
        np.testing.assert_allclose(back.tags, tags, atol=1e-6, rtol=0)
        assert back.frame_ids.tolist() == data.frame_ids.tolist()
        assert back.tracked.tolist() == data.tracked.tolist()
    assert read_csv(tmp / "out" / "take.csv").time[1] == pytest.approx(1 / 30, abs=1e-6)


def test_bad_files_exit_1_naming_file_and_line(fitted):
    tmp, _ = fitted
    (tmp / "truncated.txt").write_text("1" + " 0.5" * 60 + "\n2" + " 0.5" * 59 + "\n")
    (tmp / "notes.md").write_text("hello\n")
    write_csv(tmp / "v2.csv", toy_skeletons(2, 1, skeleton="kinect25")[0], skeleton="kinect25")
    write_csv(tmp / "fine.csv", X[:4])
    run = skpose_cmd("correct", "truncated.txt", "notes.md", "missing.txt", "v2.csv", "fine.csv",
                     "--model", "model.joblib", "--out", "bad_out", cwd=tmp)  # fmt: skip
    assert run.returncode == 1
    err = run.stderr
    assert "skpose correct: error: truncated.txt, line 2: expected 61 numbers, got 60" in err
    assert "skpose correct: error: notes.md: unknown file type '.md'; known formats:" in err
    assert "msr-action3d" in err and "azure-json" in err
    assert "skpose correct: error: missing.txt: no such file" in err
    assert "v2.csv: a kinect25 recording (25 joints), but model.joblib corrects kinect20 skeletons" in err
    assert "4 of 5 recording(s) failed" in err
    assert (tmp / "bad_out" / "fine.csv").exists()  # the good file is still corrected
    assert main(["info", str(tmp / "notes.md")]) == 1


def test_usage_errors_exit_2(tmp_path, capsys):
    run = skpose_cmd("correct", "take.csv", "--out", "o", cwd=tmp_path)
    assert run.returncode == 2 and "usage: skpose correct" in run.stderr
    assert "the following arguments are required: --model" in run.stderr
    for argv, message in (
        (["correct", "a.csv", "--model", "m", "--out", "o", "--format", "bvh"], "invalid choice: 'bvh'"),
        (["fit", "--model", "m.joblib"], "give training data (DATA.npz) or --generated N"),
        (["fit", "a.npz", "--generated", "3", "--model", "m.joblib"], "not both"),
        (["fit", "--generated", "0", "--model", "m.joblib"], "0 is not positive"),
        (["fit", "--generated", "2", "--estimator", "rfr", "--bone-lengths", "tracker", "--model", "m.joblib"],
         "--bone-lengths tracker needs a temporal corrector"),
        (["correct", "a.csv", "b/a.csv", "--model", "m", "--out", "o"], "would both be written to o/a.csv"),
        ([], "the following arguments are required: COMMAND"),
    ):
        with pytest.raises(SystemExit) as exit_info:
            main(argv)
        assert exit_info.value.code == 2
        assert message in capsys.readouterr().err


def test_help_on_every_command_has_an_example(capsys):
    for command in ([], ["demo"], ["fit"], ["correct"], ["info"]):
        with pytest.raises(SystemExit) as exit_info:
            main([*command, "--help"])
        assert exit_info.value.code == 0
        text = capsys.readouterr().out
        assert ("example:" in text or "start with:" in text) and "skpose" in text
    with pytest.raises(SystemExit):
        main(["--version"])
    assert capsys.readouterr().out.strip() == f"skpose {skpose.__version__}"


def test_kinect_text_output_and_fit_on_generated(tmp_path, capsys):
    assert main(["fit", "--generated", "2", "--estimator", "rfr", "--n-estimators", "2", "--tags",
                 "--model", str(tmp_path / "rfr.joblib")]) == 0  # fmt: skip
    assert "2 sequence(s) of kinect20 skeletons" in capsys.readouterr().out
    write_csv(tmp_path / "take.csv", X[:7])
    args = ["correct", str(tmp_path / "take.csv"), "--model", str(tmp_path / "rfr.joblib"), "--out", str(tmp_path)]
    assert main(args + ["--format", "kinect-text"]) == 0
    assert "no tag column" in capsys.readouterr().err
    model = load_model(tmp_path / "rfr.joblib")
    back = read_kinect_sdk_text(tmp_path / "take.txt")
    # what was corrected is the csv file's content (written to 6 decimals), and the output file
    # holds 6 decimals again: within 5e-7 m of the model's prediction on that content
    corrected = model.corrector.predict(read_csv(tmp_path / "take.csv").X)
    np.testing.assert_allclose(back.X[:, :60], corrected, atol=5e-7 + 1e-12, rtol=0)
    with pytest.raises(SystemExit):  # the output would overwrite the input
        main(args)
    (tmp_path / "take.dat").write_text((tmp_path / "take.csv").read_text())
    assert main(["correct", str(tmp_path / "take.dat"), "--reader", "csv", "--model", str(tmp_path / "rfr.joblib"),
                 "--out", str(tmp_path / "o")]) == 0  # fmt: skip
    assert main(["correct", str(tmp_path / "take.dat"), "--model", str(tmp_path / "rfr.joblib"),
                 "--out", str(tmp_path / "o")]) == 1  # fmt: skip
    assert "take.dat: unknown file type '.dat'" in capsys.readouterr().err


def test_demo(tmp_path, capsys):
    assert main(["demo", "--out", str(tmp_path / "demo")]) == 0
    out = capsys.readouterr().out
    assert "corrected a new take" in out and "next: skpose info" in out
    written = {p.name for p in (tmp_path / "demo").iterdir()}
    assert {"training.npz", "model.joblib", "recording.csv", "recording_corrected.csv"} <= written
    pytest.importorskip("matplotlib")
    assert {"demo.png", "demo_tags.png"} <= written


def test_progress_bar_only_on_a_terminal():
    class Terminal(io.StringIO):
        def isatty(self):
            return True

    tty, pipe = Terminal(), io.StringIO()
    for stream in (tty, pipe):
        bar = ProgressBar(300, "take.txt", stream=stream)
        for _ in range(3):
            bar.update(100)
        bar.close()
    assert "take.txt [" in tty.getvalue() and "100%  300/300 frames" in tty.getvalue()
    assert pipe.getvalue() == ""


def test_real_recordings_read_back(tmp_path):
    """A few real UTKinect and MSR Action3D files (one with lost frames): outputs read back to 1e-6 m."""
    files = [shared_data("utkinect", "joints_s01_e01.txt"), shared_data("msr_action3d", "a20_s02_e01_skeleton3D.txt"),
             shared_data("msr_action3d", "a19_s01_e01_skeleton3D.txt")]  # fmt: skip
    save_training_data(tmp_path / "train.npz", X, Y, TAGS, G)
    assert main(["fit", str(tmp_path / "train.npz"), "--model", str(tmp_path / "m.joblib"), "--tags",
                 "--n-estimators", "3"]) == 0  # fmt: skip
    run = skpose_cmd("correct", *files, "--model", "m.joblib", "--out", "out", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    model = load_model(tmp_path / "m.joblib")
    for f in files:
        data = read_recording(f)
        back = read_csv(tmp_path / "out" / (f.stem + ".csv"))
        positions, tags = expected_output(model, data)
        np.testing.assert_allclose(back.X[:, :60], positions, atol=1e-6, rtol=0)
        np.testing.assert_allclose(back.tags, tags, atol=1e-6, rtol=0)
        assert back.tracked.tolist() == data.tracked.tolist()
    assert (~read_csv(tmp_path / "out" / "a20_s02_e01_skeleton3D.csv").tracked).sum() == 32


def test_kinect_v2_recordings_with_a_25_joint_model(tmp_path, capsys):
    """fit on 25-joint training data, correct the real KERAAL Kinect v2 files."""
    files = sorted(shared_data("keraal").glob("G3-Kinect-*.txt"))
    X25, Y25, T25, G25 = toy_skeletons(n_frames=10, n_sequences=3, skeleton="kinect25")
    save_training_data(tmp_path / "v2.npz", X25, Y25, T25, G25, skeleton="kinect25")
    assert main(["fit", str(tmp_path / "v2.npz"), "--model", str(tmp_path / "v2.joblib"), "--estimator", "rfr",
                 "--n-estimators", "2"]) == 0  # fmt: skip
    assert main(["correct", *map(str, files), "--model", str(tmp_path / "v2.joblib"), "--out", str(tmp_path / "o")]) == 0
    model = load_model(tmp_path / "v2.joblib")
    for f in files:
        back = read_csv(tmp_path / "o" / (f.stem + ".csv"))
        assert back.skeleton == "kinect25"
        np.testing.assert_allclose(back.X[:, :75], model.corrector.predict(read_recording(f).X), atol=1e-6, rtol=0)


def test_fit_holds_the_trackers_bone_lengths(tmp_path, capsys):
    path = tmp_path / "held.joblib"
    assert main(["fit", "--generated", "2", "--n-estimators", "2", "--bone-lengths", "tracker",
                 "--model", str(path)]) == 0  # fmt: skip
    corrector = load_model(path).corrector
    assert corrector.bone_lengths == "tracker" and corrector.bone_ratios_.shape == (19,)
