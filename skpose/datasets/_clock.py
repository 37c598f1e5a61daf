"""Clock offset and rate ratio between two recordings of the same motion.

Two devices filming one person have unrelated clocks: a start offset and, as
their crystals differ (or a rate is only known roughly), a rate ratio. Both
are found from the motion itself: the overall joint speed is the same signal
in every coordinate frame, so its normalised cross-correlation over a grid of
rate ratios gives a coarse answer, refined below one sample by a continuous
search. The model is ``t_tracker = offset + rate * t_mocap``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import gaussian_filter1d
from scipy.optimize import minimize
from scipy.signal import correlate

__all__ = ["ClockFit", "motion_signal", "estimate_clock", "interpolate", "check_timestamps"]


@dataclass(frozen=True)
class ClockFit:
    """``t_tracker = offset + rate * t_mocap``, with how sure the correlation is."""

    offset: float
    rate: float
    confidence: float  # normalised correlation at the peak, in [-1, 1]
    margin: float  # peak minus the best correlation away from the peak
    lags: np.ndarray  # the coarse curve at the best rate: offsets (s) ...
    correlation: np.ndarray  # ... and their normalised correlation


def check_timestamps(t, name):
    """1-D finite strictly increasing timestamps, or ValueError naming ``name``."""
    t = np.asarray(t, dtype=np.float64)
    if t.ndim != 1 or t.size < 4:
        raise ValueError(f"{name} timestamps must be a 1-D array of at least 4 times, got shape {t.shape}.")
    if not np.all(np.isfinite(t)):
        raise ValueError(f"{name} timestamps contain NaN or infinite values.")
    steps = np.diff(t)
    if np.any(steps <= 0):
        k = int(np.argmax(steps <= 0))
        raise ValueError(
            f"{name} timestamps are not strictly increasing: t[{k + 1}] = {t[k + 1]:g} s after "
            f"t[{k}] = {t[k]:g} s."
        )
    return t


def interpolate(t, values, t_new):
    """Linear interpolation along axis 0; NaN outside ``[t[0], t[-1]]`` (no extrapolation) and next to NaN."""
    values = np.asarray(values, dtype=np.float64)
    t_new = np.asarray(t_new, dtype=np.float64)
    i = np.clip(np.searchsorted(t, t_new, side="right") - 1, 0, len(t) - 2)
    frac = (t_new - t[i]) / (t[i + 1] - t[i])
    shape = (-1,) + (1,) * (values.ndim - 1)
    out = (1.0 - frac).reshape(shape) * values[i] + frac.reshape(shape) * values[i + 1]
    outside = (t_new < t[0] - 1e-9) | (t_new > t[-1] + 1e-9)
    out[outside] = np.nan
    return out


def motion_signal(t, positions, sigma_s):
    """Overall joint speed (m/s, mean over the joints seen) at each time, smoothed over ``sigma_s`` seconds.

    Speed, unlike a height or a coordinate, is the same in every rigid frame,
    so it can be compared before the frames are registered.
    """
    pos = np.asarray(positions, dtype=np.float64)
    dt = float(np.median(np.diff(t)))
    # Smooth before differentiating: the tracker's jitter is amplified by the derivative.
    sigma = max(sigma_s / dt, 1e-6)
    smooth = _nan_gaussian(pos, sigma)
    speed = np.linalg.norm(np.gradient(smooth, t, axis=0), axis=2)
    with np.errstate(invalid="ignore"), _quiet():
        return np.nanmean(speed, axis=1)


class _quiet:
    def __enter__(self):
        import warnings

        self._ctx = warnings.catch_warnings()
        self._ctx.__enter__()
        warnings.simplefilter("ignore", RuntimeWarning)

    def __exit__(self, *exc):
        return self._ctx.__exit__(*exc)


def _nan_gaussian(values, sigma):
    """Gaussian smoothing along axis 0 that ignores NaN (normalised convolution)."""
    ok = np.isfinite(values)
    num = gaussian_filter1d(np.where(ok, values, 0.0), sigma, axis=0, mode="nearest")
    den = gaussian_filter1d(ok.astype(np.float64), sigma, axis=0, mode="nearest")
    with np.errstate(invalid="ignore", divide="ignore"):
        out = num / den
    out[den < 0.2] = np.nan
    return out


def _masked_ncc(a, b, min_overlap):
    """Normalised correlation of ``a[i]`` with ``b[i - L]`` for every lag ``L`` (NaN = missing).

    Each lag's Pearson correlation uses only the samples both signals have,
    computed for all lags at once by FFT sums. Lags with fewer than
    ``min_overlap`` common samples get -inf.
    """
    ma, mb = np.isfinite(a), np.isfinite(b)
    a0, b0 = np.where(ma, a, 0.0), np.where(mb, b, 0.0)
    fa, fb = ma.astype(float), mb.astype(float)

    def xc(u, v):
        return correlate(u, v, mode="full", method="fft")

    n = xc(fa, fb)
    sa, sb = xc(a0, fb), xc(fa, b0)
    saa, sbb = xc(a0 * a0, fb), xc(fa, b0 * b0)
    sab = xc(a0, b0)
    with np.errstate(invalid="ignore", divide="ignore"):
        cov = sab - sa * sb / n
        va = saa - sa * sa / n
        vb = sbb - sb * sb / n
        r = cov / np.sqrt(np.maximum(va, 0) * np.maximum(vb, 0))
    r[(n < min_overlap - 0.5) | ~np.isfinite(r)] = -np.inf
    lags = np.arange(-(len(b) - 1), len(a))
    return lags, r


def _ncc_at(ta, sa, tb, sb, offset, rate):
    """Pearson correlation of tracker signal and mocap signal mapped by (offset, rate), where both exist."""
    mapped = interpolate(tb, sb, (ta - offset) / rate)
    ok = np.isfinite(mapped) & np.isfinite(sa)
    if ok.sum() < 8:
        return -1.0, int(ok.sum())
    u, v = sa[ok] - sa[ok].mean(), mapped[ok] - mapped[ok].mean()
    den = np.sqrt((u * u).sum() * (v * v).sum())
    return (float((u * v).sum() / den) if den > 0 else -1.0), int(ok.sum())


def estimate_clock(ta, sa, tb, sb, *, rate_range=(0.95, 1.05), max_offset=None, min_overlap=0.5):
    """Find ``offset`` and ``rate`` with ``t_a = offset + rate * t_b`` maximising the signals' correlation.

    Parameters
    ----------
    ta, sa : ndarray of shape (n_a,)
        Tracker timestamps (s) and motion signal.
    tb, sb : ndarray of shape (n_b,)
        Mocap timestamps (its own clock) and motion signal.
    rate_range : (float, float)
        Rate ratios searched; the grid is fine enough that the drift over the
        recording stays under half a tracker frame between grid points.
    max_offset : float, default=None
        Largest ``|offset|`` searched, in seconds; None: any with enough overlap.
    min_overlap : float
        Least overlap, as a fraction of the shorter recording's duration.
    """
    dt = float(np.median(np.diff(ta)))
    grid_a = np.arange(ta[0], ta[-1] + dt / 2, dt)
    ga = interpolate(ta, sa, grid_a)
    dur_b = tb[-1] - tb[0]
    lo, hi = rate_range
    step = 0.5 * dt / max(dur_b * hi, dt)
    rates = np.array([lo]) if hi <= lo else np.linspace(lo, hi, max(2, int(np.ceil((hi - lo) / step)) + 1))
    overlap = min_overlap * min(ta[-1] - ta[0], dur_b * lo) / dt
    best = (-np.inf, None, None, None)
    for rate in rates:
        # mocap signal on the tracker's clock with zero offset, sampled on the tracker grid
        grid_b = np.arange(tb[0] * rate, tb[-1] * rate + dt / 2, dt)
        gb = interpolate(tb, sb, grid_b / rate)
        lags, r = _masked_ncc(ga, gb, overlap)
        offsets = grid_a[0] - grid_b[0] + lags * dt
        if max_offset is not None:
            r = np.where(np.abs(offsets) <= max_offset + dt, r, -np.inf)
        k = int(np.argmax(r))
        if r[k] > best[0]:
            best = (float(r[k]), rate, offsets, r)
    peak, rate, offsets, r = best
    if not np.isfinite(peak):
        raise ValueError(
            "The recordings do not overlap in time: no clock offset within the search range leaves "
            f"{min_overlap:.0%} of the shorter recording in common."
        )
    k = int(np.argmax(r))
    offset = float(offsets[k])
    if 0 < k < len(r) - 1 and np.all(np.isfinite(r[k - 1 : k + 2])):
        den = r[k - 1] - 2 * r[k] + r[k + 1]
        if den < 0:
            offset += 0.5 * (r[k - 1] - r[k + 1]) / den * dt
    margin = _margin(r, k, dt)

    def loss(p):
        # the refinement may not leave the rate range asked for (a short recording's
        # correlation is flat enough in the rate to wander far off otherwise)
        if not lo - 1e-12 <= p[1] <= hi + 1e-12:
            return 1.0
        value, n = _ncc_at(ta, sa, tb, sb, p[0], p[1])
        return -value if n >= overlap else 1.0

    scale = np.array([dt, max(step, 1e-5)])
    if hi <= lo:
        res = minimize(lambda q: loss([q[0] * dt, rate]), np.array([offset / dt]), method="Nelder-Mead",
                       options={"xatol": 1e-3, "fatol": 1e-7, "maxiter": 400})  # fmt: skip
        res.x = np.array([res.x[0], rate / scale[1]])
    else:
        res = minimize(lambda q: loss(q * scale), np.array([offset, rate]) / scale, method="Nelder-Mead",
                       options={"xatol": 1e-3, "fatol": 1e-7, "maxiter": 400})  # fmt: skip
    if -res.fun >= peak - 1e-12:
        offset, rate = float(res.x[0] * scale[0]), float(res.x[1] * scale[1])
        peak = float(-res.fun)
    finite = np.isfinite(r)
    return ClockFit(offset, float(rate), float(peak), margin, offsets[finite], r[finite])


def _margin(r, k, dt):
    """Peak minus the highest correlation outside the peak's lobe (and at least 0.5 s away)."""
    left = k
    while left > 0 and r[left - 1] <= r[left] and np.isfinite(r[left - 1]):
        left -= 1
    right = k
    while right < len(r) - 1 and r[right + 1] <= r[right] and np.isfinite(r[right + 1]):
        right += 1
    w = int(round(0.5 / dt))
    left, right = max(0, min(left, k - w)), min(len(r) - 1, max(right, k + w))
    rest = np.concatenate([r[:left], r[right + 1 :]])
    rest = rest[np.isfinite(rest)]
    return float(r[k] - rest.max()) if rest.size else float(r[k] + 1.0)
