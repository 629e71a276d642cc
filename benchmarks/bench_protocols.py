"""Wall time of the default benchmark protocols (a script, not a timed test).

Goals (issue 7): the 500-trial single-object run in at most 10 minutes with 2
workers, the 20-episode clutter run in at most 15 minutes.  Uses the oracle
policy until trained checkpoints exist (``--policy`` to change it).  Each run
starts from an empty folder so nothing is resumed.

    python benchmarks/bench_protocols.py                       # both, defaults
    python benchmarks/bench_protocols.py --only single --trials 100
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def timed(argv: list[str], out: Path) -> dict:
    shutil.rmtree(out, ignore_errors=True)
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "simgrasp.cli", *argv, "--out", str(out), "--no-progress"],
                          env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(argv)} failed:\n{proc.stderr[-2000:]}")
    summary = json.loads((out / "summary.json").read_text())
    return {"command": "simgrasp " + " ".join(argv), "wall_s": round(wall, 1), "headline": proc.stdout.strip().splitlines()[0],
            "summary_total": summary.get("total")}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--policy", default="oracle")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--only", choices=("single", "clutter"))
    ap.add_argument("--trials", type=int, default=None, help="single: trials (default 500)")
    ap.add_argument("--episodes", type=int, default=None, help="clutter: episodes (default 20)")
    ap.add_argument("--out", default=str(ROOT / "runs" / "benchmarks"))
    ap.add_argument("--json", default=None, help="also write the measurements to this file")
    a = ap.parse_args()
    base = ["--policy", a.policy, "--workers", str(a.workers)]
    res = {"machine": {"host": platform.node(), "cpus": os.cpu_count(), "platform": platform.platform(),
                       "load_avg_at_start": os.getloadavg()}, "runs": {}}
    if a.only in (None, "single"):
        extra = ["--trials", str(a.trials)] if a.trials else []
        res["runs"]["single"] = r = timed(["bench", "single", *base, *extra], Path(a.out) / "single")
        print(f"single : {r['wall_s']:7.1f} s  (goal <= 600 s for 500 trials)  {r['headline']}", flush=True)
    if a.only in (None, "clutter"):
        extra = ["--episodes", str(a.episodes)] if a.episodes else []
        res["runs"]["clutter"] = r = timed(["bench", "clutter", *base, *extra], Path(a.out) / "clutter")
        print(f"clutter: {r['wall_s']:7.1f} s  (goal <= 900 s for 20 episodes)  {r['headline']}", flush=True)
    res["machine"]["load_avg_at_end"] = os.getloadavg()
    if a.json:
        Path(a.json).write_text(json.dumps(res, indent=2) + "\n")
    print(json.dumps(res, indent=2))


if __name__ == "__main__":
    main()
