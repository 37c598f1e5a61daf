"""Writes skpose_0_1_0.joblib: models saved by skpose 0.1.0, which tests/test_persist.py loads.

Run with skpose 0.1.0 on the path (``git archive eaef6b4``), from the tests folder:

    PYTHONPATH=/path/to/skpose-0.1.0 python data/make_skpose_0_1_0.py
"""


def models():
    """The models, fitted; the test fits them again with the current skpose and compares."""
    import inspect

    from sklearn.ensemble import RandomForestRegressor
    from sklearn.pipeline import make_pipeline

    from helpers import toy_skeletons
    from skpose import CascadeRegressor, OffsetForestRegressor, SkeletonNormalizer, TemporalSmoother

    X, Y, tags, groups = toy_skeletons(n_frames=20, n_sequences=2, random_state=0)
    small = {"n_estimators": 2, "max_depth": 4, "random_state": 0}
    cascade = {"cv": 2}
    if "ensemble" in inspect.signature(OffsetForestRegressor).parameters:
        # refitted now: 0.1.0's only forest, and its cascade kept every layer
        small["ensemble"], cascade["check_layers"] = "random-forest", False
    if "mirror" in inspect.signature(OffsetForestRegressor).parameters:
        small["mirror"] = False  # 0.1.0 learnt from the training rows alone
    tagger = make_pipeline(SkeletonNormalizer(), RandomForestRegressor(2, max_depth=4, random_state=0))
    return {
        "rfr": OffsetForestRegressor(**small).fit(X, Y),
        "rfrct": TemporalSmoother(CascadeRegressor(OffsetForestRegressor(**small), **cascade), bandwidth=1.0)
        .fit(X, Y, groups=groups),
        "tagger": tagger.fit(X, tags),
    }


if __name__ == "__main__":
    import joblib

    import skpose

    assert skpose.__version__ == "0.1.0"
    joblib.dump(models(), "data/skpose_0_1_0.joblib", compress=3)
