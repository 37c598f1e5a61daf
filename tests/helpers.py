"""Test helpers: small skeleton data sets built without the generator, and the real recordings.

Tests import from here (``from helpers import toy_skeletons, shared_data``);
``conftest.py`` only defines fixtures.
"""

from pathlib import Path

import numpy as np
import pytest

from skpose import KINECT20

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


def toy_skeletons(n_frames=60, n_sequences=3, random_state=0):
    """Random rigid poses of the template with a pose-dependent, systematic error.

    Returns ``X`` (n, 80), ``y`` (n, 60), ``tags`` (n,), ``groups`` (n,).
    """
    rng = np.random.default_rng(random_state)
    T = KINECT20.template
    X, Y, tags, groups = [], [], [], []
    for g in range(n_sequences):
        scale = rng.uniform(0.85, 1.15)
        t = np.linspace(0.0, 1.0, n_frames)
        yaw = rng.uniform(-1.5, 1.5) + 0.5 * np.sin(2 * np.pi * t)
        offset = np.array([rng.uniform(-0.5, 0.5), rng.uniform(-0.2, 0.2), rng.uniform(2.0, 3.0)])
        arm = np.sin(np.pi * t)[:, None] * np.array([0.0, 0.3, -0.2])
        for i in range(n_frames):
            gt = scale * T.copy()
            gt[5:8] += scale * arm[i] * np.array([1.0, 1.0, 1.0])[None]
            gt = gt @ _yaw(yaw[i]).T + offset
            st = gt.copy()
            conf = np.ones(20)
            side = abs(np.sin(yaw[i]))
            # systematic: side views pull the far arm toward the body and flag it
            if side > 0.6:
                st[5:8] += (gt[1] - gt[5:8]) * 0.4
                conf[5:8] = 0.0
            st += rng.normal(scale=0.01, size=st.shape)
            X.append(np.concatenate([st.ravel(), conf]))
            Y.append(gt.ravel())
            tags.append(t[i])
            groups.append(g)
    return np.array(X), np.array(Y), np.array(tags), np.array(groups)
