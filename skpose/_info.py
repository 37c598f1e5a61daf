"""What skpose runs on: versions of its dependencies and whether the compiled kernels are used."""

from __future__ import annotations

import platform
import sys

__all__ = ["show_versions"]


def show_versions(*, as_dict=False):
    """Print (or return) the versions skpose runs with, and whether its compiled kernels are on.

    Parameters
    ----------
    as_dict : bool, default=False
        Return the information as a dict instead of printing it.

    Returns
    -------
    info : dict or None
        ``skpose``, ``python``, ``platform``, ``numpy``, ``scipy``,
        ``scikit-learn``, ``joblib``, and the optional ``numba``, ``skops``,
        ``onnx`` and ``onnxruntime`` (None when not installed) and
        ``compiled_kernels`` (True when the numba kernels are used; set
        ``SKPOSE_DISABLE_NUMBA=1`` to turn them off).

    Examples
    --------
    >>> import skpose
    >>> info = skpose.show_versions(as_dict=True)
    >>> sorted(info)[:3]
    ['compiled_kernels', 'joblib', 'numba']
    """
    from importlib.metadata import PackageNotFoundError, version

    from . import __version__, _fastpath

    def _version(dist):
        try:
            return version(dist)
        except PackageNotFoundError:
            return None

    info = {
        "skpose": __version__,
        "python": sys.version.split()[0],
        "platform": platform.platform(),
        **{name: _version(name) for name in ("numpy", "scipy", "scikit-learn", "joblib", "numba", "skops", "onnx",
                                               "onnxruntime")},
        "compiled_kernels": _fastpath.available(),
    }
    if as_dict:
        return info
    width = max(map(len, info))
    for key, value in info.items():
        print(f"{key:>{width}}: {value}")
    return None
