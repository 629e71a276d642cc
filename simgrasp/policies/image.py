"""Policies that detect grasps in the image: the networks and users' own detectors.

A detector is any function ``detect(rgb, depth, K) -> list[Grasp]``: ``rgb``
(H, W, 3) uint8, ``depth`` (H, W) float metres along the optical axis, ``K``
the 3x3 intrinsics; the grasps are in image coordinates (see
:class:`simgrasp.grasp.Grasp`).  The policy turns them into world grasps
through the depth and the camera model (the paper's eq. 4).
"""
from __future__ import annotations

from typing import Any, Callable, Sequence

import numpy as np

from simgrasp.errors import SimgraspError
from simgrasp.grasp.grasp import Grasp, WorldGrasp
from simgrasp.policies.base import Policy

from simgrasp.policies.oracle import OracleConfig

#: Lowest tool-centre-point height above the table (m), the oracle's: the fingertips
#: reach about 1 cm below the TCP.  A grasp the depth puts lower (a flat object, 2 cm
#: under its top) is raised to this, as a real cell's controller would: the table
#: height is part of its calibration.
MIN_TCP_HEIGHT = OracleConfig.min_tcp_height

Detect = Callable[[np.ndarray, np.ndarray, np.ndarray], Sequence[Grasp]]


class DetectorPolicy(Policy):
    """Wraps an image-space detector; ``name`` names it in reports."""

    def __init__(self, detect: Detect, name: str, mu: float = 0.4, width: str = "adaptive") -> None:
        super().__init__(mu=mu, width=width)
        self.detect = detect
        self.name = name

    def propose(self, obs: Any, cell: Any = None) -> list[WorldGrasp]:
        from simgrasp.grasp.world import to_world

        grasps = self.detect(obs.rgb, obs.depth, obs.camera.K)
        if grasps is None:
            return []
        if isinstance(grasps, Grasp):
            grasps = [grasps]
        out = []
        for g in grasps:
            if not isinstance(g, Grasp):
                raise SimgraspError(
                    f"policy {self.name}: the detector must return a list of simgrasp.grasp.Grasp, got {type(g).__name__}"
                )
            if not all(np.isfinite([g.x, g.y, g.angle, g.width_open])):
                continue  # a non-finite prediction is no grasp
            try:
                wg = to_world(g, obs.depth, obs.camera)
            except SimgraspError:
                continue  # no valid depth under the centre, or outside the image: not executable
            table_z = getattr(getattr(cell, "workspace", None), "table_z", None)
            if table_z is not None and wg.position[2] < table_z + MIN_TCP_HEIGHT:
                wg.position = np.array([wg.position[0], wg.position[1], table_z + MIN_TCP_HEIGHT])
            out.append(wg)
        return out


def network_detector(checkpoint: str, n: int = 5) -> Detect:
    """The detector of a trained checkpoint (EDINet, GG-CNN, GR-ConvNet), the same call users make."""
    from simgrasp.nets.detector import Detector

    det = Detector.from_checkpoint(checkpoint)

    def detect(rgb: np.ndarray, depth: np.ndarray, K: np.ndarray) -> list[Grasp]:
        return list(det(rgb, depth, K=K, n=n))

    return detect
