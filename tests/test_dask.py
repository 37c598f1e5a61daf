"""Fitting on a Dask cluster through joblib gives the model of the local fit (the ``dask`` extra).

One ``LocalCluster`` (2 worker processes, 1 thread each) serves the whole
module. Predictions of a model fitted locally with ``n_jobs=1`` and of the
same model fitted under ``joblib.parallel_config(backend="dask")`` are
compared bit for bit; the task stream shows that the fits ran on the workers,
and the client's traffic that the training data went to them once, not with
every task.
"""

from __future__ import annotations

import contextlib
import logging
import os
import re

import joblib
import numpy as np
import pytest

dask = pytest.importorskip("dask")
distributed = pytest.importorskip("distributed")

from sklearn.model_selection import GridSearchCV, GroupKFold  # noqa: E402

from skpose import CascadeRegressor, OffsetForestRegressor, TemporalSmoother  # noqa: E402
from skpose.datasets import make_swings  # noqa: E402
from skpose.metrics import msje_scorer  # noqa: E402

TIMEOUT = "180s"
# No dashboard, and the scheduler's health/metrics HTTP server on a free port: with the
# default, 8787, a second cluster on the machine gets a "port in use" warning.
QUIET_HTTP = {"dashboard_address": ":0"}


@pytest.fixture(scope="module")
def client():
    # A busy 2-core machine can take tens of seconds to start and connect the workers.
    timeouts = {"distributed.comm.timeouts.connect": TIMEOUT, "distributed.comm.timeouts.tcp": TIMEOUT}
    with dask.config.set(timeouts), distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        scheduler_kwargs=QUIET_HTTP,
        silence_logs=logging.ERROR,
    ) as cluster, distributed.Client(cluster, timeout=TIMEOUT) as client:
        client.wait_for_workers(2, timeout=180)
        yield client


@pytest.fixture(scope="module")
def data():
    train = make_swings(n_sequences=6, random_state=0)
    test = make_swings(n_sequences=1, random_state=1)
    return train.X, train.y, train.groups, test.X, test.groups


class Record:
    """What happened under the dask backend: the task stream, and what the driver sent.

    ``scattered`` lists every array the driver scattered (sent once, referenced by
    the tasks); ``inline_bytes`` is the largest array any task carried inline.
    """

    def __init__(self):
        self.scattered, self.inline_bytes, self.stream = [], 0, None

    def calls(self, function):
        """Calls of ``function`` per worker.

        joblib names a task batch_of_<function>_<k>_calls-<uuid>, and mixed_batch_of_... when
        its auto-batching put several function objects in one task: scikit-learn wraps each
        call of GridSearchCV's fit in its own object, and batches of 2 fits were seen about
        one run in four (the test failed then, counting half the fits).
        """
        pattern, per_worker = re.compile(rf"(?:mixed_)?batch_of_{function}_(\d+)_calls-"), {}
        for task in self.stream.data:
            match = pattern.match(str(task["key"]))
            if match:
                per_worker[task["worker"]] = per_worker.get(task["worker"], 0) + int(match.group(1))
        return per_worker

    def times_scattered(self, match):
        return sum(bool(match(a)) for a in self.scattered)


@contextlib.contextmanager
def on_cluster(client, monkeypatch, **config):
    """``joblib.parallel_config(backend="dask", **config)``, recorded."""
    record = Record()
    scatter, submit = distributed.Client.scatter, distributed.Client.submit

    def recording_scatter(self, data, *args, **kwargs):
        items = data if isinstance(data, (list, tuple)) else [data]
        record.scattered += [a for a in items if isinstance(a, np.ndarray)]
        return scatter(self, data, *args, **kwargs)

    def recording_submit(self, func, *args, **kwargs):
        for _, task_args, task_kwargs in kwargs.get("tasks", ()):  # joblib's batch of calls
            for a in [*task_args, *task_kwargs.values()]:
                if isinstance(a, np.ndarray):
                    record.inline_bytes = max(record.inline_bytes, a.nbytes)
        return submit(self, func, *args, **kwargs)

    with monkeypatch.context() as m:
        m.setattr(distributed.Client, "scatter", recording_scatter)
        m.setattr(distributed.Client, "submit", recording_submit)
        with distributed.get_task_stream(client) as record.stream, joblib.parallel_config(backend="dask", **config):
            yield record


def assert_ran_on_workers(client, record, function, n_calls):
    per_worker = record.calls(function)
    assert sum(per_worker.values()) == n_calls, per_worker
    assert set(per_worker) <= set(client.scheduler_info()["workers"])


def test_workers_are_other_processes(client):
    pids = client.run(os.getpid)
    assert len(pids) == 2 and os.getpid() not in pids.values()


def test_forest_fitted_on_cluster_predicts_like_local_fit(client, data, monkeypatch):
    X, y, _, X_test, _ = data
    local = OffsetForestRegressor(8, n_jobs=1, random_state=0).fit(X, y)
    with on_cluster(client, monkeypatch) as record:
        remote = OffsetForestRegressor(8, n_jobs=-1, random_state=0).fit(X, y)
    assert_ran_on_workers(client, record, "_parallel_build_trees", 8)
    np.testing.assert_array_equal(remote.predict(X_test), local.predict(X_test))
    # the trees' input, the H(ST) features of the rows and their mirror images, goes out once
    # for all 8 tree tasks
    n_features = remote.normalizer_.get_feature_names_out().size
    assert remote.mirror
    assert record.times_scattered(lambda a: a.shape == (2 * X.shape[0], n_features)) == 1
    assert record.inline_bytes < X.nbytes // 10


def test_cascade_out_of_fold_layers_on_cluster(client, data, monkeypatch):
    X, y, groups, X_test, _ = data

    def make(n_jobs):
        # unchecked: the check's probe cascade fits on a subset first and may keep one layer,
        # leaving no out-of-fold layer on the whole X to watch
        return CascadeRegressor(OffsetForestRegressor(6, random_state=0), cv=3, learning_rate=0.5,
                                check_layers=False, n_jobs=n_jobs)

    local = make(1).fit(X, y, groups=groups)
    with on_cluster(client, monkeypatch) as record:
        remote = make(-1).fit(X, y, groups=groups)
    assert_ran_on_workers(client, record, "_fit_apply", 3)
    np.testing.assert_array_equal(remote.predict(X_test), local.predict(X_test))
    # the out-of-fold input (layer 0's: X itself) goes out once for the 3 folds
    assert record.times_scattered(lambda a: a.shape == X.shape) == 1
    assert record.inline_bytes < X.nbytes // 10


def test_smoother_auto_bandwidth_on_cluster(client, data, monkeypatch):
    X, y, groups, X_test, groups_test = data

    def make(n_jobs):
        return TemporalSmoother(OffsetForestRegressor(6, random_state=0), n_jobs=n_jobs)

    local = make(1).fit(X, y, groups=groups)
    with on_cluster(client, monkeypatch) as record:
        remote = make(-1).fit(X, y, groups=groups)
    assert_ran_on_workers(client, record, "_fit_apply", 2)
    assert record.times_scattered(lambda a: a.shape == X.shape) == 1
    assert remote.bandwidth_ == local.bandwidth_ and remote.alpha_ == local.alpha_
    # numpy's minimiser for both: compiling numba's would take longer than the whole module
    monkeypatch.setenv("SKPOSE_DISABLE_NUMBA", "1")
    np.testing.assert_array_equal(
        remote.predict(X_test, groups=groups_test), local.predict(X_test, groups=groups_test)
    )


def test_grid_search_on_cluster_picks_the_local_best(client, data, monkeypatch):
    X, y, groups, _, _ = data

    def search(n_jobs):
        return GridSearchCV(
            OffsetForestRegressor(6, random_state=0),
            {"min_samples_leaf": [2, 20], "max_features": [0.3, 0.8]},
            cv=GroupKFold(2),
            scoring=msje_scorer,
            n_jobs=n_jobs,
        )

    local = search(1).fit(X, y, groups=groups)
    with on_cluster(client, monkeypatch, scatter=[X, y]) as record:
        remote = search(-1).fit(X, y, groups=groups)
    assert_ran_on_workers(client, record, "_fit_and_score", 8)
    assert remote.best_params_ == local.best_params_
    np.testing.assert_array_equal(remote.cv_results_["mean_test_score"], local.cv_results_["mean_test_score"])
    # X and y are broadcast once up front, and no task carries them
    assert record.times_scattered(lambda a: a is X) == 1 and record.times_scattered(lambda a: a is y) == 1
    assert record.inline_bytes < X.nbytes // 10
