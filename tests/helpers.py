"""Test helpers: small skeleton data sets built without the generator, and the real recordings.

Tests import from here (``from helpers import toy_skeletons, shared_data``);
``conftest.py`` only defines fixtures.
"""

from pathlib import Path

import numpy as np
import pytest

from skpose import KINECT20, get_skeleton

SHARED_DATA = Path(__file__).resolve().parents[2] / "shared" / "data"


def shared_data(*parts):
    """Path under ../shared/data, or skip the test when the folder is absent."""
    path = SHARED_DATA.joinpath(*parts)
    if not path.exists():
        pytest.skip(f"real recordings not available at {path}")
    return path


def _yaw(angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def toy_skeletons(n_frames=60, n_sequences=3, random_state=0, skeleton=KINECT20):
    """Random rigid poses of the template with a pose-dependent, systematic error.

    Returns ``X`` (n, 4 J), ``y`` (n, 3 J), ``tags`` (n,), ``groups`` (n,). The
    systematic error pulls the left arm beyond the shoulder (template x < -0.2:
    elbow, wrist, hand and, on 25/32-joint skeletons, the hand tip and thumb)
    toward joint 1 in side views and flags it inferred.
    """
    sk = get_skeleton(skeleton)
    rng = np.random.default_rng(random_state)
    T = sk.template
    J = sk.n_joints
    arm_joints = np.flatnonzero(T[:, 0] < -0.2)
    X, Y, tags, groups = [], [], [], []
    for g in range(n_sequences):
        scale = rng.uniform(0.85, 1.15)
        t = np.linspace(0.0, 1.0, n_frames)
        yaw = rng.uniform(-1.5, 1.5) + 0.5 * np.sin(2 * np.pi * t)
        offset = np.array([rng.uniform(-0.5, 0.5), rng.uniform(-0.2, 0.2), rng.uniform(2.0, 3.0)])
        arm = np.sin(np.pi * t)[:, None] * np.array([0.0, 0.3, -0.2])
        for i in range(n_frames):
            gt = scale * T.copy()
            gt[arm_joints] += scale * arm[i] * np.array([1.0, 1.0, 1.0])[None]
            gt = gt @ _yaw(yaw[i]).T + offset
            st = gt.copy()
            conf = np.ones(J)
            side = abs(np.sin(yaw[i]))
            # systematic: side views pull the far arm toward the body and flag it
            if side > 0.6:
                st[arm_joints] += (gt[1] - gt[arm_joints]) * 0.4
                conf[arm_joints] = 0.0
            st += rng.normal(scale=0.01, size=st.shape)
            X.append(np.concatenate([st.ravel(), conf]))
            Y.append(gt.ravel())
            tags.append(t[i])
            groups.append(g)
    return np.array(X), np.array(Y), np.array(tags), np.array(groups)
