"""Where the Kinect sensor stands relative to the person, and the world -> sensor transform."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._rotations import rot_x, rot_y

# Kinect v1 depth camera field of view (degrees), horizontal x vertical.
FIELD_OF_VIEW = (57.0, 43.0)


@dataclass(frozen=True)
class Camera:
    """Placement of a Kinect v1 sensor relative to a person.

    The person's world frame has the floor at ``y = 0``, the centre of the
    stance at the origin and the person addressing the ball (or the target)
    toward ``-z``, left side at ``-x``; this is the frame the generator's
    ground truth lives in before it is seen by a sensor. The sensor looks
    horizontally at the person from ``distance`` metres, ``height`` metres
    above the floor, then pitched up by ``tilt``; its output is in Kinect
    skeleton space (origin at the sensor, y up, z into the scene, x toward
    the sensor's left).

    Parameters
    ----------
    view_angle : float, default=0.0
        The person's yaw relative to facing the sensor, in degrees: 0 is
        frontal, +90 shows the sensor the person's right side (the person has
        turned to their left, counter-clockwise seen from above), -90 their
        left side. This is the orientation of the stance, not of the turning
        chest.
    distance : float, default=2.5
        Horizontal distance from the sensor to the stance centre, in metres.
    height : float, default=1.0
        Height of the sensor above the floor, in metres.
    tilt : float, default=0.0
        Upward pitch of the sensor in degrees (the Kinect's tilt motor).
    lateral : float, default=0.0
        Offset of the stance centre toward the sensor's left (+x), in metres.

    Examples
    --------
    >>> import numpy as np
    >>> from skpose.datasets import Camera
    >>> cam = Camera(view_angle=90.0, distance=3.0, height=1.0)
    >>> right_hip = np.array([[0.1, 0.9, 0.0]])      # person's right (+x), 0.9 m up
    >>> cam.to_sensor(right_hip).round(3).tolist()     # closer to the sensor: a right-side view
    [[0.0, -0.1, 2.9]]
    >>> np.allclose(cam.from_sensor(cam.to_sensor(right_hip)), right_hip)
    True
    """

    view_angle: float = 0.0
    distance: float = 2.5
    height: float = 1.0
    tilt: float = 0.0
    lateral: float = 0.0

    def __post_init__(self):
        for name in ("view_angle", "distance", "height", "tilt", "lateral"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
                raise TypeError(f"Camera.{name} must be a real number, got {type(value).__name__}.")
            if not np.isfinite(value):
                raise ValueError(f"Camera.{name} must be finite, got {value}.")
            object.__setattr__(self, name, float(value))
        if self.distance <= 0:
            raise ValueError(f"Camera.distance must be positive, got {self.distance}.")
        if abs(self.tilt) >= 90:
            raise ValueError(f"Camera.tilt must lie strictly between -90 and 90 degrees, got {self.tilt}.")

    @property
    def rotation(self):
        """World -> sensor rotation matrix."""
        return rot_x(self.tilt) @ rot_y(self.view_angle)

    @property
    def translation(self):
        """Sensor coordinates of the world origin (the stance centre on the floor)."""
        return rot_x(self.tilt) @ np.array([self.lateral, -self.height, self.distance])

    def to_sensor(self, points):
        """World-frame points ``(..., 3)`` -> Kinect skeleton space."""
        return np.asarray(points, dtype=np.float64) @ self.rotation.T + self.translation

    def from_sensor(self, points):
        """Kinect skeleton space ``(..., 3)`` -> world-frame points."""
        return (np.asarray(points, dtype=np.float64) - self.translation) @ self.rotation

    @property
    def floor(self):
        """Floor plane in sensor space as ``(normal, offset)``: height = points @ normal + offset."""
        normal = self.rotation @ np.array([0.0, 1.0, 0.0])
        return normal, -float(normal @ self.translation)


# A player stands roughly in front of the sensor, not exactly on its axis (the
# MSR Action3D performers stand 0.1-0.3 m off it, the UTKinect ones up to 0.7 m).
_LATERAL_RANGE = (-0.45, 0.45)
# A person framing themselves aims the sensor at their middle: its axis meets
# the person at this share of their stature, give or take _AIM_SD metres.
_AIM_SHARE, _AIM_SD = 0.55, 0.05


def sample_camera(rng, person_height, view_range, distance_range, height_range, tilt_range=None):
    """A random sensor placement that frames the person's torso, as one sets up a sensor at home.

    With ``tilt_range`` and no ``height_range``, the tilt is drawn and the
    height follows from aiming the sensor's axis at the person's middle (a
    sensor looking down sits higher: the real UTKinect and MSR Action3D
    sensors look down 7-10 degrees from about 1.3 m). With ``height_range``
    and no ``tilt_range``, the height is drawn and the tilt aims; with both,
    both are drawn independently.
    """
    distance = rng.uniform(*distance_range)
    if tilt_range is None:
        # The draws in the order of the aimed-tilt generator before tilt_range existed (same takes).
        height = rng.uniform(*height_range)
        view_angle = rng.uniform(*view_range)
        tilt = np.degrees(np.arctan2(_AIM_SHARE * person_height - height, distance)) + rng.normal(0.0, 2.0)
    else:
        tilt = rng.uniform(*tilt_range)
        if height_range is None:
            aim = _AIM_SHARE * person_height + rng.normal(0.0, _AIM_SD)
            height = aim - distance * np.tan(np.radians(tilt))
        else:
            height = rng.uniform(*height_range)
        view_angle = rng.uniform(*view_range)
    return Camera(view_angle=view_angle, distance=distance, height=height, tilt=tilt,
                  lateral=rng.uniform(*_LATERAL_RANGE))
