"""Export fitted correctors and taggers to ONNX, for C++, C# or Unity hosts (``pip install 'skpose[onnx]'``).

:func:`to_onnx` builds one graph with the ``onnx`` helper API alone: the
features H(ST) (bone directions, confidences, then the joint-pair vectors and
lengths), the scale lambda(ST) of
Eq. 1-2 with its 3-sigma rule, each forest as an ``ai.onnx.ml``
``TreeEnsembleRegressor`` made directly from scikit-learn's trees, and
Eq. 6 (Eq. 11-12 for a cascade). Every runtime with the ``ai.onnx.ml``
domain runs it, e.g. onnxruntime::

    import onnxruntime
    session = onnxruntime.InferenceSession(to_onnx(model).SerializeToString())
    corrected, = session.run(None, {"X": rows.astype("float32")})

How it stays equal to :meth:`predict`:

* everything before and after the trees runs in double precision;
* the trees see the features rounded to float32, as scikit-learn's do, held
  in double and compared with the trees' float64 thresholds (onnxruntime
  compares a double input in double), so they reach the same leaves;
* each tree ensemble outputs the leaf *number*, and a ``Gather`` reads the
  leaf values from one float32 table (an initializer, which
  ``onnx.save_model(..., save_as_external_data=True)`` can keep outside the
  2 GB protobuf), as skpose's own :class:`~skpose.LeafTable` does.

The graph expects finite rows: skpose imputes missing (NaN) joints before it
predicts, the graph does not.
"""

from __future__ import annotations

import numpy as np

from ._optional import require

__all__ = ["to_onnx"]

_OPSET = 18  # ReduceMean/ReduceSum take their axes as an input from 18 on
_ML_OPSET = 3  # TreeEnsembleRegressor with the *_as_tensor (double) attributes
_IR_VERSION = 8  # the IR of opset 18, so that older runtimes read the file
_FLOAT, _DOUBLE, _INT64 = 1, 11, 7  # onnx.TensorProto element types
# What SkeletonNormalizer's features are made of; any other parameter (a new
# kind of feature) is refused rather than exported wrongly.
_NORMALIZER_PARAMS = {"skeleton", "include_confidence", "joint_pairs"}


class _Graph:
    """Nodes and constants of one ONNX graph, with unique names."""

    def __init__(self, onnx):
        self.onnx = onnx
        self.nodes, self.inits, self._n = [], [], 0

    def name(self, hint):
        self._n += 1
        return f"{hint}_{self._n}"

    def const(self, value, dtype=np.float64, hint="c"):
        name = self.name(hint)
        self.inits.append(self.onnx.numpy_helper.from_array(np.asarray(value, dtype=dtype), name))
        return name

    def ints(self, values):
        return self.const(values, np.int64)

    def op(self, op_type, *inputs, domain="", hint=None, **attrs):
        out = self.name(hint or op_type.lower())
        self.nodes.append(self.onnx.helper.make_node(op_type, list(inputs), [out], domain=domain, **attrs))
        return out

    def cols(self, X, start, stop):
        return self.op("Slice", X, self.ints([start]), self.ints([stop]), self.ints([1]))

    def reshape(self, x, shape):
        return self.op("Reshape", x, self.ints(shape))

    def reduce(self, kind, x, axis, keepdims=0):
        return self.op(kind, x, self.ints([axis]), keepdims=keepdims)


# ------------------------------------------------------------------ skeleton maths
def _bone_vectors(g, P, joints, sk):
    child = g.op("Gather", P, g.ints(joints), axis=1)
    return g.op("Sub", child, g.op("Gather", P, g.ints(sk.parent_index[joints]), axis=1))


def _directions(g, P, sk):
    """skpose.bone_directions, flattened: unit vectors, zero for a bone shorter than ``tiny``."""
    vec = _bone_vectors(g, P, sk.bones, sk)
    norm = g.op("Sqrt", g.reduce("ReduceSum", g.op("Mul", vec, vec), -1, keepdims=1))
    tiny = np.finfo(np.float64).tiny / np.finfo(np.float64).eps  # as skpose._normalizer
    ok = g.op("Greater", norm, g.const(tiny))
    unit = g.op("Div", vec, g.op("Where", ok, norm, g.const(1.0)))
    return g.reshape(g.op("Where", ok, unit, g.const(0.0)), [-1, 3 * sk.n_bones])


def _scale(g, P, sk):
    """lambda(ST) of Eq. 1-2 with its 3-sigma rule, as skpose._scale.scale_from_positions."""
    stable = sk.stable_indices
    vec = _bone_vectors(g, P, stable, sk)
    lengths = g.op("Sqrt", g.reduce("ReduceSum", g.op("Mul", vec, vec), -1))
    ratios = g.op("Div", lengths, g.const(sk.template_bone_lengths[stable - 1]))
    mean = g.reduce("ReduceMean", ratios, -1, keepdims=1)
    dev = g.op("Sub", ratios, mean)
    th = g.op("Mul", g.const(3.0), g.op("Sqrt", g.reduce("ReduceMean", g.op("Mul", dev, dev), -1, keepdims=1)))
    keep = g.op("LessOrEqual", g.op("Abs", dev), th)
    n_keep = g.reduce("ReduceSum", g.op("Cast", keep, to=_DOUBLE), -1)
    kept = g.reduce("ReduceSum", g.op("Where", keep, ratios, g.const(0.0)), -1)
    robust = g.op("Div", kept, g.op("Max", n_keep, g.const(1.0)))
    fallback = g.op("Or", g.op("Equal", n_keep, g.const(0.0)),
                    g.op("Equal", g.reshape(th, [-1]), g.const(0.0)))
    return g.op("Where", fallback, g.reshape(mean, [-1]), robust, hint="scale")


def _pairs(g, P, pairs, lam3):
    """skpose._pairs.pair_columns: per pair the vector over lambda, then its length."""
    vec = g.op("Div", g.op("Sub", g.op("Gather", P, g.ints(pairs[:, 1]), axis=1),
                           g.op("Gather", P, g.ints(pairs[:, 0]), axis=1)), lam3)
    length = g.op("Sqrt", g.reduce("ReduceSum", g.op("Mul", vec, vec), -1))
    return g.op("Concat", g.reshape(vec, [-1, 3 * len(pairs)]), length, axis=1)


class _Rows:
    """The input rows split as skpose reads them: positions ST (n, J, 3) and confidences (n, J)."""

    def __init__(self, g, sk, width):
        p, J = sk.n_position_columns, sk.n_joints
        if width not in (p, p + J):
            raise ValueError(f"the model takes {width} columns; only rows of {p} or {p + J} columns export.")
        X64 = g.op("Cast", "X", to=_DOUBLE, hint="x64")
        self.flat = g.cols(X64, 0, p)
        self.P = g.reshape(self.flat, [-1, J, 3])
        if width == p + J:
            self.conf = g.cols(X64, p, p + J)
        else:  # a positions-only row: every joint tracked
            n = g.op("Slice", g.op("Shape", X64), g.ints([0]), g.ints([1]))
            self.conf = g.op("Expand", g.const(np.ones((1, J))), g.op("Concat", n, g.ints([J]), axis=0))


def _features(g, rows, normalizer, refs, n_expected, scale=None):
    """H(ST) as SkeletonNormalizer._features, rounded to float32 as the trees see it, held in double.

    ``scale``: the graph's lambda(ST), shape (n,), when it has one (the
    joint pairs need it; without it they get their own).
    """
    from ._normalizer import SkeletonNormalizer

    unknown = set(normalizer.get_params()) - _NORMALIZER_PARAMS - {"sensor_features"}
    if getattr(normalizer, "sensor_groups_", ()):  # the sensor-relative columns have no graph (yet)
        unknown.add("sensor_features")
    if type(normalizer) is not SkeletonNormalizer or unknown:
        raise NotImplementedError(
            f"to_onnx exports SkeletonNormalizer's bone directions and confidences only, not "
            f"{type(normalizer).__name__}{' with ' + str(sorted(unknown)) if unknown else ''}."
        )
    sk = normalizer.skeleton_
    blocks = [_directions(g, rows.P, sk)] + [_directions(g, R, sk) for R in refs]
    n_features = 3 * sk.n_bones * len(blocks)
    if normalizer.include_confidence:
        blocks.append(rows.conf)
        n_features += sk.n_joints
    pairs = getattr(normalizer, "pair_index_", None)
    if pairs is not None and len(pairs):
        if scale is None:
            scale = _scale(g, rows.P, sk)
        # over world_unit(lambda), as the normalizer: 1 where the scale is 0
        unit = g.op("Where", g.op("Greater", scale, g.const(0.0)), scale, g.const(1.0))
        lam3 = g.reshape(unit, [-1, 1, 1])
        blocks += [_pairs(g, P, pairs, lam3) for P in (rows.P, *refs)]
        n_features += 4 * len(pairs) * (1 + len(refs))
    if n_features != n_expected:
        raise NotImplementedError(f"the forest takes {n_expected} features, the exported H(ST) has {n_features}.")
    H = g.op("Concat", *blocks, axis=1)
    # float32 features against float64 thresholds, exactly as scikit-learn's trees compare
    return g.op("Cast", g.op("Cast", H, to=_FLOAT), to=_DOUBLE, hint="features")


# ------------------------------------------------------------------ forests
def _trees(forest):
    from sklearn.ensemble import ExtraTreesRegressor, RandomForestRegressor

    if not isinstance(forest, (RandomForestRegressor, ExtraTreesRegressor)):
        raise NotImplementedError(
            f"to_onnx exports random forests and extra-trees of regression trees, not {type(forest).__name__}."
        )
    return [est.tree_ for est in forest.estimators_]


def _leaf_numbers(g, F, trees):
    """(n, T) int64: the global leaf-table row each frame reaches in each tree."""
    onnx = g.onnx
    a = {k: [] for k in ("nt", "nn", "nf", "nv", "ntrue", "nfalse", "nmiss", "tt", "tn", "ti", "tw")}
    modes, offsets, start = [], [], 0
    for t, tree in enumerate(trees):
        n = tree.node_count
        leaf = tree.children_left == -1
        leaves = np.flatnonzero(leaf)
        a["nt"].append(np.full(n, t))
        a["nn"].append(np.arange(n))
        a["nf"].append(np.where(leaf, 0, tree.feature))
        a["nv"].append(np.where(leaf, 0.0, tree.threshold))
        modes += ["LEAF" if is_leaf else "BRANCH_LEQ" for is_leaf in leaf]
        a["ntrue"].append(np.where(leaf, 0, tree.children_left))
        a["nfalse"].append(np.where(leaf, 0, tree.children_right))
        a["nmiss"].append(np.asarray(tree.missing_go_to_left, dtype=np.int64))
        # leaf k of tree t writes k into output t (exact in float while a tree has < 2**24 leaves)
        a["tt"].append(np.full(leaves.size, t))
        a["tn"].append(leaves)
        a["ti"].append(np.full(leaves.size, t))
        a["tw"].append(np.arange(leaves.size, dtype=np.float64))
        offsets.append(start)
        start += leaves.size
    if max(len(w) for w in a["tw"]) >= 2**24:
        raise NotImplementedError("a tree with 2**24 leaves or more does not export.")
    ints = {k: np.concatenate(v).astype(np.int64).tolist() for k, v in a.items() if k not in ("nv", "tw")}
    tensor = onnx.numpy_helper.from_array
    local = g.name("leaf")
    g.nodes.append(onnx.helper.make_node(
        "TreeEnsembleRegressor", [F], [local], domain="ai.onnx.ml",
        n_targets=len(trees), aggregate_function="SUM", post_transform="NONE",
        nodes_treeids=ints["nt"], nodes_nodeids=ints["nn"], nodes_featureids=ints["nf"],
        nodes_values_as_tensor=tensor(np.concatenate(a["nv"]).astype(np.float64), g.name("thresholds")),
        nodes_modes=modes, nodes_truenodeids=ints["ntrue"], nodes_falsenodeids=ints["nfalse"],
        nodes_missing_value_tracks_true=ints["nmiss"],
        target_treeids=ints["tt"], target_nodeids=ints["tn"], target_ids=ints["ti"],
        target_weights_as_tensor=tensor(np.concatenate(a["tw"]), g.name("leaf_ids")),
    ))
    return g.op("Add", g.op("Cast", local, to=_INT64), g.const(np.asarray(offsets)[None, :], np.int64))


def _per_tree(g, F, trees, table):
    """(n, T, d) float32: every tree's leaf values, read from the float32 ``table``."""
    table = g.const(np.asarray(table, dtype=np.float32), np.float32, hint="leaf_table")
    return g.op("Gather", table, _leaf_numbers(g, F, trees), axis=0)


def _forest_values(forest, trees):
    """Leaf values of every tree, tree after tree, in leaf order: skpose's table layout."""
    return np.concatenate([tree.value[tree.children_left == -1, :, 0] for tree in trees])


# ------------------------------------------------------------------ models
def _corrector(g, model, candidates):
    from ._cascade import CascadeRegressor
    from ._forest import OffsetForestRegressor

    if isinstance(model, CascadeRegressor):
        layers, rate = model.estimators_, float(model.learning_rate)
    else:
        layers, rate = [model], 1.0
    for layer in layers:
        if not isinstance(layer, OffsetForestRegressor):
            raise NotImplementedError(f"to_onnx exports cascades of OffsetForestRegressor, not of "
                                      f"{type(layer).__name__}.")
        if layer.target != "offset":
            raise NotImplementedError(f"target={layer.target!r} is not exported; only 'offset' (Eq. 3, 6) is.")
    sk = layers[0].skeleton_
    rows = _Rows(g, sk, model.n_features_in_)
    scale = _scale(g, rows.P, sk)
    lam = g.op("Unsqueeze", scale, g.ints([1]))
    current, candidate_values = rows.flat, None
    for k, layer in enumerate(layers):
        refs = [] if k == 0 else [g.reshape(current, [-1, sk.n_joints, 3])]
        trees = _trees(layer.forest_)
        F = _features(g, rows, layer.normalizer_, refs, layer.forest_.n_features_in_, scale)
        per = g.op("Cast", _per_tree(g, F, trees, layer.leaf_table_.values), to=_DOUBLE)
        # the mean in double, as predict: a float32 mean (off by ~1e-7 of lambda) would move
        # the next layer's features H(CT) enough to send a frame down another branch
        f = g.reduce("ReduceMean", per, 1)
        shrink = 1.0 if k == 0 else rate  # Eq. 11 with the cascade's shrinkage
        step = g.op("Mul", lam, f) if shrink == 1.0 else g.op("Mul", g.const(shrink), g.op("Mul", lam, f))
        if candidates and k == len(layers) - 1:
            # every tree's candidate on top of the earlier layers, as predict_candidates
            spread = g.op("Mul", g.op("Unsqueeze", lam, g.ints([2])), per)
            candidate_values = g.op("Add", g.op("Unsqueeze", current, g.ints([1])),
                                    g.op("Mul", g.const(shrink), spread))
        current = g.op("Add", current, step, hint="corrected")
    p = sk.n_position_columns
    outputs = {"corrected": (current, ["n", p])}
    if candidates:
        outputs["candidates"] = (candidate_values, ["n", len(layers[-1].forest_.estimators_), p])
        outputs["scale"] = (scale, ["n"])
    return outputs


def _tagger(g, pipeline, candidates):
    from ._normalizer import SkeletonNormalizer

    head, forest = pipeline[:-1], pipeline[-1]
    if len(head) != 1 or not isinstance(head[0], SkeletonNormalizer):
        raise NotImplementedError(
            "to_onnx exports a Pipeline(SkeletonNormalizer, RandomForestRegressor or ExtraTreesRegressor) "
            f"(skpose.baselines.rfr_tagger), not Pipeline({', '.join(type(s).__name__ for _, s in pipeline.steps)})."
        )
    norm = head[0]
    if norm.n_references_:
        raise NotImplementedError("a normalizer fitted on rows with reference skeletons does not export.")
    trees = _trees(forest)
    rows = _Rows(g, norm.skeleton_, pipeline.n_features_in_)
    F = _features(g, rows, norm, [], forest.n_features_in_)
    values = _forest_values(forest, trees)
    per = _per_tree(g, F, trees, values)
    mean = g.reduce("ReduceMean", per, 1)
    d, T = values.shape[1], len(trees)
    outputs = {"tags" if d == 1 else "predicted": (mean, ["n", d])}
    if candidates:
        outputs["candidates"] = (g.reshape(per, [-1, T]) if d == 1 else per, ["n", T] if d == 1 else ["n", T, d])
    return outputs


def to_onnx(model, *, candidates=False):
    """An ONNX graph that predicts what a fitted per-frame corrector or tagger predicts.

    Parameters
    ----------
    model : fitted estimator
        :class:`~skpose.OffsetForestRegressor` (offset target), a
        :class:`~skpose.CascadeRegressor` of them, or a per-frame tagger
        ``Pipeline(SkeletonNormalizer, RandomForestRegressor or
        ExtraTreesRegressor)`` (:func:`skpose.baselines.rfr_tagger`); any of
        them inside ``FrozenEstimator``. A :class:`~skpose.TemporalSmoother`
        exports its per-frame model with ``candidates=True`` and its
        ``alpha_``, ``bandwidth_`` and ``bounds`` in the graph's metadata
        (``skpose.alpha``, ...; with ``prior="velocity"`` also
        ``skpose.prior`` and ``skpose.damping``; with held bone lengths
        ``skpose.bone_lengths``, and for ``"tracker"`` the per-bone
        ``skpose.bone_ratios``; values are Python literals,
        ``ast.literal_eval`` reads them), so that a host can run the
        temporal energy of Eq. 14 / 18 itself. Anything else raises ``NotImplementedError``
        or ``TypeError`` naming what is not supported.
    candidates : bool, default=False
        Also output every tree's candidate (Eq. 5 / 16) and, for correctors,
        the scale :math:`\\lambda(ST)`.

    Returns
    -------
    onnx.ModelProto
        Input ``"X"``: float32 ``(n, n_features_in_)`` skeleton rows (80 or
        60 columns for KINECT20; finite). First output: ``"corrected"``
        float32 ``(n, 60)``, or ``"tags"`` ``(n, 1)`` for a tagger. With
        ``candidates``: ``"candidates"`` ``(n, T, 60)`` (``(n, T)`` for tags)
        and, for correctors, ``"scale"`` ``(n,)``.

    Examples
    --------
    >>> import numpy as np
    >>> import onnxruntime
    >>> from skpose import OffsetForestRegressor
    >>> from skpose.datasets import make_swings
    >>> from skpose.export import to_onnx
    >>> data = make_swings(n_sequences=2, random_state=0)
    >>> model = OffsetForestRegressor(n_estimators=5, random_state=0).fit(data.X, data.y)
    >>> graph = to_onnx(model)
    >>> [o.name for o in graph.graph.output]
    ['corrected']
    >>> session = onnxruntime.InferenceSession(graph.SerializeToString())
    >>> rows = data.X[:100].astype(np.float32)
    >>> corrected, = session.run(None, {"X": rows})
    >>> bool(np.abs(corrected - model.predict(rows)).max() < 1e-4)          # metres
    True
    """
    onnx = require("onnx", "onnx", "skpose.export.to_onnx")
    from sklearn.pipeline import Pipeline
    from sklearn.utils.validation import check_is_fitted

    from ._candidates import _unwrap
    from ._cascade import CascadeRegressor
    from ._forest import OffsetForestRegressor
    from ._temporal import TemporalSmoother

    meta = {}
    if isinstance(model, TemporalSmoother):
        check_is_fitted(model)
        if model.mode != "causal":
            raise NotImplementedError("mode='offline' looks at future frames; only the causal smoother exports.")
        meta = {"alpha": model.alpha_, "bandwidth": model.bandwidth_, "bounds": model.bounds}
        if model.prior == "velocity":
            # absent: the paper's prior, the previous output
            meta.update(prior=model.prior, damping=model.damping)
        if model.bone_lengths != "free":
            # absent: bones as corrected; a host holding them needs the option and the learned ratios
            meta["bone_lengths"] = model.bone_lengths
            if model.bone_lengths == "tracker":
                meta["bone_ratios"] = [float(r) for r in model.bone_ratios_]
        model, candidates = model.estimator_, True
    from ._posetag import predicts_tag

    model = _unwrap(model)
    if predicts_tag(model):
        raise NotImplementedError(
            f"to_onnx does not export {type(model).__name__} (its tag column and tag feature have no graph yet); "
            "export a corrector and a tagger fitted separately."
        )
    if not isinstance(model, (OffsetForestRegressor, CascadeRegressor, Pipeline)):
        raise TypeError(
            f"to_onnx exports OffsetForestRegressor, CascadeRegressor, a per-frame tagger Pipeline or a "
            f"TemporalSmoother of them, not {type(model).__name__}."
        )
    check_is_fitted(model)
    g = _Graph(onnx)
    outputs = _tagger(g, model, candidates) if isinstance(model, Pipeline) else _corrector(g, model, candidates)
    return _model(g, model.n_features_in_, outputs, meta)


def _model(g, width, outputs, meta):
    onnx = g.onnx
    helper, FLOAT = onnx.helper, onnx.TensorProto.FLOAT
    out_info = []
    for name, (src, shape) in outputs.items():
        g.nodes.append(helper.make_node("Cast", [src], [name], to=_FLOAT))
        out_info.append(helper.make_tensor_value_info(name, FLOAT, shape))
    graph = helper.make_graph(g.nodes, "skpose", [helper.make_tensor_value_info("X", FLOAT, ["n", width])],
                              out_info, initializer=g.inits)
    proto = helper.make_model(graph, producer_name="skpose", opset_imports=[
        helper.make_opsetid("", _OPSET), helper.make_opsetid("ai.onnx.ml", _ML_OPSET)])
    proto.ir_version = _IR_VERSION
    for key, value in meta.items():
        entry = proto.metadata_props.add()
        entry.key, entry.value = f"skpose.{key}", repr(value)
    onnx.checker.check_model(proto)
    return proto
