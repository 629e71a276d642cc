"""The Franka Emika Panda with the Franka Hand: kinematics, analytic IK and the MJCF.

Public API: ``fk(q) -> (4, 4)`` TCP pose in the robot base frame, ``ik(T, q_near=None)
-> (7,) | None``, ``ik_q7(T, q7)`` (all solutions for one q7), joint limits ``Q_MIN``,
``Q_MAX``, the home configuration ``HOME`` and the model files ``PANDA_XML``, ``HAND_XML``.
``simgrasp.robot.ik`` is the function (it shadows the submodule's name); reach the
module's internals with ``from simgrasp.robot.ik import solve_q7``.
"""
import os

os.environ.setdefault("MUJOCO_GL", "egl")

from simgrasp import ASSETS as _ASSETS  # noqa: E402
from simgrasp.robot.ik import ik, ik_q7  # noqa: E402
from simgrasp.robot.kinematics import (  # noqa: E402
    HOME,
    Q_MAX,
    Q_MIN,
    T_FLANGE_TCP,
    TCP_OFFSET,
    fk,
    flange_fk,
    link_frames,
    pose_error,
)

#: Arm + hand MJCF (no floor, camera, lights or gripper actuator; the scene adds those).
PANDA_XML = _ASSETS / "panda" / "panda.xml"
#: The Franka Hand alone (the same hand definition panda.xml includes).
HAND_XML = _ASSETS / "panda" / "hand.xml"

__all__ = [
    "fk", "ik", "ik_q7", "flange_fk", "link_frames", "pose_error", "Q_MIN", "Q_MAX", "HOME",
    "T_FLANGE_TCP", "TCP_OFFSET", "PANDA_XML", "HAND_XML",
]
