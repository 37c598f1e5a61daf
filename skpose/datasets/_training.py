"""Training data files: tracker rows ``X``, ground truth ``y``, tags and sequence ids in one ``.npz``.

The layout ``skpose fit`` reads (``docs/guide/command-line.rst``): a NumPy
``.npz`` archive with arrays ``X`` (n, 3 J or 4 J), ``y`` (n, 3 J), optionally
``tags`` (n,) and ``groups`` (n,), and the strings ``skeleton`` (a registered
name), ``source`` (free text) and ``format_version``. NaN is allowed in every
array but ``groups`` (a missing joint or an unknown tag).
"""

from __future__ import annotations

import os
import zipfile

import numpy as np
from sklearn.utils import Bunch

from .._params import PATH, SKELETON, validate_args
from .._skeleton import Skeleton, get_skeleton
from .._validation import joint_arrays_to_rows, skeleton_layout, skeleton_targets

__all__ = ["save_training_data", "load_training_data", "TRAINING_DATA_VERSION"]

#: Version of the ``.npz`` layout written by :func:`save_training_data`.
TRAINING_DATA_VERSION = 1
_REQUIRED = ("X", "y")
_OPTIONAL = ("tags", "groups")


def _check(X, y, tags, groups, sk, where):
    """Arrays in the layout, or ValueError naming the array and what is wrong."""
    X = np.asarray(joint_arrays_to_rows(X, sk), dtype=np.float64)
    y = np.asarray(skeleton_targets(y), dtype=np.float64)
    if X.ndim != 2:
        raise ValueError(f"{where}'X' has shape {X.shape}; expected (n_frames, {sk.n_position_columns} or "
                         f"{sk.n_columns}) skeleton rows.")  # fmt: skip
    try:
        skeleton_layout(X.shape[1], sk)
    except ValueError as exc:
        raise ValueError(f"{where}{exc}") from None
    n = X.shape[0]
    if y.shape != (n, sk.n_position_columns):
        raise ValueError(
            f"{where}'y' has shape {y.shape}; expected ({n}, {sk.n_position_columns}): one ground-truth "
            f"skeleton ({sk.n_joints} joints of {sk.name!r}) for each of the {n} rows of X."
        )
    out = {"X": X, "y": y}
    if tags is not None:
        tags = np.asarray(tags, dtype=np.float64)
        if tags.shape != (n,):
            raise ValueError(f"{where}'tags' has shape {tags.shape}; expected ({n},), one tag per row of X.")
        out["tags"] = tags
    if groups is not None:
        groups = np.asarray(groups)
        if groups.shape != (n,):
            raise ValueError(f"{where}'groups' has shape {groups.shape}; expected ({n},), one sequence id per row.")
        out["groups"] = groups.astype(str) if groups.dtype == object else groups
    return out


@validate_args({
    "path": PATH, "X": ["array-like"], "y": ["array-like"], "tags": ["array-like", None],
    "groups": ["array-like", None], "skeleton": SKELETON, "source": [str],
})  # fmt: skip
def save_training_data(path, X, y, tags=None, groups=None, *, skeleton="kinect20", source=""):
    """Save a training set (tracker rows, ground truth, tags, sequences) for ``skpose fit``.

    Parameters
    ----------
    path : str or path-like
        The ``.npz`` file to write (NumPy adds ``.npz`` to a name without it).
    X : array-like of shape (n_frames, 3 J), (n_frames, 4 J) or (n_frames, J, 3 or 4)
        Tracker skeletons.
    y : array-like of shape (n_frames, 3 J) or (n_frames, J, 3)
        Ground-truth skeletons (motion capture), NaN where unknown.
    tags : array-like of shape (n_frames,), default=None
        Stage of the action in [0, 1].
    groups : array-like of shape (n_frames,), default=None
        Sequence id of each row (rows of a sequence in time order).
    skeleton : str or Skeleton, default="kinect20"
        A registered skeleton (its name is stored).
    source : str, default=""
        Where the data come from, shown by ``skpose info``.

    See Also
    --------
    load_training_data : Reads the file back, checking the layout.

    Examples
    --------
    >>> import os, tempfile
    >>> from skpose.datasets import load_training_data, make_swings, save_training_data
    >>> data = make_swings(n_sequences=2, hold_before=0.2, hold_after=0.2, random_state=0)
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = os.path.join(tmp, "train.npz")
    ...     save_training_data(path, data.X, data.y, data.tags, data.groups, source="make_swings")
    ...     back = load_training_data(path)
    >>> back.X.shape == data.X.shape, back.skeleton, back.source, back.n_sequences
    (True, 'kinect20', 'make_swings', 2)
    """
    sk = get_skeleton(skeleton)
    if isinstance(skeleton, Skeleton) and get_skeleton(sk.name) != sk:
        raise ValueError(f"skeleton {sk.name!r} is not registered; register_skeleton() it so the file can name it.")
    arrays = _check(X, y, tags, groups, sk, "")
    meta = {"skeleton": np.array(sk.name), "source": np.array(source), "format_version": np.array(TRAINING_DATA_VERSION)}
    np.savez_compressed(path, **arrays, **meta)


@validate_args({"path": PATH})
def load_training_data(path):
    """Load a training set written by :func:`save_training_data` (or any ``.npz`` in that layout).

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    data : :class:`~sklearn.utils.Bunch`
        ``X``, ``y``, ``tags`` (or None), ``groups`` (or None),
        ``skeleton`` (name; ``"kinect20"`` when the file names none),
        ``source``, ``n_frames``, ``n_sequences`` (1 without groups),
        ``filename``.

    Raises
    ------
    ValueError
        If the file is not an ``.npz`` archive, lacks ``X`` or ``y``, or an
        array has the wrong shape; the message names the file and the array.
    """
    name = os.fspath(path)
    try:
        archive = np.load(path, allow_pickle=False)
    except (ValueError, OSError, zipfile.BadZipFile) as exc:
        if isinstance(exc, FileNotFoundError):
            raise
        raise ValueError(f"{name}: not a NumPy .npz archive of training data ({exc}).") from None
    if not isinstance(archive, np.lib.npyio.NpzFile):
        raise ValueError(f"{name}: a single .npy array, not an .npz archive with X and y.")
    with archive:
        keys = set(archive.files)
        missing = [k for k in _REQUIRED if k not in keys]
        if missing:
            raise ValueError(
                f"{name}: no {' or '.join(repr(k) for k in missing)} array (it has {sorted(keys) or 'none'}); "
                "training data need X (tracker rows) and y (ground truth), optionally tags and groups."
            )
        skeleton = str(archive["skeleton"]) if "skeleton" in keys else "kinect20"
        try:
            sk = get_skeleton(skeleton)
        except ValueError as exc:
            raise ValueError(f"{name}: {exc}") from None
        arrays = {k: archive[k] for k in (*_REQUIRED, *_OPTIONAL) if k in keys}
        source = str(archive["source"]) if "source" in keys else ""
    checked = _check(arrays["X"], arrays["y"], arrays.get("tags"), arrays.get("groups"), sk, f"{name}: ")
    groups = checked.get("groups")
    return Bunch(
        X=checked["X"],
        y=checked["y"],
        tags=checked.get("tags"),
        groups=groups,
        skeleton=sk.name,
        source=source,
        n_frames=checked["X"].shape[0],
        n_sequences=1 if groups is None else len(np.unique(groups)),
        filename=name,
    )
