"""experiments/hand_contacts.py: counts on records with known answers, and on the committed runs their attempts
agree with the runs' summaries."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
RES = ROOT / "experiments" / "results"


def test_counts_on_known_attempts(experiment):
    hc = experiment("hand_contacts")
    log = [
        {
            "target": "a",
            "success": False,
            "extra": {"touched_by_hand_or_arm": ["b"]},
            "plan_info": {"housing_blocked": 1, "blocked": 2, "order": [0, 1]},
        },  # neighbour, failed, all blocked
        {
            "target": "a",
            "success": True,
            "extra": {"touched_by_hand_or_arm": ["a", "c"]},
            "plan_info": {"housing_blocked": 0, "blocked": 0, "order": [0]},
        },  # neighbour and target, lifted
        {"target": "b", "success": True, "extra": {}, "plan_info": {"fingers_blocked": 0, "order": [0]}},  # no housing
    ]
    c = hc.counts(hc.attempts({"ep0": {"attempt_log": log}, "x-p0": {"object": "x", "success": True, "extra": {}}}))
    assert c == {
        "attempts": 4,
        "recorded": True,
        "neighbour": 2,
        "neighbour_failed": 1,
        "target": 1,
        "target_lifted": 1,
        "checked": 2,
        "housing_blocked": 1,
        "all_blocked": 1,
    }
    assert hc.counts([{"object": "x", "extra": {}}])["recorded"] is False  # made before the field: not 0 contacts


@pytest.mark.skipif(
    not (RES / "clutter-edinet-fingers-ycb50" / "trials.jsonl").is_file(), reason="committed clutter run absent"
)
def test_the_report_counts_every_attempt_of_the_committed_runs(experiment, tmp_path):
    hc = experiment("hand_contacts")
    runs = ["clutter-edinet-fingers-ycb50", "single-edinet-ycb50", "single-ggcnn-ycb50"]
    out = tmp_path / "hc.md"
    assert hc.main(["--runs", *runs, "--out", str(out)]) == 0
    text = out.read_text()
    for r in runs:
        s = json.loads((RES / r / "summary.json").read_text())
        n = s["total"]["attempts"] if "attempts" in s["total"] else s["total"]["trials"]
        assert f"| {r} | {n} |" in text
    assert hc.main(["--runs", "no-such-run", "--out", str(tmp_path / "x.md")]) == 2


def test_a_run_made_before_the_contact_fields_reads_not_recorded(experiment, tmp_path, monkeypatch):
    """A committed run of a commit before a5cdb1f has no contact fields: its row says so, not 0 contacts (the
    committed single-ggcnn-ycb50 was such a run until its re-run; a synthetic one keeps the case tested)."""
    hc = experiment("hand_contacts")
    (tmp_path / "single-old").mkdir()
    recs = [{"id": f"x-p{i:02d}", "object": "x", "success": True, "extra": {}} for i in range(3)]
    (tmp_path / "single-old" / "trials.jsonl").write_text("".join(json.dumps(r) + "\n" for r in recs))
    (tmp_path / "single-old" / "summary.json").write_text(json.dumps({"total": {"trials": 3}}))
    monkeypatch.setattr(hc, "RESULTS", tmp_path)
    out = tmp_path / "hc.md"
    assert hc.main(["--runs", "single-old", "--out", str(out)]) == 0
    assert "| single-old | 3 | not recorded | not recorded | - |" in out.read_text()
