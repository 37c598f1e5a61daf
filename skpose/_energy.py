"""The temporal energy of Eq. 14 / Eq. 18 and its minimisers.

For one frame with candidates :math:`c_1..c_K` (world units), bandwidth
:math:`\\sigma` (:math:`\\lambda_i h_D` for skeletons, :math:`h` for tags) and
the prior :math:`p` (the previous output in the paper's Eq. 14/18, or the
damped constant-velocity prediction of ``TemporalSmoother(prior="velocity")``;
either way a point fixed before the frame is minimised, so both backends take
it as an argument and nothing below depends on which),

.. math::

    E(y) = \\alpha \\bigl(-\\log \\tfrac1K \\sum_k e^{-\\|y - c_k\\|^2 / \\sigma^2}\\bigr)
           + (1 - \\alpha) \\|y - p\\|^2 .

Minimisation is by majorise-minimise (mean-shift with a prior): with
posterior weights :math:`w_k \\propto e^{-\\|y - c_k\\|^2/\\sigma^2}`, Jensen's
inequality bounds the first term by a quadratic, whose minimiser is
:math:`y \\leftarrow (a\\,\\sum_k w_k c_k + b\\,p) / (a + b)` with
:math:`a = \\alpha / \\sigma^2`, :math:`b = 1 - \\alpha`. Each step never
increases E; with box bounds the clipped step keeps that property because the
majoriser is isotropic. SQUAREM extrapolation accelerates the steps.

The energy is a non-convex mixture in general. Its Hessian is at least
:math:`2[a (1 - 2 R^2 / \\sigma^2) + b] I`, where R is the largest distance of
a candidate from the candidates' mean (a distribution on points within R of
their mean has covariance at most :math:`R^2 I`). When that bound is
non-negative the energy is convex and one start from the minimiser of its
quadratic part suffices. Otherwise the minimisers of the quadratic parts
around the mean and around every candidate are scored, the best 8 are
iterated (starts that meet within a quarter bandwidth merge) and the lowest
converged energy wins (``starts="all"`` iterates every one). One-dimensional
outputs (tags) use an exact dense search over the candidates' hull followed by
refinement.

Distances use the Gram expansion on candidates centred per frame (accurate to
~1e-14 m^2 for world coordinates) and one matrix product per frame, so a frame
gets the same bits whether it is minimised alone (streaming) or with many.

Two implementations, one choice: this module is the numpy reference and
:mod:`skpose._kernels` its compiled (numba) twin, called through
:mod:`skpose._fastpath`. :func:`minimize_frames`
picks the twin when numba is available (``backend="auto"``), for every frame
alike, so a stream and a batch take the same path. The constants below are
the single source of both.

Adding a term to the energy
---------------------------
1. Here: its value in ``_Frames._terms`` and its quadratic majoriser in
   ``_Frames.step`` (the MM update must stay a weighted mean, so that each step
   never increases E), its weight in ``_Frames.starts`` and in the convexity
   certificate ``_Frames.convex`` (a convex quadratic term only adds to ``b``).
2. The compiled twin in :mod:`skpose._kernels` (``energy``, ``step`` and the
   starts in ``minimize``), with the same arguments; its wrapper
   ``minimize_frames`` in :mod:`skpose._fastpath` passes them.
3. ``sequence_energy`` and ``smooth_offline`` when the term couples frames.
4. The model: what the term needs from the past is the causal state of
   :class:`~skpose.TemporalSmoother` (``_start``/``_next``), see :mod:`skpose._causal`.
5. Tests: a brute-force minimum in ``tests/test_energy.py`` and the parity of
   the twins in ``tests/test_fastpath.py``.
"""

from __future__ import annotations

import numpy as np

from . import _fastpath
from ._reduce import row_sum

# Starts kept for a non-convex frame: the mean's and the 7 best candidates'.
N_KEEP = 8
# Starts closer than this many bandwidths to a better start are merged into it.
MERGE_RADIUS = 0.25
# One-dimensional dense search: grid step in bandwidths, grid size cap, seeds refined.
GRID_STEP = 0.25
GRID_CAP = 4097
N_SEEDS_1D = 3
BACKENDS = ("auto", "numpy", "compiled")

__all__ = [
    "mean_over_candidates",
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


class _Frames:
    """A batch of frames: centred candidates, weights of the two energy terms, bounds.

    Positions ``Y`` handled here are centred on each frame's candidate mean.
    """

    def __init__(self, C, inv_s2, prior, alpha, b=None, bounds=None):
        n, K, d = C.shape
        self.centre = mean_over_candidates(C)
        self.Cc = np.ascontiguousarray(C - self.centre[:, None, :])
        self.CcT = np.ascontiguousarray(np.swapaxes(self.Cc, 1, 2))
        self.cn = row_sum(self.Cc * self.Cc)
        self.inv_s2 = inv_s2
        self.alpha = alpha
        self.a = alpha * inv_s2
        self.prior = None if prior is None else prior - self.centre
        if prior is None:
            self.b = None
        else:
            self.b = np.full(n, 1.0 - alpha) if b is None else b
        if bounds is None:
            self.lo = self.hi = None
        else:
            self.lo = bounds[0] - self.centre
            self.hi = bounds[1] - self.centre

    def take(self, idx):
        new = object.__new__(_Frames)
        for name, value in vars(self).items():
            new.__dict__[name] = value[idx] if isinstance(value, np.ndarray) else value
        return new

    def clip(self, Y):
        return Y if self.lo is None else np.clip(Y, self.lo[:, None, :], self.hi[:, None, :])

    def sq_dist(self, Y):
        """``||y - c_k||^2`` for Y (n, S, d): (n, S, K)."""
        q = row_sum(Y * Y)[:, :, None] - 2.0 * np.matmul(Y, self.CcT) + self.cn[:, None, :]
        return np.maximum(q, 0.0)

    def _terms(self, Y):
        q = self.sq_dist(Y) * self.inv_s2[:, None, None]
        low = np.min(q, axis=-1, keepdims=True)
        w = np.exp(low - q)
        total = row_sum(w)
        energy = self.alpha * (low[..., 0] - np.log(total / q.shape[-1]))
        if self.prior is not None:
            energy = energy + self.b[:, None] * row_sum((Y - self.prior[:, None, :]) ** 2)
        return w, total, energy

    def energy(self, Y):
        """Eq. 14/18 at Y (n, S, d): (n, S)."""
        return self._terms(Y)[2]

    def step(self, Y):
        """One MM step from Y (n, S, d), and the energy at Y."""
        w, total, energy = self._terms(Y)
        m = np.matmul(w / total[..., None], self.Cc)
        if self.prior is not None:
            a, b = self.a[:, None, None], self.b[:, None, None]
            m = (a * m + b * self.prior[:, None, :]) / (a + b)
        return self.clip(m), energy

    def starts(self):
        """Minimisers of the quadratic parts around the mean and each candidate: (n, K+1, d)."""
        centres = np.concatenate([np.zeros_like(self.centre)[:, None, :], self.Cc], axis=1)
        if self.prior is None:
            return self.clip(centres)
        a, b = self.a[:, None, None], self.b[:, None, None]
        return self.clip((a * centres + b * self.prior[:, None, :]) / (a + b))

    def convex(self):
        """Certificate that each frame's energy is convex (see module docstring).

        The weighted covariance of the candidates is at most (diameter / 2)^2 in
        any direction, and the diameter is at most the sum of the two largest
        distances from the mean.
        """
        radii = np.sqrt(np.sort(self.cn, axis=-1)[:, -2:]) if self.cn.shape[1] > 1 else np.sqrt(self.cn)
        half_diam2 = (0.5 * np.sum(radii, axis=-1)) ** 2 if radii.shape[1] > 1 else radii[:, 0] ** 2
        return self.a * (1.0 - 2.0 * half_diam2 * self.inv_s2) + (0.0 if self.b is None else self.b) >= 0


def _iterate(frames, Y, tol, max_iter, merge=False):
    """Minimise from every (frame, start) with SQUAREM-accelerated MM steps.

    SQUAREM (Varadhan & Roland, 2008) extrapolates two MM steps along their
    difference; the extrapolated point is kept only if its energy is below the
    first step's, so the energy never increases. A start stops when its move is
    below ``tol * sigma``; stopped starts are frozen and a frame leaves the
    batch when all its starts stopped, so each result depends on its frame only.

    With ``merge``, a start that comes within ``MERGE_RADIUS * sigma`` of a start of
    lower energy stops: modes of a Gaussian mixture closer than a fraction of
    the bandwidth are one mode (as in mean-shift clustering).
    """
    Y = Y.copy()
    thresh = (tol / np.sqrt(frames.inv_s2))[:, None]
    live = np.ones(Y.shape[:2], dtype=bool)
    rows = np.arange(Y.shape[0])
    sub = frames
    for _ in range(max(1, max_iter // 3)):
        if rows.size == 0:
            break
        x0 = Y[rows]
        x1, _ = sub.step(x0)
        x2, e1 = sub.step(x1)
        r, v = x1 - x0, x2 - 2.0 * x1 + x0
        nr, nv = np.sqrt(row_sum(r * r)), np.sqrt(row_sum(v * v))
        s = -np.maximum(np.divide(nr, nv, out=np.ones_like(nr), where=nv > 0), 1.0)
        xs = sub.clip(x0 - 2.0 * s[..., None] * r + (s * s)[..., None] * v)
        x3, es = sub.step(xs)
        bad = es > e1
        if np.any(bad):
            # rejected extrapolation: plain MM from the second step
            x3 = np.where(bad[..., None], sub.step(x2)[0], x3)
        moving = live[rows]
        Y[rows] = np.where(moving[..., None], x3, x0)
        still = moving & (np.max(np.abs(x3 - x0), axis=-1) > thresh[rows])
        if merge and Y.shape[1] > 1:
            still &= ~_merged(Y[rows], np.where(moving, es, np.inf), MERGE_RADIUS * thresh[rows] / tol)
        live[rows] = still
        keep = np.any(live[rows], axis=1)
        if not np.all(keep):
            rows = rows[keep]
            sub = frames.take(rows)
    return Y


def _merged(Y, energy, radius):
    """Starts within ``radius`` of another start of lower energy (ties: lower index)."""
    diff = Y[:, :, None, :] - Y[:, None, :, :]
    close = row_sum(diff * diff) < (radius * radius)[..., None]
    S = Y.shape[1]
    better = (energy[:, None, :] < energy[:, :, None]) | (
        (energy[:, None, :] == energy[:, :, None]) & (np.arange(S)[None, :] < np.arange(S)[:, None])[None]
    )
    return np.any(close & better, axis=2)


def _best(frames, Y):
    e = frames.energy(Y)
    return Y[np.arange(Y.shape[0]), np.argmin(e, axis=1)]


def _minimize_1d(frames, tol, max_iter):
    """Exact dense search over the hull of candidates and prior, then refinement."""
    pts = frames.Cc[:, :, 0] if frames.prior is None else np.concatenate([frames.Cc[:, :, 0], frames.prior], 1)
    lo, hi = pts.min(axis=1), pts.max(axis=1)
    if frames.lo is not None:
        lo = np.clip(lo, frames.lo[:, 0], frames.hi[:, 0])
        hi = np.clip(hi, frames.lo[:, 0], frames.hi[:, 0])
    sigma = 1.0 / np.sqrt(frames.inv_s2)
    # Basins of a Gaussian mixture are at least ~sigma wide: a grid of sigma / 4
    # lands in every one; the cap keeps tiny bandwidths tractable. Each frame keeps
    # its own grid (padding scored +inf), independent of the rest of the batch.
    n_grid = np.minimum(np.ceil((hi - lo) / (GRID_STEP * sigma)).astype(int) + 1, GRID_CAP)
    j = np.arange(int(n_grid.max()))[None, :]
    step = (hi - lo) / np.maximum(n_grid - 1, 1)
    grid = (lo[:, None] + np.minimum(j, (n_grid - 1)[:, None]) * step[:, None])[:, :, None]
    e = frames.energy(grid)
    e[j >= n_grid[:, None]] = np.inf
    # the best grid points seed refinements; the best refined energy wins
    seeds = np.argsort(e, axis=1, kind="stable")[:, : min(N_SEEDS_1D, j.shape[1])]
    Y0 = np.take_along_axis(grid, seeds[:, :, None], axis=1)
    return _best(frames, _iterate(frames, Y0, tol, max_iter))


def minimize_frames(C, inv_s2, prior, alpha, bounds=None, tol=1e-6, max_iter=200, starts="auto", backend="auto"):
    """argmin of Eq. 14/18 for a batch of independent frames.

    Parameters
    ----------
    C : ndarray of shape (n, K, d)
        Candidates in world units.
    inv_s2 : ndarray of shape (n,)
        :math:`1 / \\sigma^2` per frame.
    prior : ndarray of shape (n, d) or None
        Target of the temporal term (previous outputs, or their extrapolation);
        ``None`` minimises :math:`-\\log P` alone.
    alpha : float
    bounds : (low, high) or None
        Box of the outputs: scalars, or arrays of shape (d,) or (n, d) (per
        column, per frame and column; infinite for an unbounded column).
    tol : float
        Stop a start when its move is below ``tol * sigma``.
    max_iter : int
        Cap on MM steps per start.
    starts : {"auto", "all"}
        ``"auto"`` uses one start when the convexity certificate holds, else
        the mean's start and the 7 candidates' starts of lowest energy, merging
        starts that meet; ``"all"`` iterates from every candidate without
        merging (the reference).
    backend : {"auto", "numpy", "compiled"}, default="auto"
        ``"auto"`` is the compiled twin when numba is available, else numpy.

    Returns
    -------
    y : ndarray of shape (n, d)
    """
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}.")
    if backend == "compiled" or (backend == "auto" and _fastpath.energy_available()):
        return _fastpath.minimize_frames(
            C, inv_s2, prior, alpha, bounds, tol, max_iter, starts=starts, keep=N_KEEP,
            merge=MERGE_RADIUS, grid_step=GRID_STEP, grid_cap=GRID_CAP, n_seeds=N_SEEDS_1D,
        )
    frames = _Frames(C, inv_s2, prior, alpha, bounds=bounds)
    n, K, d = C.shape
    if d == 1:
        return _minimize_1d(frames, tol, max_iter) + frames.centre
    S0 = frames.starts()
    out = np.empty((n, d))
    single = frames.convex() if starts == "auto" else np.zeros(n, bool)
    keep = K + 1 if starts == "all" else min(K + 1, N_KEEP)
    for mask, S in ((single, 1), (~single, K + 1)):
        idx = np.flatnonzero(mask)
        if idx.size == 0:
            continue
        sub = frames.take(idx)
        Y0 = S0[idx, :S]
        if S > keep:
            # the lowest starting energies seed the search (the mean's start always)
            order = np.argsort(sub.energy(Y0)[:, 1:], axis=1, kind="stable")[:, : keep - 1] + 1
            pick = np.concatenate([np.zeros((idx.size, 1), np.intp), order], axis=1)
            Y0 = np.take_along_axis(Y0, pick[:, :, None], axis=1)
        Y = _iterate(sub, Y0, tol, max_iter, merge=starts == "auto")
        out[idx] = Y[:, 0] if S == 1 else _best(sub, Y)
    return out + frames.centre


def frame_energy(Y, C, inv_s2, prior, alpha):
    """Eq. 14/18 at Y (n, S, d); prior (n, d) or None (no temporal term)."""
    frames = _Frames(C, inv_s2, prior, alpha)
    return frames.energy(Y - frames.centre[:, None, :])


def sequence_energy(Y, C, inv_s2, alpha):
    """Total energy of one sequence: sum of Eq. 14 terms over all its frames.

    Y (m, d), C (m, K, d), inv_s2 (m,). The first frame has no temporal term.
    """
    density = frame_energy(Y[:, None, :], C, inv_s2, None, alpha)[:, 0]
    return float(np.sum(density) + (1.0 - alpha) * np.sum(row_sum((Y[1:] - Y[:-1]) ** 2)))


def _viterbi(states, C, inv_s2, alpha):
    """Best path through per-frame discrete states under the total energy.

    states (m, S, d) -> (m, d).
    """
    m = states.shape[0]
    unary = frame_energy(states, C, inv_s2, None, alpha)  # (m, S)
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


def _bounds_of_rows(bounds, idx):
    """The bounds of frames ``idx``: per-frame (n, d) arrays are indexed, others shared."""
    if bounds is None:
        return None
    return tuple(b[idx] if np.ndim(b) == 2 else b for b in bounds)


def smooth_offline(C, inv_s2, alpha, causal, bounds=None, tol=1e-6, max_iter=200, max_sweeps=100):
    """Non-causal minimum of the total energy of one sequence.

    Dynamic programming (Viterbi) over each frame's candidates, their mean and
    the causal output picks the best discrete path — never worse than the
    causal solution, which is one of its paths — then red-black block
    coordinate descent refines it: frames of one parity are independent given
    the others, so each half-sweep is a batch of exact MM minimisations with
    the prior at the neighbours' mean and weight :math:`2(1-\\alpha)`
    (:math:`1-\\alpha` at the ends). No step increases the energy.

    C (m, K, d), inv_s2 (m,), causal (m, d) -> (m, d); bounds as for :func:`minimize_frames`.
    """
    m, K, d = C.shape
    if m == 1 or alpha >= 1.0:
        return causal.copy()
    states = np.concatenate([C, mean_over_candidates(C)[:, None, :], causal[:, None, :]], axis=1)
    Y = _viterbi(states, C, inv_s2, alpha)
    n_nb = np.full(m, 2.0)
    n_nb[0] = n_nb[-1] = 1.0
    energy = sequence_energy(Y, C, inv_s2, alpha)
    for _ in range(max_sweeps):
        for parity in (0, 1):
            idx = np.arange(parity, m, 2)
            left, right = idx - 1, idx + 1
            nb_sum = np.zeros((idx.size, d))
            nb_sum[left >= 0] += Y[left[left >= 0]]
            nb_sum[right < m] += Y[right[right < m]]
            frames = _Frames(
                C[idx], inv_s2[idx], nb_sum / n_nb[idx][:, None], alpha,
                b=(1.0 - alpha) * n_nb[idx], bounds=_bounds_of_rows(bounds, idx),
            )
            # start from where we are, so the block energy cannot rise
            cur = (Y[idx] - frames.centre)[:, None, :]
            ref = _iterate(frames, cur, tol, max_iter)
            take = frames.energy(ref)[:, 0] < frames.energy(cur)[:, 0]
            Y[idx[take]] = ref[take, 0] + frames.centre[take]
        new_energy = sequence_energy(Y, C, inv_s2, alpha)
        done = energy - new_energy <= tol * max(1.0, abs(energy))
        energy = new_energy
        if done:
            break
    return Y
