"""Per-object ceiling of ycb50: how often the ceiling oracle succeeds on each object.

    python experiments/ycb50/ceiling.py [--run experiments/results/single-oracle]

Reads the committed ceiling-oracle run (``python experiments/bench_results.py
single-oracle --workers 2``: ycb50 x 10 poses, mu 0.4), its geometric twin
(``single-geometric``) when present, and the set's physics screen
(``experiments/ycb50/screen.json``), and writes ``experiments/ycb50/ceiling.md``:
per object its successes, what the physics said about the failures, and how many
candidates the oracle simulated.  Objects the screen found no lifting grasp for
are listed with the reason (they left the set by rule 5 of
``simgrasp/objects/build_ycb50.py``).  Regenerated, never edited by hand.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import Counter, defaultdict
from pathlib import Path
from statistics import median_high

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
from simgrasp.bench.summary import kind as summary_kind  # noqa: E402

RESULTS = ROOT / "experiments" / "results"
SCREEN = ROOT / "experiments" / "ycb50" / "screen.json"
OUT = ROOT / "experiments" / "ycb50" / "ceiling.md"


def per_object(path: Path) -> dict[str, dict]:
    rows: dict[str, dict] = defaultdict(lambda: {"n": 0, "ok": 0, "fail": Counter(), "sim": 0, "cat": None})
    for line in path.read_text().splitlines():
        rec = json.loads(line)
        r = rows[rec["object"]]
        r["n"] += 1
        r["cat"] = rec.get("category")
        kind = summary_kind(rec)
        r["ok"] += kind == "success"
        if kind != "success":
            r["fail"][kind] += 1
        info = rec.get("plan_info") or {}
        r["sim"] += info.get("simulated", 0)
        r.setdefault("tried", Counter()).update(info.get("outcomes") or {})
        r.setdefault("recs", []).append(rec)
    return rows


def shortfall(rows: dict[str, dict], screen: dict, mu: float | None) -> list[str]:
    """Why each object below 10/10 falls short, from the physics of its trials and the set's screen."""
    from simgrasp.objects.library import load_object_set  # lazy: loads the set's cards

    cards = {o.name: o for o in load_object_set("ycb50")}
    out = [
        "",
        "## Below 10/10: what the physics measured",
        "",
        "Per object short of 10/10: its narrowest width W; the candidates the oracle simulated over its 10 "
        "trials and what the physics predicted for them (*not_held*: not lifted; *damage*: strained past "
        "yield); for the grasps executed, the median squeeze at the end of closing, the median compressive "
        "strain against the material's yield strain, and the median rise with the gripper; and the closing "
        f"ratios at which the set's screen found a lifting grasp.  The screen's rule (an object stays when "
        f"some grasp lifts it at any mu in 0.1-0.9) is fixed; the benchmark runs at mu {mu}, so an object "
        "that lifts only at another closing ratio stays in the set and caps this ceiling.",
        "",
        "| object | material | W (mm) | simulated: predicted outcomes | squeeze (N) | strain / yield | rise (mm) | "
        "screen lifted it at mu |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name in sorted(rows):
        r = rows[name]
        if r["ok"] == r["n"]:
            continue
        recs = r["recs"]
        card = cards.get(name)
        mat = card.material if card else None
        ys = getattr(mat, "yield_strain", None)
        # what damage is judged on (the ovalisation; records before issue 31 have only the local strain)
        strain = median_high([float(x.get("max_ovalisation", x.get("max_strain")) or 0.0) for x in recs])
        squeeze = median_high([float((x.get("extra") or {}).get("squeeze_at_close") or 0.0) for x in recs])
        rise = median_high([1000 * float((x.get("extra") or {}).get("max_rise") or 0.0) for x in recs])
        # the width the jaws met (simgrasp.bench.facts), absent from records before 2026-12-21
        met = [1000 * float(x["enclosed_width"]) for x in recs if x.get("enclosed_width") is not None]
        width = f"{median_high(met):.0f}" if met else "-"
        tried = ", ".join(f"{k} {v}" for k, v in r["tried"].most_common())
        sc = (screen.get("objects") or {}).get(name) or {}
        lifted = sorted({t["mu"] for t in sc.get("tries", []) if (t.get("outcomes") or {}).get("success")})
        mat_cell = f"{mat.kind}" + (f" ({mat.name})" if mat and mat.name else "") if mat else "?"
        ratio = f"{strain:.2f} / {ys:.3f}" if ys else f"{strain:.2f} / -"
        out.append(
            f"| {name} | {mat_cell} | {width} | {r['sim']}: {tried} | {squeeze:.1f} | {ratio} | "
            f"{rise:.1f} | {', '.join(f'{m:g}' for m in lifted) or 'none'} |"
        )
    return out


def cause(rec: dict, card) -> str:
    """A failed trial's physical cause, in words, from its record (the executor's fields, simgrasp.cell.rules)."""
    ex = rec.get("extra") or {}
    g = rec.get("grasp") or {}
    st = rec.get("status")
    mat = card.material if card else None
    squeeze = float(ex.get("squeeze_at_close") or 0.0)
    wc = 1000 * float(g.get("width_close") or 0.0)
    met = rec.get("enclosed_width")  # the width the jaws met (simgrasp.bench.facts)
    w = "-" if met is None else f"{1000 * float(met):.0f}"
    rise = 1000 * float(ex.get("com_max_rise", ex.get("max_rise")) or 0.0)
    if st == "damage":
        ov, ys = float(rec.get("max_ovalisation") or 0.0), getattr(mat, "yield_strain", None)
        if ys and ov > ys:
            return f"ovalised {ov:.2f} across the jaws, past its yield strain {ys:.3f}"
        return (
            f"a pinch of a wall that yields when flattened (indentation {float(rec.get('max_indentation') or 0):.2f})"
        )
    final, first = 1000 * float(rec.get("final_width") or 0.0), 1000 * float(ex.get("contact_width") or 0.0)
    if st == "slip" and first and abs(final - wc) < 0.5:
        return (
            f"the jaws reached w_c = {wc:.1f} mm (both fingers first touched at {first:.1f} mm, peak squeeze "
            f"{float(rec.get('peak_squeeze_force') or 0):.0f} N): at its target the position servo squeezes no more, "
            f"so the w_c floor let it turn out of the grip (centre of mass up {rise:.0f} mm)"
        )
    if st == "slip":
        return (
            f"gripped ({squeeze:.1f} N at the end of closing) but its centre of mass rose only {rise:.0f} mm "
            f"(tilt {float(ex.get('tilt_deg') or 0):.0f} deg): it turned or slid in the fingers"
        )
    if st == "drop":
        return f"rose {rise:.0f} mm with the hand, then left the fingers"
    if st in ("miss", "collision"):
        if squeeze <= 0.0:
            return f"never squeezed: the jaws closed to w_c = {wc:.1f} mm without gripping it (W {w} mm)"
        return f"squeezed {squeeze:.1f} N but not lifted ({st})"
    return str(rec.get("error") or st)


def failures(rows: dict[str, dict]) -> list[str]:
    """Every failed trial with its physical cause (what remains of the ceiling, trial by trial)."""
    from simgrasp.objects.library import load_object_set  # lazy: loads the set's cards

    cards = {o.name: o for o in load_object_set("ycb50")}
    out = [
        "",
        "## Each failure and its physical cause",
        "",
        "| trial | status | cause (from the record) |",
        "|---|---|---|",
    ]
    for name in sorted(rows):
        for rec in rows[name]["recs"]:
            if summary_kind(rec) != "success":
                out.append(f"| {rec.get('id')} | {rec.get('status')} | {cause(rec, cards.get(name))} |")
    return out


def clutter_section(run: Path) -> list[str]:
    """The clutter ceiling: rates, and what the verification knew before each failed attempt."""
    eps = [json.loads(x) for x in (run / "trials.jsonl").read_text().splitlines() if x.strip()]
    tot = json.loads((run / "summary.json").read_text())["total"]  # the run's own summary (bench report)
    att = [a for e in eps for a in e.get("attempt_log", [])]
    verified = [a for a in att if ((a.get("plan_info") or {}).get("verified_success") or 0) > 0]
    unverified = [a for a in att if a not in verified]
    ends = tot["end_reasons"]
    left: Counter = Counter()
    for e in eps:
        left.update(e.get("remaining") or [])
    cfg = json.loads((run / "config.json").read_text())
    pct = lambda a, b: f"{a}/{b} ({100 * a / max(b, 1):.1f} %)"  # noqa: E731
    lines = [
        "",
        f"## Clutter ceiling (`{run.resolve().relative_to(ROOT) if run.resolve().is_relative_to(ROOT) else run}`, {len(eps)} episodes)",
        "",
        f"Command: `{cfg['provenance']['command']}` ({cfg['provenance'].get('date', '?')[:16]} UTC).  "
        f"Grasp success {pct(tot['successes'], tot['attempts'])}; declutter {pct(tot['removed'], tot['n_objects'])} "
        f"of the objects drawn, {pct(tot['removed'], tot['n_start'])} of those in the workspace once the pile "
        f"settled (VGN's rate).  Episode ends: " + ", ".join(f"{k} {v}" for k, v in sorted(ends.items())) + ".",
        "",
        "Every attempt is searched first.  When the search verified a lifting grasp, the protocol executed "
        f"it: {pct(sum(a['status'] == 'success' for a in verified), len(verified))} of those attempts "
        f"succeeded.  When it verified none, the ceiling declined and the episode ended as nothing graspable "
        f"({tot.get('declined', 0)} declined attempts; the run's report gives the grasp success both with "
        "them left out and with each counted as a failure)."
        + (
            f"  {len(unverified)} attempts were executed without a verified grasp, "
            f"{sum(a['status'] == 'success' for a in unverified)} of them successful: the last object of an "
            "episode, which the ceiling treated as a single-object trial (its best failing candidate executed) "
            "until it was told the episode's history; a run made since declines those too."
            if unverified
            else ""
        )
        + "  The grasp success rate above counts, as VGN's does, every attempt executed.",
        "",
        "Objects left on the table when the episodes ended (how many episodes): "
        + (", ".join(f"{k} {v}" for k, v in left.most_common()) or "none")
        + ".",
        "",
    ]
    fails = Counter((a.get("target") or "?", a["status"]) for a in unverified if a["status"] != "success")
    if fails:
        lines += [
            "| object aimed at | failed attempts without a verified grasp | predicted outcomes of every candidate those searches simulated (all objects) |",
            "|---|---|---|",
        ]
        pred: dict[str, Counter] = defaultdict(Counter)
        for a in unverified:
            pred[a.get("target") or "?"].update((a.get("plan_info") or {}).get("outcomes") or {})
        per: Counter = Counter()
        for (t, _), v in fails.items():
            per[t] += v
        for t, v in per.most_common():
            lines.append(f"| {t} | {v} | " + ", ".join(f"{k} {n}" for k, n in pred[t].most_common()) + " |")
    return lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--run", default=str(RESULTS / "single-oracle"))
    ap.add_argument("--geometric", default=str(RESULTS / "single-geometric"))
    ap.add_argument(
        "--clutter",
        default=str(RESULTS / "clutter-oracle"),
        help="the clutter ceiling run (its section is left out when the run is absent)",
    )
    args = ap.parse_args(argv)
    run = Path(args.run)
    trials = run / "trials.jsonl"
    if not trials.is_file():
        raise SystemExit(f"ceiling: error: no {trials} (run python experiments/bench_results.py single-oracle)")
    cfg = json.loads((run / "config.json").read_text())
    rows = per_object(trials)
    geo_path = Path(args.geometric) / "trials.jsonl"
    geo = per_object(geo_path) if geo_path.is_file() else {}
    n = sum(r["n"] for r in rows.values())
    ok = sum(r["ok"] for r in rows.values())
    prov = cfg["provenance"]
    lines = [
        "# ycb50: per-object ceiling",
        "",
        f"_Generated by `python experiments/ycb50/ceiling.py` from `{run.relative_to(ROOT)}` "
        f"(commit `{str(prov.get('git_commit'))[:12]}`, {prov.get('date', '?')[:16]} UTC, this project's 2-core "
        f"CPU box); do not edit by hand._",
        "",
        f"The ceiling oracle (`--policy oracle`: candidates tried in a copy of the physics state, the best "
        f"verified one executed) on ycb50 x 10 seeded poses at mu {cfg['run'].get('mu')}: "
        f"**{ok}/{n} ({100 * ok / max(n, 1):.1f} %)**.  *geometric*: the geometric oracle on the same "
        f"trials (`single-geometric`), which never tries a grasp.  *failures*: what the physics recorded for "
        f"the executed grasp of each failed trial, in the run report's words (damage: ovalised past yield, or a "
        f"pinch creased a wall that yields when flattened; slip: both jaws held it at the end of closing, yet its "
        f"centre of mass did not rise 10 cm between the fingers; drop: it rose with the hand, then left the "
        f"fingers; miss: neither).  *simulated*: candidates the oracle tried per trial (mean).",
        "",
        "| object | category | ceiling | geometric | failures | simulated |",
        "|---|---|---|---|---|---|",
    ]
    for name in sorted(rows):
        r = rows[name]
        g = geo.get(name)
        fails = ", ".join(f"{k} {v}" for k, v in r["fail"].most_common()) or ""
        geo_cell = f"{g['ok']}/{g['n']}" if g else ""
        lines.append(
            f"| {name} | {r['cat']} | {r['ok']}/{r['n']} | {geo_cell} | {fails} | {r['sim'] / max(r['n'], 1):.1f} |"
        )
    screen = json.loads(SCREEN.read_text()) if SCREEN.is_file() else {}
    lines += shortfall(rows, screen, cfg["run"].get("mu"))
    lines += failures(rows)
    if screen:
        gone = {k: v for k, v in screen["objects"].items() if not v["lifted"]}
        lines += ["", f"## Left out because no grasp lifts them (rule 5, `{screen['command']}`)", ""]
        lines += [f"- {k}: {v['reason']}" for k, v in sorted(gone.items())] or ["- none"]
    if (Path(args.clutter) / "trials.jsonl").is_file():
        lines += clutter_section(Path(args.clutter))
    OUT.write_text("\n".join(lines) + "\n")
    print(f"wrote {OUT}: {ok}/{n}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
