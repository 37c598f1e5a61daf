"""One seed, many independent streams: every random choice derives from ``random_state``."""

from __future__ import annotations

import numpy as np
from sklearn.utils import check_random_state


def seed_sequence(random_state):
    """A :class:`numpy.random.SeedSequence` from an int, RandomState, Generator or None.

    Generation spawns child sequences from it (one per subject, take and
    recording), so a sequence's data does not depend on how many others are made.
    """
    if isinstance(random_state, np.random.Generator):
        return np.random.SeedSequence(int(random_state.integers(2**63 - 1)))
    return np.random.SeedSequence(int(check_random_state(random_state).randint(0, 2**31 - 1)))
