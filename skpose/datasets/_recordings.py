"""One entry point for tracker recordings in any supported format: :func:`read_recording`.

The format comes from the file name's extension and, for ``.txt`` files, from
the count of numbers on the first line; ``reader=`` names it instead. Used by
``skpose correct``.
"""

from __future__ import annotations

import os

from .._params import PATH, validate_args
from .._skeleton import registered_skeletons
from ._azure import read_azure_kinect_json
from ._csv import read_csv
from ._kinect_v2 import KINECT_V2_JOINT_ORDER, read_kinect_v2_text
from ._read_text import file_error
from ._tracker_text import read_kinect_sdk_text, read_msr_action3d

__all__ = ["read_recording", "READERS"]


def _kinect_sdk_text(path):
    """The SDK text layout for the registered skeleton whose ``1 + 3 J`` numbers the first line has."""
    n = _first_line_fields(path)
    for sk in registered_skeletons().values():
        if n == 1 + sk.n_position_columns:
            return read_kinect_sdk_text(path, skeleton=sk)
    return read_kinect_sdk_text(path)  # its error names the line and the expected count


#: Reader name -> function(path) returning the layout of ``docs/readers.rst``.
READERS = {
    "csv": read_csv,
    "azure-json": read_azure_kinect_json,
    "kinect-sdk-text": _kinect_sdk_text,
    "kinect-v2-text": read_kinect_v2_text,
    "msr-action3d": read_msr_action3d,
}

_DESCRIPTIONS = {
    "csv": ".csv, one row a frame, columns named <joint>_x, ... (write_csv)",
    "azure-json": ".json, Azure Kinect Body Tracking offline processor",
    "kinect-sdk-text": ".txt, frame id then 3 numbers a joint on each line (UTKinect, write_kinect_sdk_text)",
    "kinect-v2-text": f".txt, {7 * len(KINECT_V2_JOINT_ORDER)} numbers a line (Kinect v2, KERAAL)",
    "msr-action3d": ".txt, 4 numbers a line, 20 lines a frame (MSR Action3D)",
}
_BY_SUFFIX = {".csv": "csv", ".json": "azure-json"}


def known_formats():
    """A one-line-per-reader description of every format, for messages and ``--help``."""
    return "\n".join(f"  {name:16s}{text}" for name, text in _DESCRIPTIONS.items())


def _first_line_fields(path):
    with open(path, encoding="utf-8-sig", errors="replace") as handle:
        for line in handle:
            if line.strip():
                return len(line.split())
    return 0


def recording_format(path):
    """The reader name for ``path``, from its extension and first line; ValueError listing the formats."""
    name = os.fspath(path)
    suffix = os.path.splitext(name)[1].lower()
    if suffix in _BY_SUFFIX:
        return _BY_SUFFIX[suffix]
    if suffix == ".txt":
        n = _first_line_fields(path)
        if n == 4:
            return "msr-action3d"
        if n == 7 * len(KINECT_V2_JOINT_ORDER):
            return "kinect-v2-text"
        if any(n == 1 + sk.n_position_columns for sk in registered_skeletons().values()):
            return "kinect-sdk-text"
        raise file_error(name, 1, f"{n} numbers on the first line match no known text layout; known formats:\n"
                         f"{known_formats()}\nname one with reader= (--reader on the command line).")  # fmt: skip
    raise file_error(name, None, f"unknown file type {suffix or '(no extension)'!r}; known formats:\n"
                     f"{known_formats()}\nname one with reader= (--reader on the command line).")  # fmt: skip


@validate_args({"path": PATH, "reader": [str, None]})
def read_recording(path, *, reader=None):
    """Read a tracker recording in any supported format.

    ===================  ===================================================
    reader               file
    ===================  ===================================================
    ``csv``              ``.csv`` in the layout of :func:`write_csv`
    ``azure-json``       ``.json`` of the Azure Kinect offline processor
    ``kinect-sdk-text``  ``.txt``, ``frame_id`` then ``3 J`` numbers a line
    ``kinect-v2-text``   ``.txt``, 175 numbers a line (Kinect v2, KERAAL)
    ``msr-action3d``     ``.txt``, 4 numbers a line (MSR Action3D)
    ===================  ===================================================

    Parameters
    ----------
    path : str or path-like
    reader : str, default=None
        One of :data:`READERS`; ``None`` chooses by extension, and for
        ``.txt`` by the count of numbers on the first line.

    Returns
    -------
    data : :class:`~sklearn.utils.Bunch`
        What the reader returns; every reader gives ``X``, ``tracked``,
        ``frame_ids``, ``time``, ``skeleton``, ``joint_names`` and
        ``filename``, plus ``reader`` (the name used).

    Raises
    ------
    ValueError
        For an unknown reader or a file whose format cannot be told, listing
        the known formats, and for a malformed file (naming file and line).

    Examples
    --------
    >>> import os, tempfile
    >>> from skpose.datasets import make_swings, read_recording, write_csv
    >>> data = make_swings(n_sequences=1, hold_before=0.2, hold_after=0.2, random_state=0)
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = os.path.join(tmp, "take.csv")
    ...     write_csv(path, data.X)
    ...     back = read_recording(path)
    >>> back.reader, back.skeleton, back.X.shape == data.X.shape
    ('csv', 'kinect20', True)
    """
    if reader is None:
        reader = recording_format(path)
    elif reader not in READERS:
        raise ValueError(f"Unknown reader {reader!r}; known formats:\n{known_formats()}")
    data = READERS[reader](path)
    data.reader = reader
    return data
