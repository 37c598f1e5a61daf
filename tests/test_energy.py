"""The energy minimiser against brute force, and its batch independence."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize
from scipy.special import logsumexp

from skpose import _fastpath
from skpose._density import log_kernel_density
from skpose._energy import (
    frame_energy,
    mean_over_candidates,
    minimize_frames,
    sequence_energy,
    smooth_offline,
)


# The numpy reference and its compiled twin must both pass every check.
BACKENDS = [
    "numpy",
    pytest.param("compiled", marks=pytest.mark.skipif(not _fastpath.available(), reason="numba not installed")),
]


def _energy_1(y, C, inv_s2, prior, alpha):
    return frame_energy(np.asarray(y, float)[None, None, :], C[None], np.array([inv_s2]), prior[None], alpha)[0, 0]


def _brute_force(C, inv_s2, prior, alpha, bounds=None):
    """Dense-ish global search: L-BFGS from a grid over the hull, keep the best."""
    lo = np.minimum(C.min(0), prior) - 0.1
    hi = np.maximum(C.max(0), prior) + 0.1
    axes = [np.linspace(l, h, 25) for l, h in zip(lo, hi)]
    grid = np.stack(np.meshgrid(*axes), -1).reshape(-1, C.shape[1])
    e = frame_energy(grid[None], C[None], np.array([inv_s2]), prior[None], alpha)[0]
    best = None
    for start in grid[np.argsort(e)[:30]]:
        res = minimize(_energy_1, start, args=(C, inv_s2, prior, alpha), method="L-BFGS-B",
                       bounds=None if bounds is None else [bounds] * C.shape[1])
        if best is None or res.fun < best.fun:
            best = res
    return best.fun


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("sigma", [0.02, 0.1, 0.3, 1.0, 5.0])
@pytest.mark.parametrize("seed", range(6))
def test_matches_brute_force_in_2d(sigma, seed, backend):
    rng = np.random.default_rng(seed)
    C = np.r_[rng.normal(0, 0.3, (4, 2)), rng.normal(0.8, 0.05, (3, 2))]
    prior = rng.normal(0.3, 0.3, 2)
    alpha, inv_s2 = 0.5, 1.0 / sigma**2
    y = minimize_frames(C[None], np.array([inv_s2]), prior[None], alpha, tol=1e-10, max_iter=2000, backend=backend)[0]
    ours = _energy_1(y, C, inv_s2, prior, alpha)
    assert ours <= _brute_force(C, inv_s2, prior, alpha) + 1e-7


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("h", [0.001, 0.01, 0.03, 0.1, 0.5])
@pytest.mark.parametrize("seed", range(5))
def test_tags_match_dense_search(h, seed, backend):
    rng = np.random.default_rng(seed)
    C = np.clip(np.r_[rng.normal(0.3, 0.05, 30), rng.normal(0.7, 0.02, 20)], 0, 1)[:, None]
    prior = np.array([rng.uniform()])
    alpha = 0.5
    y = minimize_frames(C[None], np.array([1 / h**2]), prior[None], alpha, bounds=(0.0, 1.0), backend=backend)[0]
    grid = np.linspace(0, 1, 200001)
    e = frame_energy(grid[None, :, None], C[None], np.array([1 / h**2]), prior[None], alpha)[0]
    assert 0.0 <= y[0] <= 1.0
    assert _energy_1(y, C, 1 / h**2, prior, alpha) <= e.min() + 1e-9


@pytest.mark.parametrize("backend", BACKENDS)
def test_single_start_is_used_only_when_convex_and_agrees_with_all_starts(backend):
    rng = np.random.default_rng(3)
    C = rng.normal(size=(40, 50, 6)) * 0.05
    prior = rng.normal(size=(40, 6)) * 0.05
    for sigma in (0.05, 2.0):
        inv_s2 = np.full(40, 1 / sigma**2)
        auto = minimize_frames(C, inv_s2, prior, 0.5, tol=1e-10, max_iter=5000, backend=backend)
        every = minimize_frames(C, inv_s2, prior, 0.5, tol=1e-10, max_iter=5000, starts="all", backend=backend)
        e_auto = frame_energy(auto[:, None], C, inv_s2, prior, 0.5)
        e_all = frame_energy(every[:, None], C, inv_s2, prior, 0.5)
        assert np.all(e_auto <= e_all + 1e-9)


@pytest.mark.parametrize("backend", BACKENDS)
def test_frames_are_independent_of_the_batch(backend):
    """Bit-identical results whether a frame is minimised alone or with others."""
    rng = np.random.default_rng(0)
    for d, sigma, bounds in ((60, 0.02, None), (60, 0.7, None), (1, 0.03, (0.0, 1.0))):
        C = rng.normal(size=(17, 50, d)) * 0.1
        prior = rng.normal(size=(17, d)) * 0.1
        inv_s2 = np.full(17, 1 / sigma**2) * rng.uniform(0.5, 2, 17)
        batch = minimize_frames(C, inv_s2, prior, 0.5, bounds, backend=backend)
        for i in (0, 5, 16):
            alone = minimize_frames(C[i : i + 1], inv_s2[i : i + 1], prior[i : i + 1], 0.5, bounds, backend=backend)
            assert np.array_equal(alone[0], batch[i])
        assert np.array_equal(mean_over_candidates(C[3:4])[0], mean_over_candidates(C)[3])


def test_density_does_not_underflow():
    rng = np.random.default_rng(0)
    C = rng.normal(size=(4, 50, 60))
    for h in (0.001, 0.01, 0.1):
        lp = log_kernel_density(rng.normal(size=(4, 60)), C, h)
        assert np.all(np.isfinite(lp)) and np.all(lp < -1e3)
    q = rng.normal(size=(4, 60))
    sq = np.sum((q[:, None, :] - C) ** 2, axis=-1)
    for h in (0.001, 0.01, 0.1):
        ref = logsumexp(-sq / h**2, axis=1) - np.log(50)
        np.testing.assert_allclose(log_kernel_density(q, C, h), ref, rtol=1e-12)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 10_000), alpha=st.floats(0.05, 0.95), sigma=st.floats(0.01, 3.0))
def test_offline_energy_never_above_causal(seed, alpha, sigma):
    rng = np.random.default_rng(seed)
    m, K, d = 12, 8, 3
    C = np.cumsum(rng.normal(scale=0.1, size=(m, 1, d)), axis=0) + rng.normal(scale=0.1, size=(m, K, d))
    inv_s2 = np.full(m, 1 / sigma**2)
    causal = np.empty((m, d))
    causal[0] = mean_over_candidates(C[:1])[0]
    for i in range(1, m):
        causal[i] = minimize_frames(C[i : i + 1], inv_s2[i : i + 1], causal[i - 1 : i], alpha, backend="numpy")[0]
    offline = smooth_offline(C, inv_s2, alpha, causal)
    assert sequence_energy(offline, C, inv_s2, alpha) <= sequence_energy(causal, C, inv_s2, alpha) + 1e-9
