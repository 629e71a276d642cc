"""Why a trial failed, read from its record alone: one class per failed trial for the analysis reports.

The physics gives each trial its outcome (:mod:`simgrasp.outcome`); this module only sorts the
failures by what the record shows about the executed grasp, so that a report can say whether a
policy lost a trial to the width it chose, to where it aimed, or to the lift.  The classes, in the
order they are tested (the first that applies):

- ``no grasp``: the policy returned none; ``error``: the trial raised (policy, simulation, IK);
- ``damage``, ``collision`` (the hand hit the table or the object on the way down);
- ``width not recorded``: a record from before the width the jaws met was recorded
  (``enclosed_width``, 2026-12-21); the classes below need it;
- ``jaw line misses the object``: nothing of the object lies between the open pads at the
  fingertips' height (the record's ``enclosed_width``, :mod:`simgrasp.bench.facts`): the grasp was
  aimed beside it;
- ``wider than the hand``: the width the jaws met (the parts between the pads and those closer to
  them than a finger's thickness) exceeds the hand's largest opening (the run's
  ``HandSpec.max_width``): no opening along this line could pass beside the object;
- ``opening too narrow``: w_o at most that width, so a finger lands on the object;
- ``closing too wide``: w_c within :data:`FIRM_MARGIN` of the width or wider: the fingers stop
  at w_c before they squeeze;
- ``slid out of the jaws``: the fingers reached w_c (their final gap within :data:`FIRM_MARGIN`
  of it) although the object is wider across the jaw line: it was pushed out while they closed,
  the mark of a jaw line near the object's edge;
- ``dropped in the lift``: held at first, then lost (the record's ``drop``);
- ``other (slip)``: held at the end of closing and neither lifted nor dropped.
"""

from __future__ import annotations

from simgrasp.embodiments import default_hand

#: A gap within 2 mm of w_c (or a w_c within 2 mm of the object's width) counts as "met nothing firm":
#: the finger pads' rubber and the contact margin take up about that much (width_anatomy's threshold).
FIRM_MARGIN = 0.002

#: Every class :func:`failure_class` returns, in its order of precedence.
CLASSES = (
    "no grasp",
    "error",
    "damage",
    "collision",
    "width not recorded",
    "jaw line misses the object",
    "wider than the hand",
    "opening too narrow",
    "closing too wide",
    "slid out of the jaws",
    "dropped in the lift",
    "other (slip)",
)


def failure_class(r: dict, max_width: float | None = None) -> str:
    """The class (one of :data:`CLASSES`) of the failed trial record ``r``; see the module docstring.

    ``max_width``: the stroke of the run's hand (default: the default embodiment's)."""
    max_width = default_hand().max_width if max_width is None else max_width
    # the width the jaws met, not the object's whole extent across the line (object_width): on a bowl's
    # rim that is the bowl, 160 mm, where the jaws met its wall, and a w_c wider than the wall is the fault
    g, w = r.get("grasp") or {}, r.get("enclosed_width")
    if r.get("status") == "no_grasp" or not g:
        return "no grasp"
    if r.get("error") or r.get("sim_error") or r.get("ik_failure"):
        return "error"
    if r.get("damage"):
        return "damage"
    if r.get("collision") or r.get("table_contact"):
        return "collision"
    if "enclosed_width" not in r:
        return "width not recorded"
    if w is None or w <= 0:
        return "jaw line misses the object"
    if w > max_width:
        return "wider than the hand"
    if g["width_open"] <= w:
        return "opening too narrow"
    if g["width_close"] >= w - FIRM_MARGIN:
        return "closing too wide"
    if r.get("drop"):
        return "dropped in the lift"
    final = r.get("final_width")
    if final is not None and final <= g["width_close"] + FIRM_MARGIN:
        return "slid out of the jaws"
    return "other (slip)"
