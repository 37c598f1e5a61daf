"""TemporalSmoother: the causal temporal constraint of Eq. 13-15 and 17-18 (RFRT, RFRCT)."""

from __future__ import annotations

import copy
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
from sklearn.utils import check_array, check_consistent_length
from sklearn.utils.validation import has_fit_parameter, validate_data

from ._bones import bone_lengths, length_keeper, length_ratios
from ._candidates import _unwrap, candidate_source
from ._causal import SequenceModelMixin, negated_error, run_causal, warn_if_unrouted
from ._energy import mean_over_candidates, minimize_frames, sequence_energy, smooth_offline
from ._folds import out_of_fold_apply, sequence_cv
from ._forest import default_estimator, fold_estimator
from ._posetag import predicts_tag
from ._scale import world_unit
from ._skeleton import get_skeleton
from ._state import DerivedStateMixin
from ._validation import (
    check_groups,
    conform_skeleton_input,
    sequence_indices,
    skeleton_of,
    skeleton_targets,
    split_skeleton_rows,
)
from ._verbose import VERBOSE, Progress, timed

__all__ = ["TemporalSmoother"]

# A bandwidth (in normalised target units) so broad that the density's mode is
# the candidates' mean: with alpha_ = 1 the smoother is then its per-frame model.
PER_FRAME_BANDWIDTH = 1e3


def _fold_candidates(model, X):
    # a module-level function, so that joblib can send it to workers
    values, scale = candidate_source(model)(X)
    values = np.asarray(values, dtype=np.float64)
    return (values[:, :, None] if values.ndim == 2 else values), np.asarray(scale, dtype=np.float64)


class TemporalSmoother(DerivedStateMixin, SequenceModelMixin, RegressorMixin, BaseEstimator):
    """Temporal consistency over the candidates' density (Shen et al. 2012, Sec. 3.3.4, 3.4).

    The wrapped estimator gives, for every frame i, candidates :math:`c_{i,t}`
    (one per tree, or per neighbour) whose kernel density is Eq. 5 / Eq. 16.
    The first frame of a sequence takes the estimator's mean prediction; every
    later frame takes (Eq. 13-15, 17-18)

    .. math::

        y_i = \\arg\\min_y\\; \\alpha \\bigl(-\\log P_i(y)\\bigr)
              + (1 - \\alpha) \\|y - p_i\\|^2,

    where the paper's prior (``prior="paper"``, Eq. 14 and 18) is the previous
    output, :math:`p_i = y_{i-1}`: a zero-velocity prior, which trades jitter
    for lag when the motion is fast. ``prior="velocity"`` pulls instead toward
    a damped constant-velocity prediction from the two previous outputs,
    :math:`p_i = y_{i-1} + d\\,(y_{i-1} - y_{i-2})` (:math:`d` is ``damping``;
    clipped to ``bounds``), still causal. The kernel bandwidth is
    :math:`\\sigma_i = \\lambda(ST_i)\\, h` in world units for skeleton estimators
    (so that :math:`h` is the paper's :math:`h_D`) and :math:`\\sigma_i = h` otherwise (tags, :math:`h_\\Upsilon`).
    The energy is a non-convex mixture: it is minimised by majorise-minimise
    iterations from one start when a convexity certificate holds and from every
    candidate otherwise, and by an exact dense search for one-dimensional
    outputs (see :mod:`skpose._energy`).

    ``mode="offline"`` minimises the paper's energy summed over the whole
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
        ``alpha=1`` drops the temporal term: each frame takes its density's
        mode (with a broad bandwidth, the wrapped model's mean prediction), so
        a tuning grid that holds ``alpha=1`` cannot end below the per-frame
        model on its validation data. Recommended grids:
        ``{"alpha": [0.3, 0.5, 0.7, 0.9, 1.0], "bandwidth": [0.01, 0.03, 0.1,
        0.3, 1.0]}`` (plus ``"prior": ["paper", "velocity"]``), with
        metadata routing on so that every sequence is scored whole.
    bandwidth : float or "auto", default="auto"
        :math:`h` in the estimator's normalised target units (0.001-10 are all
        handled). ``"auto"`` picks, at fit time, the bandwidth whose
        broad-kernel smoothing gain best trades lag against noise for the
        training sequences (see ``_auto_bandwidth``; it costs two extra fits on
        half the data each), and keeps it only if the smoother then beats its
        per-frame model on those out-of-fold candidates (else ``alpha_`` is 1:
        the per-frame model). The paper's values are ``h_D = 0.01`` (skeletons)
        and ``h_Y = 0.03`` (tags); ``GridSearchCV`` over ``bandwidth`` and
        ``alpha`` usually does a little better than ``"auto"``.
    bounds : (low, high) or None, default=None
        Box constraint on every output, e.g. ``(0, 1)`` for tags. A smoother
        with bounds is a tagger: skeleton targets (``3 J`` columns) are refused
        at fit with a message saying so.
    tag_bandwidth : float, default=1.0
        :math:`h_\\Upsilon` of the tag, for an ``estimator`` that predicts the
        skeleton and the tag together (:class:`PoseTagRegressor`; ignored
        otherwise). The joint density of each frame is the product of Eq. 5's
        kernel (:math:`\\lambda_i h`, ``bandwidth``) and Eq. 16's
        (:math:`h_\\Upsilon`), and one energy is minimised over both: its
        temporal term weighs a tag step of :math:`h_\\Upsilon` as much as a
        joint step of :math:`\\lambda_i h`. The tag stays in [0, 1]. The
        default is what tuning on held-out golfers chose in most runs of
        ``benchmarks/pose_tag.py`` (a broad tag kernel: the tag follows the
        exemplars the skeleton's kernel selects); the paper's
        :math:`h_\\Upsilon` for a tag forest alone is 0.03. ``score`` of such a
        model is the RMS error over all outputs (joint coordinates and tag
        together): give a search a scorer of your own (msJE of the joints,
        RMS of the tag) to tune ``tag_bandwidth``.
    mode : {"causal", "offline"}, default="causal"
        ``"offline"`` minimises the paper's sequence energy (zero-velocity
        prior, whatever ``prior`` says): with the future in view there is no
        lag to remove.
    tol : float, default=1e-6
        Convergence threshold of the minimiser, relative to :math:`\\sigma_i`.
    max_iter : int, default=200
        Iteration cap of the minimiser, per start.
    bone_lengths : {"free", "sequence", "tracker"}, default="free"
        ``"sequence"`` keeps each person's bones at one length through a
        sequence, as a body's are: every corrected frame is projected onto
        the running mean of the bone lengths corrected so far (causal, so
        the stream does the same), walking the tree from the root and keeping
        each bone's direction (:mod:`skpose._bones`); the offline mode
        projects onto the whole sequence's mean lengths. On held-out
        generated sequences it changes the msJE by -0.7 to +1.8 % depending
        on the tracker and bandwidth (off by default since it can cost
        accuracy; see the simulator documentation); it cuts the output's
        bone-length CV about threefold. ``"tracker"`` projects onto the
        running mean of the *input's* bone lengths instead, each bone times
        ``bone_ratios_``, the ratio of its true to its tracked length learned
        from the training pairs: a real tracker's bones are steady from the
        first frame, where the corrected lengths' running mean still drifts
        (on the real MSR golf swings the output's bones are then steadier
        than the tracker's). Its estimate follows the tracker, so a tracker
        other than the training data's gets the training tracker's ratios.
        Skeleton outputs and skeleton-row inputs only.
    prior : {"paper", "velocity"}, default="paper"
        What the temporal term pulls toward: the previous output (the paper's
        zero-velocity prior) or its damped constant-velocity extrapolation.
    damping : float in [0, 1], default=0.5
        :math:`d` of ``prior="velocity"``: the share of the last output's
        velocity carried into the prediction (0 is the paper's prior). 0.5 is
        what every grid search of ``benchmarks/_lag_table.py`` chose. The
        velocity prior pays most under strong smoothing (small ``alpha``):
        with ``bandwidth=1`` and ``alpha=0.1`` on the generated skeletons
        (``load_paper_splits``, a quarter of the test sequences) it lowers the
        msJE from 2.06 to 1.97 and the lag from 3.05 to 2.78 frames; at the
        tuned ``alpha`` (0.9) the two priors are within 0.2 %.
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
    alpha_ : float
        The density weight used: ``alpha``, or 1 when ``bandwidth="auto"``
        found the temporal term worse than none out of fold.
    bone_ratios_ : ndarray of shape (J - 1,)
        With ``bone_lengths="tracker"`` only: per bone, the median true length
        over the median tracked length in the training pairs.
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
        "tag_bandwidth": [Interval(Real, 0, None, closed="neither")],
        "mode": [StrOptions({"causal", "offline"})],
        "tol": [Interval(Real, 0, None, closed="neither")],
        "max_iter": [Interval(Integral, 1, None, closed="left")],
        "bone_lengths": [StrOptions({"free", "sequence", "tracker"})],
        "prior": [StrOptions({"paper", "velocity"})],
        "damping": [Interval(Real, 0, 1, closed="both")],
        "n_jobs": [Integral, None],
        "verbose": VERBOSE,
    }

    def __init__(
        self, estimator=None, *, alpha=0.5, bandwidth="auto", bounds=None, tag_bandwidth=1.0, mode="causal",
        tol=1e-6, max_iter=200, bone_lengths="free", prior="paper", damping=0.5, n_jobs=None, verbose=0,
    ):
        self.estimator = estimator
        self.alpha = alpha
        self.bandwidth = bandwidth
        self.bounds = bounds
        self.tag_bandwidth = tag_bandwidth
        self.mode = mode
        self.tol = tol
        self.max_iter = max_iter
        self.bone_lengths = bone_lengths
        self.prior = prior
        self.damping = damping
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
        # NaN in y is ground truth with gaps: the wrapped estimator says whether it learns from them
        if y is None:
            validate_data(self, X, y)  # scikit-learn's "requires y" error
        X = validate_data(self, X, dtype=np.float64, ensure_all_finite="allow-nan")
        y = check_array(y, ensure_all_finite="allow-nan", ensure_2d=False, dtype=np.float64, input_name="y")
        check_consistent_length(X, y)
        check_groups(groups, X.shape[0])
        warn_if_unrouted(self, groups, "fit")
        if bounds is not None and predicts_tag(self._base()):
            joint = type(_unwrap(self._base())).__name__
            raise ValueError(
                f"bounds={self.bounds} is for taggers; the tag of {joint} is kept in [0, 1] "
                "already and its joints are unbounded: use bounds=None."
            )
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
        if self.bone_lengths == "tracker":
            self.bone_ratios_ = self._length_ratios(X, y)
        with timed("TemporalSmoother", f"(step 2 of {n_steps}) candidate tables", self.verbose):
            self._rebuild_derived()
        if self.bandwidth == "auto":
            with timed("TemporalSmoother", "(step 3 of 3) bandwidth='auto' (out-of-fold fits)", self.verbose):
                self.bandwidth_, self.alpha_ = self._auto_bandwidth(X, y, groups, params)
        else:
            self.bandwidth_, self.alpha_ = float(self.bandwidth), float(self.alpha)
        return self

    def _length_ratios(self, X, y):
        """``bone_lengths="tracker"``: each bone's true over tracked length, from the training pairs."""
        sk = get_skeleton(self._score_skeleton() or "kinect20")
        p = sk.n_position_columns
        if y.ndim != 2 or y.shape[1] < p:
            return None  # the keeper refuses non-skeleton outputs with its own message
        tracked = split_skeleton_rows(X, sk, check_confidence=False).positions
        return length_ratios(tracked, y[:, :p].reshape(-1, sk.n_joints, 3), sk)

    def _check_tags(self, y):
        """A smoother with ``bounds`` is a tagger: skeleton targets are a mistake worth naming."""
        sk = self._input_skeleton
        if sk is not None and y.ndim == 2 and y.shape[1] == sk.n_position_columns:
            raise ValueError(
                f"TemporalSmoother with bounds={self.bounds} is a tagger, but y has {y.shape[1]} columns: "
                f"the joint positions of {sk.name!r} skeletons, not tags. Give one tag per frame, "
                "shape (n_frames,), or use bounds=None to smooth corrected skeletons."
            )

    def _auto_bandwidth(self, X, y, groups, params):
        """The bandwidth whose broad-regime smoothing gain suits the training motion, and the weight.

        For a wide kernel the energy is nearly quadratic and the causal optimum is
        exponential smoothing of the mean, :math:`y_i = K \\bar c_i + (1 - K) y_{i-1}`
        with gain :math:`K = a / (a + b)`. For targets moving by about :math:`v`
        per frame under prediction noise of variance :math:`r`, the error of such
        a filter is :math:`v^2 (1 - K)^2 / K^2` (lag) plus :math:`r K / (2 - K)`
        (noise). ``v^2`` is measured on the training sequences and ``r`` from
        out-of-fold candidates of a two-fold split by sequence (the wrapped
        estimator's own when it is a ``FrozenEstimator``, whose training data are
        elsewhere); the minimising K then fixes the bandwidth.

        The model then runs, causally, on those out-of-fold candidates: if it
        does worse there than their per-frame mean (the wrapped model's own
        prediction), the temporal term is dropped (``alpha_ = 1`` with a kernel
        so broad that the density's mode is the mean), so that ``"auto"`` never
        chooses a smoother worse than its own per-frame model out of fold.

        Returns
        -------
        bandwidth, alpha : float, float
        """
        # a joint model's bandwidth is the pose's: its tag has its own (tag_bandwidth)
        p = self._n_pose()
        Y = y.reshape(y.shape[0], -1)[:, :p]
        alpha = float(self.alpha)
        g = check_groups(groups, X.shape[0])
        seqs = [rows for rows in sequence_indices(g) if rows.size > 1]
        if not seqs:
            return 1.0, alpha
        # over the known coordinates only (ground truth with gaps)
        v2 = np.mean(np.concatenate([np.nansum(np.diff(Y[r], axis=0) ** 2, axis=1) for r in seqs]))
        C, scale = self._out_of_fold_candidates(X, y, g, params)
        per_frame = mean_over_candidates(C)[:, :p]
        r = float(np.mean(np.nansum((per_frame - Y) ** 2, axis=1)))
        unit = float(np.median(world_unit(scale)))
        if alpha >= 1.0:
            return 1.0, alpha  # no temporal term to weigh
        if alpha <= 0.0 or r <= 0.0:
            bandwidth = 1.0  # no trade-off to balance: the check below decides
        else:
            K = np.linspace(1e-3, 1.0, 2000)
            gain = K[np.argmin(v2 * (1 - K) ** 2 / K**2 + r * K / (2 - K))]
            sigma2 = alpha * (1.0 - gain) / ((1.0 - alpha) * gain)
            bandwidth = float(max(np.sqrt(sigma2), 1e-3) / unit)
        smoothed = self._run_with(C, scale, g, bandwidth, alpha, self._keeper_inputs(X))[:, :p]
        skeleton = self._score_skeleton()
        if negated_error(Y, smoothed, skeleton) < negated_error(Y, per_frame, skeleton):
            return PER_FRAME_BANDWIDTH, 1.0
        return bandwidth, alpha

    def _out_of_fold_candidates(self, X, y, groups, params):
        """Candidates (and frame scales) of each row from a model that did not see its sequence."""
        base = self._base()
        if isinstance(base, FrozenEstimator):
            return self._candidates(X)
        return out_of_fold_apply(
            fold_estimator(base, len(X)), X, y, groups, sequence_cv(2, groups), params, n_jobs=self.n_jobs,
            apply=_fold_candidates,
        )

    def _run_with(self, C, scale, groups, bandwidth, alpha, extra=()):
        """Causal outputs on given candidates at a trial bandwidth and weight (fitted state untouched)."""
        trial = copy.copy(self)
        trial.bandwidth_, trial.alpha_ = bandwidth, alpha
        return run_causal(trial, trial._inputs(C, scale) + extra, sequence_indices(groups), self.n_outputs_)

    # -------------------------------------------------------------- helpers
    _derived_attributes = ("_source", "_keeper", "_tag")

    def _rebuild_derived(self):
        # unfitted, or a copy taken while fitting (scikit-learn's metadata routing
        # deep-copies the estimator before n_outputs_ exists): nothing to rebuild yet
        if not hasattr(self, "n_outputs_"):
            return
        if not hasattr(self, "alpha_") and hasattr(self, "bandwidth_"):
            self.alpha_ = float(self.alpha)  # a model saved before alpha_ existed used alpha
        try:
            self._source = candidate_source(self.estimator_)
        except (AttributeError, NotFittedError):
            return
        # a joint pose-and-tag model (PoseTagRegressor) says where its tag is
        self._tag = getattr(_unwrap(self.estimator_), "tag_index_", None)
        self._keeper = length_keeper(self.bone_lengths, self._n_pose(), self._score_skeleton() or "kinect20",
                                     getattr(self, "bone_ratios_", None))

    def _n_pose(self):
        """Outputs before the tag of a joint model: all of them otherwise."""
        return self.n_outputs_ if self._tag is None else self._tag

    def _candidates(self, X):
        values, scale = self._source(X)
        values = np.ascontiguousarray(values, dtype=np.float64)
        if values.ndim == 2:
            values = values[:, :, None]
        return values, np.ascontiguousarray(scale, dtype=np.float64)

    def _inv_s2(self, scale):
        sigma = self.bandwidth_ * world_unit(scale)
        return 1.0 / sigma**2

    def _output_bounds(self):
        """Box of the outputs: ``bounds``, or for a joint model the tag's [0, 1] (per column)."""
        if self._tag is None:
            return self._bounds()
        low, high = np.full(self.n_outputs_, -np.inf), np.full(self.n_outputs_, np.inf)
        low[self._tag], high[self._tag] = 0.0, 1.0
        return low, high

    # -- a joint model's tag in the minimiser's units --
    def _inputs(self, C, scale):
        """Per-row inputs of the causal protocol: candidates and :math:`1/\\sigma_i^2`, plus the tag factor.

        A joint model's tag column is multiplied by :math:`\\sigma_i / h_\\Upsilon`, so that
        one isotropic kernel of width :math:`\\sigma_i = \\lambda_i h_D` is the product of
        Eq. 5's and Eq. 16's, and the temporal term weighs a tag step of
        :math:`h_\\Upsilon` as a pose step of :math:`\\sigma_i`.
        """
        inv_s2 = self._inv_s2(scale)
        if self._tag is None:
            return C, inv_s2
        factor = 1.0 / (np.sqrt(inv_s2) * float(self.tag_bandwidth))
        C = C.copy()
        C[:, :, self._tag] *= factor[:, None]
        return C, inv_s2, factor

    def _working(self, y, inputs, back=False):
        """Outputs ``y`` (n, d) in the minimiser's units (``back``: from them), a copy for a joint model."""
        if self._tag is None:
            return y
        y = y.copy()
        factor = inputs[2]
        y[:, self._tag] = y[:, self._tag] / factor if back else y[:, self._tag] * factor
        return y

    def _working_bounds(self, inputs):
        bounds = self._output_bounds()
        if self._tag is None:
            return bounds
        factor = inputs[2][:, None]
        # the box scales with its column; an infinite side stays as it is
        return tuple(np.where(np.isfinite(b), b * factor, b) for b in bounds)

    # -- the causal-model protocol of skpose._causal --
    def _prepare(self, X):
        return self._inputs(*self._candidates(X)) + self._keeper_inputs(X)

    def _keeper_inputs(self, X):
        """The input's bone lengths of every row, last in the inputs, when the keeper averages them."""
        if self._keeper is None or not self._keeper.needs_input:
            return ()
        sk = self._keeper.skeleton
        positions = split_skeleton_rows(X, sk, check_confidence=False).positions
        return (np.ascontiguousarray(bone_lengths(positions, sk)),)

    def _observed(self, inputs):
        return inputs[-1] if self._keeper.needs_input else None

    def _start(self, inputs):
        return self._kept(self._first_output(inputs), None, None, inputs)

    def _first_output(self, inputs):
        """The first frame of a sequence: the candidates' mean, in the box."""
        y = self._working(mean_over_candidates(inputs[0]), inputs, back=True)
        bounds = self._output_bounds()
        return y if bounds is None else np.clip(y, *bounds)

    def _next(self, inputs, state):
        C, inv_s2 = inputs[:2]
        prior = self._working(self._predicted(state), inputs)
        y = minimize_frames(
            C, inv_s2, prior, self.alpha_, self._working_bounds(inputs), float(self.tol), int(self.max_iter)
        )
        return self._kept(self._working(y, inputs, back=True), state[0], state[2:], inputs)

    def _predicted(self, state):
        """Where the temporal term pulls frame i: Eq. 14/18's :math:`y_{i-1}`, or its damped extrapolation."""
        last, velocity = state[0], state[1]
        if self._causal_prior() == "paper":
            return last
        guess = last + float(self.damping) * velocity
        bounds = self._output_bounds()
        return guess if bounds is None else np.clip(guess, *bounds)

    def _causal_prior(self):
        # the offline mode minimises the paper's sequence energy; its causal pass (the
        # solution it starts from and never does worse than) uses the same prior
        return "paper" if self.mode == "offline" else self.prior

    def _kept(self, y, last, lengths, inputs):
        """The output and the state: y, its velocity, then the running bone lengths when they are held."""
        if self._keeper is not None:
            p = self._n_pose()
            pose, lengths = self._keeper.update(y[:, :p], lengths or None, self._observed(inputs))
            y = pose if self._tag is None else np.column_stack([pose, y[:, p:]])
        else:
            lengths = ()
        velocity = np.zeros_like(y) if last is None else y - last
        return y, (y, velocity) + tuple(lengths)

    def _run(self, inputs, groups):
        seqs = sequence_indices(groups)
        n = inputs[0].shape[0]
        offline = self.mode == "offline"
        what = "predict, causal pass" if offline else "predict"
        out = run_causal(self, inputs, seqs, self.n_outputs_, Progress("TemporalSmoother", what, n, self.verbose))
        if offline:
            C, inv_s2 = inputs[:2]
            progress = Progress("TemporalSmoother", "predict, offline pass", n, self.verbose)
            done = 0
            p = self._n_pose()
            for rows in seqs:
                part = tuple(a[rows] for a in inputs)
                bounds = self._working_bounds(part)
                out[rows] = self._working(smooth_offline(
                    C[rows], inv_s2[rows], self.alpha_, self._working(out[rows], part), bounds,
                    float(self.tol), int(self.max_iter),
                ), part, back=True)
                if self._keeper is not None:
                    out[rows, :p] = self._keeper.project_sequence(out[rows, :p], self._observed(part))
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
        inputs = self._prepare(X)
        C, inv_s2 = inputs[:2]
        Y = self._working(np.asarray(y, dtype=np.float64).reshape(X.shape[0], -1), inputs)
        return np.array(
            [sequence_energy(Y[r], C[r], inv_s2[r], self.alpha_) for r in sequence_indices(g)]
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
