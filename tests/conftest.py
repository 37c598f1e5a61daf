"""Shared fixtures (the data behind them is in ``helpers.py``)."""

import numpy as np
import pytest

from helpers import toy_skeletons
from skpose import KINECT20, flatten_skeleton


@pytest.fixture(scope="session")
def toy():
    return toy_skeletons()


@pytest.fixture(scope="session")
def template_row():
    # in front of the sensor: a joint at (0, 0, 0) would be untracked (docs/data-format.rst)
    return flatten_skeleton(KINECT20.template[None] + [0.0, 0.0, 2.5], np.ones((1, 20)))
