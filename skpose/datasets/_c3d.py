"""C3D loading through the optional pure-Python ``c3d`` package."""

from __future__ import annotations

import os
import warnings

import numpy as np

_UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001}


def _import_c3d():
    try:
        import c3d
    except ImportError:
        raise ImportError("read_c3d needs the optional dependency 'c3d': pip install 'skpose[c3d]'") from None
    return c3d


def load_c3d(path):
    """Marker trajectories of a C3D file.

    Returns
    -------
    markers : ndarray of shape (n_frames, n_markers, 3)
        Metres, NaN where the residual marks the marker as missing.
    labels : list of str
    frame_rate : float
    """
    c3d = _import_c3d()
    name = os.fspath(path)
    with open(path, "rb") as handle, warnings.catch_warnings():
        # The package warns (instead of raising) at a premature end of file
        # and about absent analog data; the frame count is checked below.
        warnings.simplefilter("ignore")
        try:
            reader = c3d.Reader(handle)
            expected = reader.last_frame - reader.first_frame + 1
            frames = [points for _, points, _ in reader.read_frames(copy=True)]
        except Exception as exc:  # the package raises struct.error, ValueError, ... on corrupt files
            raise ValueError(f"{name}: not a readable C3D file ({type(exc).__name__}: {exc})") from None
        labels = [str(label).strip() for label in reader.point_labels]
        units = _point_units(reader, name)
        rate = float(reader.point_rate)
    if len(frames) < expected:
        raise ValueError(
            f"{name}, frame {reader.first_frame + len(frames)}: file truncated, the header "
            f"announces {expected} frames but the data ends after {len(frames)}"
        )
    if not frames:
        raise ValueError(f"{name}: no frames")
    points = np.stack(frames)
    markers = points[:, :, :3].astype(np.float64) * units
    markers[points[:, :, 3] < 0] = np.nan
    return markers, labels, rate


def _point_units(reader, name):
    param = reader.get("POINT:UNITS")
    if param is None:
        return _UNITS["mm"]  # the C3D default
    unit = param.string_value.strip().lower()
    if unit not in _UNITS:
        raise ValueError(f"{name}: unsupported POINT:UNITS {unit!r}; expected one of {sorted(_UNITS)}")
    return _UNITS[unit]
