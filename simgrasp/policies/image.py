"""Policies that detect grasps in the image: the networks and users' own detectors.

A detector is any callable ``detect(rgb, depth, camera) -> list[Grasp]``: ``rgb``
(H, W, 3) uint8, ``depth`` (H, W) float metres along the optical axis,
``camera`` the :class:`simgrasp.plugin.DetectorCamera` (intrinsics, told pose,
table height, workspace in the image); the old ``detect(rgb, depth, K)`` gets
the 3x3 intrinsics (:func:`simgrasp.plugin.as_detector`).  The grasps are in
image coordinates (see :class:`simgrasp.grasp.Grasp`).  The policy turns them
into world grasps through the depth and the camera model (the paper's eq. 4:
:func:`simgrasp.grasp.world.executable`).
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from simgrasp.errors import PolicyError
from simgrasp.grasp.clearance import ClearanceConfig, order_by_clearance
from simgrasp.grasp.grasp import Grasp, WorldGrasp
from simgrasp.grasp.world import executable
from simgrasp.plugin import DetectorCamera, as_detector
from simgrasp.policies.base import DEFAULT_MU, Policy
from simgrasp.policies.suppress import failed_points, image_regions, outside_world

Detect = Callable[[np.ndarray, np.ndarray, np.ndarray], Sequence[Grasp]]


#: Grasp fields a detector must fill with numbers (``length`` may be None).
_NUMERIC_FIELDS = ("x", "y", "angle", "width_open", "width_close", "quality")


def checked_grasps(grasps: Any, name: str) -> list[Grasp]:
    """A detector's output as a list of Grasps; :class:`PolicyError` (one line) if it is anything else.

    None or an empty list means no grasp; a single Grasp is taken as a list of
    one.  A non-finite number is allowed here (it is no grasp, skipped later);
    a number where a number belongs is not negotiable, nor a negative opening.
    """
    if grasps is None:
        return []
    if isinstance(grasps, Grasp):
        return [grasps]
    if not isinstance(grasps, (list, tuple)):
        raise PolicyError(f"policy {name}: the detector must return a list of simgrasp.grasp.Grasp, "
                          f"got {type(grasps).__name__}")
    for i, g in enumerate(grasps):
        if not isinstance(g, Grasp):
            raise PolicyError(f"policy {name}: the detector must return a list of simgrasp.grasp.Grasp, "
                              f"got {type(g).__name__} at index {i}")
        for f in _NUMERIC_FIELDS + (("length",) if g.length is not None else ()):
            v = getattr(g, f)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
                raise PolicyError(f"policy {name}: grasp {i} has {f}={v!r} ({type(v).__name__}), expected a number")
        if g.width_open < 0:
            raise PolicyError(f"policy {name}: grasp {i} has a negative opening width_open={g.width_open:g} px")
    return list(grasps)


class DetectorPolicy(Policy):
    """Wraps an image-space detector; ``name`` names it in reports.

    ``suppress``: a :class:`~simgrasp.policies.suppress.SuppressConfig` to leave
    out the image regions of the episode's failed grasps (off by default).
    ``clearance``: a :class:`~simgrasp.grasp.clearance.ClearanceConfig` to try the
    grasps whose open fingers would land on the observed surface last (off by
    default); when every grasp is blocked and the detector ``accepts_more``, its
    dense candidates that are clear go first (the fallback); what it found is
    :attr:`plan_info`.
    """

    def __init__(self, detect: Detect, name: str, mu: float = DEFAULT_MU, width: str = "adaptive",
                 suppress: Any = None, clearance: ClearanceConfig | None = None) -> None:
        super().__init__(mu=mu, width=width)
        self.detect = as_detector(detect)
        self.name = name
        self.suppress = suppress
        self.clearance = clearance
        self.plan_info: dict | None = None

    @property
    def uses_history(self) -> bool:
        return self.suppress is not None

    def propose(self, obs: Any, cell: Any = None, history: Sequence[dict] | None = None,
                more: int | None = None) -> list[WorldGrasp]:
        """The detector's grasps in the world; ``more``: its dense candidates instead (a detector that
        ``accepts_more``: the finger check's fallback)."""
        kw = {"more": int(more)} if more else {}
        workspace = getattr(obs, "workspace", None) or getattr(cell, "workspace", None)
        camera = DetectorCamera.build(obs.camera, workspace)
        failed = []
        if self.suppress is not None:
            failed = failed_points(history, self.suppress)
        if failed and getattr(self.detect, "accepts_suppress", False):
            regions = image_regions(failed, obs.camera, obs.depth, self.suppress.radius_m)
            grasps = checked_grasps(self.detect(obs.rgb, obs.depth, camera, suppress=regions, **kw), self.name)
        else:
            grasps = checked_grasps(self.detect(obs.rgb, obs.depth, camera, **kw), self.name)
        table_z = getattr(getattr(cell, "workspace", None), "table_z", None)
        out = []
        for g in grasps:
            wg = executable(g, obs.depth, obs.camera, table_z)
            if wg is not None:  # None: a non-finite prediction, no valid depth under it: not executable
                out.append(wg)
        if failed:
            out = outside_world(out, failed, self.suppress.radius_m)
        return out

    def plan(self, obs: Any, cell: Any, history: list[dict] | None = None) -> list[WorldGrasp]:
        """The grasps with the protocol's widths; with ``clearance`` the blocked ones last.

        The check runs on the executed widths (after the width rule: ``--width fixed`` opens 80 mm
        whatever was proposed), on the observation's depth and the camera the policy is told.  When
        it blocks every grasp, the detector's dense candidates (``clearance.fallback`` of them, if it
        ``accepts_more``) are checked the same way and the clear ones put first, best first; the
        blocked candidates are dropped and the policy's own grasps follow, as ordered before.
        :attr:`plan_info` is :func:`~simgrasp.grasp.clearance.order_by_clearance`'s record of the
        policy's own grasps, plus ``fallback`` (candidates asked, how many were clear, their fingers'
        shares and housing areas) when it was used; the executed grasp's ``rank`` counts in the returned list.
        """
        self.plan_info = None
        grasps = super().plan(obs, cell, history=history)
        if self.clearance is None:
            return grasps
        table_z = getattr(getattr(obs, "workspace", None) or getattr(cell, "workspace", None), "table_z", None)
        if table_z is None or not grasps:
            return grasps
        tz = float(table_z)
        grasps, info = order_by_clearance(grasps, obs.depth, obs.camera, tz, self.clearance)
        if info["blocked"] == len(grasps) and self.clearance.fallback \
                and getattr(self.detect, "accepts_more", False):
            more = self.propose(obs, cell, history=history, more=self.clearance.fallback)
            more, extra = order_by_clearance(self.finish(more), obs.depth, obs.camera, tz, self.clearance)
            clear = more[:len(more) - extra["blocked"]]
            info["fallback"] = {"candidates": len(more), "clear": len(clear),
                                "finger_blocked_share": extra["finger_blocked_share"]}
            if "housing_blocked_mm2" in extra:
                info["fallback"]["housing_blocked_mm2"] = extra["housing_blocked_mm2"]
            grasps = clear + grasps
        self.plan_info = info
        return grasps


class BrokenPolicy(Policy):
    """A plug-in whose construction failed in the worker: every trial is a ``policy_error`` saying why."""

    def __init__(self, message: str, name: str, mu: float = DEFAULT_MU, width: str = "adaptive") -> None:
        super().__init__(mu=mu, width=width)
        self.message = message
        self.name = name

    def propose(self, obs: Any, cell: Any = None) -> list[WorldGrasp]:
        raise PolicyError(self.message)
