"""TemporalSmoother: the causal temporal constraint of Eq. 13-15 and 17-18 (RFRT, RFRCT)."""

from __future__ import annotations

from numbers import Integral, Real

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin, clone
from sklearn.exceptions import NotFittedError
from sklearn.frozen import FrozenEstimator
from sklearn.utils._param_validation import HasMethods, Interval, StrOptions
from sklearn.utils.metadata_routing import (
    MetadataRouter,
    MethodMapping,
    _routing_enabled,
    process_routing,
)
from sklearn.utils.validation import has_fit_parameter, validate_data

from ._bones import length_keeper
from ._candidates import candidate_source
from ._causal import SequenceModelMixin, run_causal
from ._energy import mean_over_candidates, minimize_frames, sequence_energy, smooth_offline
from ._folds import fit_on_folds, sequence_cv
from ._forest import default_estimator
from ._scale import world_unit
from ._state import DerivedStateMixin
from ._validation import check_groups, conform_skeleton_input, sequence_indices, skeleton_of, skeleton_targets
from ._verbose import VERBOSE, Progress, timed

__all__ = ["TemporalSmoother"]


class TemporalSmoother(DerivedStateMixin, SequenceModelMixin, RegressorMixin, BaseEstimator):
    """Temporal consistency over the candidates' density (Shen et al. 2012, Sec. 3.3.4, 3.4).

    The wrapped estimator gives, for every frame i, candidates :math:`c_{i,t}`
    (one per tree, or per neighbour) whose kernel density is Eq. 5 / Eq. 16.
    The first frame of a sequence takes the estimator's mean prediction; every
    later frame takes (Eq. 13-15, 17-18)

    .. math::

        y_i = \\arg\\min_y\\; \\alpha \\bigl(-\\log P_i(y)\\bigr)
              + (1 - \\alpha) \\|y - y_{i-1}\\|^2,

    with the kernel bandwidth :math:`\\sigma_i = \\lambda(ST_i)\\, h` in world
    units for skeleton estimators (so that :math:`h` is the paper's
    :math:`h_D`) and :math:`\\sigma_i = h` otherwise (tags, :math:`h_\\Upsilon`).
    The energy is a non-convex mixture: it is minimised by majorise-minimise
    iterations from one start when a convexity certificate holds and from every
    candidate otherwise, and by an exact dense search for one-dimensional
    outputs (see :mod:`skpose._energy`).

    ``mode="offline"`` minimises the same energy summed over the whole
    sequence, non-causally, by dynamic programming over the candidates followed
    by block coordinate descent; its total energy is never above the causal
    solution's.

    Parameters
    ----------
    estimator : estimator, default=None
        A model with candidates: :class:`OffsetForestRegressor` (RFRT),
        :class:`CascadeRegressor` (RFRCT), a ``RandomForestRegressor``,
        ``ExtraTreesRegressor`` or ``KNeighborsRegressor`` (KNNS), possibly at the
        end of a Pipeline or inside ``FrozenEstimator``. ``None`` means
        ``OffsetForestRegressor()``.
    alpha : float in [0, 1], default=0.5
        Weight of the density term; ``1 - alpha`` weighs the temporal term.
    bandwidth : float or "auto", default="auto"
        :math:`h` in the estimator's normalised target units (0.001-10 are all
        handled). ``"auto"`` picks, at fit time, the bandwidth whose
        broad-kernel smoothing gain best trades lag against noise for the
        training sequences (see ``_auto_bandwidth``; it costs two extra fits on
        half the data each). The paper's values are ``h_D = 0.01`` (skeletons)
        and ``h_Y = 0.03`` (tags); ``GridSearchCV`` over ``bandwidth`` and
        ``alpha`` usually does a little better than ``"auto"``. ``"auto"`` then
        checks the choice out of fold: on each half, the smoother over the
        model fitted on the other half against that model's per-frame output;
        when smoothing does not lower the squared error there, ``predict`` and
        ``stream`` give the per-frame output (``per_frame_``). A tracker whose
        error is smooth in time, as a real one's on a new person, leaves the
        smoother little noise to remove and some lag to add.
    bounds : (low, high) or None, default=None
        Box constraint on every output, e.g. ``(0, 1)`` for tags. A smoother
        with bounds is a tagger: skeleton targets (``3 J`` columns) are refused
        at fit with a message saying so.
    mode : {"causal", "offline"}, default="causal"
    tol : float, default=1e-6
        Convergence threshold of the minimiser, relative to :math:`\\sigma_i`.
    max_iter : int, default=200
        Iteration cap of the minimiser, per start.
    bone_lengths : {"free", "sequence"}, default="free"
        ``"sequence"`` keeps each person's bones at one length through a
        sequence, as a body's are: every corrected frame is projected onto
        the running mean of the bone lengths corrected so far (causal, so
        the stream does the same), walking the tree from the root and keeping
        each bone's direction (:mod:`skpose._bones`); the offline mode
        projects onto the whole sequence's mean lengths. Skeleton outputs
        only. On held-out generated sequences it changes the msJE by -4 to
        +1.6 % depending on the tracker and bandwidth (off by default since
        it can cost accuracy; see the simulator documentation); it cuts the
        output's bone-length CV about threefold.
    n_jobs : int, default=None
        The two fits of ``bandwidth="auto"`` run in parallel, through joblib:
        under ``joblib.parallel_config(backend="dask")`` on a Dask cluster
        (see :doc:`/guide/scaling`). ``None`` means 1 unless in a joblib
        context. The model does not depend on it; ``predict`` is sequential.
    verbose : int, default=0
        Print the time of each fit step and, for predictions of thousands of
        frames, their progress with the time left (``stream()`` stays silent).

    Attributes
    ----------
    estimator_ : estimator
        The fitted clone of ``estimator``.
    bandwidth_ : float
        The bandwidth used.
    per_frame_ : bool
        True when ``bandwidth="auto"`` found that smoothing did not help out of
        fold: the outputs are then the wrapped model's per-frame ones
        (the mean of its candidates), bounded and bone-projected as usual.
    n_outputs_ : int
    n_features_in_ : int

    Notes
    -----
    ``groups`` (one sequence id per row) is consumed by ``fit``, ``predict`` and
    ``score`` and requested by default for metadata routing: with
    ``sklearn.set_config(enable_metadata_routing=True)``, ``Pipeline``,
    ``GridSearchCV``, ``cross_validate`` pass it through, and ``scoring=None``
    scores whole test sequences. String scorers (``scoring="r2"``) call
    ``predict`` without groups: each test fold is then treated as one
    sequence. Without routing, ``groups=None`` means one sequence too.

    Examples
    --------
    >>> from skpose import OffsetForestRegressor, TemporalSmoother
    >>> from skpose.datasets import make_swings
    >>> data = make_swings(n_sequences=3, random_state=0)
    >>> rfrt = TemporalSmoother(OffsetForestRegressor(n_estimators=10, random_state=0))
    >>> rfrt.fit(data.X, data.y, groups=data.groups).predict(data.X, groups=data.groups).shape
    (..., 60)
    >>> stream = rfrt.stream()
    >>> stream.update(data.X[0]).shape
    (60,)
    """

    _parameter_constraints = {
        "estimator": [HasMethods(["fit", "predict"]), None],
        "alpha": [Interval(Real, 0, 1, closed="both")],
        "bandwidth": [Interval(Real, 0, None, closed="neither"), StrOptions({"auto"})],
        "bounds": [tuple, None],
        "mode": [StrOptions({"causal", "offline"})],
        "tol": [Interval(Real, 0, None, closed="neither")],
        "max_iter": [Interval(Integral, 1, None, closed="left")],
        "bone_lengths": [StrOptions({"free", "sequence"})],
        "n_jobs": [Integral, None],
        "verbose": VERBOSE,
    }

    def __init__(
        self, estimator=None, *, alpha=0.5, bandwidth="auto", bounds=None, mode="causal", tol=1e-6, max_iter=200,
        bone_lengths="free", n_jobs=None, verbose=0,
    ):
        self.estimator = estimator
        self.alpha = alpha
        self.bandwidth = bandwidth
        self.bounds = bounds
        self.mode = mode
        self.tol = tol
        self.max_iter = max_iter
        self.bone_lengths = bone_lengths
        self.n_jobs = n_jobs
        self.verbose = verbose

    def _base(self):
        return default_estimator(self.estimator)

    def _bounds(self):
        if self.bounds is None:
            return None
        low, high = (float(v) for v in self.bounds)
        if not low < high:
            raise ValueError(f"bounds must be (low, high) with low < high, got {self.bounds}.")
        return (low, high)

    # ------------------------------------------------------------------ fit
    def fit(self, X, y, groups=None, **fit_params):
        """Fit the wrapped estimator and set the bandwidth.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
            Skeleton rows (or whatever the estimator takes).
        y : array-like of shape (n_samples,) or (n_samples, n_outputs)
            Ground-truth skeletons or tags.
        groups : array-like of shape (n_samples,), default=None
            Sequence id of each row; ``None`` means one sequence.
        **fit_params : dict
            Passed to the estimator's ``fit`` (routed when metadata routing is on).

        Returns
        -------
        self : TemporalSmoother
        """
        self._validate_params()
        bounds = self._bounds()
        # the wrapped model's skeleton rows follow the forgiving-input rules here too
        self._input_skeleton = skeleton_of(self._base())
        X = conform_skeleton_input(self, X, self._input_skeleton, reset=True)
        y = skeleton_targets(y)
        X, y = validate_data(
            self, X, y, multi_output=True, y_numeric=True, dtype=np.float64, ensure_all_finite="allow-nan"
        )
        check_groups(groups, X.shape[0])
        if bounds is not None:
            self._check_tags(y)
            if np.any((y < bounds[0]) | (y > bounds[1])):
                raise ValueError(f"y has values outside bounds={self.bounds}.")
        self.estimator_ = clone(self._base())
        if _routing_enabled():
            routed = process_routing(self, "fit", groups=groups, **fit_params)
            params = routed.estimator.fit
        else:
            params = dict(fit_params)
            if groups is not None and has_fit_parameter(self.estimator_, "groups"):
                params["groups"] = groups
        n_steps = 3 if self.bandwidth == "auto" else 2
        base = self._base()
        what = f"{type(base.estimator).__name__}, frozen" if isinstance(base, FrozenEstimator) else type(base).__name__
        with timed("TemporalSmoother", f"(step 1 of {n_steps}) fit {what}", self.verbose):
            self.estimator_.fit(X, y, **params)
        self._single_output = y.ndim == 1
        self.n_outputs_ = 1 if y.ndim == 1 else y.shape[1]
        with timed("TemporalSmoother", f"(step 2 of {n_steps}) candidate tables", self.verbose):
            self._rebuild_derived()
        self.per_frame_ = False
        if self.bandwidth == "auto":
            with timed("TemporalSmoother", "(step 3 of 3) bandwidth='auto' (out-of-fold fits)", self.verbose):
                held_out = self._held_out_models(X, y, groups, params)
                self.bandwidth_ = self._auto_bandwidth(X, y, groups, held_out)
                self.per_frame_ = not self._smoothing_helps(X, y, groups, held_out)
        else:
            self.bandwidth_ = float(self.bandwidth)
        return self

    def _check_tags(self, y):
        """A smoother with ``bounds`` is a tagger: skeleton targets are a mistake worth naming."""
        sk = self._input_skeleton
        if sk is not None and y.ndim == 2 and y.shape[1] == sk.n_position_columns:
            raise ValueError(
                f"TemporalSmoother with bounds={self.bounds} is a tagger, but y has {y.shape[1]} columns: "
                f"the joint positions of {sk.name!r} skeletons, not tags. Give one tag per frame, "
                "shape (n_frames,), or use bounds=None to smooth corrected skeletons."
            )

    def _auto_bandwidth(self, X, y, groups, held_out):
        """The bandwidth whose broad-regime smoothing gain suits the training motion.

        For a wide kernel the energy is nearly quadratic and the causal optimum is
        exponential smoothing of the mean, :math:`y_i = K \\bar c_i + (1 - K) y_{i-1}`
        with gain :math:`K = a / (a + b)`. For targets moving by about :math:`v`
        per frame under prediction noise of variance :math:`r`, the error of such
        a filter is :math:`v^2 (1 - K)^2 / K^2` (lag) plus :math:`r K / (2 - K)`
        (noise). ``v^2`` is measured on the training sequences and ``r`` from
        out-of-fold predictions of a two-fold split by sequence (the wrapped
        estimator's own predictions when it is a ``FrozenEstimator``, whose
        training data are elsewhere); the minimising K then fixes the bandwidth.
        """
        Y = y.reshape(y.shape[0], -1)
        g = check_groups(groups, X.shape[0])
        seqs = [rows for rows in sequence_indices(g) if rows.size > 1]
        if not seqs:
            return 1.0
        v2 = np.mean(np.concatenate([np.sum(np.diff(Y[r], axis=0) ** 2, axis=1) for r in seqs]))
        r = self._residual_variance(X, y, held_out)
        alpha = float(self.alpha)
        if alpha >= 1.0 or alpha <= 0.0 or r <= 0.0:
            return 1.0  # no temporal trade-off to balance
        K = np.linspace(1e-3, 1.0, 2000)
        gain = K[np.argmin(v2 * (1 - K) ** 2 / K**2 + r * K / (2 - K))]
        sigma2 = alpha * (1.0 - gain) / ((1.0 - alpha) * gain)
        _, scale = self._candidates(X)
        unit = float(np.median(world_unit(scale)))
        return float(max(np.sqrt(sigma2), 1e-3) / unit)

    def _held_out_models(self, X, y, groups, params):
        """``[(rows, model)]``: models that did not see their rows, for ``bandwidth="auto"``.

        Two folds by sequence (one sequence: its two halves in time); a
        ``FrozenEstimator`` is its own held-out model, its training data being
        elsewhere.
        """
        if isinstance(self._base(), FrozenEstimator):
            return [(np.arange(X.shape[0]), self.estimator_)]
        g = check_groups(groups, X.shape[0])
        splits = list(sequence_cv(2, g).split(X, y, g))
        models = fit_on_folds(self._base(), X, y, splits, params, n_jobs=self.n_jobs)
        return [(test, model) for (_, test), model in zip(splits, models)]

    @staticmethod
    def _residual_variance(X, y, held_out):
        Y = y.reshape(y.shape[0], -1)
        sq = [np.sum((np.asarray(m.predict(X[rows])).reshape(len(rows), -1) - Y[rows]) ** 2) for rows, m in held_out]
        return float(np.sum(sq) / Y.shape[0])

    def _smoothing_helps(self, X, y, groups, held_out):
        """Whether smoothing at ``bandwidth_`` lowers the held-out squared error below the per-frame output."""
        Y = y.reshape(y.shape[0], -1)
        g = check_groups(groups, X.shape[0])
        smoothed = per_frame = 0.0
        for rows, model in held_out:
            probe = clone(self).set_params(estimator=FrozenEstimator(model), bandwidth=self.bandwidth_, verbose=0)
            probe.fit(X[rows], y[rows], groups=g[rows])
            smoothed += np.sum((probe.predict(X[rows], groups=g[rows]).reshape(len(rows), -1) - Y[rows]) ** 2)
            probe.per_frame_ = True
            per_frame += np.sum((probe.predict(X[rows], groups=g[rows]).reshape(len(rows), -1) - Y[rows]) ** 2)
        return bool(smoothed < per_frame)

    # -------------------------------------------------------------- helpers
    _derived_attributes = ("_source", "_keeper")

    def _rebuild_derived(self):
        # unfitted, or a copy taken while fitting (scikit-learn's metadata routing
        # deep-copies the estimator before n_outputs_ exists): nothing to rebuild yet
        if not hasattr(self, "n_outputs_"):
            return
        try:
            self._source = candidate_source(self.estimator_)
        except (AttributeError, NotFittedError):
            return
        self._keeper = length_keeper(self.bone_lengths, self.n_outputs_, self._score_skeleton() or "kinect20")

    def _candidates(self, X):
        values, scale = self._source(X)
        values = np.ascontiguousarray(values, dtype=np.float64)
        if values.ndim == 2:
            values = values[:, :, None]
        return values, np.ascontiguousarray(scale, dtype=np.float64)

    def _inv_s2(self, scale):
        sigma = self.bandwidth_ * world_unit(scale)
        return 1.0 / sigma**2

    def _first(self, C):
        y = mean_over_candidates(C)
        bounds = self._bounds()
        return y if bounds is None else np.clip(y, *bounds)

    # -- the causal-model protocol of skpose._causal --
    def _prepare(self, X):
        C, scale = self._candidates(X)
        return C, self._inv_s2(scale)

    def _start(self, inputs):
        return self._kept(self._first(inputs[0]), None)

    def _next(self, inputs, state):
        C, inv_s2 = inputs
        if getattr(self, "per_frame_", False):  # files from before it: smoothing
            return self._kept(self._first(C), state[1:])
        y = minimize_frames(C, inv_s2, state[0], float(self.alpha), self._bounds(), float(self.tol), int(self.max_iter))
        return self._kept(y, state[1:])

    def _kept(self, y, lengths):
        """The output and the state: y, then the running bone lengths when they are held."""
        if self._keeper is None:
            return y, (y,)
        y, lengths = self._keeper.update(y, lengths or None)
        return y, (y,) + lengths

    def _run(self, inputs, groups):
        seqs = sequence_indices(groups)
        n = inputs[0].shape[0]
        offline = self.mode == "offline"
        what = "predict, causal pass" if offline else "predict"
        out = run_causal(self, inputs, seqs, self.n_outputs_, Progress("TemporalSmoother", what, n, self.verbose))
        if offline and not getattr(self, "per_frame_", False):
            C, inv_s2 = inputs
            progress = Progress("TemporalSmoother", "predict, offline pass", n, self.verbose)
            done = 0
            for rows in seqs:
                out[rows] = smooth_offline(
                    C[rows], inv_s2[rows], float(self.alpha), out[rows], self._bounds(),
                    float(self.tol), int(self.max_iter),
                )
                if self._keeper is not None:
                    out[rows] = self._keeper.project_sequence(out[rows])
                done += len(rows)
                progress.update(done)
        return out

    def sequence_energy(self, X, y, groups=None):
        """Total energy (sum of Eq. 14/18 terms) of outputs ``y`` for each sequence.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
        y : array-like of shape (n_samples,) or (n_samples, n_outputs)
            Candidate outputs, e.g. ``predict(X, groups)``.
        groups : array-like of shape (n_samples,), default=None

        Returns
        -------
        energy : ndarray of shape (n_sequences,)
            In order of first appearance of each sequence.
        """
        X = self._check_frames(X)
        g = check_groups(groups, X.shape[0])
        C, inv_s2 = self._prepare(X)
        Y = np.asarray(y, dtype=np.float64).reshape(X.shape[0], -1)
        return np.array(
            [sequence_energy(Y[r], C[r], inv_s2[r], float(self.alpha)) for r in sequence_indices(g)]
        )

    def stream(self):
        """A live-input corrector: ``update(frame) -> output`` and ``reset()``.

        Returns
        -------
        CausalStream
            Gives exactly what :meth:`predict` gives for the same sequence.
        """
        if self.mode != "causal":
            raise ValueError("stream() needs mode='causal'; the offline mode looks at future frames.")
        return super().stream()

    def _score_skeleton(self):
        return getattr(self.estimator_, "skeleton_", None)

    def get_metadata_routing(self):
        """Metadata routing: ``groups`` for this smoother, fit parameters for the estimator.

        Returns
        -------
        routing : MetadataRouter
        """
        return (
            MetadataRouter(owner=self)
            .add_self_request(self)
            .add(estimator=self._base(), method_mapping=MethodMapping().add(caller="fit", callee="fit"))
        )

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.target_tags.multi_output = True
        tags.target_tags.required = True
        return tags
