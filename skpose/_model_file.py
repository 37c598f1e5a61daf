"""Model files: a fitted corrector, an optional tagger and what they were trained on, in one file.

The layout (``docs/guide/command-line.rst``) is a plain dict, written with
joblib, or with skops when the file name ends in ``.skops`` (a file others can
open safely: :func:`skpose.load` builds only trusted types). A joblib model
file is read by ``joblib.load(path)`` without skpose's help::

    {"format": "skpose-model", "format_version": 1, "skpose_version": "0.1.0",
     "kind": "rfrt",                 # skpose fit's --estimator, or "" for a model built in Python
     "skeleton": "kinect20",         # the name of the corrector's skeleton
     "corrector": <fitted estimator>, "tagger": <fitted estimator or None>,
     "training": {"n_frames": 3902, "n_sequences": 20, "source": "..."}}

``skpose info`` shows it and ``skpose correct`` runs it. A file holding a bare
fitted skpose estimator (``joblib.dump(model, path)``) loads as a corrector
without tagger or training information.
"""

from __future__ import annotations

import os
from numbers import Integral

import joblib
from sklearn.utils import Bunch
from sklearn.utils.validation import check_is_fitted

from ._params import PATH, validate_args
from ._validation import skeleton_of

__all__ = ["save_model", "load_model", "MODEL_FORMAT_VERSION"]

#: Version of the dict layout written by :func:`save_model`.
MODEL_FORMAT_VERSION = 1
_FORMAT = "skpose-model"


def _is_skops(path):
    return os.fspath(path).lower().endswith(".skops")


def _checked_estimator(estimator, role):
    if not (hasattr(estimator, "fit") and hasattr(estimator, "predict")):
        raise TypeError(f"{role} must be a fitted estimator with predict, got {type(estimator).__name__}.")
    check_is_fitted(estimator)
    sk = skeleton_of(estimator)
    if sk is None:
        raise ValueError(
            f"{role} {type(estimator).__name__} does not take skeleton rows (no skeleton parameter); "
            "a model file holds skpose skeleton models."
        )
    return sk


@validate_args({
    "path": PATH, "corrector": "no_validation", "tagger": "no_validation",
    "n_frames": [Integral, None], "n_sequences": [Integral, None], "source": [str], "kind": [str],
})  # fmt: skip
def save_model(path, corrector, tagger=None, *, n_frames=None, n_sequences=None, source="", kind=""):
    """Save a fitted corrector (and tagger) as a model file for ``skpose correct`` and ``skpose info``.

    Parameters
    ----------
    path : str or path-like
        A name ending in ``.skops`` writes a skops file (needs the ``skops``
        extra), which others can load without running code from it; any
        other name writes a joblib file (a pickle: load only your own).
    corrector : fitted skpose estimator
        Corrects skeleton rows (``predict(X) -> (n, 3 J)``), e.g. an
        :class:`OffsetForestRegressor` or a :class:`TemporalSmoother`.
    tagger : fitted estimator, default=None
        Predicts one tag a frame from the same skeleton rows.
    n_frames, n_sequences : int, default=None
        Size of the training set, shown by ``skpose info``.
    source : str, default=""
        Where the training data came from.
    kind : str, default=""
        A short name of the model (``skpose fit`` writes its ``--estimator``).

    See Also
    --------
    load_model : Reads the file back.

    Examples
    --------
    >>> import os, tempfile
    >>> import joblib
    >>> from skpose import OffsetForestRegressor, load_model, save_model
    >>> from skpose.datasets import make_swings
    >>> data = make_swings(n_sequences=2, hold_before=0.2, hold_after=0.2, random_state=0)
    >>> rfr = OffsetForestRegressor(n_estimators=5, random_state=0).fit(data.X, data.y)
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = os.path.join(tmp, "model.joblib")
    ...     save_model(path, rfr, n_frames=len(data.X), n_sequences=2, source="make_swings")
    ...     model = load_model(path)
    ...     plain = joblib.load(path)            # a plain dict, no skpose needed to read it
    >>> model.skeleton.name, model.tagger, model.training["n_frames"] == len(data.X)
    ('kinect20', None, True)
    >>> sorted(plain)[:4]
    ['corrector', 'format', 'format_version', 'kind']
    """
    sk = _checked_estimator(corrector, "corrector")
    if tagger is not None and _checked_estimator(tagger, "tagger") != sk:
        raise ValueError(f"tagger takes {skeleton_of(tagger).name!r} skeletons but the corrector {sk.name!r}.")
    from . import __version__

    document = {
        "format": _FORMAT,
        "format_version": MODEL_FORMAT_VERSION,
        "skpose_version": __version__,
        "kind": kind,
        "skeleton": sk.name,
        "corrector": corrector,
        "tagger": tagger,
        "training": {
            "n_frames": None if n_frames is None else int(n_frames),
            "n_sequences": None if n_sequences is None else int(n_sequences),
            "source": source,
        },
    }
    if _is_skops(path):
        from ._persist import save

        save(document, path)
    else:
        joblib.dump(document, path)


@validate_args({"path": PATH, "trusted": [list, tuple, None]})
def load_model(path, trusted=None):
    """Load a model file written by :func:`save_model` (or a file of one fitted skpose model).

    joblib files run code when loaded (they are pickles): load only files
    you trust. A ``.skops`` file is read by :func:`skpose.load`, which builds
    skpose's and scikit-learn's types only.

    Parameters
    ----------
    path : str or path-like
    trusted : list of str or type, default=None
        For a ``.skops`` file: further types to trust (see :func:`skpose.load`).

    Returns
    -------
    model : :class:`~sklearn.utils.Bunch`
        ``corrector``, ``tagger`` (or None), ``skeleton`` (the corrector's
        :class:`~skpose.Skeleton`), ``kind``, ``training`` (dict:
        ``n_frames``, ``n_sequences``, ``source``; None where unknown),
        ``format_version``, ``skpose_version``, ``filename``.

    Raises
    ------
    ValueError
        If the file is not a joblib file, not a skpose model, or written in a
        newer format.
    """
    name = os.fspath(path)
    if _is_skops(path):
        from ._persist import load

        document = load(path, trusted=trusted)
    else:
        try:
            document = joblib.load(path)
        except FileNotFoundError:
            raise
        except Exception as exc:  # joblib/pickle raise many types for a file that is not theirs
            raise ValueError(f"{name}: not a joblib model file ({type(exc).__name__}: {exc}).") from None
    if not isinstance(document, dict):
        try:
            _checked_estimator(document, "the object in the file")
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{name}: not a skpose model file: {exc}") from None
        document = {"corrector": document, "format_version": 0, "skpose_version": None}
    elif document.get("format") != _FORMAT:
        raise ValueError(f"{name}: not a skpose model file (a dict without format={_FORMAT!r}).")
    elif int(document.get("format_version", 0)) > MODEL_FORMAT_VERSION:
        raise ValueError(
            f"{name}: model file format {document['format_version']} was written by a newer skpose "
            f"({document.get('skpose_version')}); this one reads format {MODEL_FORMAT_VERSION}: upgrade skpose."
        )
    corrector = document["corrector"]
    training = {"n_frames": None, "n_sequences": None, "source": "", **document.get("training", {})}
    return Bunch(
        corrector=corrector,
        tagger=document.get("tagger"),
        skeleton=skeleton_of(corrector),
        kind=document.get("kind", ""),
        training=training,
        format_version=document.get("format_version"),
        skpose_version=document.get("skpose_version"),
        filename=name,
    )
