"""Clutter removal (paper 8.2, in the VGN / GIGA protocol's form): one episode = one trial.

An episode draws ``n_objects`` (15) objects from the set, dumps them from a
box onto the workspace and then, repeatedly: observe, execute the policy's
best grasp, take a lifted object out of the scene (and any object pushed out
of the workspace).  It ends when the workspace is clear, the policy finds no
grasp, after ``max_consecutive_failures`` (3) failed grasps in a row, or after
``attempts_factor * n_objects`` (2 x 15) attempts.  ``--protocol`` picks a
preset of these settings and of the scene and workspace
(:mod:`simgrasp.bench.protocols.clutter_presets`: ``edinet``, the default,
as above; ``vgn-pile`` and ``vgn-packed``, VGN's 5 objects in 30 cm, 2
failures in a row).  The ceiling oracle may decline an attempt no candidate
verified: the episode ends as ``nothing_graspable`` and the episode's record
keeps it under ``declined``.

Grasp success rate = successes / attempts; declutter rate = objects removed by
successful grasps / objects drawn, and beside it VGN / GIGA's: removed / objects in the
workspace once the dumped pile has settled (the dump can throw objects out, which no
policy can then clear).  An attempt is every grasp the policy
returned and the cell executed (IK failures included: the policy chose it).
``damage`` counts attempts in which the cell saw any object damaged (a
deformable strained past yield or a brittle one cracked, which includes one
crushed under the pile itself); ``damage_touched``
only those in which the damaged object was the target or touched by the hand.
"""

from __future__ import annotations

import argparse
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from simgrasp.bench import paper, plots
from simgrasp.bench.ceiling_ref import ceiling_lines
from simgrasp.bench.common import WorkerContext, attempt, context, guarded
from simgrasp.bench.config import ProtocolParams, RunConfig, TrialContext
from simgrasp.bench.film_states import recorded
from simgrasp.bench.protocols import clutter_presets as presets
from simgrasp.bench.protocols.base import Protocol, one_mu
from simgrasp.bench.sections import header, pct, result, set_label, setting
from simgrasp.bench.summary import all_errors, count, error_summary, rate, wilson
from simgrasp.bench.width_stats import run_width_correlation
from simgrasp.errors import SimgraspError, SimulationError
from simgrasp.limits import DEFAULT_EPISODE_TIMEOUT_S, check_count
from simgrasp.policies.registry import PolicySpec
from simgrasp.runner import TrialSpec, derive_seed


@dataclass(frozen=True, kw_only=True)
class Params(ProtocolParams):
    """config.json ``run``: ``mu``, ``episodes`` of ``n_objects``, the end rules, ``suppress_failed``, ``sleep``."""

    mu: float
    episodes: int
    n_objects: int
    max_consecutive_failures: int
    attempts_factor: int
    #: ``--suppress-failed``; recorded only when on, so older configs stay as they were.
    suppress_failed: bool = False
    #: ``--sleep`` (MuJoCo island sleeping once the pile settled; the command's default since issue 34);
    #: recorded only when on, so a config without the key is a run made without it, and reads back so.
    sleep: bool = False
    #: ``--protocol`` (:mod:`simgrasp.bench.protocols.clutter_presets`): None is ``edinet``, the settings of
    #: every clutter run made before the presets (so their configs stay as they were).
    preset: str | None = None
    #: The preset's scene rule ("pile", "packed"; None: our dump) and workspace side (m; None: the cell's).
    scene: str | None = None
    workspace: float | None = None
    #: ``--carrier`` (None: the arm).
    carrier: str | None = None

    @property
    def preset_name(self) -> str:
        return self.preset or presets.DEFAULT_PRESET

    def worker(self) -> dict[str, Any]:
        return {"mu": self.mu, "suppress_failed": self.suppress_failed, "sleep": self.sleep}


def specs(run: RunConfig, ctx: TrialContext) -> list[TrialSpec]:
    cp = run.params
    if not isinstance(cp, Params):
        raise SimgraspError(f"the {run.protocol} run config has no 'episodes'")
    params, n_objects = ctx.to_dict(), cp.n_objects
    out = []
    for e in range(cp.episodes):
        seed = derive_seed(run.seed, "clutter", e)
        out.append(
            TrialSpec(
                f"ep{e:03d}",
                seed,
                {
                    "context": params,
                    "episode": e,
                    "n_objects": n_objects,
                    "object_names": list(run.object_names),
                    "max_consecutive_failures": cp.max_consecutive_failures,
                    "max_attempts": cp.attempts_factor * n_objects,
                    # a preset's scene rule and workspace, only when it has them (the default's specs as they were)
                    **({"scene": cp.scene} if cp.scene else {}),
                    **({"workspace": cp.workspace} if cp.workspace else {}),
                    # and the carrier, only when it is not the arm
                    **({"carrier": cp.carrier} if cp.carrier else {}),
                },
            )
        )
    return out


def draw_objects(names: list[str], n: int, seed: int) -> list[str]:
    """The episode's objects: ``n`` distinct names drawn with the episode seed."""
    rng = np.random.default_rng(derive_seed(seed, "draw"))
    if n > len(names):
        raise ValueError(f"cannot draw {n} distinct objects from a set of {len(names)}")
    return [names[i] for i in sorted(rng.choice(len(names), size=n, replace=False))]


def run_episode(spec: TrialSpec, ctx: WorkerContext | None = None) -> dict[str, Any]:
    """One episode; ``ctx`` replaces the spec's worker context (a replay brings its own)."""
    p = spec.params
    meta = {"episode": p["episode"], "n_objects": p["n_objects"]}
    return guarded(meta, recorded(_episode), spec, ctx)  # recorded: the film's states (bench.film_states)


def _episode(spec: TrialSpec, ctx: WorkerContext | None = None) -> dict[str, Any]:
    # lazy: the scene modules load MuJoCo, trimesh and scipy; `simgrasp --help` loads this module
    from simgrasp.bench.world import clear_after_grasp, clutter_scene

    p = spec.params
    ctx = ctx or context(p["context"])
    if sorted(ctx.objects) != p["object_names"]:
        raise SimgraspError(
            f"the object set {p['context']['objects']} changed since this run started; start a new run (--out)"
        )
    names = draw_objects(p["object_names"], p["n_objects"], spec.seed)
    cell, dump = clutter_scene(
        ctx,
        [ctx.objects[n] for n in names],
        derive_seed(spec.seed, "dump"),
        p.get("scene"),
        p.get("workspace"),
        p.get("carrier") or presets.DEFAULT_CARRIER,
    )
    remaining = [n for n in names if n in set(dump["in_workspace"])]
    left = [n for n in names if n not in remaining]
    log: list[dict[str, Any]] = []
    failure: dict[str, Any] = {}
    declined: dict[str, Any] | None = None
    consecutive = 0
    end = None
    counts = dict(
        successes=0,
        removed=0,
        collisions=0,
        drops=0,
        damage=0,
        damage_touched=0,
        ik_failures=0,
        sim_errors=0,
        policy_errors=0,
    )
    while end is None:
        if not remaining:
            end = "cleared"
            break
        if len(log) >= p["max_attempts"]:
            end = "max_attempts"
            break
        k = len(log)
        a = attempt(
            ctx,
            cell,
            None,
            derive_seed(spec.seed, "attempt", k),
            f"{spec.id}-a{k:02d}",
            calib_seed=spec.seed,
            history=log,
        )
        if a.no_grasp:
            rec = a.to_record()
            if (rec.get("plan_info") or {}).get("declined"):
                # the ceiling oracle's search verified nothing (simgrasp.policies.ceiling): kept, not an attempt
                declined = {"attempt": k, **rec}
                end = "nothing_graspable"
            else:
                end = "no_grasp"
            break
        rec = a.to_record()
        if a.outcome is None:
            # The policy failed, or returned only invalid grasps: not an attempt (nothing was executed);
            # it would most likely fail again.
            counts["policy_errors"] += a.policy_error is not None
            failure = {
                k: rec[k]
                for k in ("status", "policy_error", "invalid_grasp", "error", "traceback", "invalid_grasps")
                if k in rec
            }
            end = rec["status"]
            break
        o = a.outcome
        rec["attempt"] = k
        counts["successes"] += bool(o.success)
        counts["collisions"] += bool(o.collision)
        counts["drops"] += bool(o.drop)
        counts["damage"] += bool(o.damage)
        # The cell flags any damaged object, including one crushed by the pile's own
        # weight; this counts only damage to an object the hand touched.
        touched = set(o.extra.get("touched") or []) | {o.target}
        rec["damage_touched"] = bool(set(o.extra.get("damaged") or []) & touched)
        counts["damage_touched"] += rec["damage_touched"]
        counts["ik_failures"] += bool(o.ik_failure)
        counts["sim_errors"] += bool(o.sim_error)
        if o.sim_error:
            log.append(rec)
            end = "sim_error"  # the scene is no longer trustworthy
            break
        # What leaves the pile: whatever the gripper holds up (counted as removed only when
        # the grasp succeeded: a crushed or wrong object is out of the pile but not cleared),
        # and whatever was pushed out of the workspace.
        try:
            gone = clear_after_grasp(cell, remaining, o.target if o.success else None)
        except SimulationError as exc:
            rec["error"] = f"after the grasp: {exc}"
            rec["sim_error"] = True
            counts["sim_errors"] += 1
            log.append(rec)
            end = "sim_error"
            break
        for n in gone:
            remaining.remove(n)
        if o.success:
            counts["removed"] += len(gone)
        pushed = [n for n in remaining if not cell.in_workspace(n)]
        for n in pushed:
            cell.remove_object(n)
            remaining.remove(n)
            left.append(n)
        rec["removed_objects"] = gone
        rec["pushed_out"] = pushed
        log.append(rec)
        consecutive = 0 if o.success else consecutive + 1
        if consecutive >= p["max_consecutive_failures"]:
            end = "consecutive_failures"
    return {
        "objects": names,
        "n_objects": len(names),
        "dump": {k: v for k, v in dump.items() if k not in ("in_workspace", "wall_time")},
        "dump_wall_time": dump.get("wall_time"),
        "left_workspace": len(left),
        "left_workspace_objects": left,
        "attempts": len(log),
        "end_reason": end,
        "remaining": remaining,
        "attempt_log": log,
        "cleared": not remaining,
        **counts,
        **failure,
        **({"declined": declined} if declined is not None else {}),
    }


EPISODE_KEYS = (
    "attempts",
    "successes",
    "removed",
    "collisions",
    "drops",
    "damage",
    "damage_touched",
    "ik_failures",
    "sim_errors",
    "policy_errors",
    "left_workspace",
    "n_start",
    "first_attempts",
    "first_successes",
    "vgn_recorded",
    "vgn_successes",
    "declined",
)
#: The keys of :data:`EPISODE_KEYS` an episode row derives from the record (not counts the episode kept).
DERIVED_KEYS = frozenset({"n_start", "first_attempts", "first_successes", "vgn_recorded", "vgn_successes", "declined"})


def vgn_success(a: dict) -> bool | None:
    """VGN's success rule for one attempt record (``extra["vgn_success"]``, the executor's reading of VGN's
    ``check_success``: after the lift the fingers touch an object and the gap is over 10 % of the stroke).
    An attempt refused before any motion (a grasp outside the workspace or out of the arm's reach: an IK
    failure or an error, and no execution record) grasped nothing: a failure by VGN's rule as by ours, so
    both rates share one denominator.  None where an executed attempt's record has no reading (attempts
    made before the executor recorded it)."""
    extra = a.get("extra") or {}
    v = extra.get("vgn_success")
    if v is None and not extra and (a.get("ik_failure") or a.get("error")):
        return False
    return None if v is None else bool(v)


def first_n(ep: dict) -> tuple[int, int]:
    """(attempts, successes) among the first ``n_objects`` attempts of an episode: the paper's count (281/300
    in 20 experiments of 15 objects is one attempt per object)."""
    log = list(ep.get("attempt_log") or [])[: int(ep.get("n_objects", 0))]
    return len(log), sum(bool(a.get("success")) for a in log)


def objects_at_start(ep: dict) -> int:
    """Objects in the workspace when the dumped pile has settled (VGN / GIGA's "objects at the start").

    An episode's ``left_workspace`` counts the objects the dump threw out and those pushed out
    later (each attempt's ``pushed_out``); only the former are missing at the start.
    """
    pushed = sum(len(a.get("pushed_out") or []) for a in ep.get("attempt_log", []))
    return int(ep.get("n_objects", 0)) - (int(ep.get("left_workspace", 0)) - pushed)


def episode_row(ep: dict) -> dict:
    """One clutter episode's line of the summary, from its record."""
    # the episode's own counts; the others are derived from its attempts below
    row: dict[str, Any] = {k: int(ep.get(k, 0)) for k in EPISODE_KEYS if k not in DERIVED_KEYS}
    row["n_start"] = objects_at_start(ep)
    row["first_attempts"], row["first_successes"] = first_n(ep)
    vgn = [vgn_success(a) for a in ep.get("attempt_log") or []]
    row["vgn_recorded"] = sum(v is not None for v in vgn)
    row["vgn_successes"] = sum(bool(v) for v in vgn)
    row["declined"] = int(bool(ep.get("declined")))
    row["id"] = ep["id"]
    row["n_objects"] = int(ep.get("n_objects", 0))
    row["end_reason"] = ep.get("end_reason") or ("crash" if ep.get("crash") else "unknown")
    row["grasp_success_rate"] = rate(row["successes"], row["attempts"])
    row["declutter_rate"] = rate(row["removed"], row["n_objects"])
    row["declutter_rate_start"] = rate(row["removed"], row["n_start"])
    return row


def summarize(records: list[dict], config: RunConfig) -> dict:
    """Clutter removal: per episode and overall.

    GSR = successes / attempts; DR = removed / objects drawn (``declutter_rate``, ours) and removed /
    objects in the workspace once the pile settled (``declutter_rate_start``, VGN / GIGA's).
    """
    assert isinstance(config.params, Params)
    rows, tot = totals(records)
    attempts = [a for r in records for a in r.get("attempt_log", [])]
    return {
        "protocol": "clutter",
        "policy": config.policy.name,
        "width": config.width,
        "mu": config.params.mu,
        "total": tot,
        "attempts": count(attempts),
        "width_correlation": run_width_correlation(attempts, config, object_key="object_measured"),
        "episodes": rows,
        "errors": error_summary(records),
    }


def totals(records: list[dict]) -> tuple[list[dict], dict]:
    """(each episode's row, the run's totals and rates) of clutter episode records: the counts of
    :func:`summarize` and of the results page (experiments/readme_results.py), from outcome fields only."""
    rows = [episode_row(r) for r in records]
    tot: dict[str, Any] = {k: sum(r[k] for r in rows) for k in EPISODE_KEYS}
    tot["episodes"] = len(rows)
    tot["n_objects"] = sum(r["n_objects"] for r in rows)
    tot["grasp_success_rate"] = rate(tot["successes"], tot["attempts"])
    tot["declutter_rate"] = rate(tot["removed"], tot["n_objects"])
    tot["declutter_rate_start"] = rate(tot["removed"], tot["n_start"])
    tot["first_success_rate"] = rate(tot["first_successes"], tot["first_attempts"])
    # the ceiling's declined attempts (none executed) counted as failed attempts: the other way to count them
    tot["grasp_success_rate_declines_failed"] = rate(tot["successes"], tot["attempts"] + tot["declined"])
    # VGN / GIGA: DR = the successful grasps (one object each) / the objects in the workspace at the start
    tot["vgn_declutter_rate"] = rate(tot["successes"], tot["n_start"])
    tot["vgn_not_recorded"] = tot["attempts"] - tot["vgn_recorded"]
    tot["vgn_grasp_success_rate"] = rate(tot["vgn_successes"], tot["vgn_recorded"])
    ends: dict[str, int] = defaultdict(int)
    for r in rows:
        ends[r["end_reason"]] += 1
    tot["end_reasons"] = dict(sorted(ends.items()))
    return rows, tot


def _damage_rule(run: dict) -> str:
    """What "damage" meant for this run: run configs before the strain-based physics have no grasp force."""
    if run.get("grasp_force") is None:
        return (
            "some fragile object's squeeze (1750 N/m x (W - w_c), the cell's physics before the grasp force "
            "and deformable objects) went over its limit"
        )
    return "some object was damaged (a deformable strained past yield, or a brittle one cracked)"


def report(run_dir: Path, cfg: dict, s: dict, records: list[dict]) -> list[str]:
    """The section: table 6's shape, the ceiling, overall counts and rates, per episode."""
    run = cfg["run"]
    t = s["total"]
    adaptive = run["width"] == "adaptive"
    cell, text = result(t["successes"], t["attempts"], s, "grasp success ")
    if not all_errors(s):
        text += (
            f", declutter {pct(t['removed'], t['n_objects'])} % of the objects drawn, "
            f"{pct(t['removed'], t['n_start'])} % of those at the start"
        )
    preset = presets.get(run.get("preset"))
    lines = header(f"Clutter removal: {setting(run)}", cfg)
    lines += protocol_lines(run, preset)
    if preset.scene is None:
        lines += [
            f"## Table 6 (shape of the paper's): {set_label(run)} in clutter",
            "",
            "| Authors | Accuracy (%) | Adaptive grasping width | Where |",
            "|---|---|---|---|",
        ]
        lines += [
            f"| {a} | {v:g} | {'YES' if ad else 'NO'} | real robot (paper, table 6) |" for a, v, ad in paper.TABLE6
        ]
        lines += [
            f"| **simgrasp: {setting(run)}** | {cell} | {'YES' if adaptive else 'NO'} | simulation (this run) |",
            "",
        ]
        lines += paper_count_lines(t, int(run["n_objects"]))
    else:
        lines += vgn_lines(t)
    lines += success_rule_lines(t)
    lines += ceiling_lines_both_ways(t)
    lines += ceiling_lines(run, text)
    lines += [
        "## Overall",
        "",
        "| episodes | objects drawn | at the start | attempts | successes | grasp success (%) | removed | "
        "declutter, of drawn (%) | declutter, of start (%) | "
        "collisions | drops | damage (any / touched) | IK failures | sim errors | left workspace |",
        "|" + "---|" * 15,
        f"| {t['episodes']} | {t['n_objects']} | {t['n_start']} | {t['attempts']} | {t['successes']} | "
        f"{pct(t['successes'], t['attempts'])} | {t['removed']} | {pct(t['removed'], t['n_objects'])} | "
        f"{pct(t['removed'], t['n_start'])} | "
        f"{t['collisions']} | {t['drops']} | {t['damage']} / {t.get('damage_touched', 'n/a')} | {t['ik_failures']} | "
        f"{t['sim_errors']} | {t['left_workspace']} |",
        "",
        "Declutter *of drawn*: objects removed / the objects drawn for the episode (ours); *of start*: removed / "
        "the objects still in the workspace once the dumped pile settled (VGN / GIGA's rate: the dump can throw "
        "objects out, which no policy can clear). "
        f"Damage *any*: attempts in which {_damage_rule(run)}, which includes one crushed "
        "under the pile's own weight; *touched*: the damaged object was the target or touched by the hand. "
        "Left workspace: objects that left it in the dump or were pushed out.",
        "",
        "Episodes ended by: " + ", ".join(f"{k} {v}" for k, v in t["end_reasons"].items()) + ".",
        "",
    ]
    plots.clutter_episodes(s, run_dir / "plots" / "clutter_episodes.png", f"Clutter: {setting(run)}")
    lines += [
        "## Per episode",
        "",
        "![episodes](plots/clutter_episodes.png)",
        "",
        "| episode | objects | at the start | attempts | successes | grasp success (%) | removed | "
        "declutter, of drawn (%) | declutter, of start (%) | collisions | "
        "drops | damage (any / touched) | left workspace | end |",
        "|" + "---|" * 14,
    ]
    for r in s["episodes"]:
        lines.append(
            f"| {r['id']} | {r['n_objects']} | {r['n_start']} | {r['attempts']} | {r['successes']} | "
            f"{pct(r['successes'], r['attempts'])} | {r['removed']} | {pct(r['removed'], r['n_objects'])} | "
            f"{pct(r['removed'], r['n_start'])} | "
            f"{r['collisions']} | {r['drops']} | {r['damage']} / {r.get('damage_touched', 'n/a')} | "
            f"{r['left_workspace']} | {r['end_reason']} |"
        )
    return lines + [""]


def _interval(k: int, n: int) -> str:
    lo, hi = wilson(k, n)
    return "" if lo is None or hi is None else f" [{100 * lo:.1f}, {100 * hi:.1f}]"


def figure(k: int, n: int) -> str:
    """``k/n (p %) [lo, hi]``: a rate with its 95 % Wilson interval (:func:`simgrasp.bench.summary.wilson`)."""
    return f"{k}/{n} ({pct(k, n)} %){_interval(k, n)}"


def protocol_lines(run: dict, preset: presets.Preset) -> list[str]:
    """The header's protocol paragraph: the preset, what it copies, the carrier, what stays ours."""
    carrier = run.get("carrier") or presets.DEFAULT_CARRIER
    out = [
        f"Protocol **{preset.name}** (`--protocol {preset.name}`): {preset.source}. "
        f"{run['episodes']} episodes of {run['n_objects']} objects; an episode ends when the workspace is clear, "
        f"the policy finds no grasp, after {run['max_consecutive_failures']} failed attempts in a row or after "
        f"{run['attempts_factor']} x {run['n_objects']} attempts. "
        f"Workspace {100 * (preset.workspace or 0.45):.0f} cm square; carrier `{carrier}` "
        f"(`--carrier {carrier}`): {presets.CARRIER_WORDS[carrier]}.",
        "",
    ]
    if preset.scene is not None:
        out += [
            "What this preset copies of VGN, and what it does not: VGN's scenes (5 objects; a pile dropped "
            "one by one into a box that is then removed, or objects stood upright where they touch nothing), its "
            "30 cm workspace with objects outside it removed, its 2-failures-in-a-row stop, and its GSR and DR. "
            "The camera and the grasp are ours: one fixed top-down RGB-D camera and planar top-down grasps, "
            "not VGN's TSDF fused from several views and its 6-DoF grasps. The object pool is this run's set "
            f"(`{run['objects']}`), not VGN's: VGN's pile and packed objects are mesh files of its data download, "
            "not shape rules that could be regenerated, and no 0.7-1.0 scale is applied to ours "
            "(docs/protocols.md).",
            "",
        ]
    return out


def paper_count_lines(t: dict, n_objects: int) -> list[str]:
    """The edinet preset's two figures, each with its definition."""
    made, full = t.get("first_attempts", 0), t["episodes"] * n_objects
    short = (
        f" (the paper made all {t['episodes']} x {n_objects} = {full}; here {made}: episodes ended before attempt {n_objects})"
        if made < full
        else ""
    )
    return [
        f"Two counts of the same attempts. **Per attempt**: successes / every attempt, "
        f"{figure(t['successes'], t['attempts'])}. **As the paper counts** (281/300 in 20 experiments of 15 "
        f"objects, one attempt per object): successes / attempts among the first {n_objects} attempts of each "
        f"episode, {figure(t.get('first_successes', 0), made)}{short}. Brackets: 95 % Wilson intervals.",
        "",
    ]


def vgn_lines(t: dict) -> list[str]:
    """A VGN preset's figures by VGN's definitions."""
    return [
        "## By VGN / GIGA's definitions",
        "",
        f"* GSR = successes / attempts: {figure(t['successes'], t['attempts'])}.",
        f"* DR = objects removed / objects in the workspace at the start (after the scene settled and the "
        f"objects outside the workspace were removed; one object per successful grasp, as VGN sums its labels): "
        f"{figure(t['successes'], t['n_start'])}.",
        "",
        "Published figures of this protocol (VGN's and GIGA's, with their own camera, grasps and objects) are "
        "in docs/results.md, beside this run's, never mixed into it. Brackets: 95 % Wilson intervals.",
        "",
    ]


def success_rule_lines(t: dict) -> list[str]:
    """Our success and VGN's, side by side (VGN's where the records have it)."""
    rec, nrec = t.get("vgn_recorded", 0), t.get("vgn_not_recorded", t["attempts"])
    vgn = (
        f"{figure(t.get('vgn_successes', 0), rec)} of the attempts that recorded it"
        + (f" ({nrec} made before it was recorded: not recorded)" if nrec else "")
        if rec
        else "not recorded (these records were made before the executor recorded it)"
    )
    return [
        f"Success by two rules. **Ours**: the lifted object's lowest point 10 cm up, not damaged, "
        f"{figure(t['successes'], t['attempts'])}. **VGN's** (`check_success`: after the lift the fingers still "
        f"touch an object and the gap is wider than 10 % of the stroke): {vgn}.",
        "",
    ]


def ceiling_lines_both_ways(t: dict) -> list[str]:
    """GSR and DR with and without the ceiling's declined attempts (none when it declined none)."""
    n = int(t.get("declined", 0))
    if not n:
        return []
    s, a = t["successes"], t["attempts"]
    return [
        f"**Declined attempts**: in {n} episode(s) the ceiling oracle verified no candidate and declined to grasp "
        "(the episode ended as *nothing graspable*). Counted both ways: GSR with declining, the declined "
        f"attempts not counted, {figure(s, a)}; without, each counted as the failed attempt it would have "
        f"executed (its best candidate failed in the verification, recorded in `declined`), {figure(s, a + n)}. "
        f"The declutter rate is the same both ways, {figure(t['removed'], t['n_start'])} of the objects at the "
        "start: a declined attempt removes nothing, and where the episode would have gone after the failed "
        "grasp the records cannot say.",
        "",
    ]


def headline(s: dict) -> str:
    t = s["total"]
    return (
        f"clutter: grasp success {t['successes']}/{t['attempts']} "
        f"({100.0 * (t['grasp_success_rate'] or 0):.1f}%), declutter {t['removed']}/{t['n_objects']} "
        f"({100.0 * (t['declutter_rate'] or 0):.1f}%; {100.0 * (t['declutter_rate_start'] or 0):.1f}% of the "
        f"{t['n_start']} at the start)"
    )


def _score(ep: dict[str, Any]) -> tuple[int, int]:
    return int(ep.get("successes", 0)), int(ep.get("attempts", 0))


class Clutter(Protocol):
    name = "clutter"
    help = "clutter removal from dumped piles (paper 8.2, table 6)"
    count_key = "episodes"
    Params = Params
    #: An episode: clutter-edinet-fixed-ycb50 82 s, clutter-geometric 338 s, clutter-oracle ~510 s (the first
    #: 3 episodes of the day-6 run) on the 2-CPU VM, 2026-12.
    trial_seconds = {"network": 82.0, "geometric": 340.0, "ceiling": 510.0}
    timeout_s = DEFAULT_EPISODE_TIMEOUT_S
    trial = staticmethod(run_episode)
    score = staticmethod(_score)

    def add_arguments(self, p: argparse.ArgumentParser) -> None:
        super().add_arguments(p)
        p.add_argument(
            "--protocol",
            dest="preset",
            default=None,
            metavar="NAME",
            help="the clutter protocol as published: edinet (default; the paper's 20 x 15 objects dumped from a box "
            "into the 45 cm workspace), vgn-pile or vgn-packed (VGN / GIGA's 5 objects in a 30 cm workspace, "
            "2 failures in a row end a round); docs/protocols.md",
        )
        p.add_argument(
            "--carrier",
            default=None,
            metavar="NAME",
            help="what carries the hand: arm (default; the Panda arm by IK); floating (the Franka Hand alone on "
            "the dataset generator's free-floating carrier, VGN's: isolates what the arm costs); docs/protocols.md",
        )
        p.add_argument(
            "--episodes",
            type=int,
            default=None,
            help="episodes (default: the protocol's, 20 for edinet, 100 for vgn-*; a larger number on a finished "
            "run adds the episodes it lacks)",
        )
        p.add_argument(
            "--n-objects", type=int, default=None, help="objects per pile (default: the protocol's, 15 or 5)"
        )
        p.add_argument(
            "--suppress-failed",
            action="store_true",
            help="image policies leave out the image region (20 mm around it) of the grasps that failed "
            "since the last success, instead of repeating them (simgrasp.policies.suppress; off by "
            "default)",
        )
        p.add_argument(
            "--sleep",
            action=argparse.BooleanOptionalAction,
            default=True,
            help="MuJoCo island sleeping once the pile has settled: objects at rest are not simulated "
            "until something touches them; faster, outcomes within the noise of a run without it "
            "(benchmarks/speedups/clutter_sleep.md; recorded in config.json; on by default, --no-sleep: off)",
        )

    def check_arguments(self, args: argparse.Namespace) -> None:
        presets.get(args.preset)
        presets.check_carrier(args.carrier)
        check_count(args.episodes, "--episodes")
        check_count(args.n_objects, "--n-objects")
        one_mu(args, self.name)

    def params(self, args: argparse.Namespace, objects: str, names: list[str]) -> tuple[ProtocolParams, list[str], str]:
        if args.n_objects and args.n_objects > len(names):
            raise SimgraspError(f"--n-objects {args.n_objects} is more than the {len(names)} objects in {objects}")
        mu = one_mu(args, self.name)
        preset = presets.get(args.preset)
        carrier = presets.check_carrier(args.carrier)
        n_obj = args.n_objects or min(preset.n_objects, len(names))
        episodes = args.episodes or preset.episodes
        # the default preset adds no words: the commands and run folders of every earlier clutter run
        named = preset.name != presets.DEFAULT_PRESET
        cmd = (["--protocol", preset.name] if named else []) + ["--mu", f"{mu:g}", "--episodes", str(episodes)]
        cmd += ["--n-objects", str(n_obj)]
        tag = (f"{preset.name}-" if named else "") + f"mu{mu:g}-seed{args.seed}-n{episodes}x{n_obj}"
        if carrier != presets.DEFAULT_CARRIER:  # the arm adds no words (every earlier run's command and folder)
            cmd += ["--carrier", carrier]
            tag += f"-{carrier}"
        # --suppress-failed and --sleep are recorded only when on: the configs of runs without them stay as
        # they were
        if args.suppress_failed:
            cmd += ["--suppress-failed"]
            tag += "-suppress"
        if args.sleep:
            cmd += ["--sleep"]
            tag += "-sleep"
        return (
            Params(
                mu=mu,
                episodes=episodes,
                n_objects=n_obj,
                max_consecutive_failures=preset.max_consecutive_failures,
                attempts_factor=preset.attempts_factor,
                suppress_failed=bool(args.suppress_failed),
                sleep=bool(args.sleep),
                preset=preset.name if named else None,
                scene=preset.scene,
                workspace=preset.workspace,
                carrier=None if carrier == presets.DEFAULT_CARRIER else carrier,
            ),
            cmd,
            tag,
        )

    def check_policy(self, params: ProtocolParams, policy: PolicySpec) -> None:
        if isinstance(params, Params) and params.suppress_failed:  # one line, before any run folder
            from simgrasp.policies import registry
            from simgrasp.policies.wrappers import Suppressed

            Suppressed.check(registry.capabilities(policy), policy.name)

    def specs(self, run: RunConfig, ctx: TrialContext) -> list[TrialSpec]:
        return specs(run, ctx)

    def summarize(self, records: list[dict], run: RunConfig) -> dict:
        return summarize(records, run)

    def report(self, run_dir: Path, cfg: dict, summary: dict, records: list[dict]) -> list[str]:
        return report(run_dir, cfg, summary, records)

    def headline(self, summary: dict) -> str:
        return headline(summary)


PROTOCOL: Protocol = Clutter()
