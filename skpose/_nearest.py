"""NearestExemplarRegressor: the paper's Kinect nearest-exemplar baseline, K-SYS."""

from __future__ import annotations

from numbers import Integral

from sklearn.neighbors import KNeighborsRegressor
from sklearn.pipeline import make_pipeline
from sklearn.utils._param_validation import Interval

from ._docs import fill_doc
from ._normalizer import SkeletonNormalizer
from ._offset import _BaseOffsetRegressor

__all__ = ["NearestExemplarRegressor"]


@fill_doc
class NearestExemplarRegressor(_BaseOffsetRegressor):
    """Nearest training exemplar in H(ST) space, rescaled to the query (K-SYS).

    The approach of the Kinect system the paper compares with (Sec. 4.1.2):
    find the nearest training ST in the normalised feature space H(ST); its
    ground truth, scaled by :math:`\\lambda(ST) / \\lambda(ST_{nn})` and placed at
    the query's hip centre, is the output. With ``n_neighbors > 1`` the
    neighbours' rescaled ground truths are averaged and each is a candidate.

    Parameters
    ----------
    n_neighbors : int, default=1
    metric : str, default="euclidean"
        Any metric of :class:`~sklearn.neighbors.KNeighborsRegressor`.
    include_confidence : bool, default=True
    %(skeleton)s
    n_jobs : int, default=None

    Attributes
    ----------
    regressor_ : Pipeline
        SkeletonNormalizer followed by the fitted KNeighborsRegressor.
    skeleton_ : Skeleton
    unknown_joints_ : ndarray of shape (n_joints,) of bool
        Joints without ground truth in any training row (NaN in ``y``);
        predicted as the tracker gave them.
    n_features_in_ : int

    Examples
    --------
    >>> from skpose import NearestExemplarRegressor
    >>> from skpose.datasets import make_swings
    >>> data = make_swings(n_sequences=2, random_state=0)
    >>> NearestExemplarRegressor().fit(data.X, data.y).predict(data.X[:4]).shape
    (4, 60)
    """

    _parameter_constraints = {
        **_BaseOffsetRegressor._parameter_constraints,
        "n_neighbors": [Interval(Integral, 1, None, closed="left")],
        "metric": [str],
        "include_confidence": ["boolean"],
        "n_jobs": [Integral, None],
    }

    def __init__(
        self, n_neighbors=1, *, metric="euclidean", include_confidence=True, skeleton="kinect20", n_jobs=None
    ):
        self.n_neighbors = n_neighbors
        self.metric = metric
        self.include_confidence = include_confidence
        self.skeleton = skeleton
        self.n_jobs = n_jobs

    def _target_kind(self):
        return "exemplar"

    def _make_regressor(self):
        return make_pipeline(
            SkeletonNormalizer(skeleton=self.skeleton, include_confidence=self.include_confidence),
            KNeighborsRegressor(n_neighbors=self.n_neighbors, metric=self.metric, n_jobs=self.n_jobs),
        )
