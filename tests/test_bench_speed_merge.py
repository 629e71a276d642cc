"""benchmarks/bench_speed.py --merge: a full-size measurement split over sessions is one report, each row dated."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

import bench_speed  # noqa: E402


def _side(wall, cpu, attempts=None):
    r = {"command": "simgrasp bench x", "wall_s": wall, "cpu_s": cpu, "load_before": [0.1], "load_after": [0.1]}
    r["headline"] = "h"
    if attempts:
        r.update(attempts=attempts, cpu_per_attempt=cpu / attempts)
    return r


def _res(date, commit, runs):
    return {
        "date": date,
        "machine": {"host": "vm", "cpus": 2, "processor": "", "platform": "Linux"},
        "old": "77ee984",
        "new": commit,
        "argv": f"python benchmarks/bench_speed.py ({commit})",
        "runs": runs,
        "baseline_34": "e2206c6",
        "sizes": {},
    }


def test_merge_keeps_the_rows_not_measured_now_each_with_its_own_date_and_report_shows_both():
    stamp = {"measured": "2026-12-22 10:00 UTC", "commit": "bbb", "argv": "second", "cpu": "2 CPUs, avx2"}
    clutter = {"baseline": "e2206c6", "old": _side(100, 300, 100), "new": _side(60, 150, 100), **stamp}
    first = _res("2026-12-21 17:00 UTC", "aaa", {"default": {"old": _side(300, 500), "new": _side(150, 400)}})
    merged = bench_speed.merge(first, _res("2026-12-22 10:00 UTC", "bbb", {"clutter_oracle": clutter}))
    assert list(merged["runs"]) == ["default", "clutter_oracle"]  # in the targets' order
    assert merged["runs"]["default"]["measured"] == "2026-12-21 17:00 UTC"  # stamped with its own file's date
    assert merged["runs"]["default"]["commit"] == "aaa"
    md = bench_speed.report(merged)
    default_row = next(line for line in md.splitlines() if line.startswith("| default |"))
    clutter_row = next(line for line in md.splitlines() if line.startswith("| clutter_oracle |"))
    assert "| 0.50 |" in default_row and "measured 2026-12-21 17:00 UTC at `aaa`" in default_row
    assert "| 0.50 |" in clutter_row and "measured 2026-12-22 10:00 UTC on 2 CPUs, avx2 at `bbb`" in clutter_row
    # measuring a row again replaces it
    again = bench_speed.merge(
        merged, _res("2026-12-23", "ccc", {"default": {"old": _side(300, 1), "new": _side(90, 1)}})
    )
    assert again["runs"]["default"]["new"]["wall_s"] == 90 and again["runs"]["clutter_oracle"]["commit"] == "bbb"
