"""Quickstart: the features and scale of a skeleton (replaced by the paper benchmark)."""

import numpy as np

from skpose import KINECT20, SkeletonNormalizer, flatten_skeleton, skeleton_scale

X = flatten_skeleton(1.7 * KINECT20.template[None] + 2.0, np.ones((1, 20)))
print("scale:", skeleton_scale(X))
print("features:", SkeletonNormalizer().fit_transform(X).shape)
