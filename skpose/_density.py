"""Kernel density of the candidates: paper Eq. 5 (offsets) and Eq. 16 (tags).

:math:`P(D) = \\frac{1}{T} \\sum_t \\exp(-\\|(D - F_t) / h\\|_2^2)`, evaluated in
log space with the log-sum-exp shift, so that a bandwidth of 0.001 over 60
dimensions (exponents near -1e7) never underflows to ``log 0``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["log_kernel_density", "squared_distances"]


def squared_distances(queries, candidates):
    """``||q - c||^2`` for every query and candidate of each frame.

    Parameters
    ----------
    queries : ndarray of shape (n, Q, d)
    candidates : ndarray of shape (n, T, d)

    Returns
    -------
    sq : ndarray of shape (n, Q, T)
    """
    # Explicit differences, not the Gram expansion: exact zero at a candidate and
    # no cancellation when candidates sit far from the origin (world metres).
    diff = queries[:, :, None, :] - candidates[:, None, :, :]
    return np.einsum("nqtd,nqtd->nqt", diff, diff)


def _logsumexp(a, axis):
    peak = np.max(a, axis=axis, keepdims=True)
    return np.log(np.sum(np.exp(a - peak), axis=axis)) + np.squeeze(peak, axis=axis)


def log_kernel_density(queries, candidates, bandwidth):
    """Log of the candidates' kernel density at each query (Eq. 5 / Eq. 16).

    Parameters
    ----------
    queries : ndarray of shape (n, d) or (n, Q, d)
        Points at which to evaluate, per frame.
    candidates : ndarray of shape (n, T, d)
        The T candidates (tree predictions, neighbours' targets) of each frame.
    bandwidth : float or ndarray of shape (n,)
        Kernel bandwidth in the units of the candidates, per frame if an array.

    Returns
    -------
    log_p : ndarray of shape (n,) or (n, Q)
        :math:`\\log \\frac{1}{T} \\sum_t \\exp(-\\|(y - c_t)/h\\|^2)`; finite
        for any finite input and positive bandwidth.

    Examples
    --------
    >>> import numpy as np
    >>> from skpose._density import log_kernel_density
    >>> cands = np.zeros((1, 50, 60))
    >>> float(log_kernel_density(np.full((1, 60), 0.5), cands, 0.001)[0])
    -15000000.0
    """
    q = np.asarray(queries, dtype=np.float64)
    c = np.asarray(candidates, dtype=np.float64)
    single = q.ndim == 2
    if single:
        q = q[:, None, :]
    if c.ndim != 3 or q.ndim != 3 or q.shape[0] != c.shape[0] or q.shape[2] != c.shape[2]:
        raise ValueError(
            f"queries {np.shape(queries)} and candidates {c.shape} must be (n, [Q,] d) and (n, T, d)."
        )
    h = np.asarray(bandwidth, dtype=np.float64)
    if np.any(~np.isfinite(h)) or np.any(h <= 0):
        raise ValueError("bandwidth must be positive and finite.")
    h2 = np.broadcast_to(h, (c.shape[0],))[:, None, None] ** 2
    out = _logsumexp(-squared_distances(q, c) / h2, axis=2) - np.log(c.shape[1])
    return out[:, 0] if single else out
