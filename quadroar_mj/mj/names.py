"""The names the MuJoCo model of the swimmer is edited, driven and read by (models/quadroar.xml): its shape
joints and servos, its frame geoms, and how a pose and a shape are put into a model's qpos."""

from __future__ import annotations

import mujoco
import numpy as np

from ..swimmer import DISK_NAMES

SLIDES = ("body_slide_front", "body_slide_rear")


HINGES = tuple(f"{d}_hinge" for d in DISK_NAMES)


#: Servo actuators in the order of the shape (s, s, th_1..th_4): both slides read +s.
SERVOS = SLIDES + DISK_NAMES


FRAME_GEOMS = ("body_link", "front_flange", "rear_flange")


def shape_qpos(model: mujoco.MjModel) -> np.ndarray:
    """qpos addresses of the shape joints: front slide, rear slide, D1..D4 hinges."""
    return np.array([model.jnt_qposadr[model.joint(n).id] for n in SLIDES + HINGES])


#: Shape component each servo follows: both slides read +s, then th_1..th_4.
SERVO_SHAPE = [0, 0, 1, 2, 3, 4]


def set_pose(model: mujoco.MjModel, data: mujoco.MjData, position, quaternion, shape) -> None:
    """Put the swimmer at a pose (X_c, body-to-world quaternion) and shape (s, th_1..th_4)."""
    data.qpos[:3] = position
    data.qpos[3:7] = quaternion
    data.qpos[shape_qpos(model)] = np.asarray(shape, dtype=float)[SERVO_SHAPE]
