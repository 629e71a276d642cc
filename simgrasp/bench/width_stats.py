"""Does the policy's opening follow the object?  Correlation of w_o with the object's width (issue 14).

An adaptive-width policy should open wider for wider objects.  Three Pearson
correlations over the grasp records of a run (records with an executed grasp):

- ``r_trials``: each trial's opening w_o against its object's *narrowest
  width* W, the narrowest horizontal extent of the object's collision parts
  as its spec defines it (rotating calipers,
  :func:`simgrasp.objects.geometry.min_width_xy`), capped at the hand's
  maximum opening (the hand's ``HandSpec.max_width``): no policy can open
  wider, so an ideal one follows min(W, 80 mm);
- ``r_objects``: the same with w_o averaged per object (one point per
  object, so an object with many trials does not weigh more);
- ``r_line``: w_o against the object's extent across the executed grasp line
  (the record's ``object_width``, :mod:`simgrasp.bench.facts`), which also sees
  the pose the object rests in (not ``enclosed_width``, the width the jaws met:
  that one depends on the opening itself).

w_o is the policy's own opening before the hand's clip (``w_o_raw``) where the
record has it.  None where fewer than 3 points or no spread (a fixed-width
policy has no correlation to speak of: its w_o never varies).
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable
from typing import TYPE_CHECKING

import numpy as np

from simgrasp.errors import SimgraspError
from simgrasp.gripper import MAX_WIDTH
from simgrasp.objects.geometry import min_width_xy
from simgrasp.objects.mjcf import object_vertices

if TYPE_CHECKING:
    from simgrasp.bench.config import RunConfig

#: Fewest points a correlation is reported over.
MIN_POINTS = 3


def narrowest_widths(objects: Iterable) -> dict[str, float]:
    """Object name -> narrowest horizontal width (m) of its collision parts, from its spec."""
    return {o.name: float(min_width_xy(object_vertices(o))) for o in objects}


def _pearson(x, y) -> float | None:
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    if len(x) < MIN_POINTS or np.ptp(x) <= 1e-12 or np.ptp(y) <= 1e-12:
        return None
    return round(float(np.corrcoef(x, y)[0, 1]), 4)


def _opening(r: dict) -> float | None:
    w = r.get("w_o_raw")
    if w is None:
        w = (r.get("grasp") or {}).get("width_open")
    return None if w is None else float(w)


def width_correlation(records: Iterable[dict], widths: dict[str, float] | None, object_key: str = "object") -> dict:
    """The three correlations (see module doc) over grasp ``records``; ``widths`` from :func:`narrowest_widths`.

    ``object_key``: the record field naming the grasped object (``object`` in
    single-object runs, ``object_measured`` in clutter attempts).
    """
    rows = [(r.get(object_key), _opening(r), r.get("object_width")) for r in records if r.get("grasp")]
    rows = [(o, w, ow) for o, w, ow in rows if w is not None]
    out: dict = {
        "n_grasps": len(rows),
        "r_trials": None,
        "r_objects": None,
        "r_line": None,
        "width": "narrowest horizontal width of the spec, capped at the hand's maximum opening",
    }
    line = [(w, ow) for _, w, ow in rows if ow is not None]
    out["r_line"] = _pearson([w for w, _ in line], [ow for _, ow in line])
    if widths:
        known: list[tuple[str, float]] = [(o, w) for o, w, _ in rows if o in widths and w is not None]
        cap = lambda o: min(widths[o], MAX_WIDTH)  # noqa: E731
        out["r_trials"] = _pearson([w for _, w in known], [cap(o) for o, _ in known])
        per: dict[str, list[float]] = defaultdict(list)
        for o, w in known:
            per[o].append(w)
        names = sorted(per)
        out["r_objects"] = _pearson([np.mean(per[n]) for n in names], [cap(n) for n in names])
        out["n_objects"] = len(names)
    return out


def run_width_correlation(records: list[dict], run: RunConfig, object_key: str = "object") -> dict:
    """:func:`width_correlation` for a bench run, the widths from the run's object set (``run.objects``).

    A set that cannot be loaded any more (a folder since removed) leaves the
    spec-based correlations None rather than failing the summary.
    """
    widths = None
    name = run.objects
    if name:
        try:
            # lazy: the library loads trimesh and scipy (~1 s); of the modules that import this one (the summary,
            # the protocols, replays, reports) only this line needs it
            from simgrasp.objects.library import load_object_set

            widths = narrowest_widths(load_object_set(name))
        except (SimgraspError, OSError, ValueError):
            widths = None
    return width_correlation(records, widths, object_key)
