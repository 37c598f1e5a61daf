"""Optional dependencies: imported when a function needs them, with the extra that installs them."""

from __future__ import annotations

import importlib

__all__ = ["require"]


def require(module, extra, feature):
    """``importlib.import_module(module)``, or an ImportError naming ``pip install 'skpose[extra]'``."""
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise ImportError(
            f"{feature} needs the optional dependency {module.split('.')[0]!r}: pip install 'skpose[{extra}]'."
        ) from exc
