"""Line-numbered parsing of whitespace-separated numeric text files.

Shared by the MSR Action3D and Kinect SDK text readers. Parsing goes through
one vectorised conversion; only when that fails are the lines rescanned, so
that an error can name the first bad line without slowing down good files.
"""

from __future__ import annotations

import os
from itertools import chain

import numpy as np


def tracked_frames(positions):
    """Frames with a skeleton: trackers write all-zero positions when they lost the person.

    A frame whose every joint is zero or NaN (a missing value) is lost too.
    """
    positions = np.asarray(positions)
    gone = (positions == 0) | np.isnan(positions)
    return ~np.all(gone.reshape(positions.shape[0], -1), axis=1)


def frame_rate_from(time):
    """Frames per second from timestamps in seconds (median step), or None."""
    if time is None or len(time) < 2:
        return None
    step = np.median(np.diff(time))
    return float(1.0 / step) if np.isfinite(step) and step > 0 else None


def file_error(filename, line, message):
    """A ValueError whose text starts with ``"<file>, line <n>: "``."""
    where = f"{filename}, line {line}" if line is not None else f"{filename}"
    return ValueError(f"{where}: {message}")


def read_lines(path):
    """Lines of a text file (without line ends) and the name to use in messages.

    Undecodable bytes are replaced rather than raised on, so that a binary
    file handed to a text reader fails with a line-numbered parse error; a
    UTF-8 byte-order mark (written by some Windows exporters) is dropped.
    """
    name = os.fspath(path)
    with open(path, encoding="utf-8-sig", errors="replace") as handle:
        return handle.read().splitlines(), name


def parse_number_rows(lines, n_columns, filename, first_line=1):
    """Parse non-blank lines of exactly ``n_columns`` finite numbers each.

    Parameters
    ----------
    lines : list of str
        The lines to parse; blank lines are skipped.
    n_columns : int
        Numbers expected on each non-blank line.
    filename : str
        Used in error messages.
    first_line : int, default=1
        Line number of ``lines[0]`` in the file.

    Returns
    -------
    values : ndarray of shape (n_rows, n_columns)
    line_numbers : ndarray of shape (n_rows,)
        File line number of each row.

    Raises
    ------
    ValueError
        Naming the file and the first line with the wrong number of
        columns, a token that is not a number, or a non-finite number.
    """
    tokens, line_numbers = [], []
    for number, line in enumerate(lines, start=first_line):
        fields = line.split()
        if fields:
            tokens.append(fields)
            line_numbers.append(number)
    line_numbers = np.asarray(line_numbers, dtype=np.intp)
    counts = np.fromiter(map(len, tokens), dtype=np.intp, count=len(tokens))
    wrong = np.flatnonzero(counts != n_columns)
    if wrong.size:
        k = wrong[0]
        raise file_error(filename, line_numbers[k], f"expected {n_columns} numbers, got {counts[k]}")
    try:
        values = np.array(list(chain.from_iterable(tokens)), dtype=np.float64)
    except ValueError:
        _raise_first_non_number(tokens, line_numbers, filename)
    values = values.reshape(len(tokens), n_columns)
    bad_rows = np.flatnonzero(~np.all(np.isfinite(values), axis=1))
    if bad_rows.size:
        k = bad_rows[0]
        token = tokens[k][int(np.flatnonzero(~np.isfinite(values[k]))[0])]
        raise file_error(filename, line_numbers[k], f"non-finite value {token!r}")
    return values, line_numbers


def _raise_first_non_number(tokens, line_numbers, filename):
    for fields, number in zip(tokens, line_numbers, strict=True):
        for token in fields:
            try:
                float(token)
            except ValueError:
                raise file_error(filename, number, f"{token!r} is not a number") from None
    raise AssertionError("unreachable: numpy rejected a token that float() accepts")  # pragma: no cover
