"""The Franka Hand's geometry: the one home of its dimensions (no simulator needed to read them).

Every number is read off ``assets/panda/hand_body.xml`` (the MJCF the cell and
the dataset generator load; ``tests/test_cell_gripper.py`` checks them against
the compiled model) or the Franka Hand's product data sheet:

* ``MAX_WIDTH`` = 0.08 m: the maximum opening (data sheet: 80 mm stroke); the
  gripper servo's control range;
* ``PAD_LENGTH`` = 17 mm: a pad's size along the jaw (the pad boxes'
  half-size 0.0085 m), the jaw size of simgrasp's labels;
* ``FINGER_WIDTH`` = 21 mm: the finger body across the closing line
  (half-size 0.0105 m);
* ``FINGER_THICKNESS`` = 21 mm: pad inner face to the finger's outer face
  (finger box centred 0.0145 m out, half-size 0.0065 m);
* ``FINGERTIP_BELOW_TCP`` = 9 mm: the finger frames sit 0.0584 m past the
  flange and reach 0.054 m further, the TCP site is 0.1034 m past it;
* ``MIN_TCP_HEIGHT`` = 11 mm: the lowest TCP height above the table a grasp
  is executed at, so that the fingertips stay 2 mm above it (the oracle plans
  no lower; an image grasp the depth puts lower is raised to it, as a real
  cell's controller would: the table height is part of its calibration);
* ``DEFAULT_GRASP_FORCE`` = 40 N and ``GRASP_FORCE_RANGE`` = 30-70 N: the
  Franka Hand's continuous grasp force is 70 N (140 N is a short-term maximum,
  Franka Emika, "Franka Hand" product data sheet); its force control is not
  reliable below about 30 N (franka_ros ``grasp`` documentation; libfranka
  ``Gripper::grasp``), so 30 N is the smallest force we allow; 40 N is a
  common default in grasping code for the hand (e.g. franka_ros examples);
* ``HOUSING_LENGTH`` = 205 mm along the jaw line and ``HOUSING_WIDTH`` = 63 mm
  across it: the housing's collision box (half sizes 0.1025 m and 0.0315 m),
  centred on the hand's axis; ``HOUSING_ABOVE_TCP`` = 45 mm: its underside
  (0.0352 + 0.0232 m past the flange, where the finger frames start) lies
  0.1034 - 0.0584 m above the TCP, 54 mm above the fingertips.

The TCP offset itself is the arm's (:data:`simgrasp.robot.kinematics.TCP_OFFSET`),
the force model the gripper servo's (:mod:`simgrasp.gripper`).
"""
from __future__ import annotations

MAX_WIDTH = 0.08
PAD_LENGTH = 0.017
FINGER_WIDTH = 0.021
FINGER_THICKNESS = 0.021
FINGERTIP_BELOW_TCP = 0.009
MIN_TCP_HEIGHT = round(FINGERTIP_BELOW_TCP + 0.002, 6)  # 0.011 m: fingertips 2 mm above the table
HOUSING_LENGTH = 0.205
HOUSING_WIDTH = 0.063
HOUSING_ABOVE_TCP = 0.045
#: Grasp force F_max (N) of a trial unless told otherwise, and the range a user may choose.
DEFAULT_GRASP_FORCE = 40.0
GRASP_FORCE_RANGE = (30.0, 70.0)
