"""Skeleton models: joint names, the kinematic tree, the template and the stable joints.

A :class:`Skeleton` is an immutable value object. Every estimator takes a
``skeleton`` parameter that is either a registered name (``"kinect20"``) or a
:class:`Skeleton` instance, so a 25-joint tracker is a new instance, not new code
(today's trackers, ``"kinect25"`` and ``"azure32"``, are defined in ``_trackers``).
"""

from __future__ import annotations

import numpy as np

__all__ = ["Skeleton", "KINECT20", "get_skeleton", "register_skeleton", "registered_skeletons"]


class Skeleton:
    """Immutable description of a tracked skeleton.

    Parameters
    ----------
    name : str
        Short identifier, used in messages and as the registry key.
    joint_names : sequence of str
        Joint names in column order.
    parents : sequence of int
        ``parents[j]`` is the direct predecessor ``j_o`` of joint ``j`` in the
        directed skeleton graph (paper Fig. 3(a)); the single root has ``-1``.
        Parents must precede their children (topological order), which lets
        forward kinematics run in one pass.
    template : array-like of shape (n_joints, 3)
        The fixed template skeleton :math:`\\mathcal{T}` in metres, whose bone
        lengths define unit scale (paper Sec. 3.3.1).
    stable_joints : sequence of str
        The paper's :math:`J_S`: joints whose bones to their parents are rarely
        occluded; their length ratios to the template give the scale
        :math:`\\lambda(ST)` (Eq. 1-2).
    template_source : str, default=""
        Where the template's proportions come from.

    Attributes
    ----------
    n_joints : int
        Number of joints.
    bones : ndarray of shape (n_joints - 1,)
        Indices of the non-root joints, in column order; bone ``k`` goes from
        ``parents[bones[k]]`` to ``bones[k]``.
    stable_indices : ndarray of shape (n_stable,)
        Column indices of :attr:`stable_joints`.
    mirror_pairs : ndarray of shape (n_pairs, 2)
        ``(left, right)`` joint indices that are mirror images in the template
        (x negated) and share a parent, nearest the root first (for KINECT20:
        the hips, then the shoulders). Their left-to-right vector gives a
        frame's facing direction when missing joints are imputed.
    mirror_index : ndarray of shape (n_joints,) or None
        The joint that is each joint's mirror image (x negated): left and
        right swapped, a joint on the midline its own image; ``None`` when
        the template is not left-right symmetric. :func:`mirror_skeletons`
        uses it.

    Examples
    --------
    >>> from skpose import KINECT20
    >>> KINECT20.n_joints
    20
    >>> KINECT20.joint_names[KINECT20.parents[KINECT20.index("HandLeft")]]
    'WristLeft'
    >>> round(float(KINECT20.template_bone_lengths[KINECT20.index("KneeLeft") - 1]), 3)
    0.429
    """

    __slots__ = (
        "_name",
        "_joint_names",
        "_parents",
        "_template",
        "_stable_joints",
        "_template_source",
        "_bones",
        "_stable_indices",
        "_bone_lengths",
        "_mirror_pairs",
        "_mirror_index",
    )

    def __init__(self, name, joint_names, parents, template, stable_joints, template_source=""):
        joint_names = tuple(str(n) for n in joint_names)
        parents = tuple(int(p) for p in parents)
        n = len(joint_names)
        if n < 2:
            raise ValueError(f"A skeleton needs at least 2 joints, got {n}.")
        if len(set(joint_names)) != n:
            raise ValueError("Joint names must be unique.")
        if len(parents) != n:
            raise ValueError(f"parents has {len(parents)} entries for {n} joints.")
        roots = [j for j, p in enumerate(parents) if p == -1]
        if roots != [0]:
            raise ValueError(f"Joint 0 must be the only root (parent -1); roots found: {roots}.")
        for j, p in enumerate(parents[1:], start=1):
            if not 0 <= p < j:
                raise ValueError(
                    f"parents[{j}] = {p}: every parent must be an earlier joint (topological order)."
                )
        template = np.array(template, dtype=np.float64)
        if template.shape != (n, 3) or not np.all(np.isfinite(template)):
            raise ValueError(f"template must be a finite array of shape ({n}, 3), got {template.shape}.")
        bones = np.arange(1, n)
        lengths = np.linalg.norm(template[bones] - template[np.array(parents)[bones]], axis=1)
        stable_joints = tuple(str(s) for s in stable_joints)
        unknown = [s for s in stable_joints if s not in joint_names]
        if unknown:
            raise ValueError(f"Unknown stable joints: {unknown}.")
        stable = np.array([joint_names.index(s) for s in stable_joints], dtype=np.intp)
        if stable.size == 0 or np.any(stable == 0):
            raise ValueError("stable_joints must be non-empty and must not contain the root.")
        if np.any(lengths[stable - 1] <= 0):
            raise ValueError("Template bones of the stable joints must have non-zero length.")
        mirror = _mirror_pairs(template, parents)
        image = _mirror_index(template, parents)
        for arr in (template, bones, lengths, stable, mirror) + (() if image is None else (image,)):
            arr.setflags(write=False)
        self._name = str(name)
        self._joint_names = joint_names
        self._parents = parents
        self._template = template
        self._stable_joints = stable_joints
        self._template_source = str(template_source)
        self._bones = bones
        self._stable_indices = stable
        self._bone_lengths = lengths
        self._mirror_pairs = mirror
        self._mirror_index = image

    name = property(lambda self: self._name, doc="Registry name of the skeleton.")
    joint_names = property(lambda self: self._joint_names, doc="Joint names in column order.")
    parents = property(lambda self: self._parents, doc="Parent index of each joint (-1 for the root).")
    template = property(lambda self: self._template, doc="Read-only template positions (n_joints, 3).")
    stable_joints = property(lambda self: self._stable_joints, doc="Names of the stable joints J_S.")
    stable_indices = property(lambda self: self._stable_indices, doc="Indices of the stable joints.")
    template_source = property(lambda self: self._template_source, doc="Source of the template.")
    bones = property(lambda self: self._bones, doc="Non-root joint indices (one bone each).")
    mirror_pairs = property(lambda self: self._mirror_pairs, doc="(left, right) mirror-image joints, root first.")
    mirror_index = property(lambda self: self._mirror_index, doc="Each joint's mirror image, or None.")
    n_joints = property(lambda self: len(self._joint_names), doc="Number of joints.")
    n_bones = property(lambda self: len(self._joint_names) - 1, doc="Number of bones.")

    @property
    def parent_index(self):
        """Parents as a read-only integer array (root has -1)."""
        arr = np.asarray(self._parents, dtype=np.intp)
        arr.setflags(write=False)
        return arr

    @property
    def template_bone_lengths(self):
        """Template length of bone ``k`` (joint ``bones[k]`` to its parent), in metres."""
        return self._bone_lengths

    @property
    def n_position_columns(self):
        """Columns of a flat row holding positions (``3 * n_joints``)."""
        return 3 * self.n_joints

    @property
    def n_columns(self):
        """Columns of a flat row with positions and confidences (``4 * n_joints``)."""
        return 4 * self.n_joints

    def index(self, name):
        """Column index of joint ``name``."""
        try:
            return self._joint_names.index(name)
        except ValueError:
            raise ValueError(f"{name!r} is not a joint of skeleton {self._name!r}.") from None

    def _key(self):
        return (
            self._name,
            self._joint_names,
            self._parents,
            self._template.tobytes(),
            self._stable_joints,
        )

    def __eq__(self, other):
        return isinstance(other, Skeleton) and self._key() == other._key()

    def __hash__(self):
        return hash(self._key())

    def __repr__(self):
        return f"Skeleton({self._name!r}, n_joints={self.n_joints})"

    # Immutable: copies may share the instance (keeps sklearn.clone cheap and exact).
    def __copy__(self):
        return self

    def __deepcopy__(self, memo):
        return self

    def __reduce__(self):
        return (
            Skeleton,
            (
                self._name,
                self._joint_names,
                self._parents,
                np.array(self._template),
                self._stable_joints,
                self._template_source,
            ),
        )


def _mirror_pairs(template, parents):
    """(left, right) joints whose template positions mirror each other in x, with one parent.

    Left is the joint at negative x (the template's left side); pairs are
    ordered by their depth in the tree, then by index.
    """
    depth = [0] * len(parents)
    for j in range(1, len(parents)):
        depth[j] = depth[parents[j]] + 1
    pairs = []
    for a in range(len(parents)):
        if template[a, 0] >= 0:
            continue
        mirrored = template[a] * np.array([-1.0, 1.0, 1.0])
        for b in range(len(parents)):
            if parents[b] == parents[a] and np.allclose(template[b], mirrored, atol=1e-9):
                pairs.append((depth[a], a, b))
    pairs.sort()
    return np.array([(a, b) for _, a, b in pairs], dtype=np.intp).reshape(-1, 2)


def _mirror_index(template, parents):
    """Each joint's mirror image in the template (x negated, parent the parent's image), or None.

    None when some joint has no image: the skeleton is not left-right symmetric.
    """
    image = np.full(len(parents), -1, dtype=np.intp)
    flipped = template * np.array([-1.0, 1.0, 1.0])
    for j, p in enumerate(parents):  # parents come first, so image[p] is known
        for k in range(len(parents)):
            same_parent = (parents[k] == -1) if p == -1 else (parents[k] == image[p])
            if same_parent and np.allclose(template[k], flipped[j], atol=1e-9):
                image[j] = k
                break
        else:
            return None
    return image


def _kinect20_template():
    """Standing template for a 1.75 m adult, facing the sensor (-z), left side at -x.

    Limb segments follow the stature fractions of Winter (2009), *Biomechanics and
    Motor Control of Human Movement*, 4th ed., Fig. 4.1 (after Drillis & Contini,
    1966): upper arm 0.186 H, forearm 0.146 H, thigh 0.245 H, leg 0.246 H. The
    trunk joints and the hip offsets follow where the Kinect SDK v1 tracker puts
    them (medians over the UTKinect-Action3D skeletons): Spine just above
    HipCenter, hip joints below and beside it, the hand joint at mid-palm.
    """
    H = 1.75
    upper_arm, forearm, thigh, leg = 0.186 * H, 0.146 * H, 0.245 * H, 0.246 * H
    hand = 0.043 * H  # wrist to mid-palm, ~40 % of the 0.108 H hand length
    arm_abduction = np.deg2rad(8.0)
    joints = {
        "HipCenter": (0.0, 0.0, 0.0),
        "Spine": (0.0, 0.07, 0.0),
        "ShoulderCenter": (0.0, 0.45, 0.0),
        "Head": (0.0, 0.64, 0.0),
    }
    for side, sx in (("Left", -1.0), ("Right", 1.0)):
        shoulder = np.array([sx * 0.18, 0.42, 0.0])
        down = np.array([sx * np.sin(arm_abduction), -np.cos(arm_abduction), 0.0])
        elbow = shoulder + upper_arm * down
        wrist = elbow + forearm * down
        hand_pt = wrist + hand * down
        hip = np.array([sx * 0.085, -0.06, 0.0])
        knee = hip + np.array([0.0, -thigh, 0.0])
        ankle = knee + np.array([0.0, -leg, 0.0])
        foot = ankle + np.array([0.0, -0.04, -0.09])
        joints.update(
            {
                f"Shoulder{side}": shoulder,
                f"Elbow{side}": elbow,
                f"Wrist{side}": wrist,
                f"Hand{side}": hand_pt,
                f"Hip{side}": hip,
                f"Knee{side}": knee,
                f"Ankle{side}": ankle,
                f"Foot{side}": foot,
            }
        )
    return np.array([joints[name] for name in _KINECT20_NAMES])


_KINECT20_NAMES = (
    "HipCenter",
    "Spine",
    "ShoulderCenter",
    "Head",
    "ShoulderLeft",
    "ElbowLeft",
    "WristLeft",
    "HandLeft",
    "ShoulderRight",
    "ElbowRight",
    "WristRight",
    "HandRight",
    "HipLeft",
    "KneeLeft",
    "AnkleLeft",
    "FootLeft",
    "HipRight",
    "KneeRight",
    "AnkleRight",
    "FootRight",
)

KINECT20 = Skeleton(
    name="kinect20",
    joint_names=_KINECT20_NAMES,
    parents=(-1, 0, 1, 2, 2, 4, 5, 6, 2, 8, 9, 10, 0, 12, 13, 14, 0, 16, 17, 18),
    template=_kinect20_template(),
    stable_joints=(
        "Spine",
        "ShoulderCenter",
        "Head",
        "HipLeft",
        "HipRight",
        "KneeLeft",
        "KneeRight",
        "AnkleLeft",
        "AnkleRight",
    ),
    template_source=(
        "Winter (2009) stature fractions (Drillis & Contini 1966) for a 1.75 m adult; "
        "trunk and hip placement after the Kinect SDK v1 tracker."
    ),
)

_REGISTRY = {"kinect20": KINECT20}


def register_skeleton(skeleton):
    """Make ``skeleton`` available by name to every ``skeleton=`` parameter.

    Parameters
    ----------
    skeleton : Skeleton
        The skeleton to register under ``skeleton.name``.

    Returns
    -------
    skeleton : Skeleton
        The same object, for chaining.
    """
    if not isinstance(skeleton, Skeleton):
        raise TypeError(f"Expected a Skeleton, got {type(skeleton).__name__}.")
    _REGISTRY[skeleton.name] = skeleton
    return skeleton


def registered_skeletons():
    """Every registered :class:`Skeleton`, by name (``{"kinect20": KINECT20, ...}``)."""
    return dict(_REGISTRY)


def get_skeleton(skeleton):
    """Resolve a ``skeleton`` parameter (a registered name or an instance).

    Parameters
    ----------
    skeleton : str or Skeleton
        ``"kinect20"`` or any registered name, or a :class:`Skeleton`.

    Returns
    -------
    skeleton : Skeleton
    """
    if isinstance(skeleton, Skeleton):
        return skeleton
    if isinstance(skeleton, str):
        try:
            return _REGISTRY[skeleton.lower()]
        except KeyError:
            raise ValueError(
                f"Unknown skeleton {skeleton!r}; registered: {sorted(_REGISTRY)}."
            ) from None
    raise TypeError(
        f"skeleton must be a registered name or a Skeleton instance, got {type(skeleton).__name__}."
    )
