"""experiments/ceiling_gap.py on the committed runs: its counts agree with the runs' summaries, and runs of
other trials are refused."""
from __future__ import annotations

import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
RES = ROOT / "experiments" / "results"
RUNS = ["single-edinet-ycb50", "single-ggcnn-ycb50"]


@pytest.mark.skipif(not all((RES / r / "trials.jsonl").is_file() for r in RUNS + ["single-oracle"]),
                    reason="committed ycb50 runs absent")
def test_counts_match_the_summaries_and_other_trials_are_refused(experiment, tmp_path):
    cg = experiment("ceiling_gap")
    out = tmp_path / "gap.md"
    assert cg.main(["--runs", *RUNS, "--out", str(out)]) == 0
    text = out.read_text()
    for r in RUNS + ["single-oracle"]:
        s = json.loads((RES / r / "summary.json").read_text())["total"]
        assert f"**{s['success']}/{s['trials']}**" in text
    # classes of the first run sum to its failures
    rows = [ln for ln in text.splitlines() if ln.startswith("| ") and " / " in ln and not ln.startswith("| class")]
    first = sum(int(ln.split("|")[2].split("/")[0]) for ln in rows)
    s = json.loads((RES / RUNS[0] / "summary.json").read_text())["total"]
    assert first == s["trials"] - s["success"]
    if (RES / "single-oracle-seed1" / "trials.jsonl").is_file():  # another seed: other poses
        assert cg.main(["--runs", "single-oracle-seed1", "--out", str(tmp_path / "x.md")]) == 2
