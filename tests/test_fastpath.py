"""The optional compiled kernels agree with the numpy reference paths."""

import numpy as np
import pytest

from helpers import toy_skeletons
from skpose import OffsetForestRegressor, TemporalSmoother, _fastpath
from skpose._energy import frame_energy, minimize_frames

pytestmark = pytest.mark.skipif(not _fastpath.available(), reason="numba not installed")


@pytest.fixture
def reference(monkeypatch):
    def use(flag):
        if flag:
            monkeypatch.setenv("SKPOSE_DISABLE_NUMBA", "1")
        else:
            monkeypatch.delenv("SKPOSE_DISABLE_NUMBA", raising=False)
    return use


@pytest.mark.parametrize("n", [40, 300])  # compiled traversal; a large batch
def test_tree_traversal_is_bit_identical(reference, n):
    X, Y, _, _ = toy_skeletons(n_frames=100, n_sequences=3, random_state=1)
    model = OffsetForestRegressor(n_estimators=12, random_state=0).fit(X, Y)
    F = model.normalizer_.transform(X[:n])
    table = model.leaf_table_
    fast_rows, fast_mean = table.rows(F), table.mean(F)
    reference(True)
    np.testing.assert_array_equal(fast_rows, table.rows(F))
    np.testing.assert_array_equal(fast_mean, table.mean(F))
    # one frame at a time (a stream) gives the batch's bits
    np.testing.assert_array_equal(np.vstack([table.mean(F[i:i + 1]) for i in range(0, n, 37)]), fast_mean[::37])


@pytest.mark.parametrize("d, sigma, bounds", [(60, 0.03, None), (60, 0.5, None), (60, 3.0, None),
                                              (4, 0.1, None), (1, 0.02, (0.0, 1.0)), (1, 0.3, (0.0, 1.0))])
def test_compiled_minimiser_matches_the_reference(d, sigma, bounds):
    rng = np.random.default_rng(int(100 * sigma) + d)
    C = rng.normal(size=(25, 30, d)) * 0.1
    prior = rng.normal(size=(25, d)) * 0.1
    if bounds:
        C, prior = np.clip(C + 0.5, 0, 1), np.clip(prior + 0.5, 0, 1)
    inv = np.full(25, 1 / sigma**2) * rng.uniform(0.5, 2.0, 25)
    ref = minimize_frames(C, inv, prior, 0.5, bounds, 1e-8, 500, backend="numpy")
    fast = minimize_frames(C, inv, prior, 0.5, bounds, 1e-8, 500, backend="compiled")
    e_ref = frame_energy(ref[:, None], C, inv, prior, 0.5)
    e_fast = frame_energy(fast[:, None], C, inv, prior, 0.5)
    np.testing.assert_allclose(e_fast, e_ref, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(fast, ref, atol=1e-6)


def test_smoother_agrees_across_paths_and_streams_exactly_on_each(reference):
    X, Y, _, G = toy_skeletons(n_frames=25, n_sequences=3, random_state=2)
    model = TemporalSmoother(OffsetForestRegressor(n_estimators=6, random_state=0), bandwidth=0.4).fit(X, Y, groups=G)
    outs = {}
    for flag in (False, True):
        reference(flag)
        batch = model.predict(X, groups=G)
        live = model.stream()
        rows = np.flatnonzero(G == 1)
        np.testing.assert_array_equal(np.array([live.update(x) for x in X[rows]]), batch[rows])
        outs[flag] = batch
    np.testing.assert_allclose(outs[False], outs[True], atol=1e-6)
