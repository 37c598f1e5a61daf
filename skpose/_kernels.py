"""The compiled (numba) kernels, defined at module level so that numba's cache finds them.

Imported only by :mod:`skpose._fastpath`, on first use, and only when numba is
installed and ``SKPOSE_DISABLE_NUMBA`` is unset: importing this module imports
numba. ``cache=True`` keys each kernel by this file's content hash, its
qualified name and the argument types, so a new process loads the machine code
an earlier one wrote (milliseconds) instead of compiling it (seconds). That
needs module-level functions: a kernel defined inside a function holds the
kernels it calls in closure cells, numba's cache key then includes the pickled
cells, and a pickled dispatcher carries a per-process id, so every process
missed the cache and wrote a new entry.

Kernels call each other as module globals, resolved when a caller compiles,
so their order in this file does not matter.
"""

import numba
import numpy as np

__all__ = ["tree_rows", "tree_mean", "minimize"]

_tree_jit = numba.njit(cache=True, nogil=True)
# reassociated (vectorised) sums in the minimiser; the tree kernels stay exact
_energy_jit = numba.njit(cache=True, nogil=True, fastmath={"reassoc", "contract", "arcp"})


@_tree_jit
def tree_rows(F, feature, threshold, left, right, roots, node_row, out):
    n, T = out.shape
    # tree-major: one tree's nodes stay in cache while every frame descends it
    for t in range(T):
        for i in range(n):
            node = roots[t]
            while left[node] != -1:
                # float32 feature against the float64 threshold, as sklearn's Tree does
                if F[i, feature[node]] <= threshold[node]:
                    node = left[node]
                else:
                    node = right[node]
            out[i, t] = node_row[node]


@_tree_jit
def tree_mean(values, rows, out):
    n, T = rows.shape
    d = values.shape[1]
    for i in range(n):
        for k in range(d):
            out[i, k] = 0.0
        for t in range(T):
            r = rows[i, t]
            for k in range(d):
                out[i, k] += values[r, k]
        for k in range(d):
            out[i, k] /= T


@_energy_jit
def weights(y, C, inv_s2, w):
    """Unnormalised kernel weights of y into ``w``; returns (min scaled distance, sum of w)."""
    K, d = C.shape
    low = np.inf
    for k in range(K):
        s = 0.0
        for j in range(d):
            t = y[j] - C[k, j]
            s += t * t
        w[k] = s * inv_s2
        if w[k] < low:
            low = w[k]
    total = 0.0
    for k in range(K):
        w[k] = np.exp(low - w[k])
        total += w[k]
    return low, total


@_energy_jit
def prior_term(y, prior):
    s = 0.0
    for j in range(y.shape[0]):
        t = y[j] - prior[j]
        s += t * t
    return s


@_energy_jit
def energy(y, C, inv_s2, alpha, b, prior, has_prior):
    low, total = weights(y, C, inv_s2, np.empty(C.shape[0]))
    e = alpha * (low - np.log(total / C.shape[0]))
    return e + b * prior_term(y, prior) if has_prior else e


@_energy_jit
def step(y, C, inv_s2, alpha, a, b, prior, has_prior, lo, hi, has_bounds, out):
    """One MM step into ``out``; returns the energy at ``y``."""
    K, d = C.shape
    w = np.empty(K)
    low, total = weights(y, C, inv_s2, w)
    e = alpha * (low - np.log(total / K))
    for j in range(d):
        m = 0.0
        for k in range(K):
            m += w[k] * C[k, j]
        out[j] = m / total
    if has_prior:
        e += b * prior_term(y, prior)
        for j in range(d):
            out[j] = (a * out[j] + b * prior[j]) / (a + b)
    if has_bounds:
        for j in range(d):
            out[j] = min(max(out[j], lo[j]), hi[j])
    return e


@_energy_jit
def iterate(Y, C, inv_s2, alpha, a, b, prior, has_prior, lo, hi, has_bounds, tol, max_iter, merge, radius):
    """SQUAREM-accelerated MM from every row of Y (starts), in place."""
    S, d = Y.shape
    sigma = 1.0 / np.sqrt(inv_s2)
    live = np.ones(S, dtype=np.bool_)
    x1 = np.empty(d)
    x2 = np.empty(d)
    xs = np.empty(d)
    x3 = np.empty(d)
    es_all = np.zeros(S)
    for _ in range(max(1, max_iter // 3)):
        any_live = False
        for s in range(S):
            if not live[s]:
                continue
            any_live = True
            x0 = Y[s]
            step(x0, C, inv_s2, alpha, a, b, prior, has_prior, lo, hi, has_bounds, x1)
            e1 = step(x1, C, inv_s2, alpha, a, b, prior, has_prior, lo, hi, has_bounds, x2)
            nr = 0.0
            nv = 0.0
            for j in range(d):
                r = x1[j] - x0[j]
                v = x2[j] - 2.0 * x1[j] + x0[j]
                nr += r * r
                nv += v * v
            nr = np.sqrt(nr)
            nv = np.sqrt(nv)
            st = -max(nr / nv if nv > 0 else 1.0, 1.0)
            for j in range(d):
                r = x1[j] - x0[j]
                v = x2[j] - 2.0 * x1[j] + x0[j]
                xs[j] = x0[j] - 2.0 * st * r + st * st * v
                if has_bounds:
                    xs[j] = min(max(xs[j], lo[j]), hi[j])
            es = step(xs, C, inv_s2, alpha, a, b, prior, has_prior, lo, hi, has_bounds, x3)
            if es > e1:
                step(x2, C, inv_s2, alpha, a, b, prior, has_prior, lo, hi, has_bounds, x3)
            moved = 0.0
            for j in range(d):
                moved = max(moved, abs(x3[j] - x0[j]))
                Y[s, j] = x3[j]
            es_all[s] = es
            if moved <= tol * sigma:
                live[s] = False
        if not any_live:
            break
        if merge and S > 1:
            radius2 = (radius * sigma) ** 2
            for s in range(S):
                if not live[s]:
                    continue
                for t in range(S):
                    if t == s or not live[t]:
                        continue
                    better = es_all[t] < es_all[s] or (es_all[t] == es_all[s] and t < s)
                    if not better:
                        continue
                    dist = 0.0
                    for j in range(d):
                        u = Y[s, j] - Y[t, j]
                        dist += u * u
                    if dist < radius2:
                        live[s] = False
                        break


@_energy_jit
def minimize(C_all, inv_all, prior_all, has_prior, alpha, lo_all, hi_all, has_bounds, tol, max_iter,
             every, keep, radius, grid_step, grid_cap, n_seeds, out):
    n, K, d = C_all.shape
    for i in range(n):
        C = np.empty((K, d))
        centre = np.zeros(d)
        for k in range(K):
            for j in range(d):
                centre[j] += C_all[i, k, j]
        for j in range(d):
            centre[j] /= K
        for k in range(K):
            for j in range(d):
                C[k, j] = C_all[i, k, j] - centre[j]
        inv_s2 = inv_all[i]
        a = alpha * inv_s2
        b = 1.0 - alpha if has_prior else 0.0
        prior = np.empty(d)
        lo = np.empty(d)
        hi = np.empty(d)
        for j in range(d):
            prior[j] = (prior_all[i, j] - centre[j]) if has_prior else 0.0
            lo[j] = lo_all[i, j] - centre[j] if has_bounds else 0.0
            hi[j] = hi_all[i, j] - centre[j] if has_bounds else 0.0
        if d == 1:
            out[i, 0] = _min_1d(C, inv_s2, alpha, a, b, prior, has_prior, lo, hi, has_bounds, tol, max_iter,
                                grid_step, grid_cap, n_seeds) + centre[0]
            continue
        # starts: minimisers of the quadratic parts around the mean (0) and each candidate
        starts = np.empty((K + 1, d))
        for s in range(K + 1):
            for j in range(d):
                c = 0.0 if s == 0 else C[s - 1, j]
                v = (a * c + b * prior[j]) / (a + b) if has_prior else c
                if has_bounds:
                    v = min(max(v, lo[j]), hi[j])
                starts[s, j] = v
        r1 = 0.0
        r2 = 0.0
        for k in range(K):
            s2 = 0.0
            for j in range(d):
                s2 += C[k, j] * C[k, j]
            if s2 > r1:
                r2 = r1
                r1 = s2
            elif s2 > r2:
                r2 = s2
        half = 0.5 * (np.sqrt(r1) + np.sqrt(r2)) if K > 1 else np.sqrt(r1)
        convex = a * (1.0 - 2.0 * half * half * inv_s2) + b >= 0.0
        if convex and not every:
            Y = starts[:1].copy()
        elif every:
            Y = starts.copy()
        else:
            e0 = np.empty(K)
            for k in range(K):
                e0[k] = energy(starts[k + 1], C, inv_s2, alpha, b, prior, has_prior)
            order = np.argsort(e0, kind="mergesort")
            m = min(keep, K + 1)
            Y = np.empty((m, d))
            Y[0] = starts[0]
            for s in range(1, m):
                Y[s] = starts[order[s - 1] + 1]
        iterate(Y, C, inv_s2, alpha, a, b, prior, has_prior, lo, hi, has_bounds, tol, max_iter,
                not every and Y.shape[0] > 1, radius)
        best = 0
        e_best = np.inf
        for s in range(Y.shape[0]):
            e = energy(Y[s], C, inv_s2, alpha, b, prior, has_prior)
            if e < e_best:
                e_best = e
                best = s
        for j in range(d):
            out[i, j] = Y[best, j] + centre[j]


@_energy_jit
def _min_1d(C, inv_s2, alpha, a, b, prior, has_prior, lo, hi, has_bounds, tol, max_iter, grid_step, grid_cap,
            n_seeds):
    K = C.shape[0]
    low = C[0, 0]
    high = C[0, 0]
    for k in range(K):
        low = min(low, C[k, 0])
        high = max(high, C[k, 0])
    if has_prior:
        low = min(low, prior[0])
        high = max(high, prior[0])
    if has_bounds:
        low = min(max(low, lo[0]), hi[0])
        high = min(max(high, lo[0]), hi[0])
    sigma = 1.0 / np.sqrt(inv_s2)
    n_grid = min(int(np.ceil((high - low) / (grid_step * sigma))) + 1, grid_cap)
    stepw = (high - low) / max(n_grid - 1, 1)
    grid = np.empty(n_grid)
    e = np.empty(n_grid)
    y = np.empty(1)
    for g in range(n_grid):
        grid[g] = low + g * stepw
        y[0] = grid[g]
        e[g] = energy(y, C, inv_s2, alpha, b, prior, has_prior)
    order = np.argsort(e, kind="mergesort")
    m = min(n_seeds, n_grid)
    Y = np.empty((m, 1))
    for s in range(m):
        Y[s, 0] = grid[order[s]]
    iterate(Y, C, inv_s2, alpha, a, b, prior, has_prior, lo, hi, has_bounds, tol, max_iter, False, 0.0)
    best = 0
    e_best = np.inf
    for s in range(m):
        ev = energy(Y[s], C, inv_s2, alpha, b, prior, has_prior)
        if ev < e_best:
            e_best = ev
            best = s
    return Y[best, 0]
