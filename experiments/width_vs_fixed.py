"""Adaptive against fixed width, trial by trial: why one wins (issue 14's question).

    python experiments/width_vs_fixed.py [--adaptive single-edinet-ycb50] [--fixed single-edinet-fixed-ycb50]

Both runs must be the same trials (same set, seed, trials and policy; only ``--width`` differs), so
each trial id has the same object pose and the same network grasp position and angle in both; only
the opening and closing differ (adaptive: the network's w_o and w_c = mu w_o; fixed: the hand's
80 mm and a full close).  Each trial the two settle differently is put in one class from the
failing run's record (:func:`simgrasp.bench.failures.failure_class`: e.g. *opening too narrow*,
w_o at most the width the jaws met on the executed jaw line (the record's enclosed_width), a finger lands on it; *closing too
wide*, w_c within 2 mm of that width or wider, the fingers stop at w_c with no squeeze).  A second table sets the network's own
opening (before the hand's clip) beside what the label rule (:func:`simgrasp.policies.labels.opening_for`,
the rule the training labels were made with) gives for the width the jaws met on the executed jaw line (the record's enclosed_width),
by width bin.  Writes ``experiments/results/width_vs_fixed.md`` from the committed trials.jsonl files.
"""

from __future__ import annotations

import argparse
import statistics
import sys
from collections import Counter, defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from simgrasp.bench.failures import failure_class  # noqa: E402
from simgrasp.hand import MAX_WIDTH  # noqa: E402
from simgrasp.policies.labels import opening_for  # noqa: E402
from simgrasp.policies.oracle import OracleConfig  # noqa: E402
from simgrasp.runner import read_results  # noqa: E402

#: Bins (m) of the width the jaws met on the executed jaw line (the record's enclosed_width) for the opening table.
WIDTH_BINS = (0.0, 0.02, 0.04, 0.06, 0.07, 0.08, float("inf"))
RESULTS = ROOT / "experiments" / "results"


def _records(name: str) -> dict[str, dict]:
    path = RESULTS / name / "trials.jsonl"
    if not path.is_file():
        raise SystemExit(f"width_vs_fixed: {path} is missing (run python experiments/bench_results.py {name})")
    return read_results(path)


def opening_table(records: list[dict]) -> list[str]:
    """Median network opening (w_o before the clip) against the label rule's, per bin of the width along the
    executed jaw line, with the share of trials whose opening is at most that width (a finger lands on it)."""
    rows = []
    for lo, hi in zip(WIDTH_BINS[:-1], WIDTH_BINS[1:]):
        sel = [
            r
            for r in records
            if r.get("w_o_raw") is not None and r.get("enclosed_width") and lo <= r["enclosed_width"] < hi
        ]
        if not sel:
            continue
        pred = statistics.median(r["w_o_raw"] for r in sel)
        rule = statistics.median(opening_for(r["enclosed_width"]) for r in sel)
        narrow = sum(r["w_o_raw"] <= r["enclosed_width"] for r in sel)
        ok = sum(bool(r.get("success")) for r in sel)
        span = f"{1e3 * lo:.0f}-{1e3 * hi:.0f} mm" if hi != float("inf") else f">= {1e3 * lo:.0f} mm"
        rows.append(f"| {span} | {len(sel)} | {1e3 * pred:.1f} | {1e3 * rule:.1f} | {narrow} | {ok} |")
    rule_cfg, cap = OracleConfig(), f"{1e3 * MAX_WIDTH:g} mm"
    return [
        "",
        "## The network's opening against the label rule",
        "",
        "Per bin of the width the jaws met on the executed jaw line (the record's enclosed_width; adaptive run): the median opening the "
        f"network proposed (before the hand's {cap} clip), the median the label rule gives for that width "
        f"(W + 2 min({1e3 * rule_cfg.clearance:g} mm, {rule_cfg.clearance_ratio:g} W), at most {cap}: what the "
        "training labels ask), the trials whose proposed opening is at most the width, and the successes.",
        "",
        "| width the jaws met | trials | network w_o, median (mm) | label rule, median (mm) | "
        "w_o <= width | successes |",
        "|---|---|---|---|---|---|",
        *rows,
    ]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--adaptive", default="single-edinet-ycb50")
    ap.add_argument("--fixed", default="single-edinet-fixed-ycb50")
    ap.add_argument("--out", default=str(RESULTS / "width_vs_fixed.md"))
    a = ap.parse_args(argv)
    ad, fx = _records(a.adaptive), _records(a.fixed)
    if set(ad) != set(fx):
        print("width_vs_fixed: the two runs are not the same trials", file=sys.stderr)
        return 2
    per = defaultdict(lambda: {"n": 0, "ad": 0, "fx": 0, "why_ad": Counter(), "why_fx": Counter()})
    why_ad, why_fx = Counter(), Counter()
    for tid in sorted(ad):
        ra, rf = ad[tid], fx[tid]
        o = per[ra["object"]]
        o["n"] += 1
        o["ad"] += bool(ra.get("success"))
        o["fx"] += bool(rf.get("success"))
        if rf.get("success") and not ra.get("success"):
            k = failure_class(ra)
            o["why_ad"][k] += 1
            why_ad[k] += 1
        elif ra.get("success") and not rf.get("success"):
            k = failure_class(rf)
            o["why_fx"][k] += 1
            why_fx[k] += 1
    n = len(ad)
    s_ad = sum(o["ad"] for o in per.values())
    s_fx = sum(o["fx"] for o in per.values())
    lines = [
        "# Adaptive against fixed width, trial by trial",
        "",
        f"Generated by `python experiments/width_vs_fixed.py --adaptive {a.adaptive} --fixed {a.fixed}` from the "
        "committed trials.jsonl files; do not edit by hand. Same trials, same network grasp position and "
        "angle; adaptive opens to the network's w_o and closes towards 0.4 w_o, fixed opens to 80 mm and "
        "closes fully. Classes are read from each record (module docstring).",
        "",
        f"Adaptive {s_ad}/{n}, fixed {s_fx}/{n}. Trials fixed width lifts and adaptive does not: "
        f"{sum(why_ad.values())} (" + ", ".join(f"{k} {v}" for k, v in why_ad.most_common()) + "); "
        f"trials adaptive lifts and fixed does not: {sum(why_fx.values())} ("
        + ", ".join(f"{k} {v}" for k, v in why_fx.most_common())
        + ").",
        "",
        "| object | trials | adaptive | fixed | fixed only: why adaptive failed | adaptive only: why fixed failed |",
        "|---|---|---|---|---|---|",
    ]
    for name in sorted(per, key=lambda k: (per[k]["ad"] - per[k]["fx"], k)):
        o = per[name]
        lines.append(
            f"| {name} | {o['n']} | {o['ad']} | {o['fx']} | "
            + (", ".join(f"{k} {v}" for k, v in o["why_ad"].most_common()) or "-")
            + " | "
            + (", ".join(f"{k} {v}" for k, v in o["why_fx"].most_common()) or "-")
            + " |"
        )
    lines += opening_table([ad[t] for t in sorted(ad)])
    Path(a.out).write_text("\n".join(lines) + "\n")
    print(a.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
