"""Saved state of skpose's estimators: no derived caches, and parameters added later take defaults."""

from __future__ import annotations

import inspect

__all__ = ["DerivedStateMixin"]


class DerivedStateMixin:
    """Leave ``_derived_attributes`` out of pickles and skops files; ``_rebuild_derived`` on load.

    The caches (leaf tables, candidate sources) are functions of fitted
    attributes: saving them would double a file and, for skops, put private
    helper types into it that a loader would have to trust. Subclasses extend
    ``_derived_attributes`` and ``_rebuild_derived`` of their bases.

    A file written before a parameter existed (``verbose`` came after skpose
    0.1.0) loads with that parameter at its default, so the model predicts,
    clones and shows its parameters as a new one would. A parameter whose
    default would give another model than the file's when refitted names, in
    ``_defaults_before_it_existed``, the value that reproduces the old
    behaviour (``ensemble="random-forest"``: there was only that forest).
    """

    _derived_attributes = ()
    _defaults_before_it_existed = {}

    def __getstate__(self):
        state = dict(super().__getstate__())  # Python 3.11 hands over the live __dict__
        for name in self._derived_attributes:
            state.pop(name, None)
        return state

    def __setstate__(self, state):
        defaults = {
            name: self._defaults_before_it_existed.get(name, p.default)
            for name, p in inspect.signature(type(self).__init__).parameters.items()
            if p.default is not inspect.Parameter.empty and name not in state
        }
        super().__setstate__({**defaults, **state})
        self._rebuild_derived()

    def _rebuild_derived(self):
        """Build the caches from the fitted attributes (a no-op when unfitted)."""
