"""Mirror images of skeleton rows: the training augmentation of the offset regressors.

A tracker that treats the two sides of the body alike makes, on the mirror
image of a scene, the mirror image of its error. Every training pair then
has a twin: the scene reflected in the sensor's vertical plane (x negated),
left and right joints swapped. The offset regressors add those twins to
their training rows (``mirror=True``), which doubles what they learn from
without a single new recording.
"""

from __future__ import annotations

import numpy as np

from ._docs import fill_doc
from ._params import SKELETON, validate_args
from ._skeleton import get_skeleton
from ._validation import skeleton_layout

__all__ = ["mirror_skeletons"]


@fill_doc
@validate_args({"X": ["array-like"], "skeleton": SKELETON})
def mirror_skeletons(X, skeleton="kinect20"):
    """Skeleton rows reflected in the sensor's vertical plane, left and right swapped.

    Every joint position ``(x, y, z)`` becomes ``(-x, y, z)`` and moves to its
    mirror-image joint's columns (:attr:`Skeleton.mirror_index`), and so does
    its confidence: the left wrist of the image is the right wrist of the
    original, reflected. Reference skeletons appended after the confidences (a
    cascade layer's input) are reflected the same way. Mirroring twice gives
    the rows back exactly. NaN (a joint without ground truth) moves with its
    joint.

    Parameters
    ----------
    X : array-like of shape (n_samples, n_columns)
        Skeleton rows: positions (``3 J`` columns), optionally followed by
        confidences (``J``) and by reference skeletons (``3 J`` each).
    %(skeleton)s

    Returns
    -------
    X_mirrored : ndarray of shape (n_samples, n_columns)

    Raises
    ------
    ValueError
        If the rows are not skeleton rows of ``skeleton``, or if the skeleton's
        template is not left-right symmetric (it has no mirror image).

    Examples
    --------
    >>> import numpy as np
    >>> from skpose import KINECT20, mirror_skeletons
    >>> row = np.hstack([KINECT20.template.ravel(), np.ones(20)])[None]
    >>> row[0, 60 + KINECT20.index("WristLeft")] = 0.5     # the left wrist inferred
    >>> image = mirror_skeletons(row)
    >>> float(image[0, 60 + KINECT20.index("WristRight")])  # is the right wrist of the image
    0.5
    >>> bool(np.allclose(image[0, :60], row[0, :60]))       # the template is its own image
    True
    >>> bool(np.array_equal(mirror_skeletons(image), row))
    True
    """
    sk = get_skeleton(skeleton)
    X = np.asarray(X, dtype=np.float64)
    if X.ndim != 2:
        raise ValueError(f"Expected a 2-D array of skeleton rows, got shape {X.shape}.")
    if sk.mirror_index is None:
        raise ValueError(
            f"Skeleton {sk.name!r} has no mirror image: its template is not left-right symmetric "
            "(some joint has no counterpart at negated x whose parent is its parent's); "
            "do not mirror its rows (mirror=False)."
        )
    has_conf, n_refs = skeleton_layout(X.shape[1], sk, allow_references=True)
    J, p = sk.n_joints, sk.n_position_columns
    image = sk.mirror_index
    flip = np.array([-1.0, 1.0, 1.0])
    out = np.empty_like(X)
    starts = [0] + [p + J * has_conf + k * p for k in range(n_refs)]
    for s in starts:
        block = X[:, s : s + p].reshape(-1, J, 3)
        out[:, s : s + p] = (block[:, image] * flip).reshape(-1, p)
    if has_conf:
        out[:, p : p + J] = X[:, p : p + J][:, image]
    return out
