"""Start-up: numba's cache finds skpose's kernels, and ``import skpose`` stays light.

Each test runs a new Python process, as a user's application would start.
"""

import os
import subprocess
import sys

import pytest

_CALL = (
    "import numpy as np; from skpose import _fastpath; K = _fastpath._kernels(); "
    "K.tree_mean(np.zeros((1, 3), np.float32), np.zeros((1, 1), np.intp), np.empty((1, 3)))"
)


def _python(code, **env):
    env = {**os.environ, **env}
    for key in [k for k, v in env.items() if v is None]:
        del env[key]
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    return out.stdout + out.stderr


def test_a_new_process_loads_the_cached_kernel(tmp_path):
    pytest.importorskip("numba")
    debug = {"NUMBA_CACHE_DIR": str(tmp_path), "NUMBA_DEBUG_CACHE": "1", "SKPOSE_DISABLE_NUMBA": None}
    first = _python(_CALL, **debug)
    assert "data saved" in first
    second = _python(_CALL, **debug)
    assert "data loaded" in second and "data saved" not in second


def test_no_cache_location_falls_back_to_numpy_with_a_warning():
    pytest.importorskip("numba")
    # what numba does for a read-only install without a writable home: no cache locator
    code = (
        "import warnings, numba.core.caching as c; c.CacheImpl._locator_classes = []\n"
        "from skpose import _fastpath\n"
        "with warnings.catch_warnings(record=True) as w:\n"
        "    warnings.simplefilter('always'); ok = _fastpath.available()\n"
        "print(ok, [str(x.message) for x in w])"
    )
    out = _python(code, SKPOSE_DISABLE_NUMBA=None)
    assert out.startswith("False") and "NUMBA_CACHE_DIR" in out


def test_import_is_light_and_disable_numba_keeps_numba_out():
    heavy = ("numba", "skpose.datasets", "skpose.baselines", "skpose.plotting", "scipy.signal", "matplotlib")
    code = (
        f"import sys, skpose; print(sorted(m for m in {heavy!r} if m in sys.modules))\n"
        "from skpose import _fastpath; print(_fastpath.available(), 'numba' in sys.modules)\n"
        # the lazy submodules are still attributes
        "print(skpose.datasets.__name__, skpose.baselines.__name__, 'datasets' in dir(skpose))"
    )
    assert _python(code, SKPOSE_DISABLE_NUMBA="1").split("\n")[:3] == [
        "[]", "False False", "skpose.datasets skpose.baselines True"]
