"""Procedural action generator, Kinect v1 error simulator and paper splits."""

from __future__ import annotations

import math
from numbers import Integral, Real

from sklearn.utils._param_validation import Interval, StrOptions

from .._params import PAIR, POSITIVE, RANDOM_STATE, check_pair, validate_args
from .._skeleton import KINECT20
from ._actions import ACTIONS, check_action
from ._seeding import seed_sequence
from ._synthesis import Settings, plan_sequences, render
from ._trackers import TrackerProfile, check_tracker

__all__ = ["make_swings"]


def _describe(action, n_sequences, n_frames, n_subjects):
    return (
        f"Procedural {action} sequences with simulated Kinect v1 tracker output.\n\n"
        f"{n_sequences} sequences, {n_frames} frames, {n_subjects} subjects.\n"
        "X: (n_frames, 80) simulated tracker rows in Kinect skeleton space (20 joint positions "
        "in metres, then 20 confidences, 1 tracked / 0 inferred). y: (n_frames, 60) ground "
        "truth of the rigid-segment body model in the same space. tags: stage of the action in "
        "[0, 1] (0 first pose, 1 last pose, monotone). groups: sequence id; subject: performer "
        "id; view_angle: the stance's yaw relative to facing the sensor in degrees (0 frontal, "
        "+90 right side seen); left_handed: mirrored performer; frame: index within the "
        "sequence; cameras: one Camera per sequence; heights: stature per sequence.\n"
        "See docs/simulator.rst for the body model, the actions and the error model."
    )


@validate_args({
    "n_sequences": [Interval(Integral, 1, None, closed="left")],
    "action": [StrOptions(set(ACTIONS))],
    "n_subjects": [Interval(Integral, 1, None, closed="left"), None],
    "left_handed": [Interval(Real, 0, 1, closed="both")],
    "hold_before": PAIR,
    "hold_after": PAIR,
    "view_range": PAIR,
    "distance_range": PAIR,
    "camera_height_range": [*PAIR, None],
    "camera_tilt_range": [*PAIR, None],
    "height_range": PAIR,
    "frame_rate": POSITIVE,
    "from_standing": [Interval(Real, 0, 1, closed="both")],
    "variation": [StrOptions({"wide", "paper"})],
    "tracker": [str, TrackerProfile],
    "random_state": RANDOM_STATE,
})
def make_swings(
    n_sequences=10,
    action="golf",
    *,
    n_subjects=None,
    left_handed=Settings.left_handed,
    hold_before=Settings.hold_before,
    hold_after=Settings.hold_after,
    view_range=Settings.view_range,
    distance_range=Settings.distance_range,
    camera_height_range=Settings.camera_height_range,
    camera_tilt_range=Settings.camera_tilt_range,
    height_range=Settings.height_range,
    frame_rate=Settings.frame_rate,
    from_standing=Settings.from_standing,
    variation=Settings.variation,
    tracker="kinect-sdk-v1",
    random_state=None,
):
    """Generate whole golf swings (or overhand throws) with simulated Kinect v1 skeletons.

    Ground truth comes from a kinematic body model: the KINECT20 template
    scaled to each subject's stature with jittered segment proportions,
    driven by joint-angle keyframes (address, takeaway, top of backswing,
    downswing, impact, front swing, finish) interpolated in time, with the
    legs placed by inverse kinematics over planted feet and, in golf, the
    trail arm holding the club below the lead hand. Swings vary in tempo
    (backswing:downswing about 3:1, 1.5-3 s in all), swing plane, backswing
    length, stance and posture; a quarter of the golfers are left-handed.
    Each take is filmed from a random position and passed through
    :func:`simulate_kinect`.

    Parameters
    ----------
    n_sequences : int, default=10
        Number of sequences (takes).
    action : {"golf", "throw"}, default="golf"
        ``"throw"`` is an overhand football throw (paper Sec. 4.2.2).
    n_subjects : int, default=None
        Number of performers; each does a consecutive block of takes.
        Default: one per four takes, ``ceil(n_sequences / 4)``.
    left_handed : float, default=0.25
        Share of left-handed performers (rounded to a whole number of them).
    hold_before, hold_after : float or (float, float), default=(1.5, 3.2) and (1.2, 2.6)
        Seconds of the held first pose (address) and last pose (finish), with
        natural sway; a pair draws uniformly per sequence. The defaults give
        sequences of about 195 frames at 30 fps, as in the paper's
        correction set.
    view_range : (float, float), default=(-120, 120)
        Range of the person's yaw relative to the sensor, degrees (paper Sec. 2).
    distance_range : (float, float), default=(2.0, 3.5)
        Sensor-to-person distance, metres.
    camera_height_range : (float, float) or None, default=None
        Sensor height above the floor, metres. ``None``: the height that
        aims the tilted sensor at the person's middle (55 % of their
        stature, give or take 5 cm), as someone framing themselves sets it
        up -- about 1.3 m for a 9 degree downward tilt at 2.5 m.
    camera_tilt_range : (float, float) or None, default=(-13, -5)
        Upward pitch of the sensor in degrees (negative: looking down), see
        :class:`Camera`. The default matches the real recordings, whose
        sensors look down: 7-10.5 degrees in the 20 UTKinect files
        (median 9.0), mostly 2.5-10 in the 72 MSR Action3D files (median 8.2), estimated with
        :func:`~skpose.datasets.camera_tilt`. ``None``: the tilt aims the sensor at the
        person's middle from a height drawn from ``camera_height_range``
        (the generator before the tilt was calibrated, a level sensor
        give or take 7 degrees, with ``camera_height_range=(0.7, 1.3)``).
    height_range : (float, float), default=(1.50, 1.95)
        Performers' statures, metres.
    frame_rate : float, default=30.0
    from_standing : float, default=0.5
        Share of the takes (drawn per take) that start standing upright with
        the arms hanging, step into the first pose, and after the last pose
        relax back to standing (the ``"stand"`` and ``"relax"`` keyframes,
        tags 0 and 1), as people filmed without a cue do; the other takes
        run from the first pose to the last. Actions without such an
        approach (``"lift"`` starts and ends standing anyway) ignore it.
    variation : {"wide", "paper"}, default="wide"
        How much golfers differ. ``"wide"``: people in front of a depth
        camera -- with a club or miming the swing, half and practice swings,
        any stance and posture, hands together or apart (see the simulator
        documentation). ``"paper"``: golfers with a driver only, closer to
        the paper's data. Other actions ignore it.
    tracker : {"kinect-sdk-v1", "msr-action3d"} or TrackerProfile, default="kinect-sdk-v1"
        The tracker whose output ``X`` imitates (see :func:`simulate_kinect`).
        A performer's takes share how the tracker misplaces their joints.
    random_state : int, RandomState instance, Generator or None, default=None
        Seed of every random choice; the same seed gives bit-identical output.

    Returns
    -------
    data : :class:`~sklearn.utils.Bunch`
        ``X`` (n_frames, 80) simulated tracker rows; ``y`` (n_frames, 60)
        ground truth in sensor space; ``tags`` (n_frames,) stage in [0, 1];
        ``groups`` sequence ids (rows in time order); ``subject``;
        ``view_angle`` (degrees, 0 frontal, +90 right side seen);
        ``left_handed``; ``frame`` (index within the sequence); ``cameras``
        (one :class:`Camera` per sequence); ``heights`` (stature per
        sequence); ``keyframes`` (name -> tag); ``frame_rate``; ``action``;
        ``joint_names``; ``DESCR``.

    See Also
    --------
    simulate_kinect : The tracker error model on its own.
    load_paper_splits : The paper's training and test sets.

    Examples
    --------
    >>> from skpose.datasets import make_swings
    >>> data = make_swings(n_sequences=2, hold_before=0.5, hold_after=0.5, random_state=0)
    >>> data.X.shape[1], data.y.shape[1]
    (80, 60)
    >>> sorted(set(data.groups.tolist()))
    [0, 1]
    >>> float(data.tags.min()), float(data.tags.max())
    (0.0, 1.0)
    >>> data.keyframes["front swing"]
    0.95
    """
    act = check_action(action)
    profile = check_tracker(tracker)
    if n_subjects is None:
        n_subjects = math.ceil(n_sequences / 4)
    if n_subjects > n_sequences:
        raise ValueError(f"n_subjects ({n_subjects}) cannot exceed n_sequences ({n_sequences}).")
    if camera_height_range is None and camera_tilt_range is None:
        raise ValueError("Give camera_height_range or camera_tilt_range (or both): with neither, the "
                         "sensor's placement is not defined.")
    settings = Settings(
        n_subjects=n_subjects,
        left_handed=float(left_handed),
        hold_before=check_pair(hold_before, "hold_before", 0.0, 600.0),
        hold_after=check_pair(hold_after, "hold_after", 0.0, 600.0),
        view_range=check_pair(view_range, "view_range", -180.0, 180.0),
        distance_range=check_pair(distance_range, "distance_range", 0.8, 8.0),
        camera_height_range=None if camera_height_range is None else
        check_pair(camera_height_range, "camera_height_range", 0.0, 3.0),
        camera_tilt_range=None if camera_tilt_range is None else
        check_pair(camera_tilt_range, "camera_tilt_range", -60.0, 60.0),
        height_range=check_pair(height_range, "height_range", 1.0, 2.3),
        frame_rate=float(frame_rate),
        from_standing=float(from_standing),
        variation=variation,
    )
    plans = plan_sequences(act, n_sequences, settings, seed_sequence(random_state))
    data = render(act, plans, settings.frame_rate, profile)
    data.update(
        keyframes=dict(zip(act.keyframe_names, act.tags.tolist())),
        frame_rate=settings.frame_rate,
        action=action,
        tracker=profile.name,
        joint_names=KINECT20.joint_names,
        DESCR=_describe(action, n_sequences, len(data.tags), n_subjects),
    )
    return data
