"""Regression targets of the offset estimators and their inverse.

* ``"offset"`` (Eq. 3 and 6): :math:`D = (GT - R) / \\lambda(ST)` and
  :math:`CT = R + \\lambda(ST) D`, where the reference R is the input skeleton
  ST, or a cascade's current estimate :math:`CT^{(i)}` (Eq. 10-11).
* ``"absolute"`` (RFRA, Sec. 4.1.2): :math:`\\tilde x_j = (x_j - x_1) / \\lambda(GT)`;
  the prediction is scaled by :math:`\\lambda(ST)` and its hip centre moved to
  the input's.
* ``"exemplar"`` (K-SYS, Sec. 4.1.2): like ``"absolute"`` but divided by the
  exemplar's own :math:`\\lambda(ST)`, so the neighbour's ground truth is scaled
  by :math:`\\lambda(ST) / \\lambda(ST_{nn})`.

Every decoding is affine in the regressed vector, so per-tree candidates decode
the same way as their mean.
"""

from __future__ import annotations

import numpy as np
from sklearn.utils._param_validation import StrOptions

from ._scale import scale_from_positions
from ._validation import skeleton_targets

__all__ = ["TARGETS", "TARGET_CONSTRAINT", "SkeletonTargetTagsMixin", "check_positive_scale", "encode_target",
           "decode_target"]

TARGETS = ("offset", "absolute", "exemplar")
#: The rule of every estimator's ``target`` parameter.
TARGET_CONSTRAINT = [StrOptions(set(TARGETS))]


class SkeletonTargetTagsMixin:
    """Tags of estimators whose target is a whole skeleton (``(n, 3 J)``, required).

    Their ``score`` also takes ground truth as ``(n, J, 3)`` joint arrays, as ``fit`` does.
    """

    def score(self, X, y, sample_weight=None):
        """:math:`R^2` of the predicted joint coordinates (scikit-learn's regressor score).

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features) or (n_samples, J, 3 or 4)
        y : array-like of shape (n_samples, 3 J) or (n_samples, J, 3)
        sample_weight : array-like of shape (n_samples,), default=None

        Returns
        -------
        score : float
        """
        return super().score(X, skeleton_targets(y), sample_weight=sample_weight)

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.target_tags.multi_output = True
        tags.target_tags.single_output = False
        tags.target_tags.required = True
        return tags


def _centred(positions, root):
    return positions - positions[..., root : root + 1, :]


def encode_target(kind, truth, reference, input_scale, skeleton):
    """Regression target for ground-truth positions ``truth`` (n, J, 3).

    Returns an (n, J, 3) array.
    """
    if kind == "offset":
        return (truth - reference) / input_scale[:, None, None]
    if kind == "absolute":
        truth_scale = scale_from_positions(truth, skeleton)
        check_positive_scale(truth_scale, "ground-truth skeletons (y)")
        return _centred(truth, 0) / truth_scale[:, None, None]
    if kind == "exemplar":
        return _centred(truth, 0) / input_scale[:, None, None]
    raise ValueError(f"target must be one of {TARGETS}, got {kind!r}.")


def decode_target(kind, values, reference, inputs, input_scale):
    """Skeleton positions from regressed ``values``.

    Parameters
    ----------
    values : ndarray of shape (n, J, 3) or (n, K, J, 3)
        A prediction, or K candidates, per frame.
    reference, inputs : ndarray of shape (n, J, 3)
        The reference skeleton R and the input ST.
    input_scale : ndarray of shape (n,)
    """
    extra = values.ndim - reference.ndim
    shape = (slice(None),) + (None,) * extra
    lam = input_scale[shape + (None, None)]
    if kind != "offset":
        values = _centred(values, 0)
    # one pass: scale (float32 leaf values become float64 here), then shift in place
    out = np.multiply(values, lam, dtype=np.float64)
    if kind == "offset":
        out += reference[shape]
    else:
        # hip-centred shape placed at the input's hip centre
        out += inputs[shape][..., 0:1, :]
    return out


def check_positive_scale(scale, what):
    bad = np.flatnonzero(~(scale > 0))
    if bad.size:
        raise ValueError(
            f"{bad.size} {what} have zero scale (their stable joints coincide), e.g. row {bad[0]}; "
            "they cannot be normalised (Eq. 3)."
        )

