"""Robust skeleton scale lambda(ST), paper Eq. 1-2."""

from __future__ import annotations

import numpy as np
from sklearn.utils._param_validation import StrOptions

from ._docs import fill_doc
from ._params import SKELETON, validate_args
from ._reduce import row_mean, row_norm, row_sum
from ._skeleton import get_skeleton
from ._validation import check_positions

__all__ = ["skeleton_scale", "scale_from_positions", "world_unit"]


def scale_from_positions(positions, skeleton, method="paper"):
    """Eq. 1-2 on an (n, J, 3) position array; see :func:`skeleton_scale`."""
    sk = get_skeleton(skeleton)
    stable = sk.stable_indices
    parents = sk.parent_index[stable]
    lengths = row_norm(np.take(positions, stable, axis=1) - np.take(positions, parents, axis=1))
    # lambda(j, j_o): ratio of each stable bone to its template length.
    ratios = np.ascontiguousarray(lengths / sk.template_bone_lengths[stable - 1])
    if method == "median":
        return np.median(ratios, axis=1)
    if method != "paper":
        raise ValueError(f"method must be 'paper' or 'median', got {method!r}.")
    mean = row_mean(ratios)[:, None]
    # th = 3 * population standard deviation of the ratios (Eq. 2).
    th = 3.0 * np.sqrt(row_mean((ratios - mean) ** 2))[:, None]
    keep = np.abs(ratios - mean) <= th
    n_keep = row_sum(keep.astype(np.intp))
    robust = row_sum(np.where(keep, ratios, 0.0)) / np.maximum(n_keep, 1)
    fallback = (n_keep == 0) | (th[:, 0] == 0)
    return np.where(fallback, mean[:, 0], robust)


def world_unit(scale):
    """Per-frame factor from normalised (template) to world units: lambda(ST), or 1 where it is 0.

    A degenerate skeleton (its stable joints coincide) has zero scale; a
    bandwidth or offset in template units then keeps its size in metres.
    """
    return np.where(scale > 0, scale, 1.0)


@fill_doc
@validate_args({"X": ["array-like"], "skeleton": SKELETON, "method": [StrOptions({"paper", "median"})]})
def skeleton_scale(X, skeleton="kinect20", method="paper"):
    """Robust scale :math:`\\lambda(ST)` of each skeleton relative to the template.

    Implements Eq. 1-2 of Shen et al. (2012): for every stable joint
    :math:`j \\in J_S` the ratio :math:`\\lambda(j, j_o)` of the bone to its
    parent over the template bone; ratios farther than three (population)
    standard deviations from their mean are discarded and the rest averaged.
    When the spread is zero or every ratio is rejected, the plain mean is used.

    With the nine stable joints of :data:`KINECT20` the 3-sigma test can never
    reject a ratio: by Samuelson's inequality no value of nine lies more than
    :math:`\\sqrt{8} \\approx 2.83` population standard deviations from their
    mean, so Eq. 1 equals the plain mean of the nine ratios. ``method="median"``
    is a robust alternative that ignores up to four bad bones.

    Parameters
    ----------
    X : array-like of shape (n_frames, 60), (n_frames, 80) or (n_frames, 20, 3)
        Skeleton rows (confidences, if present, are ignored) or joint arrays.
    %(skeleton)s
    method : {"paper", "median"}, default="paper"
        ``"paper"`` is Eq. 1-2 exactly; ``"median"`` the median of the ratios.

    Returns
    -------
    scale : ndarray of shape (n_frames,)
        Zero for a degenerate skeleton whose stable joints coincide.

    Examples
    --------
    >>> import numpy as np
    >>> from skpose import KINECT20, skeleton_scale
    >>> T = KINECT20.template[None]
    >>> skeleton_scale(T)
    array([1.])
    >>> skeleton_scale(1.7 * T + np.array([0.3, -1.0, 2.5]))
    array([1.7])
    """
    positions = check_positions(X, skeleton, name="X")
    if not np.all(np.isfinite(positions)):
        raise ValueError("X contains NaN or infinite joint positions; skeleton_scale needs finite input.")
    return scale_from_positions(positions, skeleton, method)
