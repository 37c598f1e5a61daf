"""The evaluation protocol of Shen et al. (2012), rebuilt on generated data."""

from __future__ import annotations

from numbers import Real

import numpy as np
from sklearn.utils import Bunch
from sklearn.utils._param_validation import Interval, StrOptions

from .._params import RANDOM_STATE, validate_args
from ._actions import ACTIONS, check_action
from ._seeding import seed_sequence
from ._synthesis import Settings, fit_frame_total, plan_sequences, render
from ._trackers import TrackerProfile, check_tracker

__all__ = ["load_paper_splits"]

# (sequences, frames) of each part, paper Sec. 4.1 and 4.2, and the holds
# (seconds) that give sequences of the paper's average length.
PAPER_PROTOCOL = {
    "correction": {
        "train": (19, 3720), "test": (62, 12095), "hold_before": (1.5, 3.2), "hold_after": (1.2, 2.6),
    },
    "tagging": {
        "train": (37, 3066), "test": (148, 12846), "hold_before": (0.2, 0.6), "hold_after": (0.1, 0.5),
    },
}
_SEQUENCES_PER_SUBJECT = 4


@validate_args({
    "scale": [Interval(Real, 0, 10, closed="right")],
    "action": [StrOptions(set(ACTIONS))],
    "subjects": [StrOptions({"disjoint", "shared"})],
    "tracker": [str, TrackerProfile],
    "random_state": RANDOM_STATE,
})
def load_paper_splits(*, scale=1.0, action="golf", subjects="disjoint", tracker="kinect-sdk-v1", random_state=0):
    """Generated stand-ins for the paper's correction and tagging data sets.

    The paper's data (Kinect skeletons with motion capture) is not public;
    this builds sets of the same shape from :func:`make_swings`:

    * correction (Sec. 4.1): 81 sequences, 15,815 frames; 19 training
      sequences with 3,720 frames, 62 test sequences with 12,095 frames;
    * tagging (Sec. 4.2): 185 sequences, 15,912 frames; 37 training
      sequences with 3,066 frames, 148 test sequences with 12,846 frames.

    Every take runs from the first pose (address) to the last (finish), as
    the paper's sequences do (``from_standing=0`` in :func:`make_swings`
    terms); the golfers vary as :func:`make_swings`'s default ``"wide"``
    variation (``variation="paper"`` there gives golfers with a driver only:
    on that data the quick paper benchmark misses the paper's ordering of
    RFRCT, RFRC and RFR by 0.2-1 %, see docs/simulator.rst). Frame counts match exactly: each part's swings keep their drawn tempo and
    the held address and finish poses are stretched or shortened together to
    reach the part's total. Splits are by sequence, and by subject: every
    performer does four takes (from different positions) and appears in one
    part only, so test subjects are never seen in training, as for a new
    player in front of the sensor. About a quarter of the performers are
    left-handed.

    Parameters
    ----------
    scale : float, default=1.0
        Size relative to the paper's: each part gets ``max(1, round(scale *
        n))`` sequences and the paper's average number of frames per
        sequence (0.1 gives a quick set of about 3,200 frames).
    action : {"golf", "throw"}, default="golf"
    subjects : {"disjoint", "shared"}, default="disjoint"
        ``"disjoint"``: every performer appears in one set only (a new player
        in front of the sensor). ``"shared"``: each performer's takes are dealt
        at random between training and test, so test golfers have training
        swings too — likely closer to the paper's data, whose split is by
        sequence only.
    tracker : {"kinect-sdk-v1", "msr-action3d"} or TrackerProfile, default="kinect-sdk-v1"
        The tracker the input rows imitate (see :func:`simulate_kinect`).
    random_state : int, RandomState instance, Generator or None, default=0

    Returns
    -------
    splits : :class:`~sklearn.utils.Bunch`
        ``correction`` and ``tagging``, each a Bunch with ``X_train``,
        ``y_train``, ``tags_train``, ``groups_train``, ``subject_train``,
        ``view_angle_train`` and the same with ``_test``; plus
        ``frame_rate``, ``action`` and ``DESCR``. Sequence and subject ids are
        unique across all four sets.

    Examples
    --------
    >>> from skpose.datasets import load_paper_splits
    >>> splits = load_paper_splits(scale=0.03)
    >>> c = splits.correction
    >>> len(set(c.groups_train)), len(set(c.groups_test))
    (1, 2)
    >>> c.X_train.shape[0], c.X_test.shape[0]
    (196, 390)
    >>> set(c.subject_train) & set(c.subject_test)
    set()
    """
    act = check_action(action)
    profile = check_tracker(tracker)
    seed = seed_sequence(random_state)
    out = Bunch(frame_rate=Settings.frame_rate, action=action, subjects=subjects, tracker=profile.name)
    next_subject, next_group = 0, 0
    lines = []
    for (part, spec), part_seed in zip(PAPER_PROTOCOL.items(), seed.spawn(len(PAPER_PROTOCOL))):
        bunch = Bunch()
        sizes = {}
        for subset in ("train", "test"):
            n_paper, frames_paper = spec[subset]
            n = max(1, int(round(scale * n_paper)))
            sizes[subset] = (n, int(round(frames_paper * n / n_paper)))
        subset_seeds = part_seed.spawn(3)
        if subjects == "disjoint":
            drawn = {}
            for subset, ss in zip(("train", "test"), subset_seeds):
                n = sizes[subset][0]
                n_subjects = -(-n // _SEQUENCES_PER_SUBJECT)
                settings = Settings(n_subjects=n_subjects, hold_before=spec["hold_before"],
                                    hold_after=spec["hold_after"], from_standing=0.0)
                drawn[subset] = plan_sequences(act, n, settings, ss, first_subject=next_subject)
                next_subject += n_subjects
        else:
            # every performer's takes are dealt at random between training and test
            n_all = sizes["train"][0] + sizes["test"][0]
            n_subjects = -(-n_all // _SEQUENCES_PER_SUBJECT)
            settings = Settings(n_subjects=n_subjects, hold_before=spec["hold_before"],
                                hold_after=spec["hold_after"])
            plans = plan_sequences(act, n_all, settings, subset_seeds[0], first_subject=next_subject)
            order = np.random.default_rng(subset_seeds[2]).permutation(n_all)
            drawn = {"train": [plans[i] for i in sorted(order[: sizes["train"][0]])],
                     "test": [plans[i] for i in sorted(order[sizes["train"][0]:])]}
            next_subject += n_subjects
        for subset in ("train", "test"):
            n, total = sizes[subset]
            plans = fit_frame_total(drawn[subset], total, Settings.frame_rate)
            data = render(act, plans, Settings.frame_rate, profile, first_group=next_group)
            next_group += n
            for key in ("X", "y", "tags", "groups", "subject", "view_angle"):
                bunch[f"{key}_{subset}"] = data[key]
            lines.append(f"{part}/{subset}: {n} sequences, {total} frames, "
                         f"{len(set(data['subject']))} subjects")
        out[part] = bunch
    out["DESCR"] = (
        f"Paper-protocol splits of generated {action} data (Shen et al. 2012, Sec. 4), scale {scale}, "
        f"tracker {profile.name}.\n"
        + "\n".join(lines)
    )
    return out
