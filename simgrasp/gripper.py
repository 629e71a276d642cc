"""Gripper force model of the Franka Hand: a force-limited position servo on the opening width.

The paper (sec. 7.1) commands the jaws to close to w_c = mu * w_o rather than
"fully closed".  On a rigid object of width W_obj > w_c the jaws stop at
W_obj and the hand squeezes; how hard depends on the gripper's controller.
We model it as a position servo on the tendon whose length is the opening
width w (``gripper_tendon`` = finger_joint1 + finger_joint2):

    F = clip(KP * (ctrl - w) - KV * dw/dt,  -FORCE_LIMIT, +FORCE_LIMIT)

F acts along the tendon, so each finger joint receives F: with the object
between the pads, F is the grasp (squeeze) force each jaw exerts, the quantity
the Franka Hand's specification quotes.  At rest on a rigid object of width
W_obj the squeeze is

    F_squeeze = min(KP * (W_obj - w_c), FORCE_LIMIT)

which grows with the commanded penetration W_obj - w_c, so mu matters: a small
mu squeezes hard (up to the limit: fragile objects break), a mu near
W_obj / w_o barely squeezes (heavy objects slip).

Constants and the reasoning (none of them is fitted to the paper's results):

* ``FORCE_LIMIT`` = 70 N: the Franka Hand's continuous grasp force (its 140 N
  maximum is a short-term peak, not what a sustained squeeze gets).
* ``KP`` = 1750 N/m: the continuous force is reached when the commanded width is
  half the stroke (0.04 m of the 0.08 m) inside the object.  The real hand's
  stiffness is not published; this choice keeps the force proportional over
  the whole range of penetrations that mu in [0.1, 0.5] produces on 3-8 cm
  objects (e.g. a 5 cm object opened to 7 cm: mu 0.5 -> 26 N, 0.4 -> 38 N,
  0.3 -> 51 N, 0.2 -> 63 N, 0.1 -> 70 N saturated) instead of saturating for
  any contact, which is what a force-limited bang-bang gripper would do.
* ``KV`` = 20 N s/m: with the finger masses and armature of the hand model the
  width coordinate is then about critically damped (no bouncing on contact).
* ``CLOSING_SPEED`` = 0.1 m/s of opening width (0.05 m/s per finger), the
  Franka Hand's usual commanded speed; the command is ramped at this rate so
  the jaws do not slam into the object (the impact force would otherwise count
  as damage for fragile objects).

:func:`add_gripper_actuator` adds the actuator to ANY spec that contains the
hand's tendon -- the arm scene here, and a free-floating hand for the dataset
generator -- so both use exactly the same force model.
"""
from __future__ import annotations

import mujoco
import numpy as np

#: Franka Hand continuous grasp force (N), the servo's force limit.
FORCE_LIMIT = 70.0
#: Servo stiffness on the opening width (N/m): FORCE_LIMIT at 0.04 m penetration.
KP = 1750.0
#: Servo damping on the opening width (N s/m).
KV = 20.0
#: Maximum opening width (m) and the commanded closing / opening speed (m/s of width).
MAX_WIDTH = 0.08
CLOSING_SPEED = 0.1
#: Names in the hand MJCF and of the actuator added here.
TENDON = "gripper_tendon"
ACTUATOR = "gripper"


def add_gripper_actuator(
    spec: mujoco.MjSpec,
    tendon: str = TENDON,
    name: str = ACTUATOR,
    kp: float = KP,
    kv: float = KV,
    force_limit: float = FORCE_LIMIT,
) -> mujoco.MjsActuator:
    """Add the gripper servo (ctrl = commanded opening width in m) on ``tendon`` of ``spec``.

    Raises ValueError if the tendon is missing or the actuator already exists.
    """
    if spec.tendon(tendon) is None:
        raise ValueError(f"spec has no tendon {tendon!r}: is the Franka Hand in it?")
    if spec.actuator(name) is not None:
        raise ValueError(f"spec already has an actuator {name!r}")
    return add_position_servo(spec, name, mujoco.mjtTrn.mjTRN_TENDON, tendon, kp, kv, force_limit,
                              ctrlrange=(0.0, MAX_WIDTH))


def add_position_servo(spec: mujoco.MjSpec, name: str, trntype: mujoco.mjtTrn, target: str, kp: float, kv: float,
                       force_limit: float, ctrlrange: tuple[float, float] | None = None) -> mujoco.MjsActuator:
    """A force-limited PD position actuator: ``F = clip(kp (ctrl - x) - kv dx/dt, +-force_limit)``.

    Shared by the gripper and the free-floating hand's carrier joints (dataset
    generator), so both servos are built the same way.
    """
    act = spec.add_actuator()
    act.name = name
    act.trntype = trntype
    act.target = target
    act.gaintype = mujoco.mjtGain.mjGAIN_FIXED
    act.biastype = mujoco.mjtBias.mjBIAS_AFFINE
    gain = np.zeros(len(act.gainprm))
    gain[0] = kp
    bias = np.zeros(len(act.biasprm))
    bias[1], bias[2] = -kp, -kv
    act.gainprm = gain
    act.biasprm = bias
    if ctrlrange is not None:
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.ctrlrange = np.array(ctrlrange, float)
    act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
    act.forcerange = np.array([-force_limit, force_limit])
    return act


def squeeze_force(object_width: float, width_close: float, kp: float = KP, force_limit: float = FORCE_LIMIT) -> float:
    """Static squeeze (N) on a rigid object of ``object_width`` when commanded to ``width_close``."""
    return float(np.clip(kp * (object_width - width_close), 0.0, force_limit))


def width_ramp(w_from: float, w_to: float, dt: float, speed: float = CLOSING_SPEED) -> np.ndarray:
    """Per-step gripper commands moving from ``w_from`` to ``w_to`` at ``speed`` (ends at ``w_to``)."""
    n = max(1, int(np.ceil(abs(w_to - w_from) / (speed * dt))))
    return np.linspace(w_from, w_to, n + 1)[1:]
