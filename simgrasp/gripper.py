"""Gripper force model of the Franka Hand: a stiff, force-capped position servo on the opening width.

The real hand's ``grasp(width, speed, force, epsilon)`` closes at ``speed``
and, once the fingers meet resistance, holds the commanded ``force``: on a
rigid object the fingers stall at the object's width whatever width was
commanded.  We model it as a position servo on the tendon whose length is the
opening width w (``gripper_tendon`` = finger_joint1 + finger_joint2):

    F = clip(KP * (ctrl - w) - KV * dw/dt,  -F_max, +F_max)

F acts along the tendon, so each finger joint receives F: with an object
between the pads, F is the grasp (squeeze) force each jaw exerts, the quantity
the Franka Hand's specification quotes.  With ``ctrl`` = w_c = mu * w_o:

* a rigid object of width W > w_c + F_max / KP (2.7 mm at 40 N) stops the
  fingers at W and is squeezed with F_max, independent of mu;
* a compliant object of stiffness k is squeezed to the width where
  k (W - w) = KP (w - w_c); since KP >> k for the deformables of the object
  sets, the fingers go almost to w_c, the object's strain is about
  (W - w_c) / W, and mu decides whether it is crushed past yield (paper 7.1);
* with nothing between them the fingers go to w_c.

Constants and their sources (none is fitted to the paper's results):

* ``DEFAULT_GRASP_FORCE`` = 40 N and ``GRASP_FORCE_RANGE`` = 30-70 N: the
  hand's, see :mod:`simgrasp.hand` (their one home, with the sources).
* ``KP`` = 1.5e4 N/m: a stiff width servo, so that the force is F_max after a
  few millimetres of stall.  The hand's internal controller gains are not
  published; 1e4-2e4 N/m is the order of the hand's stiffness felt at the
  fingertips, and it is stable at the cell's 2 ms step (tests/test_cell_gripper.py).
* ``KV`` = 60 N s/m: critical damping 2 sqrt(KP m) of the width coordinate,
  whose effective mass is m = 0.0575 kg (each finger 0.115 kg with armature,
  and the tendon drives both: dw/dt'' = 2 F / 0.115 kg).
* ``CLOSING_SPEED`` = 0.1 m/s of opening width (0.05 m/s per finger), the
  Franka Hand's usual commanded speed; the command is ramped at this rate.

:func:`add_gripper_actuator` adds the actuator to ANY spec that contains the
hand's tendon -- the arm scene here, and a free-floating hand for the dataset
generator -- so both use exactly the same force model; :func:`set_grasp_force`
changes F_max on a compiled model without recompiling.
"""
from __future__ import annotations

import mujoco
import numpy as np

from simgrasp.hand import DEFAULT_GRASP_FORCE, GRASP_FORCE_RANGE, MAX_WIDTH

#: Franka Hand continuous grasp force (N): the largest F_max.
FORCE_LIMIT = GRASP_FORCE_RANGE[1]
#: Servo stiffness on the opening width (N/m).
KP = 1.5e4
#: Servo damping on the opening width (N s/m): critical for the width's 0.0575 kg.
KV = 60.0
#: The commanded closing / opening speed (m/s of width); the maximum opening is the hand's (simgrasp.hand).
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
    force_limit: float = DEFAULT_GRASP_FORCE,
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


def check_grasp_force(force: float) -> float:
    """``force`` as a float if it is a grasp force the Franka Hand can hold, else ValueError."""
    f = float(force)
    lo, hi = GRASP_FORCE_RANGE
    if not (lo <= f <= hi):
        raise ValueError(f"grasp force must be in [{lo:g}, {hi:g}] N (Franka Hand), got {force}")
    return f


def set_grasp_force(model: mujoco.MjModel, force: float, name: str = ACTUATOR) -> None:
    """Set F_max of the gripper servo on a compiled ``model`` (no recompile)."""
    f = check_grasp_force(force)
    model.actuator_forcerange[model.actuator(name).id] = (-f, f)


def width_ramp(w_from: float, w_to: float, dt: float, speed: float = CLOSING_SPEED) -> np.ndarray:
    """Per-step gripper commands moving from ``w_from`` to ``w_to`` at ``speed`` (ends at ``w_to``)."""
    n = max(1, int(np.ceil(abs(w_to - w_from) / (speed * dt))))
    return np.linspace(w_from, w_to, n + 1)[1:]
