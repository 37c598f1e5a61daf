import copy
import pickle

import numpy as np
import pytest

from skpose import KINECT20, Skeleton, flatten_skeleton, get_skeleton, unflatten_skeleton

SDK_ORDER = (
    "HipCenter Spine ShoulderCenter Head ShoulderLeft ElbowLeft WristLeft HandLeft "
    "ShoulderRight ElbowRight WristRight HandRight HipLeft KneeLeft AnkleLeft FootLeft "
    "HipRight KneeRight AnkleRight FootRight"
).split()


def test_kinect20_layout():
    assert KINECT20.joint_names == tuple(SDK_ORDER)
    assert KINECT20.parents[0] == -1
    assert set(KINECT20.stable_joints) == {
        "Spine", "ShoulderCenter", "Head", "HipLeft", "HipRight",
        "KneeLeft", "KneeRight", "AnkleLeft", "AnkleRight",
    }
    name = KINECT20.joint_names
    edges = {(name[j], name[p]) for j, p in enumerate(KINECT20.parents) if p >= 0}
    assert ("HandRight", "WristRight") in edges and ("FootLeft", "AnkleLeft") in edges
    assert ("ShoulderLeft", "ShoulderCenter") in edges and ("HipRight", "HipCenter") in edges


def test_template_is_an_upright_adult_facing_the_sensor():
    T = KINECT20.template
    i = KINECT20.index
    assert np.allclose(T[0], 0)
    assert T[i("Head"), 1] > T[i("ShoulderCenter"), 1] > T[i("HipCenter"), 1] > T[i("KneeLeft"), 1]
    # facing the sensor: the subject's left is toward -x (the sensor's right)
    assert T[i("HandLeft"), 0] < 0 < T[i("HandRight"), 0]
    height = T[i("Head"), 1] - T[i("FootLeft"), 1]
    assert 1.45 < height < 1.75


def test_immutable_and_value_semantics():
    with pytest.raises(ValueError):
        KINECT20.template[0, 0] = 1.0
    with pytest.raises(AttributeError):
        KINECT20.parents = ()
    assert copy.deepcopy(KINECT20) is KINECT20
    clone = pickle.loads(pickle.dumps(KINECT20))
    assert clone == KINECT20 and hash(clone) == hash(KINECT20)
    assert get_skeleton("kinect20") is KINECT20


def test_other_skeleton_is_a_new_instance():
    sk = Skeleton("chain3", ["a", "b", "c"], [-1, 0, 1], [[0, 0, 0], [0, 1, 0], [0, 2, 0]], ["b"])
    assert sk.n_joints == 3 and sk.n_columns == 12
    assert sk != KINECT20


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(parents=[-1, 0, 0, 5]), "parents has"),
        (dict(parents=[-1, 2, 0]), "earlier joint"),
        (dict(parents=[0, 0, 1]), "only root"),
        (dict(stable_joints=["zz"]), "Unknown stable"),
        (dict(stable_joints=["a"]), "must not contain the root"),
        (dict(template=[[0, 0, 0]]), "shape"),
    ],
)
def test_skeleton_validation(kwargs, match):
    args = dict(name="x", joint_names=["a", "b", "c"], parents=[-1, 0, 1],
                template=[[0, 0, 0], [0, 1, 0], [0, 2, 0]], stable_joints=["b"])
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        Skeleton(**args)


def test_get_skeleton_errors():
    with pytest.raises(ValueError, match="Unknown skeleton"):
        get_skeleton("kinect26")
    with pytest.raises(TypeError):
        get_skeleton(3)


def test_flatten_roundtrip():
    rng = np.random.default_rng(0)
    pos = rng.normal(size=(4, 20, 3))
    conf = rng.uniform(size=(4, 20))
    X = flatten_skeleton(pos, conf)
    assert X.shape == (4, 80)
    assert np.array_equal(X[1, 3:6], pos[1, 1])  # joint-major
    p2, c2 = unflatten_skeleton(X)
    assert np.array_equal(p2, pos) and np.array_equal(c2, conf)
    p3, c3 = unflatten_skeleton(X[:, :60])
    assert np.array_equal(p3, pos) and np.all(c3 == 1)
