"""BVH (Biovision hierarchy) parsing, forward kinematics and joint naming maps."""

from __future__ import annotations

import numpy as np

from .._skeleton import KINECT20
from ._read_text import file_error, parse_number_rows

_AXES = {"x": 0, "y": 1, "z": 2}


class BVHJoint:
    """One node of the hierarchy (``channels`` is empty for an End Site)."""

    __slots__ = ("name", "parent", "offset", "channels", "first_channel", "end_site")

    def __init__(self, name, parent, offset, channels, first_channel, end_site=False):
        self.name = name
        self.parent = parent
        self.offset = offset
        self.channels = channels
        self.first_channel = first_channel
        self.end_site = end_site


class _Tokens:
    """Whitespace tokens of the HIERARCHY section with their line numbers."""

    def __init__(self, lines, filename):
        self.filename = filename
        self.items = [(tok, number) for number, line in enumerate(lines, start=1) for tok in line.split()]
        self.pos = 0

    def peek(self):
        return self.items[self.pos][0] if self.pos < len(self.items) else None

    def line(self):
        if self.pos < len(self.items):
            return self.items[self.pos][1]
        return self.items[-1][1] if self.items else 1

    def next(self, what):
        if self.pos >= len(self.items):
            raise file_error(self.filename, self.line(), f"file ends where {what} was expected")
        tok = self.items[self.pos][0]
        self.pos += 1
        return tok

    def expect(self, keyword, context=""):
        line = self.line()
        tok = self.next(repr(keyword))
        if tok.upper() != keyword.upper():
            raise file_error(self.filename, line, f"expected {keyword!r}{context}, got {tok!r}")

    def number(self, what):
        line = self.line()
        tok = self.next(what)
        try:
            value = float(tok)
        except ValueError:
            raise file_error(self.filename, line, f"expected a number for {what}, got {tok!r}") from None
        if not np.isfinite(value):
            raise file_error(self.filename, line, f"non-finite value {tok!r} for {what}")
        return value

    def rest_of_line(self, what):
        """Tokens after the keyword just read, up to its line's end (names may hold spaces)."""
        line = self.items[self.pos - 1][1]
        words = []
        while self.pos < len(self.items) and self.items[self.pos][1] == line:
            words.append(self.items[self.pos][0])
            self.pos += 1
        if words and words[-1] == "{":
            self.pos -= 1
            words.pop()
        if not words:
            raise file_error(self.filename, line, f"missing {what}")
        return " ".join(words)


def parse_bvh(lines, filename):
    """Parse a BVH file's lines.

    Returns
    -------
    joints : list of BVHJoint
        In file order (parents first), End Sites included as ``"<parent>_End"``.
    motion : ndarray of shape (n_frames, n_channels)
    frame_time : float
        Seconds per frame.
    """
    motion_at = next((i for i, ln in enumerate(lines) if ln.strip().upper() == "MOTION"), None)
    if motion_at is None:
        raise file_error(filename, len(lines) or 1, "no MOTION section (file truncated?)")
    tokens = _Tokens(lines[:motion_at], filename)
    tokens.expect("HIERARCHY")
    tokens.expect("ROOT")
    joints = []
    _parse_joint(tokens, joints, parent=-1, name=tokens.rest_of_line("ROOT name"))
    if tokens.peek() is not None:
        raise file_error(
            filename, tokens.line(), f"expected 'MOTION' after the ROOT joint, got {tokens.peek()!r}"
        )
    n_channels = sum(len(j.channels) for j in joints)
    n_frames, frame_time, frames_line, first = _parse_motion_header(lines, motion_at, filename)
    body = lines[first:]
    values, line_numbers = parse_number_rows(body, n_channels, filename, first_line=first + 1)
    if len(values) != n_frames:
        where = line_numbers[-1] + 1 if len(values) else first + 1
        raise file_error(
            filename,
            where,
            f"'Frames: {n_frames}' (line {frames_line}) but {len(values)} frame lines follow"
            + (" (file truncated?)" if len(values) < n_frames else ""),
        )
    return joints, values.reshape(n_frames, n_channels), frame_time


def _parse_joint(tokens, joints, parent, name):
    tokens.expect("{", f" after joint {name!r}")
    offset = _parse_offset(tokens, name)
    channels = []
    if (tokens.peek() or "").upper() == "CHANNELS":
        channels = _parse_channels(tokens, name)
    first = sum(len(j.channels) for j in joints)
    index = len(joints)
    joints.append(BVHJoint(name, parent, offset, channels, first))
    while True:
        line = tokens.line()
        tok = tokens.next(f"'}}' closing joint {name!r}")
        key = tok.upper()
        if key == "JOINT":
            _parse_joint(tokens, joints, index, tokens.rest_of_line("JOINT name"))
        elif key == "END":
            tokens.expect("Site", " after 'End'")
            tokens.expect("{", " after 'End Site'")
            end_offset = _parse_offset(tokens, f"{name} End Site")
            tokens.expect("}", f" closing the End Site of {name!r}")
            joints.append(BVHJoint(f"{name}_End", index, end_offset, [], first, end_site=True))
        elif tok == "}":
            return
        else:
            raise file_error(
                tokens.filename, line, f"expected 'JOINT', 'End Site' or '}}' in joint {name!r}, got {tok!r}"
            )


def _parse_offset(tokens, name):
    tokens.expect("OFFSET", f" in joint {name!r}")
    return np.array([tokens.number(f"the OFFSET of {name!r}") for _ in range(3)])


def _parse_channels(tokens, name):
    tokens.expect("CHANNELS")
    line = tokens.line()
    count = tokens.number(f"the channel count of {name!r}")
    if count != int(count) or not 0 <= count <= 6:
        raise file_error(tokens.filename, line, f"channel count of {name!r} must be 0-6, got {count:g}")
    channels = []
    for _ in range(int(count)):
        line = tokens.line()
        tok = tokens.next(f"a channel name of {name!r}")
        kind = tok[1:].lower()
        if tok[:1].lower() not in _AXES or kind not in ("position", "rotation"):
            raise file_error(tokens.filename, line, f"unknown channel {tok!r} in joint {name!r}")
        channels.append((kind, _AXES[tok[0].lower()]))
    return channels


def _parse_motion_header(lines, motion_at, filename):
    """``Frames: n`` and ``Frame Time: t`` after MOTION.

    Returns n, t, the line number of ``Frames:`` and the index of the first frame line.
    """
    header = []
    i = motion_at + 1
    while len(header) < 2 and i < len(lines):
        if lines[i].strip():
            header.append((i, lines[i]))
        i += 1
    if len(header) < 2:
        raise file_error(
            filename, len(lines), "missing 'Frames:' / 'Frame Time:' after MOTION (file truncated?)"
        )
    (i_frames, frames_line), (i_time, time_line) = header
    n_frames = _header_value(frames_line, "frames:", i_frames + 1, filename, "Frames:")
    frame_time = _header_value(time_line, "frame time:", i_time + 1, filename, "Frame Time:")
    if n_frames != int(n_frames) or n_frames < 0:
        raise file_error(filename, i_frames + 1, f"'Frames:' must be a whole number, got {n_frames:g}")
    if not frame_time > 0:
        raise file_error(filename, i_time + 1, f"'Frame Time:' must be positive, got {frame_time:g}")
    return int(n_frames), frame_time, i_frames + 1, i


def _header_value(line, key, number, filename, label):
    text = " ".join(line.split())
    if not text.lower().startswith(key):
        raise file_error(filename, number, f"expected {label!r}, got {line.strip()!r}")
    value = text[len(key) :].strip()
    try:
        return float(value)
    except ValueError:
        raise file_error(filename, number, f"expected a number after {label!r}, got {value!r}") from None


def _axis_rotations(axis, degrees):
    """Rotation matrices (n, 3, 3) about a coordinate axis, right-handed."""
    a = np.deg2rad(degrees)
    c, s = np.cos(a), np.sin(a)
    r = np.zeros((len(a), 3, 3))
    i, j = [k for k in range(3) if k != axis]
    r[:, axis, axis] = 1.0
    r[:, i, i] = c
    r[:, j, j] = c
    # (i, j) is cyclic for x (y, z) and z (x, y) but not for y (x, z): about y, x rotates toward -z.
    sign = -1.0 if axis == 1 else 1.0
    r[:, i, j] = -s * sign
    r[:, j, i] = s * sign
    return r


def forward_kinematics(joints, motion):
    """Global joint positions of every frame.

    A joint's local transform is its OFFSET plus any position channels,
    then its rotation channels composed in the order listed (the rotation
    listed first is outermost: ``R = R1 @ R2 @ R3``). A child sits at
    ``parent_position + parent_rotation @ local_translation``.

    Parameters
    ----------
    joints : list of BVHJoint
    motion : ndarray of shape (n_frames, n_channels)

    Returns
    -------
    positions : ndarray of shape (n_frames, n_joints, 3)
        In the file's units and axes.
    """
    n = motion.shape[0]
    positions = np.zeros((n, len(joints), 3))
    rotations = np.zeros((len(joints), n, 3, 3))
    for k, joint in enumerate(joints):
        translation = np.broadcast_to(joint.offset, (n, 3)).copy()
        rotation = np.broadcast_to(np.eye(3), (n, 3, 3)).copy()
        for c, (kind, axis) in enumerate(joint.channels):
            values = motion[:, joint.first_channel + c]
            if kind == "position":
                translation[:, axis] += values
            else:
                rotation = rotation @ _axis_rotations(axis, values)
        if joint.parent < 0:
            positions[:, k] = translation
            rotations[k] = rotation
        else:
            parent_rot = rotations[joint.parent]
            positions[:, k] = positions[:, joint.parent] + np.einsum("nij,nj->ni", parent_rot, translation)
            rotations[k] = parent_rot @ rotation
    return positions


# Candidate BVH names for each KINECT20 joint, tried in order; "A+B" is the
# midpoint of A and B. {S} is Left/Right, {s} is l/r (Poser/DAZ names).
# CMU files (cgspeed conversion) name the hip joint centre LeftUpLeg: their
# LHipJoint is a pelvis bone starting at the root, so it is not a hip.
# Kinect's Head is the head's centre, hence midway from the skull base
# (Head) to the crown (its End Site); its Hand is mid-palm, midway from
# the wrist (Hand) to the index knuckle (HandIndex1).
_CANDIDATES = {
    "HipCenter": ("Hips", "Hip", "pelvis", "root"),
    "Spine": ("Spine", "abdomen", "LowerBack+Spine1", "Spine1", "LowerBack"),
    "ShoulderCenter": ("Neck", "Neck1", "neck", "Spine3", "chest"),
    "Head": ("Head+Head_End", "Head+HeadTop_End", "Head"),
    "Shoulder{S}": ("{S}Arm", "{S}UpperArm", "{s}Shldr", "{S}Shoulder"),
    "Elbow{S}": ("{S}ForeArm", "{S}LowerArm", "{s}ForeArm", "{S}Elbow"),
    "Wrist{S}": ("{S}Hand", "{s}Hand", "{S}Wrist"),
    "Hand{S}": (
        "{S}Hand+{S}HandIndex1",
        "{S}Hand+{S}HandMiddle1",
        "{S}FingerBase",
        "{S}Hand+{S}Hand_End",
        "{s}Hand+{s}Hand_End",
    ),
    "Hip{S}": ("{S}UpLeg", "{S}Thigh", "{S}UpperLeg", "{s}Thigh", "{S}Hip"),
    "Knee{S}": ("{S}Leg", "{S}Shin", "{S}LowerLeg", "{s}Shin", "{S}Knee"),
    "Ankle{S}": ("{S}Foot", "{s}Foot", "{S}Ankle"),
    "Foot{S}": ("{S}ToeBase", "{S}Toe", "{S}Toes", "{s}Toe", "{S}Foot_End", "{s}Foot_End"),
}


def _expand_candidates():
    out = {}
    for key, names in _CANDIDATES.items():
        if "{S}" not in key:
            out[key] = names
            continue
        for side, s in (("Left", "l"), ("Right", "r")):
            out[key.format(S=side)] = tuple(n.format(S=side, s=s) for n in names)
    return {name: out[name] for name in KINECT20.joint_names}


#: Default KINECT20 -> BVH joint names (CMU, Mixamo and Poser/DAZ namings).
CMU_JOINT_MAP = _expand_candidates()


def _normalise(name):
    """Case-insensitive, namespace-free ("mixamorig:Hips" -> "hips")."""
    return name.rsplit(":", 1)[-1].strip().lower()


def map_joints(positions, names, joint_map):
    """KINECT20 positions from BVH joint positions.

    Parameters
    ----------
    positions : ndarray of shape (n_frames, n_bvh_joints, 3)
    names : list of str
    joint_map : dict
        KINECT20 name -> candidate name or sequence of candidates (or None).

    Returns
    -------
    kinect : ndarray of shape (n_frames, 20, 3)
        NaN for joints no candidate matched.
    sources : dict
        KINECT20 name -> the candidate used (or None).
    """
    lookup = {}
    for k, name in enumerate(names):
        lookup.setdefault(_normalise(name), k)
    n = positions.shape[0]
    kinect = np.full((n, KINECT20.n_joints, 3), np.nan)
    sources = {}
    for j, joint in enumerate(KINECT20.joint_names):
        candidates = joint_map.get(joint)
        if isinstance(candidates, str):
            candidates = (candidates,)
        sources[joint] = None
        for candidate in candidates or ():
            parts = [lookup.get(_normalise(p)) for p in candidate.split("+")]
            if all(p is not None for p in parts):
                kinect[:, j] = positions[:, parts].mean(axis=1)
                sources[joint] = candidate
                break
    return kinect, sources
