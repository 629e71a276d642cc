"""Paired validation of a result-changing speed-up: the same benchmark with it and without it, side by side.

    python benchmarks/speedups/paired.py clutter_sleep [--episodes 4] [--n-objects 5]   # runs both, writes NAME.{json,md}
    python benchmarks/speedups/paired.py clutter_sleep --report                      # the .md again from the .json

Each speed-up (:data:`SPEEDUPS`) names a protocol, the options both runs share and the ones that turn
it off and on.  Both runs have the same seeds, objects and trials; the one without it runs first.

* ``single``: the trials are paired (same id: same object, pose and seed), so success is compared by
  McNemar's exact test on the discordant pairs (the trials that succeed one way only), with the
  success difference and its 95 % interval (Newcombe's method 10 for paired proportions);
* ``clutter``: attempts are not paired once two piles differ, so grasp success is compared as two
  proportions (the difference with Newcombe's hybrid Wilson 95 % interval); the declutter rate too;
* per object (the trial's object, a clutter attempt's target): successes / attempts both ways, the
  difference's 95 % interval, and a flag where it excludes 0 (a per-object rate moved by more than
  its noise: the speed-up is then dropped).

CPU seconds (user + system of the command and its workers) both ways, and per attempt.  The report
is written by this command, never by hand.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent
Z = 1.959963984540054  # the 97.5 % normal quantile: 95 % two-sided intervals

#: name: (protocol, options of both runs, options without the speed-up, options with it, what it is)
SPEEDUPS: dict[str, tuple[str, list[str], list[str], list[str], str]] = {
    "clutter_sleep": (
        "clutter",
        ["--policy", "oracle"],
        ["--no-sleep"],
        ["--sleep"],
        "MuJoCo island sleeping in clutter once the pile has settled (`Cell.allow_sleep`), on the ceiling "
        "oracle's episodes",
    ),
    "contact_exclusions": (
        "single",
        ["--policy", "oracle"],
        ["--no-contact-exclusions"],
        ["--contact-exclusions"],
        "the robot's body pairs that can never touch left out of collision checking (simgrasp/reach.py), on the "
        "ceiling oracle's single trials",
    ),
    "contact_exclusions_clutter": (
        "clutter",
        ["--policy", "oracle"],
        ["--no-contact-exclusions"],
        ["--contact-exclusions"],
        "the robot's body pairs that can never touch left out of collision checking (simgrasp/reach.py), on the "
        "ceiling oracle's clutter episodes",
    ),
}


def wilson(k: int, n: int) -> tuple[float, float]:
    if n == 0:
        return 0.0, 1.0
    p = k / n
    den = 1 + Z * Z / n
    c = (p + Z * Z / (2 * n)) / den
    h = Z * math.sqrt(p * (1 - p) / n + Z * Z / (4 * n * n)) / den
    return max(0.0, c - h), min(1.0, c + h)


def diff_interval(k1: int, n1: int, k2: int, n2: int) -> tuple[float, float, float]:
    """p2 - p1 and Newcombe's hybrid Wilson 95 % interval (two independent proportions)."""
    p1, p2 = k1 / max(n1, 1), k2 / max(n2, 1)
    l1, u1 = wilson(k1, n1)
    l2, u2 = wilson(k2, n2)
    d = p2 - p1
    return d, d - math.sqrt((p2 - l2) ** 2 + (u1 - p1) ** 2), d + math.sqrt((u2 - p2) ** 2 + (p1 - l1) ** 2)


def mcnemar(b: int, c: int) -> float:
    """Exact two-sided McNemar p-value for ``b`` and ``c`` discordant pairs."""
    n = b + c
    if n == 0:
        return 1.0
    k = min(b, c)
    return min(1.0, 2 * sum(math.comb(n, i) for i in range(k + 1)) / 2**n)


def run(argv: list[str], out: Path) -> dict:
    env = dict(os.environ, PYTHONPATH=str(ROOT), MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"))
    load0 = [round(x, 2) for x in os.getloadavg()]
    ru0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    cmd = [sys.executable, "-m", "simgrasp", *argv, "--report-videos", "0", "--no-progress", "--out", str(out)]
    p = subprocess.run(cmd, env=env, cwd=str(ROOT), capture_output=True, text=True)
    if p.returncode not in (0, 1):
        raise SystemExit(f"{' '.join(argv)} failed:\n{p.stderr[-3000:]}")
    ru1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    from simgrasp.bench.replay import outcome_view

    with open(out / "trials.jsonl") as f:
        full = [json.loads(line) for line in f if line.strip()]
    recs = [slim(r) for r in full]
    # each record's outcome fields (no timings) at every depth, hashed: the two sides' records compared bit for bit
    digests = {
        r["id"]: hashlib.sha256(json.dumps(outcome_view(r), sort_keys=True).encode()).hexdigest()[:16] for r in full
    }
    return {
        "command": "simgrasp " + " ".join(argv),
        "wall_s": round(time.perf_counter() - t0, 1),
        "cpu_s": round((ru1.ru_utime - ru0.ru_utime) + (ru1.ru_stime - ru0.ru_stime), 1),
        "load_before": load0,
        "records": recs,
        "digests": digests,
    }


def slim(r: dict) -> dict:
    """What the analysis reads of a record (no timings, no paths of this machine)."""
    from simgrasp.bench.summary import kind

    keep = ("id", "object", "success", "removed", "n_objects", "attempts", "end_reason")
    out = {k: r[k] for k in keep if k in r}
    if "attempt_log" in r:
        out["attempt_log"] = [
            {"target": a.get("target"), "success": bool(a.get("success")), "kind": kind(a)} for a in r["attempt_log"]
        ]
    else:
        out["kind"] = kind(r)
    return out


def attempts(side: dict, protocol: str) -> list[tuple[str, str, bool]]:
    """(trial id, object, success) per attempt."""
    out = []
    for r in sorted(side["records"], key=lambda r: r["id"]):
        if protocol == "clutter":
            for a in r.get("attempt_log", []):
                out.append((r["id"], str(a.get("target") or "(none)"), bool(a.get("success"))))
        else:
            out.append((r["id"], str(r.get("object")), bool(r.get("success"))))
    return out


def analyse(res: dict) -> dict:
    protocol = res["protocol"]
    off, on = attempts(res["off"], protocol), attempts(res["on"], protocol)
    k0, k1 = sum(s for *_, s in off), sum(s for *_, s in on)
    d, lo, hi = diff_interval(k0, len(off), k1, len(on))
    a = {"off": [k0, len(off)], "on": [k1, len(on)], "diff": [d, lo, hi]}
    if protocol == "single":  # paired by trial id
        s0 = {t: s for t, _, s in off}
        s1 = {t: s for t, _, s in on}
        both = sorted(set(s0) & set(s1))
        b = sum(s0[t] and not s1[t] for t in both)
        c = sum(s1[t] and not s0[t] for t in both)
        a["mcnemar"] = {"pairs": len(both), "off_only": b, "on_only": c, "p": mcnemar(b, c)}
    per: dict[str, list[int]] = defaultdict(lambda: [0, 0, 0, 0])
    for _, o, s in off:
        per[o][0] += s
        per[o][1] += 1
    for _, o, s in on:
        per[o][2] += s
        per[o][3] += 1
    rows = []
    for o in sorted(per):
        s0, n0, s1, n1 = per[o]
        dd, ll, hh = diff_interval(s0, n0, s1, n1)
        rows.append(
            {
                "object": o,
                "off": [s0, n0],
                "on": [s1, n1],
                "diff": [dd, ll, hh],
                "moved": n0 > 0 and n1 > 0 and (ll > 0 or hh < 0),
            }
        )
    a["per_object"] = rows
    if protocol == "clutter":
        for side in ("off", "on"):
            recs = res[side]["records"]
            a[f"removed_{side}"] = [
                sum(int(r.get("removed", 0)) for r in recs),
                sum(int(r.get("n_objects", 0)) for r in recs),
            ]
    a["cpu_per_attempt"] = [res["off"]["cpu_s"] / max(len(off), 1), res["on"]["cpu_s"] / max(len(on), 1)]
    return a


def identical_line(res: dict) -> list[str]:
    """How many records are the same both ways, outcome field by outcome field (runs that kept the digests)."""
    a, b = res["off"].get("digests"), res["on"].get("digests")
    if not a or not b:
        return []
    same = sum(a.get(k) == v for k, v in b.items())
    return [
        f"Records identical both ways (every outcome field at every depth, timings aside): **{same} of {len(b)}**.",
        "",
    ]


def report(res: dict) -> str:
    a = analyse(res)
    pct = lambda k, n: f"{k}/{n} ({100.0 * k / max(n, 1):.1f} %)"  # noqa: E731
    d, lo, hi = a["diff"]
    moved = [r["object"] for r in a["per_object"] if r["moved"]]
    within = lo <= 0 <= hi and not moved
    unit = "attempts" if res["protocol"] == "clutter" else "trials"
    lines = [
        f"# Speed-up `{res['name']}`: {res['what']}",
        "",
        f"Generated by `{res['argv']}` on {res['date']}, commit `{res['commit']}`, machine `{res['machine']}`; "
        f"`python benchmarks/speedups/paired.py {res['name']} --report` regenerates this file from its .json. "
        "Do not edit by hand.",
        "",
        f"Without it: `{res['off']['command']}` (load {res['off']['load_before']} before); with it: "
        f"`{res['on']['command']}` (load {res['on']['load_before']} before). Same seeds, objects and trials.",
        "",
        "| | without | with |",
        "|---|---|---|",
        f"| grasp success ({unit}) | {pct(*a['off'])} | {pct(*a['on'])} |",
    ]
    if "removed_off" in a:
        lines.append(f"| objects removed (declutter) | {pct(*a['removed_off'])} | {pct(*a['removed_on'])} |")
    lines += [
        f"| CPU s (command and workers) | {res['off']['cpu_s']:.0f} | {res['on']['cpu_s']:.0f} "
        f"(ratio {res['on']['cpu_s'] / max(res['off']['cpu_s'], 1e-9):.2f}) |",
        f"| CPU s per {unit[:-1]} | {a['cpu_per_attempt'][0]:.2f} | {a['cpu_per_attempt'][1]:.2f} |",
        f"| wall s | {res['off']['wall_s']:.0f} | {res['on']['wall_s']:.0f} |",
        "",
        *identical_line(res),
        f"Success difference (with - without): {100 * d:+.1f} points, 95 % interval [{100 * lo:+.1f}, {100 * hi:+.1f}] "
        "(Newcombe, hybrid Wilson)"
        + (
            f"; McNemar exact test on the {a['mcnemar']['pairs']} paired trials: {a['mcnemar']['off_only']} succeed "
            f"only without it, {a['mcnemar']['on_only']} only with it, p = {a['mcnemar']['p']:.3f}"
            if "mcnemar" in a
            else "; clutter attempts are not paired once the piles differ, so the two rates are compared as "
            "independent proportions"
        )
        + ".",
        "",
        f"**Verdict: {'within the noise' if within else 'NOT within the noise'}** of this sample"
        + (f" (per-object rates moved beyond their noise: {', '.join(moved)})" if moved else "")
        + f". The interval is {100 * (hi - lo):.0f} points wide: a sample this size can only rule out a change "
        "larger than about half of that.",
        "",
        f"Per object ({'the target of each attempt' if res['protocol'] == 'clutter' else 'the trial object'}):",
        "",
        "| object | without | with | difference (95 % interval) | moved beyond its noise |",
        "|---|---|---|---|---|",
    ]
    for r in a["per_object"]:
        dd, ll, hh = r["diff"]
        lines.append(
            f"| {r['object']} | {r['off'][0]}/{r['off'][1]} | {r['on'][0]}/{r['on'][1]} | "
            f"{100 * dd:+.0f} [{100 * ll:+.0f}, {100 * hh:+.0f}] | {'**yes**' if r['moved'] else 'no'} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("name", choices=sorted(SPEEDUPS))
    ap.add_argument("--episodes", type=int, default=4, help="clutter episodes (default %(default)s)")
    ap.add_argument("--n-objects", type=int, default=None, help="clutter: objects per pile (default: the protocol's)")
    ap.add_argument("--trials", type=int, default=100, help="single trials (default %(default)s)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--set", default=None, help="object set (default: the protocol's)")
    ap.add_argument("--report", action="store_true", help="only regenerate NAME.md from NAME.json")
    a = ap.parse_args(argv)
    js, md = HERE / f"{a.name}.json", HERE / f"{a.name}.md"
    if a.report:
        res = json.loads(js.read_text())
    else:
        protocol, common, off, on, what = SPEEDUPS[a.name]
        size = ["--episodes", str(a.episodes)] if protocol == "clutter" else ["--trials", str(a.trials)]
        if protocol == "clutter" and a.n_objects:
            size += ["--n-objects", str(a.n_objects)]
        base = ["bench", protocol, *common, *size, "--workers", str(a.workers)] + (["--set", a.set] if a.set else [])
        head = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
        res = {
            "name": a.name,
            "what": what,
            "protocol": protocol,
            "argv": "python benchmarks/speedups/paired.py " + " ".join(argv if argv is not None else sys.argv[1:]),
            "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
            "commit": head.stdout.strip(),
            "machine": f"{platform.node()} ({os.cpu_count()} CPUs, {platform.platform()})",
        }
        with tempfile.TemporaryDirectory() as tmp:
            for side, flags in (("off", off), ("on", on)):
                res[side] = run(base + flags, Path(tmp) / side)
                print(f"{side}: {res[side]['cpu_s']} CPU s", flush=True)
        js.write_text(json.dumps(res, indent=1) + "\n")
    text = report(res)
    md.write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    raise SystemExit(main())
