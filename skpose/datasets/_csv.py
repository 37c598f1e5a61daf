"""Skeleton CSV files: one row a frame, columns named by joint (read and write).

The layout (``docs/readers.rst``): a header line, then one line a frame, comma
separated. Columns ``<joint>_x``, ``<joint>_y``, ``<joint>_z`` for every joint
of a skeleton (metres, Kinect skeleton space), optionally ``<joint>_conf``
for every joint, ``frame`` (frame id), ``time`` (seconds) and ``tag``. The
header names decide: columns may come in any order, and files written by
other programs in this layout read the same.
"""

from __future__ import annotations

import numpy as np
from sklearn.utils import Bunch

from .._params import PATH, SKELETON, validate_args
from .._skeleton import get_skeleton, registered_skeletons
from .._validation import joint_arrays_to_rows
from ._read_text import file_error, frame_rate_from, read_lines, tracked_frames

__all__ = ["read_csv", "write_csv", "CsvRows", "csv_columns"]

_AXES = ("x", "y", "z")
_MISSING = ("", "nan", "NaN", "NAN", "na", "NA")


def csv_columns(skeleton, *, confidences=False, frame_ids=False, time=False, tags=False):
    """Column names of the CSV layout, in the order :func:`write_csv` writes them."""
    sk = get_skeleton(skeleton)
    names = ["frame"] if frame_ids else []
    names += ["time"] if time else []
    names += [f"{joint}_{a}" for joint in sk.joint_names for a in _AXES]
    names += [f"{joint}_conf" for joint in sk.joint_names] if confidences else []
    return names + (["tag"] if tags else [])


class CsvRows:
    """Writes the CSV layout block by block (:func:`write_csv`, ``skpose correct``).

    Parameters
    ----------
    handle : text file
        Open for writing; the header is written at once.
    skeleton : str or Skeleton
    confidences, frame_ids, time, tags : bool
        Which optional columns the file has; every :meth:`write` must give them.
    decimals : int, default=6
        Digits after the decimal point of every float (1 µm for positions).
    """

    def __init__(self, handle, skeleton, *, confidences=False, frame_ids=False, time=False, tags=False, decimals=6):
        self._handle = handle
        self._sk = get_skeleton(skeleton)
        self._has = {"confidences": confidences, "frame_ids": frame_ids, "time": time, "tags": tags}
        columns = csv_columns(self._sk, **self._has)
        real = f"%.{int(decimals)}f"
        self._fmt = ["%d" if c == "frame" else real for c in columns]
        handle.write(",".join(columns) + "\n")

    def write(self, X, *, frame_ids=None, time=None, tags=None):
        """Append rows: ``X`` (``3 J`` or ``4 J`` columns, or joint arrays) and the optional columns."""
        sk = self._sk
        rows = np.asarray(joint_arrays_to_rows(X, sk), dtype=np.float64)
        p, J = sk.n_position_columns, sk.n_joints
        if rows.ndim != 2 or rows.shape[1] not in (p, p + J):
            raise ValueError(f"X has shape {rows.shape}; expected {p} or {p + J} columns of {sk.name!r} rows.")
        n = rows.shape[0]
        has_conf = rows.shape[1] == p + J
        if has_conf != self._has["confidences"]:
            raise ValueError(
                f"X has {rows.shape[1]} columns but the file was opened "
                f"{'with' if self._has['confidences'] else 'without'} confidence columns."
            )
        blocks = []
        for key, value in (("frame_ids", frame_ids), ("time", time)):
            blocks += self._optional(key, value, n)
        blocks.append(rows)
        blocks += self._optional("tags", tags, n)
        np.savetxt(self._handle, np.column_stack(blocks), fmt=self._fmt, delimiter=",")

    def _optional(self, key, value, n):
        if not self._has[key]:
            if value is not None:
                raise ValueError(f"{key} given, but the file was opened without that column.")
            return []
        column = np.asarray(value, dtype=np.float64)
        if column.shape != (n,):
            raise ValueError(f"{key} has shape {column.shape}; expected ({n},), one value per row.")
        if key == "frame_ids" and not np.all(column == np.round(column)):
            raise ValueError("frame_ids must be whole numbers.")
        return [column]


@validate_args({
    "path": PATH, "X": ["array-like"], "skeleton": SKELETON, "frame_ids": ["array-like", None],
    "time": ["array-like", None], "tags": ["array-like", None],
})  # fmt: skip
def write_csv(path, X, *, skeleton="kinect20", frame_ids=None, time=None, tags=None):
    """Write skeleton rows to a CSV file that :func:`read_csv` reads back.

    One line a frame, comma separated, after a header: ``frame`` and
    ``time`` when given, ``<joint>_x, <joint>_y, <joint>_z`` for every joint
    (``HipCenter_x, HipCenter_y, ...``), ``<joint>_conf`` when ``X`` has
    confidences, and ``tag`` when given. Floats have six decimals (1 µm);
    a NaN (missing) value is written ``nan``.

    Parameters
    ----------
    path : str or path-like
    X : array-like of shape (n_frames, 3 J), (n_frames, 4 J) or (n_frames, J, 3 or 4)
        Skeleton rows; confidences (``4 J`` columns, or the fourth channel)
        are written as ``<joint>_conf`` columns.
    skeleton : str or Skeleton, default="kinect20"
    frame_ids : array-like of int of shape (n_frames,), default=None
    time : array-like of shape (n_frames,), default=None
        Seconds.
    tags : array-like of shape (n_frames,), default=None

    See Also
    --------
    read_csv : Reads the file back.

    Examples
    --------
    >>> import os, tempfile
    >>> import numpy as np
    >>> from skpose.datasets import make_swings, read_csv, write_csv
    >>> data = make_swings(n_sequences=1, hold_before=0.2, hold_after=0.2, random_state=0)
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = os.path.join(tmp, "swing.csv")
    ...     write_csv(path, data.X, time=data.frame / 30.0, tags=data.tags)
    ...     with open(path) as f:
    ...         header = f.readline().strip().split(",")
    ...     back = read_csv(path)
    >>> header[:4], header[-2:]
    (['time', 'HipCenter_x', 'HipCenter_y', 'HipCenter_z'], ['FootRight_conf', 'tag'])
    >>> bool(np.abs(back.X - data.X).max() <= 5e-7), back.skeleton
    (True, 'kinect20')
    """
    rows = np.asarray(joint_arrays_to_rows(X, skeleton), dtype=np.float64)
    sk = get_skeleton(skeleton)
    has_conf = rows.ndim == 2 and rows.shape[1] == sk.n_columns
    with open(path, "w", encoding="utf-8", newline="\n") as handle:
        writer = CsvRows(
            handle, sk, confidences=has_conf, frame_ids=frame_ids is not None, time=time is not None,
            tags=tags is not None,
        )  # fmt: skip
        writer.write(rows, frame_ids=frame_ids, time=time, tags=tags)


@validate_args({"path": PATH, "skeleton": [*SKELETON, None]})
def read_csv(path, *, skeleton=None):
    """Read a skeleton CSV file (the layout of :func:`write_csv`; header names decide).

    Columns may come in any order. Every joint of the skeleton needs its
    ``_x``, ``_y`` and ``_z`` columns; ``<joint>_conf`` columns (all or
    none), ``frame``, ``time`` and ``tag`` are optional; other columns are
    ignored, whatever they hold (listed in ``ignored_columns``). An empty
    field or ``nan`` is a missing value (a missing joint: estimators impute
    it).

    Parameters
    ----------
    path : str or path-like
    skeleton : str or Skeleton, default=None
        The joints to read. ``None`` takes the registered skeleton (largest
        first) whose every joint has position columns in the file.

    Returns
    -------
    data : :class:`~sklearn.utils.Bunch`
        ``X`` (n_frames, 4 J) positions in skeleton order, then the file's
        confidences (ones when it has none); ``has_confidence``; ``tracked``
        (n_frames,) False for lost frames (every joint zero or missing);
        ``frame_ids`` (the ``frame`` column, else 0, 1, ...); ``time``
        (seconds, or None); ``frame_rate`` (from ``time``, or None);
        ``tags`` (or None); ``skeleton`` (its name); ``joint_names``;
        ``ignored_columns``; ``filename``; ``DESCR``.

    Raises
    ------
    FileNotFoundError
        If ``path`` does not exist.
    ValueError
        For a missing column, a malformed line or a value that is not a
        number, naming the file and line.

    Examples
    --------
    A file from another program: its own column order, a text column.

    >>> import os, tempfile
    >>> from skpose import KINECT20
    >>> from skpose.datasets import read_csv
    >>> names = [f"{j}_{a}" for j in KINECT20.joint_names[::-1] for a in "xyz"]
    >>> values = (KINECT20.template[::-1] + [0.0, 0.0, 2.5]).ravel()
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = os.path.join(tmp, "export.csv")
    ...     with open(path, "w") as f:
    ...         _ = f.write("note,frame," + ",".join(names) + "\\n")
    ...         _ = f.write("standing,7," + ",".join(f"{v:.6f}" for v in values) + "\\n")
    ...     data = read_csv(path)
    >>> data.skeleton, data.frame_ids.tolist(), data.ignored_columns, data.has_confidence
    ('kinect20', [7], ['note'], False)
    >>> data.X[0, :3].tolist()   # HipCenter, the first joint of KINECT20
    [0.0, 0.0, 2.5]
    """
    lines, name = read_lines(path)
    numbered = [(k, line) for k, line in enumerate(lines, start=1) if line.strip()]
    if not numbered:
        raise file_error(name, None, "empty file (expected a header line of column names)")
    header_line, header = numbered[0]
    columns = [c.strip() for c in header.split(",")]
    duplicates = sorted({c for c in columns if columns.count(c) > 1})
    if duplicates:
        raise file_error(name, header_line, f"repeated column names {duplicates}")
    sk = _header_skeleton(columns, skeleton, name, header_line)
    conf_names = [f"{j}_conf" for j in sk.joint_names]
    present = [c for c in conf_names if c in columns]
    if present and len(present) != len(conf_names):
        missing = [c for c in conf_names if c not in columns]
        raise file_error(name, header_line, f"confidence columns for some joints only; missing {missing}")
    has_conf = bool(present)
    wanted = csv_columns(sk, confidences=has_conf, frame_ids=True, time=True, tags=True)
    used = [c for c in wanted if c in columns]
    values = _parse_values(numbered[1:], columns, [columns.index(c) for c in used], name)
    index = {c: k for k, c in enumerate(used)}
    positions = values[:, [index[f"{j}_{a}"] for j in sk.joint_names for a in _AXES]]
    conf = values[:, [index[c] for c in conf_names]] if has_conf else np.ones((len(values), sk.n_joints))
    time = values[:, index["time"]] if "time" in index else None
    frame_ids = _frame_ids(values, index, name, numbered)
    return Bunch(
        X=np.hstack([positions, conf]),
        has_confidence=has_conf,
        tracked=tracked_frames(positions),
        frame_ids=frame_ids,
        time=time,
        frame_rate=frame_rate_from(time),
        tags=values[:, index["tag"]] if "tag" in index else None,
        skeleton=sk.name,
        joint_names=list(sk.joint_names),
        ignored_columns=[c for c in columns if c not in index],
        filename=name,
        DESCR=_CSV_DESCR,
    )


def _header_skeleton(columns, skeleton, name, line):
    present = set(columns)

    def complete(sk):
        return all(f"{j}_{a}" in present for j in sk.joint_names for a in _AXES)

    if skeleton is not None:
        sk = get_skeleton(skeleton)
        if not complete(sk):
            missing = [f"{j}_{a}" for j in sk.joint_names for a in _AXES if f"{j}_{a}" not in present]
            raise file_error(name, line, f"no position columns for {len(missing) // 3 or 1} joint(s) of "
                             f"skeleton {sk.name!r}, e.g. {missing[:3]}")  # fmt: skip
        return sk
    for sk in sorted(registered_skeletons().values(), key=lambda s: -s.n_joints):
        if complete(sk):
            return sk
    known = ", ".join(f"{s.name} ({s.n_joints} joints: {s.joint_names[0]}_x, ...)" for s in registered_skeletons().values())
    raise file_error(
        name, line,
        f"no registered skeleton has all its joints in the header (<joint>_x, <joint>_y, <joint>_z columns); "
        f"registered: {known}",
    )  # fmt: skip


def _parse_values(numbered, columns, keep, name):
    """The numbers of columns ``keep`` (indices into ``columns``) of every data line."""
    n_cols = len(columns)
    tokens = []
    for number, line in numbered:
        fields = line.split(",")
        if len(fields) != n_cols:
            raise file_error(name, number, f"expected {n_cols} comma-separated fields (the header's), got {len(fields)}")
        tokens.append([fields[k].strip() for k in keep])
    flat = ["nan" if t in _MISSING else t for row in tokens for t in row]
    try:
        values = np.array(flat, dtype=np.float64).reshape(len(tokens), len(keep))
    except ValueError:
        for (number, _), row in zip(numbered, tokens, strict=True):
            for k, token in zip(keep, row, strict=True):
                try:
                    float("nan" if token in _MISSING else token)
                except ValueError:
                    raise file_error(name, number, f"column {columns[k]!r}: {token!r} is not a number") from None
        raise  # pragma: no cover
    bad = np.argwhere(np.isinf(values))
    if bad.size:
        row, col = bad[0]
        raise file_error(name, numbered[row][0], f"column {columns[keep[col]]!r}: non-finite value {tokens[row][col]!r}")
    return values


def _frame_ids(values, index, name, numbered):
    if "frame" not in index:
        return np.arange(len(values))
    ids = values[:, index["frame"]]
    bad = np.flatnonzero(~(ids == np.round(ids)))
    if bad.size:
        raise file_error(name, numbered[1 + bad[0]][0], f"frame id {ids[bad[0]]:g} is not a whole number")
    return ids.astype(np.int64)


_CSV_DESCR = """Skeleton CSV file (skpose's layout, docs/readers.rst).

One row a frame; <joint>_x, <joint>_y, <joint>_z columns in metres (Kinect
skeleton space), optional <joint>_conf, frame, time and tag columns. X holds
the positions in the skeleton's column order, then the confidences (ones
when the file has none). Lost frames (every joint zero or missing) have
tracked False.
"""
