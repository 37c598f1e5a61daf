"""skpose.plotting: stick figures, projections, figure layout, tag curves, sweeps, lazy import."""

import importlib
import sys

import numpy as np
import pytest

from skpose import KINECT20, flatten_skeleton

# Lifted off the floor and moved in front of the sensor, so every coordinate is distinct from its projection.
POSITIONS = KINECT20.template + np.array([0.3, 0.9, 2.5])
HAND = KINECT20.index("HandLeft")
FOOT = KINECT20.index("FootRight")


def _row(inferred=()):
    conf = np.ones((1, KINECT20.n_joints))
    conf[0, list(inferred)] = 0.0
    return flatten_skeleton(POSITIONS[None], conf)[0]


@pytest.fixture
def plt():
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as pyplot

    yield pyplot
    pyplot.close("all")


@pytest.fixture
def plotting(plt):
    from skpose import plotting

    return plotting


def test_one_line_per_bone(plt, plotting):
    fig, ax = plt.subplots()
    bones = plotting.plot_skeleton(ax, _row(), show_joints=False)
    assert len(bones) == KINECT20.n_bones == 19
    assert len(ax.get_lines()) == 19
    # bone k joins joint bones[k] to its parent
    for line, j in zip(bones, KINECT20.bones):
        expected = [-POSITIONS[KINECT20.parents[j], 0], -POSITIONS[j, 0]]
        np.testing.assert_array_equal(line.get_xdata(), expected)
    assert len({line.get_color() for line in bones}) == 1


@pytest.mark.parametrize(
    "view, horizontal, vertical",
    [("front", -POSITIONS[:, 0], POSITIONS[:, 1]), ("side", POSITIONS[:, 2], POSITIONS[:, 1]),
     ("top", -POSITIONS[:, 0], POSITIONS[:, 2])],
)
def test_projections(plt, plotting, view, horizontal, vertical):
    fig, ax = plt.subplots()
    artists = plotting.plot_skeleton(ax, POSITIONS, view=view)
    joints = artists[-1]  # all joints tracked: one marker line, in joint order
    np.testing.assert_array_equal(joints.get_xdata(), horizontal)
    np.testing.assert_array_equal(joints.get_ydata(), vertical)
    assert ax.get_aspect() == 1.0


def test_front_view_shows_the_subjects_left_on_the_right(plt, plotting):
    # The template faces the sensor; seen from the sensor its left hand is on the viewer's right.
    fig, ax = plt.subplots()
    joints = plotting.plot_skeleton(ax, POSITIONS)[-1]
    x = joints.get_xdata()
    assert x[HAND] > x[KINECT20.index("HandRight")]
    assert ax.get_xlabel() == "-x (m)" and ax.get_ylabel() == "y (m)"


def test_inferred_joints_are_hollow(plt, plotting):
    fig, ax = plt.subplots()
    artists = plotting.plot_skeleton(ax, _row(inferred=[HAND, FOOT]), color="k")
    assert len(artists) == 19 + 2
    tracked, inferred = artists[-2:]
    assert len(tracked.get_xdata()) == 18 and tracked.get_markerfacecolor() != "none"
    assert inferred.get_markerfacecolor() == "none"
    np.testing.assert_array_equal(inferred.get_xdata(), -POSITIONS[[HAND, FOOT], 0])
    # confidences= overrides the row's: everything tracked again
    again = plotting.plot_skeleton(ax, _row(inferred=[HAND]), confidences=np.ones(20))
    assert len(again) == 20 and again[-1].get_markerfacecolor() != "none"


def test_label_color_and_kwargs(plt, plotting):
    fig, ax = plt.subplots()
    artists = plotting.plot_skeleton(ax, _row(), label="GT", color="red", linestyle="--", show_joints=False)
    assert artists[0].get_label() == "GT"
    assert [h.get_label() for h in ax.get_legend_handles_labels()[0]] == ["GT"]
    assert all(a.get_linestyle() == "--" and a.get_color() == "red" for a in artists)


def test_accepted_frame_shapes_and_errors(plt, plotting):
    fig, ax = plt.subplots()
    a = plotting.plot_skeleton(ax, POSITIONS.ravel())
    b = plotting.plot_skeleton(ax, _row()[None])
    np.testing.assert_array_equal(a[-1].get_xdata(), b[-1].get_xdata())
    with pytest.raises(ValueError, match="60 or 80 columns"):
        plotting.plot_skeleton(ax, np.zeros(59))
    with pytest.raises(ValueError, match="confidences has 3 values"):
        plotting.plot_skeleton(ax, POSITIONS, confidences=[1, 1, 1])
    with pytest.raises(ValueError, match="3-D axes"):
        plotting.plot_skeleton(ax, POSITIONS, view=(10, 20))


def test_missing_joints_are_not_drawn(plt, plotting):
    pos = POSITIONS.copy()
    pos[HAND] = np.nan
    fig, ax = plt.subplots()
    artists = plotting.plot_skeleton(ax, pos)
    assert len(artists) == 20 and len(artists[-1].get_xdata()) == 19


def test_3d_axes(plt, plotting):
    fig = plt.figure()
    ax = fig.add_subplot(projection="3d")
    artists = plotting.plot_skeleton(ax, POSITIONS, view="side")
    assert len(artists) == 20
    X, Y, Z = artists[-1].get_data_3d()
    # matplotlib (X, Y, Z) = Kinect (-x, z, y): y is drawn vertical
    np.testing.assert_array_equal(X, -POSITIONS[:, 0])
    np.testing.assert_array_equal(Y, POSITIONS[:, 2])
    np.testing.assert_array_equal(Z, POSITIONS[:, 1])
    assert (ax.elev, ax.azim) == (0.0, 0.0)
    plotting.plot_skeleton(ax, POSITIONS, view=(20, -60))
    assert (ax.elev, ax.azim) == (20.0, -60.0)
    with pytest.raises(ValueError, match="view must be"):
        plotting.plot_skeleton(ax, POSITIONS, view="back")


def test_figure_layout_and_shared_limits(plt, plotting):
    st = POSITIONS + np.array([0.4, 0.0, 0.0])
    fig = plotting.plot_skeletons({"GT": POSITIONS, "ST": st, "K-SYS": st, "RFRC": POSITIONS})
    assert len(fig.axes) == 4
    assert [ax.get_title() for ax in fig.axes] == ["GT", "ST", "K-SYS", "RFRC"]
    limits = {(ax.get_xlim(), ax.get_ylim()) for ax in fig.axes}
    assert len(limits) == 1
    (xlim, ylim), = limits
    # the shared limits hold both skeletons
    assert xlim[0] < -st[:, 0].max() and xlim[1] > -POSITIONS[:, 0].min()
    # distinct colours per panel by default
    assert len({ax.get_lines()[0].get_color() for ax in fig.axes}) == 4


def test_overlay_under_every_other_panel(plt, plotting):
    st = POSITIONS + np.array([0.1, 0.0, 0.0])
    fig = plotting.plot_skeletons([POSITIONS, st, st], titles=["GT", "ST", "RFRC"], overlay="GT")
    gt_ax, *others = fig.axes
    assert len(gt_ax.get_lines()) == 19 + 1
    for ax in others:
        lines = ax.get_lines()
        assert len(lines) == 2 * 19 + 1
        assert all(line.get_linestyle() == "--" for line in lines[:19])
        assert all(line.get_zorder() < lines[19].get_zorder() for line in lines[:19])
    # a frame of its own goes under every panel; an index names one of the frames
    fig = plotting.plot_skeletons([st, st], overlay=POSITIONS)
    assert all(len(ax.get_lines()) == 2 * 19 + 1 for ax in fig.axes)
    fig = plotting.plot_skeletons([POSITIONS, st], overlay=0, overlay_kwargs={"color": "k"})
    assert fig.axes[1].get_lines()[0].get_color() == "k"
    with pytest.raises(ValueError, match="not one of the titles"):
        plotting.plot_skeletons({"GT": POSITIONS}, overlay="truth")
    with pytest.raises(ValueError, match="do not pass both"):
        plotting.plot_skeletons({"GT": POSITIONS}, titles=["a"])


def test_figure_of_rows_and_3d_panels(plt, plotting):
    rows = np.stack([_row(), _row(inferred=[HAND])])
    fig = plotting.plot_skeletons(rows, colors="k")
    assert len(fig.axes) == 2 and fig.axes[1].get_lines()[-1].get_markerfacecolor() == "none"
    fig = plotting.plot_skeletons([POSITIONS, POSITIONS], projection="3d", view="top")
    assert [ax.name for ax in fig.axes] == ["3d", "3d"]
    assert fig.axes[0].get_zlim() == fig.axes[1].get_zlim()


def test_tag_curves(plt, plotting):
    truth = np.linspace(0.0, 1.0, 50)
    fig, ax = plt.subplots()
    lines = plotting.plot_tag_curves(
        ax, {"K-SYS": truth[::-1], "annotated": truth, "RFRT": truth ** 2},
        reference="annotated", colors={"annotated": "green"},
    )
    assert [line.get_label() for line in lines] == ["K-SYS", "annotated", "RFRT"]
    ref = lines[1]
    assert ref.get_color() == "green"
    assert ref.get_linewidth() > lines[0].get_linewidth() and ref.get_zorder() < lines[0].get_zorder()
    np.testing.assert_array_equal(ref.get_xdata(), np.arange(50))
    assert ax.get_xlabel() == "frame" and ax.get_ylim() == (-0.05, 1.05)
    assert ax.get_legend() is not None
    fig, ax = plt.subplots()
    lines = plotting.plot_tag_curves(ax, {"annotated": truth}, frame_rate=25.0, legend=False)
    assert lines[0].get_xdata()[-1] == pytest.approx(49 / 25.0) and ax.get_xlabel() == "time (s)"
    with pytest.raises(ValueError, match="reference"):
        plotting.plot_tag_curves(ax, {"a": truth}, reference="b")
    with pytest.raises(ValueError, match="expected"):
        plotting.plot_tag_curves(ax, {"a": np.ones((3, 2))})


def test_sweep(plt, plotting):
    fig, ax = plt.subplots()
    trees = [10, 20, 30]
    out = plotting.plot_sweep(
        ax, trees, {"RFR": [1.60, 1.58, 1.57], "RFRC": [1.59, 1.56, 1.55]},
        xlabel="number of trees", ylabel="msJE (m)", yerr={"RFRC": [0.02, 0.01, 0.01]},
    )
    line, bars = out
    np.testing.assert_array_equal(line.get_xdata(), trees)
    np.testing.assert_array_equal(bars.lines[0].get_ydata(), [1.59, 1.56, 1.55])
    assert bars.has_yerr and ax.get_xlabel() == "number of trees" and ax.get_ylabel() == "msJE (m)"
    with pytest.raises(ValueError, match="do not exist"):
        plotting.plot_sweep(ax, trees, {"RFR": [1, 2, 3]}, xlabel="", ylabel="", yerr={"RFRT": [0, 0, 0]})
    with pytest.raises(ValueError, match="shape"):
        plotting.plot_sweep(ax, trees, {"RFR": [1, 2]}, xlabel="", ylabel="")


def test_sweep_of_a_count_has_whole_number_ticks(plt, plotting):
    fig, ax = plt.subplots()
    plotting.plot_sweep(ax, [4, 6, 8], {"RFRT": [0.13, 0.12, 0.12]}, xlabel="folds", ylabel="RMS")
    ticks = ax.get_xticks()
    assert len(ticks) > 1 and np.all(ticks == np.round(ticks))


def test_skeletons_into_given_axes(plt, plotting):
    fig, grid = plt.subplots(2, 2)
    st = POSITIONS + 0.05
    assert plotting.plot_skeletons({"GT": POSITIONS, "ST": st}, overlay="GT", axes=grid[1]) is fig
    assert [ax.get_title() for ax in grid[1]] == ["GT", "ST"] and not grid[0, 0].lines
    with pytest.raises(ValueError, match="2 axes for 3 frames"):
        plotting.plot_skeletons([POSITIONS, st, st], axes=grid[0])


def test_import_without_matplotlib(monkeypatch):
    # None in sys.modules makes "import matplotlib" (and any submodule) raise ImportError
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    monkeypatch.delitem(sys.modules, "skpose.plotting", raising=False)
    plotting = importlib.import_module("skpose.plotting")
    message = r"skpose.plotting needs matplotlib: pip install 'skpose\[plot\]'"
    calls = [
        lambda: plotting.plot_skeleton(None, POSITIONS),
        lambda: plotting.plot_skeletons([POSITIONS]),
        lambda: plotting.plot_tag_curves(None, {"a": [0.0]}),
        lambda: plotting.plot_sweep(None, [1], {"a": [1]}, xlabel="", ylabel=""),
    ]
    for call in calls:
        with pytest.raises(ImportError, match=message):
            call()
