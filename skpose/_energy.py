"""The temporal energy of Eq. 14 / Eq. 18 and its minimisers.

For one frame with candidates :math:`c_1..c_K` (world units), bandwidth
:math:`\\sigma` (:math:`\\lambda_i h_D` for skeletons, :math:`h` for tags) and
the previous output :math:`p`,

.. math::

    E(y) = \\alpha \\bigl(-\\log \\tfrac1K \\sum_k e^{-\\|y - c_k\\|^2 / \\sigma^2}\\bigr)
           + (1 - \\alpha) \\|y - p\\|^2 .

Minimisation is by majorise-minimise (mean-shift with a prior): with
posterior weights :math:`w_k \\propto e^{-\\|y - c_k\\|^2/\\sigma^2}`, Jensen's
inequality bounds the first term by a quadratic, whose minimiser is
:math:`y \\leftarrow (a\\,\\sum_k w_k c_k + b\\,p) / (a + b)` with
:math:`a = \\alpha / \\sigma^2`, :math:`b = 1 - \\alpha`. Each step never
increases E; with box bounds the clipped step keeps that property because the
majoriser is isotropic.

The energy is a non-convex mixture in general. Its Hessian is at least
:math:`2[a (1 - 2 R^2 / \\sigma^2) + b] I`, where R is the largest distance of
a candidate from the candidates' mean (a distribution on points within R of
their mean has covariance at most :math:`R^2 I`). When that bound is
non-negative the energy is convex and one start from the minimiser of its
quadratic part suffices; otherwise every candidate seeds a start and the
lowest converged energy wins. One-dimensional outputs (tags) use an exact
dense search over the candidates' hull followed by refinement.

Every frame is computed independently of the others in a batch, with
elementwise operations and fixed reduction orders, so a frame gets the same
bits whether it is minimised alone (streaming) or with many others.
"""

from __future__ import annotations

import numpy as np

from ._reduce import row_mean, row_sum

__all__ = [
    "mean_over_candidates",
    "neg_log_density",
    "frame_energy",
    "minimize_frames",
    "sequence_energy",
    "smooth_offline",
]


def mean_over_candidates(C):
    """Mean over axis 1 of (n, K, d), accumulated candidate by candidate."""
    acc = C[:, 0].copy()
    for k in range(1, C.shape[1]):
        acc += C[:, k]
    return acc / C.shape[1]


def _sq_dist(Y, C):
    # Y (n, S, d), C (n, K, d) -> (n, S, K)
    diff = Y[:, :, None, :] - C[:, None, :, :]
    return row_sum(diff * diff)


def _neg_lse(q):
    """-log mean_k exp(-q_k) along the last axis, stable for huge q."""
    low = np.min(q, axis=-1, keepdims=True)
    return low[..., 0] - np.log(row_mean(np.exp(low - q)))


def neg_log_density(Y, C, inv_s2):
    """:math:`-\\log P(y)` of Eq. 5/16 for Y (n, S, d) against C (n, K, d); (n, S)."""
    return _neg_lse(_sq_dist(Y, C) * inv_s2[:, None, None])


def frame_energy(Y, C, inv_s2, prior, alpha):
    """Eq. 14/18 for Y (n, S, d); prior (n, d) or None (no temporal term)."""
    e = alpha * neg_log_density(Y, C, inv_s2)
    if prior is not None:
        e = e + (1.0 - alpha) * row_sum((Y - prior[:, None, :]) ** 2)
    return e


def _mm_step(Y, C, inv_s2, prior, a, b, bounds):
    """One majorise-minimise step for Y (n, S, d) with its own prior weight b (n,)."""
    q = _sq_dist(Y, C) * inv_s2[:, None, None]
    w = np.exp(np.min(q, axis=-1, keepdims=True) - q)
    w /= row_sum(w)[..., None]
    # sum over K via a contiguous last axis, so the order is fixed per frame
    m = row_sum(np.swapaxes(w[..., None] * C[:, None, :, :], 2, 3))
    if prior is None:
        out = m
    else:
        out = (a[:, None, None] * m + b[:, None, None] * prior[:, None, :]) / (a + b)[:, None, None]
    return out if bounds is None else np.clip(out, bounds[0], bounds[1])


def _iterate(Y, C, inv_s2, prior, a, b, bounds, tol, max_iter):
    """Run MM steps on every (frame, start) until its step is below tol * sigma.

    Converged starts are frozen, so each result depends on its own frame only.
    """
    n, S, d = Y.shape
    Y = Y.copy()
    flat = Y.reshape(n * S, d)
    frame = np.repeat(np.arange(n), S)
    thresh = np.repeat(tol / np.sqrt(inv_s2), S)
    active = np.arange(n * S)
    for _ in range(max_iter):
        if active.size == 0:
            break
        f = frame[active]
        new = _mm_step(
            flat[active][:, None, :],
            C[f],
            inv_s2[f],
            None if prior is None else prior[f],
            a[f],
            None if b is None else b[f],
            bounds,
        )[:, 0]
        step = np.max(np.abs(new - flat[active]), axis=-1)
        flat[active] = new
        active = active[step > thresh[active]]
    return Y


def _convex(C, mean, inv_s2, a, b):
    """Certificate that the frame's energy is convex (see module docstring)."""
    R2 = np.max(row_sum((C - mean[:, None, :]) ** 2), axis=-1)
    return a * (1.0 - 2.0 * R2 * inv_s2) + (0.0 if b is None else b) >= 0


def _starts(C, mean, prior, a, b):
    """Minimisers of the quadratic parts: around the mean, and around each candidate."""
    centres = np.concatenate([mean[:, None, :], C], axis=1)
    if prior is None:
        return centres
    return (a[:, None, None] * centres + b[:, None, None] * prior[:, None, :]) / (a + b)[:, None, None]


def _minimize_1d(C, inv_s2, prior, alpha, a, b, bounds, tol, max_iter):
    """Exact dense search over the hull of candidates and prior, then refinement."""
    n, K, _ = C.shape
    pts = C[:, :, 0] if prior is None else np.concatenate([C[:, :, 0], prior], axis=1)
    lo, hi = pts.min(axis=1), pts.max(axis=1)
    if bounds is not None:
        lo, hi = np.clip(lo, *bounds), np.clip(hi, *bounds)
    sigma = 1.0 / np.sqrt(inv_s2)
    # Basins of a Gaussian mixture are at least ~sigma wide: a grid of sigma / 4
    # lands in every one; the cap keeps tiny bandwidths tractable.
    n_grid = np.minimum(np.ceil((hi - lo) / (0.25 * sigma)).astype(int) + 1, 4097)
    # Each frame keeps its own grid (padding scored +inf), so a frame's result
    # does not depend on the other frames of the batch.
    j = np.arange(int(n_grid.max()))[None, :]
    step = (hi - lo) / np.maximum(n_grid - 1, 1)
    grid = lo[:, None] + np.minimum(j, (n_grid - 1)[:, None]) * step[:, None]
    e = frame_energy(grid[:, :, None], C, inv_s2, prior, alpha)
    e[j >= n_grid[:, None]] = np.inf
    G = j.shape[1]
    # the three best grid points seed refinements; the best refined energy wins
    seeds = np.argsort(e, axis=1, kind="stable")[:, : min(3, G)]
    Y0 = np.take_along_axis(grid, seeds, axis=1)[:, :, None]
    Y = _iterate(Y0, C, inv_s2, prior, a, b, bounds, tol, max_iter)
    e_ref = frame_energy(Y, C, inv_s2, prior, alpha)
    best = np.argmin(e_ref, axis=1)
    return Y[np.arange(n), best]


def minimize_frames(C, inv_s2, prior, alpha, bounds=None, tol=1e-6, max_iter=200, starts="auto"):
    """argmin of Eq. 14/18 for a batch of independent frames.

    Parameters
    ----------
    C : ndarray of shape (n, K, d)
        Candidates in world units.
    inv_s2 : ndarray of shape (n,)
        :math:`1 / \\sigma^2` per frame.
    prior : ndarray of shape (n, d) or None
        Previous outputs; ``None`` minimises :math:`-\\log P` alone.
    alpha : float
    bounds : (low, high) or None
    tol : float
        Stop a start when its step is below ``tol * sigma``.
    max_iter : int
    starts : {"auto", "all"}
        ``"auto"`` uses one start when the convexity certificate holds.

    Returns
    -------
    y : ndarray of shape (n, d)
    """
    n, K, d = C.shape
    a = alpha * inv_s2
    b = None if prior is None else np.full(n, 1.0 - alpha)
    if d == 1:
        return _minimize_1d(C, inv_s2, prior, alpha, a, b, bounds, tol, max_iter)
    mean = mean_over_candidates(C)
    S0 = _starts(C, mean, prior, a, b)
    if bounds is not None:
        S0 = np.clip(S0, bounds[0], bounds[1])
    out = np.empty((n, d))
    single = _convex(C, mean, inv_s2, a, b) if starts == "auto" else np.zeros(n, bool)
    for mask, S in ((single, 1), (~single, K + 1)):
        idx = np.flatnonzero(mask)
        if idx.size == 0:
            continue
        sub_prior = None if prior is None else prior[idx]
        Y = _iterate(
            S0[idx, :S], C[idx], inv_s2[idx], sub_prior, a[idx], None if b is None else b[idx],
            bounds, tol, max_iter,
        )
        if S == 1:
            out[idx] = Y[:, 0]
        else:
            e = frame_energy(Y, C[idx], inv_s2[idx], sub_prior, alpha)
            out[idx] = Y[np.arange(idx.size), np.argmin(e, axis=1)]
    return out


def sequence_energy(Y, C, inv_s2, alpha):
    """Total energy of one sequence: sum of Eq. 14 terms over all its frames.

    Y (m, d), C (m, K, d), inv_s2 (m,). The first frame has no temporal term.
    """
    nld = neg_log_density(Y[:, None, :], C, inv_s2)[:, 0]
    smooth = np.sum(row_sum((Y[1:] - Y[:-1]) ** 2))
    return float(alpha * nld.sum() + (1.0 - alpha) * smooth)


def _viterbi(states, C, inv_s2, alpha):
    """Best path through per-frame discrete states under the total energy.

    states (m, S, d) -> (m, d).
    """
    m = states.shape[0]
    unary = alpha * neg_log_density(states, C, inv_s2)  # (m, S)
    cost = unary[0].copy()
    back = np.zeros((m, states.shape[1]), dtype=np.intp)
    for i in range(1, m):
        diff = states[i][:, None, :] - states[i - 1][None, :, :]
        total = cost[None, :] + (1.0 - alpha) * row_sum(diff * diff)
        back[i] = np.argmin(total, axis=1)
        cost = total[np.arange(total.shape[0]), back[i]] + unary[i]
    path = np.empty(m, dtype=np.intp)
    path[-1] = int(np.argmin(cost))
    for i in range(m - 1, 0, -1):
        path[i - 1] = back[i, path[i]]
    return states[np.arange(m), path]


def smooth_offline(C, inv_s2, alpha, causal, bounds=None, tol=1e-6, max_iter=200, max_sweeps=100):
    """Non-causal minimum of the total energy of one sequence.

    Dynamic programming (Viterbi) over each frame's candidates, their mean and
    the causal output picks the best discrete path — never worse than the
    causal solution, which is one of its paths — then red-black block
    coordinate descent refines it: frames of one parity are independent given
    the others, so each half-sweep is a batch of exact MM minimisations with
    the prior at the neighbours' mean and weight :math:`2(1-\\alpha)`
    (:math:`1-\\alpha` at the ends). No step increases the energy.

    C (m, K, d), inv_s2 (m,), causal (m, d) -> (m, d).
    """
    m, K, d = C.shape
    if m == 1 or alpha >= 1.0:
        return causal.copy()
    states = np.concatenate([C, mean_over_candidates(C)[:, None, :], causal[:, None, :]], axis=1)
    Y = _viterbi(states, C, inv_s2, alpha)
    a = alpha * inv_s2
    n_nb = np.full(m, 2.0)
    n_nb[0] = n_nb[-1] = 1.0
    b = (1.0 - alpha) * n_nb
    energy = sequence_energy(Y, C, inv_s2, alpha)
    for _ in range(max_sweeps):
        for parity in (0, 1):
            idx = np.arange(parity, m, 2)
            nb_sum = np.zeros((idx.size, d))
            left, right = idx - 1, idx + 1
            has_l, has_r = left >= 0, right < m
            nb_sum[has_l] += Y[left[has_l]]
            nb_sum[has_r] += Y[right[has_r]]
            prior = nb_sum / n_nb[idx][:, None]
            # The block optimum of a non-convex energy: start from where we are
            # (so the energy cannot rise) and keep the lower result.
            cur = Y[idx][:, None, :]
            ref = _iterate(cur, C[idx], inv_s2[idx], prior, a[idx], b[idx], bounds, tol, max_iter)
            e_cur = _block_energy(cur, C[idx], inv_s2[idx], prior, alpha, b[idx])
            e_new = _block_energy(ref, C[idx], inv_s2[idx], prior, alpha, b[idx])
            take = e_new < e_cur
            Y[idx[take]] = ref[take, 0]
        new_energy = sequence_energy(Y, C, inv_s2, alpha)
        if energy - new_energy <= tol * max(1.0, abs(energy)):
            energy = new_energy
            break
        energy = new_energy
    return Y


def _block_energy(Y, C, inv_s2, prior, alpha, b):
    return alpha * neg_log_density(Y, C, inv_s2)[:, 0] + b * row_sum((Y[:, 0] - prior) ** 2)
