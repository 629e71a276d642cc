"""What the fixed RGB-D camera sees: the input of every grasp policy."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from simgrasp.camera import CameraModel


@dataclass
class Observation:
    """One RGB-D frame of the cell.

    ``rgb``: uint8 (H, W, 3).  ``depth``: float32 (H, W), metres along the
    optical axis.  ``camera``: intrinsics and pose (OpenCV frame), enough to
    turn any pixel into a world point (paper eq. 4).  ``mask``: optional int16
    (H, W) object index per pixel (the position in ``Cell.object_names()``),
    -1 for the table, robot and background; only rendered on request.
    """

    rgb: np.ndarray
    depth: np.ndarray
    camera: CameraModel
    mask: np.ndarray | None = None

    @property
    def height(self) -> int:
        return int(self.depth.shape[0])

    @property
    def width(self) -> int:
        return int(self.depth.shape[1])
