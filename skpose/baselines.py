"""Every baseline of the paper under one API, built from skpose and scikit-learn parts.

Skeleton correction (Sec. 4.1.2, Fig. 6(a)): :func:`ksys_regressor` (the Kinect
system's nearest exemplar), :func:`rfra_regressor` (absolute positions),
:func:`gpr_regressor`, :func:`svr_regressor`, :func:`knn_regressor` and
:func:`rfr_regressor`. Tag prediction (Sec. 4.2.2, Fig. 8(a)): :func:`ksys_tagger`,
:func:`knn_tagger`, :func:`gpr_tagger`, :func:`svr_tagger`, :func:`lr_tagger`
and :func:`rfr_tagger`. Every factory returns an unfitted estimator with the
usual ``fit``/``predict``; :data:`SKELETON_BASELINES` and :data:`TAG_BASELINES`
map the paper's names to the factories.

Examples
--------
>>> from skpose import baselines
>>> sorted(baselines.TAG_BASELINES)
['GPR', 'K-SYS', 'KNN', 'LR', 'RFR', 'SVR']
>>> baselines.svr_regressor()
OffsetRegressor(regressor=Pipeline(...))
"""

from __future__ import annotations

from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel
from sklearn.multioutput import MultiOutputRegressor
from sklearn.neighbors import KNeighborsRegressor
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVR

from ._forest import OffsetForestRegressor, make_forest
from ._logistic import LogisticLinkRegressor
from ._nearest import NearestExemplarRegressor
from ._normalizer import SkeletonNormalizer
from ._offset import OffsetRegressor

__all__ = [
    "LogisticLinkRegressor",
    "SKELETON_BASELINES",
    "TAG_BASELINES",
    "gpr_regressor",
    "gpr_tagger",
    "knn_regressor",
    "knn_tagger",
    "ksys_regressor",
    "ksys_tagger",
    "lr_tagger",
    "rfr_regressor",
    "rfr_tagger",
    "rfra_regressor",
    "svr_regressor",
    "svr_tagger",
]


def _features(skeleton, scale=False):
    steps = [SkeletonNormalizer(skeleton=skeleton)]
    return steps + [StandardScaler()] if scale else steps


def _gp(random_state):
    # Learned amplitude, length scale and noise, as GPML does (the paper's GPR).
    kernel = ConstantKernel(1.0) * RBF(length_scale=1.0) + WhiteKernel(noise_level=0.1)
    return GaussianProcessRegressor(kernel=kernel, normalize_y=True, random_state=random_state)


def ksys_regressor(skeleton="kinect20"):
    """K-SYS: nearest training exemplar, its GT rescaled to the query (Sec. 4.1.2)."""
    return NearestExemplarRegressor(skeleton=skeleton)


def rfr_regressor(n_estimators=50, min_samples_leaf=5, random_state=None, skeleton="kinect20", n_jobs=None):
    """RFR: the paper's random forest on offsets (Eq. 3-6); ``n_jobs`` fits the trees in parallel."""
    return OffsetForestRegressor(
        n_estimators, min_samples_leaf=min_samples_leaf, random_state=random_state, skeleton=skeleton,
        n_jobs=n_jobs, ensemble="random-forest", bootstrap=True, mirror=False, joint_pairs=False,
    )


def rfra_regressor(n_estimators=50, min_samples_leaf=5, random_state=None, skeleton="kinect20", n_jobs=None):
    """RFRA: random forest on hip-centred absolute positions (Sec. 4.1.2)."""
    return OffsetForestRegressor(
        n_estimators, min_samples_leaf=min_samples_leaf, target="absolute",
        random_state=random_state, skeleton=skeleton, n_jobs=n_jobs, ensemble="random-forest", bootstrap=True,
        mirror=False, joint_pairs=False,
    )


def gpr_regressor(random_state=None, skeleton="kinect20"):
    """GPR of offsets with a learned RBF + noise kernel (O(n^3): subsample large sets)."""
    return OffsetRegressor(make_pipeline(*_features(skeleton), _gp(random_state)), skeleton=skeleton)


def svr_regressor(C=1.0, epsilon=0.01, gamma="scale", n_jobs=None, skeleton="kinect20"):
    """RBF support vector regression of offsets, one SVR per output coordinate."""
    svr = MultiOutputRegressor(SVR(kernel="rbf", C=C, epsilon=epsilon, gamma=gamma), n_jobs=n_jobs)
    return OffsetRegressor(make_pipeline(*_features(skeleton, scale=True), svr), skeleton=skeleton)


def knn_regressor(n_neighbors=5, skeleton="kinect20"):
    """k-nearest-neighbour regression of offsets."""
    return OffsetRegressor(
        make_pipeline(*_features(skeleton), KNeighborsRegressor(n_neighbors)), skeleton=skeleton
    )


def ksys_tagger(skeleton="kinect20"):
    """K-SYS for tags: the tag of the nearest training skeleton (Sec. 4.2.2)."""
    return make_pipeline(*_features(skeleton), KNeighborsRegressor(n_neighbors=1))


def knn_tagger(n_neighbors=10, skeleton="kinect20"):
    """k-NN tags; under :class:`TemporalSmoother` this is the paper's KNNS."""
    return make_pipeline(*_features(skeleton), KNeighborsRegressor(n_neighbors=n_neighbors))


def gpr_tagger(random_state=None, skeleton="kinect20"):
    """Gaussian process regression of tags."""
    return make_pipeline(*_features(skeleton), _gp(random_state))


def svr_tagger(C=1.0, epsilon=0.01, gamma="scale", skeleton="kinect20"):
    """RBF support vector regression of tags."""
    return make_pipeline(*_features(skeleton, scale=True), SVR(kernel="rbf", C=C, epsilon=epsilon, gamma=gamma))


def lr_tagger(alpha=1e-3, skeleton="kinect20"):
    """Logistic-link linear regression of tags; predictions always inside (0, 1)."""
    return make_pipeline(*_features(skeleton, scale=True), LogisticLinkRegressor(alpha=alpha))


def rfr_tagger(
    n_estimators=50, min_samples_leaf=5, random_state=None, skeleton="kinect20", n_jobs=None,
    ensemble="random-forest", bootstrap=True,
):
    """Random forest of tags on H(ST) (Eq. 16); its trees are the smoother's candidates.

    The paper's random forest by default. ``ensemble="extra-trees"`` has the
    lower tag RMS on the generated tagging splits, but on the real golf
    swings of MSR Action3D its tags follow the swing less well (median
    Spearman correlation with time 0.79 against 0.86, ``benchmarks/real_golf.py``;
    ``docs/results.rst``, "Ensemble"), and the tags of real recordings are
    what the tagger is for. ``bootstrap=None`` keeps the forest's own default.
    Every split tries all the features (scikit-learn's default for
    regression): trying half of them, as :class:`~skpose.OffsetForestRegressor`
    does, lowers the tag RMS of the generated tagging split (0.335 to 0.315,
    ``benchmarks/pose_tag.py``) but drops the real swings' median Spearman
    correlation from 0.86 to 0.46.
    """
    if ensemble not in ("random-forest", "extra-trees"):
        raise ValueError(f"ensemble must be 'random-forest' or 'extra-trees', got {ensemble!r}.")
    forest = make_forest(
        ensemble, bootstrap, n_estimators=n_estimators, min_samples_leaf=min_samples_leaf,
        random_state=random_state, n_jobs=n_jobs,
    )
    return make_pipeline(*_features(skeleton), forest)


SKELETON_BASELINES = {
    "K-SYS": ksys_regressor,
    "RFRA": rfra_regressor,
    "GPR": gpr_regressor,
    "SVR": svr_regressor,
    "KNN": knn_regressor,
    "RFR": rfr_regressor,
}
TAG_BASELINES = {
    "K-SYS": ksys_tagger,
    "KNN": knn_tagger,
    "GPR": gpr_tagger,
    "SVR": svr_tagger,
    "LR": lr_tagger,
    "RFR": rfr_tagger,
}
