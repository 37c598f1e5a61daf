"""Planning and rendering of generated sequences: subjects, takes, cameras, then motion and tracker.

Generation runs in two steps so the paper's protocol can fix frame counts:
:func:`plan_sequences` draws every random choice of a sequence (subject,
style, tempo, holds, camera) and :func:`render` turns plans into ground
truth and simulated tracker output. Each subject and each sequence has its
own random stream spawned from one seed, so a sequence does not change when
others are added to the plan.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from sklearn.utils import Bunch

from .._skeleton import KINECT20
from .._validation import flatten_skeleton
from ._keyframes import action_frames, synthesize, trim_approach
from ._body import Body, sample_body
from ._camera import Camera, sample_camera
from ._kinect import track
from ._rig import pose

# Column permutation that swaps left and right joints (mirroring a performer).
_SWAP = np.array([
    KINECT20.index(n.replace("Left", "#").replace("Right", "Left").replace("#", "Right"))
    for n in KINECT20.joint_names
])


@dataclass(frozen=True)
class Settings:
    """The ranges a generated set is drawn from (all uniform)."""

    n_subjects: int
    left_handed: float = 0.25
    hold_before: tuple = (1.5, 3.2)
    hold_after: tuple = (1.2, 2.6)
    view_range: tuple = (-120.0, 120.0)
    distance_range: tuple = (2.0, 3.5)
    # The real sensors look down (UTKinect 7-10.5 degrees, MSR Action3D mostly 2.5-10, medians 9.0 and
    # 8.2: docs/simulator.rst); their height then follows from framing the person.
    camera_tilt_range: tuple = (-13.0, -5.0)
    camera_height_range: tuple = None
    height_range: tuple = (1.50, 1.95)
    frame_rate: float = 30.0
    from_standing: float = 0.5
    variation: str = "wide"


@dataclass(frozen=True)
class SequencePlan:
    """Every random choice of one generated sequence."""

    subject: int
    body: Body
    left_handed: bool
    table: np.ndarray
    tags: np.ndarray
    durations: np.ndarray
    n_before: int
    n_after: int
    camera: Camera
    motion_seed: np.random.SeedSequence
    tracker_seed: np.random.SeedSequence
    person_seed: np.random.SeedSequence

    def n_action(self, frame_rate):
        return action_frames(self.durations, frame_rate)


def _draw_hold(rng, hold, frame_rate):
    lo, hi = hold
    return int(round(rng.uniform(lo, hi) * frame_rate))


def plan_sequences(action, n_sequences, settings, seed, first_subject=0):
    """Draw the plans of ``n_sequences`` takes by ``settings.n_subjects`` performers.

    Subjects perform consecutive blocks of takes, each from a new sensor
    position; ``round(left_handed * n_subjects)`` of them, chosen at random,
    are left-handed.
    """
    n_subjects = settings.n_subjects
    subj_seed, seq_seed, hand_seed = seed.spawn(3)
    n_left = int(round(settings.left_handed * n_subjects))
    lefties = set(np.random.default_rng(hand_seed).permutation(n_subjects)[:n_left].tolist())
    subjects = []
    for s, ss in enumerate(subj_seed.spawn(n_subjects)):
        rng = np.random.default_rng(ss)
        subjects.append({
            "body": sample_body(rng, settings.height_range),
            "table": action.vary(action.table, rng, 1.0, settings.variation),
            "tempo": action.sample_tempo(rng, settings.variation),
            "left": s in lefties,
            # How the tracker sees this person, the same in all their takes.
            "person_seed": np.random.SeedSequence(ss.entropy, spawn_key=ss.spawn_key + (0,)),
        })
    block = np.diff(np.linspace(0, n_sequences, n_subjects + 1).round()).astype(int)
    owner = np.repeat(np.arange(n_subjects), block)
    plans = []
    for i, ss in enumerate(seq_seed.spawn(n_sequences)):
        take_seed, motion_seed, tracker_seed = ss.spawn(3)
        rng = np.random.default_rng(take_seed)
        subject = subjects[owner[i]]
        camera = sample_camera(
            rng, subject["body"].height, settings.view_range, settings.distance_range,
            settings.camera_height_range, settings.camera_tilt_range,
        )
        # Another take by the same golfer: a third of a new golfer's variation.
        table = action.vary(subject["table"], rng, 0.35, settings.variation)
        durations = action.sample_durations(rng, subject["tempo"])
        tags = action.tags
        if action.approach and not rng.uniform() < settings.from_standing:
            table, durations, tags = trim_approach(table, durations, tags)
        plans.append(SequencePlan(
            subject=first_subject + int(owner[i]),
            body=subject["body"],
            left_handed=subject["left"],
            table=table,
            tags=tags,
            durations=durations,
            n_before=_draw_hold(rng, settings.hold_before, settings.frame_rate),
            n_after=_draw_hold(rng, settings.hold_after, settings.frame_rate),
            camera=camera,
            motion_seed=motion_seed,
            tracker_seed=tracker_seed,
            person_seed=subject["person_seed"],
        ))
    return plans


def fit_frame_total(plans, total, frame_rate):
    """Rescale the holds of ``plans`` so that the sequences have ``total`` frames in all.

    The actions keep their tempo; only the time spent holding the first and
    last pose changes, in proportion to each sequence's drawn holds (largest
    remainders absorb the rounding).
    """
    fixed = sum(p.n_action(frame_rate) + 1 for p in plans)
    holds = np.array([[p.n_before, p.n_after] for p in plans], dtype=np.float64)
    need = total - fixed
    if need < 0:
        raise ValueError(f"{total} frames cannot hold {len(plans)} sequences whose actions alone take {fixed}.")
    want = holds * (need / holds.sum()) if holds.sum() > 0 else np.full(holds.shape, need / holds.size)
    base = np.floor(want).astype(int)
    extra = int(need - base.sum())
    order = np.argsort(-(want - base).ravel(), kind="stable")[:extra]
    base.ravel()[order] += 1
    return [replace(p, n_before=int(b), n_after=int(a)) for p, (b, a) in zip(plans, base)]


def _mirror(positions):
    """A left-handed performer: the right-handed motion reflected through the body's midplane."""
    out = positions[:, _SWAP].copy()
    out[..., 0] *= -1.0
    return out


def render(action, plans, frame_rate, tracker, first_group=0):
    """Ground truth and simulated tracker output of planned sequences, as a Bunch.

    ``tracker`` is a :class:`~._trackers.TrackerProfile`.
    """
    world, tags, groups, frame_idx = [], [], [], []
    for g, plan in enumerate(plans):
        channels, tag = synthesize(
            plan.table, plan.tags, plan.durations, plan.n_before, plan.n_after, frame_rate,
            np.random.default_rng(plan.motion_seed),
        )
        gt = pose(plan.body, channels, grip=action.grip)
        world.append(_mirror(gt) if plan.left_handed else gt)
        tags.append(tag)
        groups.append(np.full(len(tag), first_group + g))
        frame_idx.append(np.arange(len(tag)))
    lengths = [len(t) for t in tags]
    sensor = np.concatenate([p.camera.to_sensor(w) for p, w in zip(plans, world)])
    bounds = np.concatenate([[0], np.cumsum(lengths)])
    sequences = [np.arange(bounds[k], bounds[k + 1]) for k in range(len(plans))]
    floors = [p.camera.floor for p in plans]
    X = track(
        sensor, np.array([f[0] for f in floors]), np.array([f[1] for f in floors]), sequences,
        frame_rate, [p.tracker_seed for p in plans], tracker, [p.person_seed for p in plans],
    )
    per_row = lambda values: np.repeat(np.asarray(values), lengths)  # noqa: E731
    return Bunch(
        X=X,
        y=flatten_skeleton(sensor),
        tags=np.concatenate(tags),
        groups=np.concatenate(groups),
        frame=np.concatenate(frame_idx),
        view_angle=per_row([p.camera.view_angle for p in plans]),
        subject=per_row([p.subject for p in plans]),
        left_handed=per_row([p.left_handed for p in plans]).astype(bool),
        cameras=tuple(p.camera for p in plans),
        heights=np.array([p.body.height for p in plans]),
    )
