"""OffsetForestRegressor: the paper's random forest regression of joint offsets (RFR)."""

from __future__ import annotations

import numpy as np
from sklearn.ensemble import ExtraTreesRegressor, RandomForestRegressor
from sklearn.utils._param_validation import StrOptions

from ._compact import compact_trees, restore_trees
from ._docs import fill_doc
from ._leaves import LeafTable
from ._normalizer import SkeletonNormalizer
from ._pairs import AUTO_PAIRS_MIN_ROWS, resolve_joint_pairs
from ._skeleton import get_skeleton
from ._offset import _BaseOffsetRegressor
from ._targets import TARGET_CONSTRAINT

__all__ = ["OffsetForestRegressor", "default_estimator", "fold_estimator"]

_FOREST_PARAMS = (
    "n_estimators",
    "criterion",
    "max_depth",
    "min_samples_split",
    "min_samples_leaf",
    "max_features",
    "max_samples",
    "bootstrap",
    "n_jobs",
    "random_state",
    "verbose",
)

#: The ``ensemble`` choices: scikit-learn's two forests of regression trees.
ENSEMBLES = {"random-forest": RandomForestRegressor, "extra-trees": ExtraTreesRegressor}


def make_forest(ensemble, bootstrap=None, **params):
    """An unfitted forest of ``ensemble``; ``bootstrap=None`` means that forest's own default."""
    cls = ENSEMBLES[ensemble]
    if bootstrap is not None:
        params["bootstrap"] = bootstrap
    return cls(**params)


@fill_doc
class OffsetForestRegressor(_BaseOffsetRegressor):
    """Forest regression of normalised joint offsets, RFR (Shen et al. 2012).

    Learns :math:`f: H(ST) \\to D` with :math:`D = (GT - ST) / \\lambda(ST)`
    (Sec. 3.2, Eq. 3) using scikit-learn's
    :class:`~sklearn.ensemble.ExtraTreesRegressor` (by default) or the paper's
    :class:`~sklearn.ensemble.RandomForestRegressor` (``ensemble``; both with
    squared-error splits, i.e. Eq. 4), and predicts
    :math:`CT = ST + \\lambda(ST) f(H(ST))` (Eq. 6). Each tree's leaf mean
    :math:`F_t(H(ST))` is a candidate; together they form the kernel density
    :math:`P_{H(ST)}(D)` of Eq. 5, which :meth:`log_density` evaluates and
    :class:`TemporalSmoother` optimises. The leaf means of all trees are kept
    in one contiguous float32 table, so :meth:`predict_candidates` for many
    frames is a single indexed read.

    Parameters
    ----------
    n_estimators : int, default=50
        Number of trees T.
    criterion : {"squared_error", "friedman_mse", "absolute_error", "poisson"}, default="squared_error"
    max_depth : int, default=None
    min_samples_split : int or float, default=2
    min_samples_leaf : int or float, default=5
        The paper's leaf size :math:`\\kappa`.
    max_features : {"sqrt", "log2"}, int, float or None, default=0.5
        Fraction of the H(ST) features tried at each split. Half of them gives
        more diverse trees than all (scikit-learn's default): on the
        paper-sized generated correction set, msJE 1.549 instead of 1.650 at
        half the fitting time (``benchmarks/paper.py`` reports both).
    max_samples : int or float, default=None
    bootstrap : bool or None, default=True
        Grow each tree on a bootstrap sample of the training frames (for
        both ensembles: extra-trees on bootstrap samples had the lowest
        error in every column of ``docs/results.rst``, "Ensemble"). ``None``
        takes the ensemble's own default: resampling for the random forest,
        the whole training set for extra-trees.
    ensemble : {"random-forest", "extra-trees"}, default="extra-trees"
        scikit-learn's :class:`~sklearn.ensemble.RandomForestRegressor` (the
        paper's, best split of each tried feature; ``ensemble="random-forest",
        bootstrap=True`` is the paper's RFR) or
        :class:`~sklearn.ensemble.ExtraTreesRegressor` (a random threshold
        per tried feature: smoother leaf means). Extra-trees is the default:
        lower error on the paper-style generated splits, on generated pairs
        with real-tracker-like error and on the real paired recordings of
        issue 17, and three to five times faster to fit (the tables are in
        ``docs/results.rst``, "Ensemble"). Both fill the same leaf table,
        so candidates, :meth:`log_density`, the cascade, the smoother,
        persistence and ONNX export work the same.
    include_confidence : bool, default=True
        Use the confidences :math:`c_j` as features besides the bone directions.
    sensor_features : bool, str or list of str, default=False
        Also use where the person is relative to the sensor (field of view,
        distance, facing angle, size); see :class:`SkeletonNormalizer`.
    joint_pairs : bool, "auto" or list of (str, str), default="auto"
        Also split on the vectors between pairs of joints and their lengths
        (the hands to each other and to the head, hip and shoulder centre;
        knees and ankles to each other), over :math:`\\lambda(ST)`:
        ``True`` the :data:`~skpose.DEFAULT_JOINT_PAIRS`, or the pairs
        named; ``False`` gives the paper's H(ST) alone. ``"auto"`` uses the
        default pairs when ``fit`` gets at least ``AUTO_PAIRS_MIN_ROWS``
        (2,000) rows and the skeleton has their joints (every built-in
        skeleton does), and none otherwise; ``normalizer_.pair_index_`` says
        which were used. The folds a cascade or a smoother fits in place of
        the whole fit (out-of-fold layer inputs, the layer and bandwidth
        checks) decide as the whole fit does, not on their own fewer rows.
        See :class:`SkeletonNormalizer`. The extra columns need data:
        trained on 8 generated swings (1,738 rows) they raised the
        error on new golfers by 1.7 %, on 16 (3,430 rows) they lowered it by
        1.6 %, on 32 by 2.5 %. On generated golf splits held out from
        the benchmark (``load_paper_splits(random_state=1)`` and ``2``, 50
        trees) they lowered RFRCT's msJE by 3.5 % and 3.6 %; on
        real-tracker-like pairs the default forest's error by 2.6 % (5.37 to
        5.23 cm) and RFRCT's by 2.9 %. On the three real Kinect v2
        recordings with optical ground truth, each corrected by a forest of
        the other two (other exercises, 380 frames), they raised it, by 3 %,
        25 % and 2 %: features this specific help when the training motions
        cover the motions corrected, and a corrector of unseen motions is
        better off with ``joint_pairs=False`` (``docs/results.rst``, "Joint
        pairs"); ``"auto"`` leaves them out there for the small training set.
    mirror : bool, default=True
        Also learn from the mirror image of every training pair: the scene
        reflected in the sensor's vertical plane, left and right joints
        swapped (:func:`~skpose.mirror_skeletons`), as if the recording had
        been made of the mirrored motion. It doubles the training rows (and
        the fitting time) and holds if the tracker treats the two sides of
        the body alike, as the built-in tracker profiles do; a tracker that
        errs on one side only loses that bias with it (``mirror=False``, and
        compare the two by cross-validation on your pairs). With 30 trees it
        lowered the msJE of the paper's generated splits by 1.8 % and 7.0 %,
        the error on real-tracker-like pairs by 6.2 %, and on each of three real
        Kinect v2 recordings with optical ground truth, held out in turn
        (``benchmarks/ensembles.py``, ``_real_like.py``, ``paired.py``).
        A custom skeleton whose template is not left-right symmetric has no
        mirror image: ``fit`` then raises ``ValueError`` naming
        ``mirror=False``.
    target : {"offset", "absolute", "exemplar"}, default="offset"
        ``"absolute"`` gives the paper's RFRA baseline (hip-centred GT over
        :math:`\\lambda(GT)`); see :class:`OffsetRegressor`.
    %(skeleton)s
    n_jobs : int, default=None
        Parallel jobs for fitting the trees.
    random_state : int, RandomState instance or None, default=None
    verbose : int, default=0
        Passed to the forest: progress of building the trees (more with 2).

    Attributes
    ----------
    forest_ : RandomForestRegressor or ExtraTreesRegressor
        The fitted forest on H(ST) features.
    normalizer_ : SkeletonNormalizer
    leaf_table_ : LeafTable
        The stacked leaf means of all trees.
    skeleton_ : Skeleton
    unknown_joints_ : ndarray of shape (n_joints,) of bool
        Joints without ground truth in any training row (NaN in ``y``);
        predicted as the tracker gave them (zero offset).
    n_features_in_ : int
    feature_importances_ : ndarray of shape (n_features,)
        Impurity importances of the H(ST) features (names from
        ``normalizer_.get_feature_names_out()``).

    See Also
    --------
    CascadeRegressor : RFRC, Eq. 7-12.
    TemporalSmoother : RFRT / RFRCT, Eq. 13-15.

    Examples
    --------
    >>> from skpose import OffsetForestRegressor
    >>> from skpose.metrics import mean_sum_joint_error
    >>> from skpose.datasets import make_swings
    >>> train = make_swings(n_sequences=4, random_state=0)
    >>> model = OffsetForestRegressor(n_estimators=10, random_state=0).fit(train.X, train.y)
    >>> values, scale = model.predict_candidates(train.X[:3])
    >>> values.shape, scale.shape
    ((3, 10, 60), (3,))
    """

    _parameter_constraints = {
        **_BaseOffsetRegressor._parameter_constraints,
        **{k: RandomForestRegressor._parameter_constraints[k] for k in _FOREST_PARAMS},
        "bootstrap": ["boolean", None],
        "ensemble": [StrOptions(set(ENSEMBLES))],
        "include_confidence": ["boolean"],
        "sensor_features": SkeletonNormalizer._parameter_constraints["sensor_features"],
        "joint_pairs": SkeletonNormalizer._parameter_constraints["joint_pairs"],
        "mirror": ["boolean"],
        "target": TARGET_CONSTRAINT,
    }

    def __init__(
        self,
        n_estimators=50,
        *,
        criterion="squared_error",
        max_depth=None,
        min_samples_split=2,
        min_samples_leaf=5,
        max_features=0.5,
        max_samples=None,
        bootstrap=True,
        ensemble="extra-trees",
        include_confidence=True,
        sensor_features=False,
        joint_pairs="auto",
        mirror=True,
        target="offset",
        skeleton="kinect20",
        n_jobs=None,
        random_state=None,
        verbose=0,
    ):
        self.n_estimators = n_estimators
        self.criterion = criterion
        self.max_depth = max_depth
        self.min_samples_split = min_samples_split
        self.min_samples_leaf = min_samples_leaf
        self.max_features = max_features
        self.max_samples = max_samples
        self.bootstrap = bootstrap
        self.ensemble = ensemble
        self.include_confidence = include_confidence
        self.sensor_features = sensor_features
        self.joint_pairs = joint_pairs
        self.mirror = mirror
        self.target = target
        self.skeleton = skeleton
        self.n_jobs = n_jobs
        self.random_state = random_state
        self.verbose = verbose

    def _fit_regressor(self, batch, D, known=None):
        # the rows before their mirror images: what the crossover was measured in
        pairs = _pairs_for_rows(self.joint_pairs, len(batch) // (2 if self.mirror else 1))
        self.normalizer_ = SkeletonNormalizer(
            skeleton=self.skeleton, include_confidence=self.include_confidence,
            sensor_features=self.sensor_features, joint_pairs=pairs,
        ).fit(batch.X)
        features = self._training_features(batch, D)
        params = {k: getattr(self, k) for k in _FOREST_PARAMS}
        self.forest_ = make_forest(self.ensemble, **params).fit(features, D)
        if known is not None:
            known_leaf_means(self.forest_, features, D, known)
        self._rebuild_derived()

    def _features(self, batch):
        """What the trees split on: H(ST) of the batch (Sec. 3.2)."""
        return self.normalizer_._features(batch.rows, batch.scale)

    def _training_features(self, batch, D):
        # the features of the training rows, given their targets D (a subclass may derive features from them)
        return self._features(batch)

    def _regress(self, batch):
        return self.leaf_table_.mean(self._features(batch))

    def _regress_candidates(self, batch):
        return self.leaf_table_.candidates(self._features(batch))

    @property
    def feature_importances_(self):
        return self.forest_.feature_importances_

    _derived_attributes = ("leaf_table_",)
    # files from before ``ensemble`` hold a random forest grown on bootstrap samples,
    # files from before ``mirror`` learnt from the training rows alone, and files from
    # before ``joint_pairs`` split on H(ST) alone
    _defaults_before_it_existed = {"ensemble": "random-forest", "mirror": False, "joint_pairs": False}

    def _rebuild_derived(self):
        if hasattr(self, "forest_"):
            self.leaf_table_ = LeafTable(self.forest_)

    def __getstate__(self):
        state = super().__getstate__()
        if "forest_" in state:
            # leaf values only, as plain arrays checked on load (see skpose._compact)
            state["forest_"], trees = compact_trees(state["forest_"])
            if trees is not None:
                state["_forest_trees"] = trees
        return state

    def __setstate__(self, state):
        state = dict(state)
        trees = state.pop("_forest_trees", None)
        if trees is not None:
            restore_trees(state["forest_"], trees)
        super().__setstate__(state)


def known_leaf_means(forest, features, D, known, min_known=None):
    """Each leaf's value per output: the mean over its (in-bag) rows whose target is known.

    The trees were grown on ``D`` with unknown entries filled by the output's
    mean known value (so an unknown entry never pulls a split or a leaf
    toward "no correction"). A leaf where fewer than ``min_known`` rows
    (default: the forest's ``min_samples_leaf``, as a count) know an output
    takes, for that output, the known mean of its nearest ancestor node that
    has that many -- the same neighbourhood a tree grown only on the rows
    that know the output would have ended in. Outputs known everywhere keep
    exactly the leaf means scikit-learn computed. Written into the trees, so
    every reader of leaf values (predict, candidates, persistence, export)
    sees them.
    """
    if min_known is None:
        leaf = forest.min_samples_leaf
        min_known = leaf if isinstance(leaf, (int, np.integer)) else max(1, int(np.ceil(leaf * len(D))))
    counts_known = known.sum(axis=0)
    fill = np.where(counts_known > 0, np.where(known, D, 0.0).sum(axis=0) / np.maximum(counts_known, 1), 0.0)
    partial = np.flatnonzero(~known.all(axis=0))
    Dk = np.where(known, D, 0.0)[:, partial]
    K = known[:, partial].astype(np.float64)
    # in-bag rows of each tree, with their bootstrap multiplicity (public since scikit-learn 1.4)
    samples = forest.estimators_samples_ if forest.bootstrap else [slice(None)] * len(forest.estimators_)
    for tree, rows in zip(forest.estimators_, samples):
        t = tree.tree_
        w = np.bincount(np.arange(len(D))[rows], minlength=len(D)).astype(np.float64)
        # every node's sums over the in-bag rows passing through it
        path = tree.decision_path(features).T.tocsr()
        num = np.asarray(path @ (Dk * w[:, None]))
        den = np.asarray(path @ (K * w[:, None]))
        with np.errstate(invalid="ignore", divide="ignore"):
            own = num / den
        node_value = np.empty_like(num)
        node_value[0] = np.where(den[0] > 0, own[0], fill[partial])
        frontier = np.array([0])
        while frontier.size:  # top-down, one depth level at a time
            inner = frontier[t.children_left[frontier] >= 0]
            kids = np.concatenate([t.children_left[inner], t.children_right[inner]])
            parents = np.concatenate([inner, inner])
            node_value[kids] = np.where(den[kids] >= min_known, own[kids], node_value[parents])
            frontier = kids
        used = np.flatnonzero(t.children_left < 0)
        value = t.value  # a view of the tree's buffer: writes go into the tree
        value[np.ix_(used, partial, [0])] = node_value[used][..., None]
        if not np.allclose(t.value[used][:, partial, 0], node_value[used]):
            raise RuntimeError("scikit-learn's tree values are not writable in place; cannot apply NaN targets.")


def _pairs_for_rows(joint_pairs, n_rows):
    """``joint_pairs`` as a fit on ``n_rows`` rows takes it: ``"auto"`` below AUTO_PAIRS_MIN_ROWS is False.

    Otherwise unchanged: the normalizer resolves ``"auto"`` against the skeleton.
    """
    return False if isinstance(joint_pairs, str) and n_rows < AUTO_PAIRS_MIN_ROWS else joint_pairs


def fold_estimator(estimator, n_rows):
    """``estimator`` for a fold that stands for a fit on ``n_rows`` rows: its ``"auto"`` pairs decided.

    ``joint_pairs="auto"`` decides on the rows a forest is fitted on. A
    model fitted on part of them in place of the whole fit (a cascade's
    out-of-fold layer inputs and its layer check, a smoother's check of its
    bandwidth) would then decide on fewer rows and could lack the pairs the
    whole fit has. Every offset forest's ``"auto"`` in ``estimator``
    (nested ones too) becomes what ``n_rows`` rows give: the pairs by name,
    or ``False``. Returns ``estimator`` itself when it has no such ``"auto"``.
    """
    from sklearn.base import clone

    params = estimator.get_params(deep=True) if hasattr(estimator, "get_params") else {}
    decided = {}
    for key, value in params.items():
        if key.rsplit("__", 1)[-1] != "joint_pairs" or not (isinstance(value, str) and value == "auto"):
            continue
        owner = params[key[: -len("__joint_pairs")]] if "__" in key else estimator
        if not isinstance(owner, OffsetForestRegressor):  # a SkeletonNormalizer's "auto" counts no rows
            continue
        pairs = []
        if _pairs_for_rows(value, n_rows) is not False:
            sk = get_skeleton(owner.skeleton)
            pairs = [(sk.joint_names[a], sk.joint_names[b]) for a, b in resolve_joint_pairs(value, sk)]
        decided[key] = pairs or False
    return clone(estimator).set_params(**decided) if decided else estimator


def default_estimator(estimator):
    """``estimator``, or ``OffsetForestRegressor()`` (RFR, on extra-trees by default) when it is None.

    The default of every meta-estimator that wraps an offset model.
    """
    return OffsetForestRegressor() if estimator is None else estimator
