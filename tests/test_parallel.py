"""skpose's own parallel loops (the out-of-fold fits) go through joblib and do not change the model.

The Dask backend is tested in ``test_dask.py``; here joblib's threading backend
stands in for any backend, without the extra.
"""

import joblib
import numpy as np
import pytest

from helpers import toy_skeletons
from skpose import CascadeRegressor, OffsetForestRegressor, TemporalSmoother
from skpose._folds import out_of_fold_predict, sequence_cv

X, Y, TAGS, G = toy_skeletons(n_frames=30, n_sequences=6, random_state=3)


def _forest():
    return OffsetForestRegressor(n_estimators=5, random_state=0)


@pytest.mark.parametrize("n_jobs", [None, 1, 2])
def test_out_of_fold_predict_does_not_depend_on_n_jobs(n_jobs):
    serial = out_of_fold_predict(_forest(), X, Y, G, sequence_cv(3, G))
    with joblib.parallel_config(backend="threading"):
        parallel = out_of_fold_predict(_forest(), X, Y, G, sequence_cv(3, G), n_jobs=n_jobs)
    np.testing.assert_array_equal(parallel, serial)


def test_cascade_folds_in_parallel_give_the_same_model():
    serial = CascadeRegressor(_forest(), cv=3, n_jobs=1).fit(X, Y, groups=G)
    with joblib.parallel_config(backend="threading"):
        parallel = CascadeRegressor(_forest(), cv=3, n_jobs=2).fit(X, Y, groups=G)
    np.testing.assert_array_equal(parallel.predict(X), serial.predict(X))


def test_smoother_auto_bandwidth_folds_in_parallel_give_the_same_bandwidth():
    serial = TemporalSmoother(_forest(), n_jobs=1).fit(X, Y, groups=G)
    with joblib.parallel_config(backend="threading"):
        parallel = TemporalSmoother(_forest(), n_jobs=2).fit(X, Y, groups=G)
    assert parallel.bandwidth_ == serial.bandwidth_
