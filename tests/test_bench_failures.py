"""Failure classes read from trial records (simgrasp.bench.failures): one known record per class."""

import pytest

from simgrasp.bench.failures import CLASSES, failure_class


def rec(wo=0.05, wc=0.02, width=0.03, final=0.03, **kw):
    r = {
        "success": False,
        "status": "miss",
        "grasp": {"width_open": wo, "width_close": wc},
        "enclosed_width": width,
        "final_width": final,
    }
    r.update(kw)
    return r


CASES = [
    ({"success": False, "status": "no_grasp", "grasp": None}, "no grasp"),
    (rec(sim_error=True), "error"),
    (rec(ik_failure=True), "error"),
    (rec(damage=True, collision=True), "damage"),
    (rec(table_contact=True), "collision"),
    ({k: v for k, v in rec().items() if k != "enclosed_width"}, "width not recorded"),  # a record from before it
    (rec(width=None), "jaw line misses the object"),
    (rec(wo=0.08, width=0.09), "wider than the hand"),
    (rec(wo=0.03, width=0.035), "opening too narrow"),
    (rec(wo=0.05, wc=0.029, width=0.03), "closing too wide"),  # stops 1 mm short of the object
    (rec(drop=True, final=0.02), "dropped in the lift"),
    (rec(final=0.021), "slid out of the jaws"),  # the fingers reached w_c = 20 mm across a 30 mm object
    (rec(final=0.029), "other (slip)"),  # held at its width, not lifted
]


@pytest.mark.parametrize("r, cls", CASES)
def test_each_record_gets_its_class(r, cls):
    assert failure_class(r) == cls and cls in CLASSES


def test_every_class_is_tested_and_listed_once():
    assert len(set(CLASSES)) == len(CLASSES) and {c for _, c in CASES} == set(CLASSES)
