"""Smooth time curves: keyframe interpolation and band-limited random processes."""

from __future__ import annotations

import numpy as np
from scipy.ndimage import gaussian_filter1d


def _fritsch_carlson_slopes(t, v):
    """Slopes at the knots that keep a cubic Hermite curve monotone between them.

    The two end slopes are zero: every action starts from and ends in a held pose,
    so the motion leaves the first keyframe and reaches the last one at rest.
    """
    h = np.diff(t)[:, None]
    delta = np.diff(v, axis=0) / h
    m = np.zeros_like(v)
    if len(t) > 2:
        d0, d1 = delta[:-1], delta[1:]
        w0 = 2.0 * h[1:] + h[:-1]
        w1 = h[1:] + 2.0 * h[:-1]
        same = d0 * d1 > 0
        # Weighted harmonic mean of the neighbouring secants; zero at extrema
        # (the top of the backswing is a turning point with zero velocity).
        with np.errstate(divide="ignore", invalid="ignore"):
            hm = (w0 + w1) / (w0 / d0 + w1 / d1)
        m[1:-1] = np.where(same, hm, 0.0)
    return m


def hermite_keyframes(t_keys, values, t):
    """Interpolate keyframe values with a monotone piecewise cubic, zero end slopes.

    Parameters
    ----------
    t_keys : ndarray of shape (n_keys,)
        Strictly increasing keyframe times.
    values : ndarray of shape (n_keys, n_channels)
    t : ndarray of shape (n_frames,)
        Query times; outside ``[t_keys[0], t_keys[-1]]`` the end values hold.

    Returns
    -------
    curves : ndarray of shape (n_frames, n_channels)
        Never overshoots the keyframe values, so a monotone tag stays monotone.
    """
    t_keys = np.asarray(t_keys, dtype=np.float64)
    values = np.asarray(values, dtype=np.float64)
    m = _fritsch_carlson_slopes(t_keys, values)
    tq = np.clip(np.asarray(t, dtype=np.float64), t_keys[0], t_keys[-1])
    k = np.clip(np.searchsorted(t_keys, tq, side="right") - 1, 0, len(t_keys) - 2)
    h = (t_keys[k + 1] - t_keys[k])[:, None]
    s = ((tq - t_keys[k])[:, None]) / h
    s2, s3 = s * s, s * s * s
    h00 = 2 * s3 - 3 * s2 + 1
    h10 = s3 - 2 * s2 + s
    h01 = -2 * s3 + 3 * s2
    h11 = s3 - s2
    return h00 * values[k] + h10 * h * m[k] + h01 * values[k + 1] + h11 * h * m[k + 1]


def smooth_noise(rng, n_frames, shape=(), sigma_frames=6.0):
    """Zero-mean Gaussian process of unit standard deviation, smooth over frames.

    White noise low-passed by a Gaussian kernel of ``sigma_frames`` frames and
    rescaled to unit variance, so amplitudes read directly as standard deviations.

    Returns
    -------
    noise : ndarray of shape (n_frames, *shape)
    """
    pad = int(4 * sigma_frames) + 1
    white = rng.standard_normal((n_frames + 2 * pad,) + tuple(shape))
    if sigma_frames <= 0:
        return white[pad:-pad]
    smooth = gaussian_filter1d(white, sigma_frames, axis=0, mode="nearest")[pad : pad + n_frames]
    # Gain of a unit-area Gaussian kernel on white noise: 1 / sqrt(2 sqrt(pi) sigma).
    return smooth * np.sqrt(2.0 * np.sqrt(np.pi) * sigma_frames)
