import numpy as np
import pytest

from helpers import toy_skeletons
from skpose import baselines
from skpose.baselines import LogisticLinkRegressor

X, Y, TAGS, G = toy_skeletons(n_frames=15, n_sequences=3, random_state=8)


@pytest.mark.parametrize("name", sorted(baselines.SKELETON_BASELINES))
def test_skeleton_baselines_fit_and_predict(name):
    model = baselines.SKELETON_BASELINES[name]()
    if "random_state" in model.get_params():
        model.set_params(random_state=0, n_estimators=5)
    out = model.fit(X, Y).predict(X[:4])
    assert out.shape == (4, 60) and np.all(np.isfinite(out))


@pytest.mark.parametrize("name", sorted(baselines.TAG_BASELINES))
def test_tag_baselines_fit_and_predict(name):
    out = baselines.TAG_BASELINES[name]().fit(X, TAGS).predict(X)
    assert out.shape == TAGS.shape and np.all(np.isfinite(out))
    if name == "LR":
        assert np.all((out > 0) & (out < 1))


def test_logistic_link_recovers_a_logistic_curve():
    rng = np.random.default_rng(0)
    Z = rng.normal(size=(300, 3))
    w = np.array([1.5, -2.0, 0.5])
    t = 1 / (1 + np.exp(-(Z @ w + 0.3)))
    model = LogisticLinkRegressor(alpha=0.0).fit(Z, t)
    np.testing.assert_allclose(model.coef_, w, atol=1e-3)
    assert model.intercept_ == pytest.approx(0.3, abs=1e-3)
    with pytest.raises(ValueError, match="inside bounds"):
        LogisticLinkRegressor().fit(Z, t * 2)
    scaled = LogisticLinkRegressor(bounds=(0, 10), alpha=0.0).fit(Z, 10 * t)
    np.testing.assert_allclose(scaled.predict(Z), 10 * t, atol=1e-3)


def test_forest_factories_pass_n_jobs():
    assert baselines.rfr_regressor(n_jobs=2).n_jobs == 2
    assert baselines.rfra_regressor(n_jobs=2).n_jobs == 2
    assert baselines.rfr_tagger(n_jobs=2)[-1].n_jobs == 2
