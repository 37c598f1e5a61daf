"""Figures of skeletons, tag curves and parameter sweeps (the paper's Fig. 6-9).

matplotlib is an optional dependency (``pip install 'skpose[plot]'``): this
module imports without it, and each function raises an ImportError naming
the extra when it is called without matplotlib. Nothing here calls
``plt.show()`` or ``matplotlib.use()``: figures work under any backend,
including the non-interactive "Agg", and are saved with ``fig.savefig``.

**Views.** Kinect skeleton space has y up, z from the sensor into the scene
and x toward the sensor's left (see :doc:`/data-format`). The 2-D views draw
these projected coordinates:

======  ==========  ========  =================================================
view    horizontal  vertical  seen from
======  ==========  ========  =================================================
front   -x          y         the sensor: the image is what the camera sees, so
                              a person facing the sensor has their left side on
                              the viewer's right (a photograph, not a mirror)
side    z           y         the sensor's right (-x side): the sensor is off
                              to the left, depth grows to the right
top     -x          z         above, the sensor at the bottom of the image
======  ==========  ========  =================================================

On a 3-D axes (``projection="3d"``) Kinect ``(x, y, z)`` is drawn at
matplotlib ``(-x, z, y)`` -- a rotation, not a mirror, with y as
matplotlib's vertical axis -- and each view is a camera angle
``(elev, azim)``: front ``(0, -90)``, side ``(0, 0)``, top ``(90, -90)``,
matching the 2-D views.
"""

from __future__ import annotations

import numpy as np
from sklearn.utils._param_validation import StrOptions

from ._docs import fill_doc
from ._params import SKELETON, validate_args
from ._skeleton import get_skeleton

__all__ = ["plot_skeleton", "plot_skeletons", "plot_tag_curves", "plot_sweep", "plot_pairing"]

_MISSING = "skpose.plotting needs matplotlib: pip install 'skpose[plot]'"

# (Kinect axis, sign) of the horizontal and vertical image axes of each 2-D view.
_VIEWS_2D = {
    "front": ((0, -1.0), (1, 1.0)),
    "side": ((2, 1.0), (1, 1.0)),
    "top": ((0, -1.0), (2, 1.0)),
}
_AXIS_NAMES = ("x", "y", "z")
_VIEWS_3D = {"front": (0.0, -90.0), "side": (0.0, 0.0), "top": (90.0, -90.0)}
# Kinect (x, y, z) -> matplotlib 3-D (X, Y, Z) = (-x, z, y): a rotation (determinant +1),
# so no view shows a mirrored body.
_TO_MPL_3D = np.array([[-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]])
# Confidence below this marks an inferred joint (HoltFilter uses the same threshold).
_INFERRED_BELOW = 0.5


def _require_matplotlib():
    try:
        import matplotlib  # noqa: F401
    except ImportError as exc:
        raise ImportError(_MISSING) from exc


def _is_3d(ax):
    return getattr(ax, "name", None) == "3d"


def _frame_arrays(frame, skeleton, confidences):
    """``(positions (J, 3), confidences (J,))`` of one frame given in any accepted form."""
    sk = get_skeleton(skeleton)
    arr = np.asarray(frame, dtype=np.float64)
    J = sk.n_joints
    if arr.shape == (J, 3):
        pos, conf = arr, np.ones(J)
    else:
        if arr.ndim == 2 and arr.shape[0] == 1:
            arr = arr[0]
        if arr.ndim != 1 or arr.shape[0] not in (3 * J, 4 * J):
            raise ValueError(
                f"frame has shape {np.shape(frame)}; expected one row of {3 * J} or {4 * J} "
                f"columns or a ({J}, 3) array for skeleton {sk.name!r}."
            )
        pos = arr[: 3 * J].reshape(J, 3)
        conf = arr[3 * J :] if arr.shape[0] == 4 * J else np.ones(J)
    if confidences is not None:
        conf = np.asarray(confidences, dtype=np.float64).ravel()
        if conf.shape != (J,):
            raise ValueError(f"confidences has {conf.size} values; expected {J}.")
    return sk, pos, conf


def _project(pos, view, three_d):
    """Drawing coordinates of (J, 3) Kinect positions: (J, 2) or (J, 3)."""
    if three_d:
        return pos @ _TO_MPL_3D.T
    if isinstance(view, str) and view in _VIEWS_2D:
        (h, hs), (v, vs) = _VIEWS_2D[view]
        return np.column_stack([hs * pos[:, h], vs * pos[:, v]])
    raise ValueError(
        f"view must be one of {sorted(_VIEWS_2D)} on a 2-D axes, got {view!r}; "
        "(elev, azim) angles need a 3-D axes (projection='3d')."
    )


def _camera(view):
    if isinstance(view, str):
        try:
            return _VIEWS_3D[view]
        except KeyError:
            raise ValueError(f"view must be one of {sorted(_VIEWS_3D)} or (elev, azim), got {view!r}.") from None
    try:
        elev, azim = (float(a) for a in view)
    except (TypeError, ValueError):
        raise ValueError(f"view must be one of {sorted(_VIEWS_3D)} or (elev, azim), got {view!r}.") from None
    return elev, azim


def _axis_label(view, which):
    (h, hs), (v, vs) = _VIEWS_2D[view]
    axis, sign = (h, hs) if which == 0 else (v, vs)
    return f"{'-' if sign < 0 else ''}{_AXIS_NAMES[axis]} (m)"


@fill_doc
@validate_args({"skeleton": SKELETON, "show_joints": ["boolean"]})
def plot_skeleton(
    ax,
    frame,
    *,
    skeleton="kinect20",
    view="front",
    color=None,
    label=None,
    confidences=None,
    show_joints=True,
    **line_kwargs,
):
    """Draw one skeleton as a stick figure along the bones of ``skeleton``.

    Each bone (joint to its parent, ``skeleton.parents``) is one line.
    Tracked joints are drawn as filled markers and inferred joints
    (confidence below 0.5) as hollow ones. The axes get an equal aspect
    ratio and, where they have none yet, axis labels naming the projected
    coordinates (e.g. ``"-x (m)"``). The views are described in
    :mod:`skpose.plotting`.

    Parameters
    ----------
    ax : matplotlib Axes
        A 2-D axes, or a 3-D one (``ax.name == "3d"``).
    frame : array-like of shape (3 J,), (4 J,) or (J, 3)
        One skeleton row (positions, optionally followed by confidences) or
        a joint array, in Kinect skeleton space. NaN joints are not drawn.
    %(skeleton)s
    view : {"front", "side", "top"} or (elev, azim), default="front"
        The projection on a 2-D axes, the camera angle on a 3-D axes (where
        a pair of angles in degrees is accepted too).
    color : color, default=None
        One colour for the whole skeleton; ``None`` takes the next colour of
        the axes' cycle.
    label : str, default=None
        Legend label, given to the first bone only.
    confidences : array-like of shape (J,), default=None
        Overrides the confidences of the row; ``None`` uses the row's, or
        treats every joint as tracked for a row without confidences.
    show_joints : bool, default=True
        Draw joint markers.
    **line_kwargs
        Passed to ``ax.plot`` for every bone (e.g. ``linestyle="--"``,
        ``linewidth=1``, ``alpha=0.5``, ``zorder=1``).

    Returns
    -------
    artists : list of Line2D
        The ``J - 1`` bone lines in the order of ``skeleton.bones``, then,
        if ``show_joints``, one marker line for the tracked joints and one for
        the inferred joints (each only when there is such a joint).

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import matplotlib.pyplot as plt
    >>> import numpy as np
    >>> from skpose import KINECT20, flatten_skeleton
    >>> from skpose.plotting import plot_skeleton
    >>> conf = np.ones((1, 20))
    >>> conf[0, KINECT20.index("HandLeft")] = 0.0      # one inferred joint
    >>> row = flatten_skeleton(KINECT20.template[None] + [0.0, 0.0, 2.5], conf)[0]
    >>> fig, ax = plt.subplots()
    >>> artists = plot_skeleton(ax, row, label="ST")
    >>> len(artists)                                    # 19 bones, tracked and inferred markers
    21
    >>> hand = KINECT20.template[KINECT20.index("HandLeft")]
    >>> bool(artists[-1].get_xdata()[0] == -hand[0])    # front view: horizontal is -x
    True
    >>> plt.close(fig)
    """
    _require_matplotlib()
    sk, pos, conf = _frame_arrays(frame, skeleton, confidences)
    three_d = _is_3d(ax)
    if three_d:
        elev, azim = _camera(view)
    P = _project(pos, view, three_d)
    artists = []
    kwargs = dict(line_kwargs)
    kwargs.setdefault("solid_capstyle", "round")
    for k, j in enumerate(sk.bones):
        seg = P[[sk.parents[j], j]]
        extra = {"label": label} if (k == 0 and label is not None) else {}
        (line,) = ax.plot(*seg.T, color=color, **extra, **kwargs)
        # the first bone draws the cycle's colour; every other bone reuses it
        color = line.get_color()
        artists.append(line)
    if show_joints:
        present = np.all(np.isfinite(P), axis=1)
        inferred = conf < _INFERRED_BELOW
        marker_kwargs = {
            "linestyle": "none",
            "marker": "o",
            "markersize": 4.0,
            "color": color,
            "zorder": kwargs.get("zorder", 2) + 0.1,
        }
        if "alpha" in kwargs:
            marker_kwargs["alpha"] = kwargs["alpha"]
        for mask, face in ((present & ~inferred, color), (present & inferred, "none")):
            if mask.any():
                (markers,) = ax.plot(*P[mask].T, markerfacecolor=face, markeredgecolor=color, **marker_kwargs)
                artists.append(markers)
    if three_d:
        ax.view_init(elev=elev, azim=azim)
        ax.set_aspect("equal", adjustable="datalim")
        for axis, name in zip((ax.xaxis, ax.yaxis, ax.zaxis), ("-x (m)", "z (m)", "y (m)")):
            if not axis.get_label_text():
                axis.set_label_text(name)
    else:
        ax.set_aspect("equal", adjustable="box")
        if not ax.get_xlabel():
            ax.set_xlabel(_axis_label(view, 0))
        if not ax.get_ylabel():
            ax.set_ylabel(_axis_label(view, 1))
    return artists


def _as_panels(frames, titles):
    if isinstance(frames, dict):
        if titles is not None:
            raise ValueError("titles come from the keys when frames is a dict; do not pass both.")
        return list(frames.keys()), list(frames.values())
    items = list(frames)
    if titles is not None:
        titles = list(titles)
        if len(titles) != len(items):
            raise ValueError(f"{len(titles)} titles for {len(items)} frames.")
    return titles, items


@fill_doc
@validate_args({"skeleton": SKELETON, "titles": ["array-like", None], "overlay_kwargs": [dict, None],
                "projection": [StrOptions({"3d"}), None], "axes": ["array-like", None]})
def plot_skeletons(
    frames,
    *,
    titles=None,
    skeleton="kinect20",
    view="front",
    overlay=None,
    overlay_kwargs=None,
    colors=None,
    projection=None,
    panel_size=(2.4, 3.6),
    axes=None,
    **line_kwargs,
):
    """Skeletons side by side in one row, on shared axis limits.

    For instance the paper's Fig. 6(b): ground truth, tracker input and two
    corrections of one frame, e.g. ``{"GT": gt, "ST": st, "K-SYS": ksys,
    "RFRC": rfrc}`` with ``overlay="GT"`` to draw the ground truth dashed
    under every other panel. Several frames, one row each, go into one
    figure through ``axes``: the rows of ``plt.subplots(n_rows, n_panels)``.

    Parameters
    ----------
    frames : dict of str to frame, or sequence of frames
        Each frame as for :func:`plot_skeleton`; a dict's keys are the panel
        titles. A 2-D array counts as a sequence of rows.
    titles : sequence of str, default=None
        Panel titles when ``frames`` is a sequence.
    %(skeleton)s
    view : {"front", "side", "top"} or (elev, azim), default="front"
        See :func:`plot_skeleton`.
    overlay : str, int or frame, default=None
        A skeleton drawn under each panel: the title (dict key) or index of
        one of ``frames`` -- drawn under every *other* panel -- or a frame of
        its own, drawn under all of them.
    overlay_kwargs : dict, default=None
        Style of the overlay, passed to :func:`plot_skeleton`; default grey,
        dashed, thin and without joint markers.
    colors : color or sequence of colors, default=None
        One colour for every panel or one per panel; default the colour
        cycle ``"C0"``, ``"C1"``, ...
    projection : {None, "3d"}, default=None
        ``"3d"`` draws on 3-D axes.
    panel_size : (float, float), default=(2.4, 3.6)
        Width and height of one panel in inches (of a new figure).
    axes : sequence of matplotlib Axes, default=None
        Draw into these, one per frame, instead of a new figure
        (``projection`` and ``panel_size`` are then the axes' own).
    **line_kwargs
        Passed to :func:`plot_skeleton` for every panel's skeleton.

    Returns
    -------
    fig : matplotlib Figure
        One axes per frame (``fig.axes``), created with ``pyplot`` (close it
        with ``plt.close(fig)`` when done); with ``axes``, their figure.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import matplotlib.pyplot as plt
    >>> from skpose.datasets import make_swings
    >>> from skpose.plotting import plot_skeletons
    >>> data = make_swings(n_sequences=1, hold_before=0.2, hold_after=0.2, random_state=0)
    >>> i = 40
    >>> fig = plot_skeletons({"GT": data.y[i], "ST": data.X[i]}, overlay="GT", view="side")
    >>> [ax.get_title() for ax in fig.axes]
    ['GT', 'ST']
    >>> fig.axes[0].get_xlim() == fig.axes[1].get_xlim()
    True
    >>> plt.close(fig)
    >>> fig, grid = plt.subplots(2, 2)                   # two frames, one row each
    >>> for row, k in zip(grid, (20, 40)):
    ...     _ = plot_skeletons({"GT": data.y[k], "ST": data.X[k]}, overlay="GT", axes=row)
    >>> plt.close(fig)
    """
    _require_matplotlib()
    import matplotlib.pyplot as plt
    from matplotlib.colors import is_color_like

    titles, items = _as_panels(frames, titles)
    n = len(items)
    if n == 0:
        raise ValueError("frames is empty: nothing to plot.")
    if axes is not None:
        axes = list(np.ravel(np.asarray(axes, dtype=object)))
        if len(axes) != n:
            raise ValueError(f"{len(axes)} axes for {n} frames.")
        projection = "3d" if _is_3d(axes[0]) else None
    three_d = projection == "3d"

    skip = None
    if overlay is None:
        under = None
    elif isinstance(overlay, str):
        if titles is None or overlay not in titles:
            raise ValueError(f"overlay {overlay!r} is not one of the titles {titles}.")
        skip = titles.index(overlay)
        under = items[skip]
    elif isinstance(overlay, (int, np.integer)) and not isinstance(overlay, bool):
        if not -n <= overlay < n:
            raise ValueError(f"overlay index {overlay} is out of range for {n} frames.")
        skip = int(overlay) % n
        under = items[skip]
    else:
        under = overlay

    if colors is None:
        colors = [f"C{k % 10}" for k in range(n)]
    elif is_color_like(colors):
        colors = [colors] * n
    else:
        colors = list(colors)
        if len(colors) != n:
            raise ValueError(f"{len(colors)} colors for {n} frames.")

    style = {"color": "0.6", "linestyle": "--", "linewidth": 1.0, "show_joints": False, "zorder": 1}
    style.update(overlay_kwargs or {})

    if axes is None:
        width, height = panel_size
        fig, grid = plt.subplots(
            1,
            n,
            figsize=(width * n, height),
            squeeze=False,
            subplot_kw={"projection": "3d"} if three_d else None,
            layout="constrained",
        )
        axes = grid[0]
    else:
        fig = axes[0].figure
    drawn = []
    for k, (ax, frame) in enumerate(zip(axes, items)):
        if under is not None and k != skip:
            plot_skeleton(ax, under, skeleton=skeleton, view=view, **style)
            drawn.append(_frame_arrays(under, skeleton, None)[1])
        plot_skeleton(ax, frame, skeleton=skeleton, view=view, color=colors[k], **line_kwargs)
        drawn.append(_frame_arrays(frame, skeleton, None)[1])
        if titles is not None:
            ax.set_title(str(titles[k]))
        if k > 0 and not three_d:
            ax.set_ylabel("")

    points = np.concatenate([_project(p, view, three_d) for p in drawn])
    points = points[np.all(np.isfinite(points), axis=1)]
    if points.size == 0:
        return fig
    low, high = points.min(axis=0), points.max(axis=0)
    if three_d:
        # a cube around all skeletons keeps the aspect equal on every panel
        centre, half = 0.5 * (low + high), 0.55 * max(float(np.max(high - low)), 1e-3)
        for ax in axes:
            ax.set_xlim(centre[0] - half, centre[0] + half)
            ax.set_ylim(centre[1] - half, centre[1] + half)
            ax.set_zlim(centre[2] - half, centre[2] + half)
            ax.set_box_aspect((1, 1, 1))
    else:
        pad = 0.05 * max(float(np.max(high - low)), 1e-3)
        for ax in axes:
            ax.set_xlim(low[0] - pad, high[0] + pad)
            ax.set_ylim(low[1] - pad, high[1] + pad)
    return fig


def plot_tag_curves(ax, curves, *, frame_rate=None, reference=None, colors=None, legend=True, **line_kwargs):
    """Tag against frame index for several predictions of one sequence, as in the paper's Figure 8(c).

    Parameters
    ----------
    ax : matplotlib Axes
    curves : dict of str to array-like of shape (n_frames,)
        Tag curves by name, e.g. ``{"annotated": tags, "K-SYS": ..., "RFR":
        ..., "RFRT": ...}``; curves may differ in length.
    frame_rate : float, default=None
        When given, the horizontal axis is time in seconds
        (``frame / frame_rate``) instead of the frame index.
    reference : str, default=None
        Name of the annotated curve, which is drawn emphasised: thicker,
        half transparent and beneath the others. ``None`` means the first
        curve.
    colors : dict of str to color, default=None
        Colours by curve name; curves not named take the colour cycle.
    legend : bool, default=True
        Add a legend.
    **line_kwargs
        Passed to ``ax.plot`` for every curve.

    Returns
    -------
    lines : list of Line2D
        One per curve, in the order of ``curves``.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import matplotlib.pyplot as plt
    >>> import numpy as np
    >>> from skpose.plotting import plot_tag_curves
    >>> truth = np.linspace(0, 1, 60)
    >>> fig, ax = plt.subplots()
    >>> lines = plot_tag_curves(ax, {"annotated": truth, "RFRT": np.clip(truth + 0.05, 0, 1)})
    >>> [line.get_label() for line in lines]
    ['annotated', 'RFRT']
    >>> lines[0].get_linewidth() > lines[1].get_linewidth()
    True
    >>> plt.close(fig)
    """
    _require_matplotlib()
    if not curves:
        raise ValueError("curves is empty: nothing to plot.")
    names = list(curves)
    if reference is None:
        reference = names[0]
    elif reference not in curves:
        raise ValueError(f"reference {reference!r} is not one of the curves {names}.")
    colors = dict(colors or {})
    base_width = float(line_kwargs.pop("linewidth", line_kwargs.pop("lw", 1.5)))
    lines = []
    for name in names:
        tags = np.asarray(curves[name], dtype=np.float64)
        if tags.ndim != 1:
            raise ValueError(f"curve {name!r} has shape {tags.shape}; expected (n_frames,).")
        t = np.arange(tags.shape[0], dtype=np.float64)
        if frame_rate is not None:
            t = t / float(frame_rate)
        style = dict(line_kwargs)
        if name == reference:
            style.update(linewidth=2.5 * base_width, alpha=0.6, zorder=1.5)
        else:
            style.update(linewidth=base_width, zorder=2)
        if name in colors:
            style["color"] = colors[name]
        (line,) = ax.plot(t, tags, label=str(name), **style)
        lines.append(line)
    ax.set_xlabel("frame" if frame_rate is None else "time (s)")
    ax.set_ylabel("tag")
    ax.set_ylim(-0.05, 1.05)
    if legend:
        ax.legend()
    return lines


def plot_sweep(ax, x, curves, *, xlabel, ylabel, yerr=None, marker="o", legend=True, **line_kwargs):
    """Error against a parameter for several methods, as in the paper's Figures 7, 8(b) and 9.

    Parameters
    ----------
    ax : matplotlib Axes
    x : array-like of shape (n_values,)
        Parameter values, e.g. numbers of trees or leaf sizes; when all are
        whole numbers the axis gets whole-number ticks only.
    curves : dict of str to array-like of shape (n_values,)
        The measured value of each method at every ``x``.
    xlabel, ylabel : str
        Axis labels, e.g. ``"number of trees"`` and ``"msJE (m)"``.
    yerr : dict of str to array-like of shape (n_values,), default=None
        Error bar half-lengths (e.g. standard deviations over repeats) by
        curve name; curves not named get no error bars.
    marker : str, default="o"
    legend : bool, default=True
        Add a legend.
    **line_kwargs
        Passed to ``ax.plot`` or ``ax.errorbar`` for every curve.

    Returns
    -------
    artists : list
        One per curve, in the order of ``curves``: a Line2D, or an
        ``ErrorbarContainer`` (whose ``lines[0]`` is the data line) for a
        curve with error bars.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import matplotlib.pyplot as plt
    >>> from skpose.plotting import plot_sweep
    >>> fig, ax = plt.subplots()
    >>> out = plot_sweep(ax, [4, 6, 8], {"K-SYS": [0.15, 0.14, 0.14], "RFRT": [0.13, 0.12, 0.12]},
    ...                  xlabel="training folds", ylabel="RMS", yerr={"RFRT": [0.01, 0.01, 0.005]})
    >>> [type(a).__name__ for a in out]
    ['Line2D', 'ErrorbarContainer']
    >>> plt.close(fig)
    """
    _require_matplotlib()
    xs = np.asarray(x, dtype=np.float64)
    if xs.ndim != 1:
        raise ValueError(f"x has shape {xs.shape}; expected (n_values,).")
    yerr = dict(yerr or {})
    unknown = sorted(set(yerr) - set(curves))
    if unknown:
        raise ValueError(f"yerr names curves that do not exist: {unknown}.")
    artists = []
    for name, values in curves.items():
        ys = np.asarray(values, dtype=np.float64)
        if ys.shape != xs.shape:
            raise ValueError(f"curve {name!r} has shape {ys.shape}; x has {xs.shape}.")
        if name in yerr:
            err = np.asarray(yerr[name], dtype=np.float64)
            if err.shape != xs.shape:
                raise ValueError(f"yerr[{name!r}] has shape {err.shape}; x has {xs.shape}.")
            artists.append(ax.errorbar(xs, ys, yerr=err, marker=marker, capsize=3, label=str(name), **line_kwargs))
        else:
            (line,) = ax.plot(xs, ys, marker=marker, label=str(name), **line_kwargs)
            artists.append(line)
    if np.all(xs == np.round(xs)):
        # a count (trees, folds, leaf size): whole-number ticks only
        from matplotlib.ticker import MaxNLocator

        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if legend and artists:
        ax.legend()
    return artists


def plot_pairing(report, ax=None, *, normalise=True, legend=True):
    """The two motion signals a pairing aligned, on the tracker's clock: a check of the clock found.

    Parameters
    ----------
    report : PairingReport or dict
        What :func:`skpose.datasets.pair_recordings` returned (its
        ``signals``), or a dict with ``t``, ``tracker`` and ``mocap``: the
        times and the two signals (the mocap's already on the tracker's clock).
    ax : matplotlib Axes, default=None
        Where to draw; None: a new figure.
    normalise : bool, default=True
        Scale each signal to zero mean and unit spread, so their shapes compare
        (the correlation the clock was chosen by).
    legend : bool, default=True

    Returns
    -------
    ax : matplotlib Axes

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import matplotlib.pyplot as plt
    >>> import numpy as np
    >>> from skpose.plotting import plot_pairing
    >>> t = np.linspace(0, 4, 120)
    >>> ax = plot_pairing({"t": t, "tracker": np.sin(3 * t) ** 2, "mocap": np.sin(3 * t) ** 2 * 1.1})
    >>> [line.get_label() for line in ax.get_lines()]
    ['tracker', 'mocap (aligned)']
    >>> plt.close(ax.figure)
    """
    _require_matplotlib()
    signals = report.signals if hasattr(report, "signals") else report
    try:
        t = np.asarray(signals["t"], dtype=np.float64)
        a = np.asarray(signals["tracker"], dtype=np.float64)
        b = np.asarray(signals["mocap"], dtype=np.float64)
    except (KeyError, TypeError):
        raise TypeError("report must be a PairingReport or a dict with 't', 'tracker' and 'mocap'.") from None
    if not (t.shape == a.shape == b.shape) or t.ndim != 1:
        raise ValueError(f"t, tracker and mocap must be 1-D of one length, got {t.shape}, {a.shape}, {b.shape}.")
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(8, 2.5))

    def scaled(v):
        if not normalise:
            return v
        ok = np.isfinite(v)
        sd = np.std(v[ok]) if ok.any() else 1.0
        return (v - np.mean(v[ok])) / (sd if sd > 0 else 1.0) if ok.any() else v

    ax.plot(t, scaled(a), label="tracker", color="tab:blue", linewidth=1.5)
    ax.plot(t, scaled(b), label="mocap (aligned)", color="tab:orange", linewidth=1.2, linestyle="--")
    ax.set_xlabel("tracker time (s)")
    ax.set_ylabel("joint speed" + (" (normalised)" if normalise else " (m/s)"))
    if hasattr(report, "confidence"):
        ax.set_title(f"offset {report.offset:+.3f} s, rate {report.rate:.4f}, r = {report.confidence:.3f}",
                     fontsize=9)  # fmt: skip
    if legend:
        ax.legend(loc="upper right", fontsize=8)
    return ax
