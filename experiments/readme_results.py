"""Regenerate the result blocks of README.md and docs/results.md from the committed reports.

    python experiments/readme_results.py

Reads experiments/rectangle_accuracy.json (written by
``python experiments/rectangle_accuracy.py``) and the summary.json/config.json
of each run in experiments/results/ (written by
``python experiments/bench_results.py NAME ...``), and rewrites the part of
docs/results.md between the ``results:start`` and ``results:end`` markers, and the
``quickstart`` block of both files: README.md's the default run's one table with its
ceiling and a picture, docs/results.md's all its headline tables and its film.  No
figure in those blocks is typed by hand.
"""

from __future__ import annotations

import functools
import hashlib
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from simgrasp.cell.rules import PHYSICS_VERSION  # noqa: E402  (after the checkout is on sys.path)

START, END = "<!-- results:start -->", "<!-- results:end -->"
QS_START, QS_END = "<!-- quickstart:start -->", "<!-- quickstart:end -->"
CP_START, CP_END = "<!-- clutter-protocols:start -->", "<!-- clutter-protocols:end -->"
RESULTS = ROOT / "experiments" / "results"

#: (row label, run name) of the benchmark table, in the order of the paper's sections.  The ceiling
#: oracle is the benchmark's measured upper bound: every table prints it beside the policies.
SINGLE = [
    ("ceiling oracle (physics-verified)", "single-oracle"),
    ("ceiling oracle, force closing (`--close force`)", "single-oracle-force"),
    ("ceiling oracle, another seed (`--seed 1`)", "single-oracle-seed1"),
    ("ceiling oracle, Robotiq 2F-85 hand (`--embodiment robotiq_2f85`)", "single-oracle-robotiq"),
    ("geometric oracle", "single-geometric"),
    ("EDINet-RGBD", "single-edinet-ycb50"),
    ("EDINet-RGBD", "single-edinet"),
    ("EDINet-RGBD, perfect depth", "single-edinet-perfect"),
    ("EDINet-RGBD, fixed width", "single-edinet-fixed-ycb50"),
    ("EDINet-RGBD, fixed width", "single-edinet-fixed"),
    ("EDINet-RGBD, finger check (`--check-fingers`)", "single-edinet-fingers-ycb50"),
    ("GG-CNN-D", "single-ggcnn-ycb50"),
    ("GG-CNN-D, finger check", "single-ggcnn-fingers-ycb50"),
    ("GR-ConvNet-RGBD", "single-grconvnet-ycb50"),
    ("GG-CNN-D", "single-ggcnn"),
    ("GR-ConvNet-RGBD", "single-grconvnet"),
    ("ceiling oracle (physics-verified)", "single-oracle-household50"),
    ("ceiling oracle, force closing (`--close force`)", "single-oracle-household50-force"),
    ("geometric oracle", "single-geometric-household50"),
    ("geometric oracle, fixed width", "single-geometric-fixed-household50"),
    ("example depth heuristic (`examples/my_policy.py`)", "single-depth-blob"),
]
CLUTTER = [
    ("ceiling oracle (physics-verified)", "clutter-oracle"),
    ("ceiling oracle, force closing (`--close force`)", "clutter-oracle-force"),
    ("geometric oracle", "clutter-geometric"),
    ("EDINet-RGBD", "clutter-edinet-ycb50"),
    ("EDINet-RGBD, fixed width", "clutter-edinet-fixed-ycb50"),
    ("EDINet-RGBD, failed grasps suppressed (`--suppress-failed`)", "clutter-edinet-suppress-ycb50"),
    ("EDINet-RGBD, finger check (`--check-fingers`)", "clutter-edinet-fingers-ycb50"),
    ("EDINet-RGBD", "clutter-edinet"),
    ("EDINet-RGBD, fixed width", "clutter-edinet-fixed"),
    ("GG-CNN-D", "clutter-ggcnn-ycb50"),
    ("GG-CNN-D, finger check", "clutter-ggcnn-fingers-ycb50"),
    ("GR-ConvNet-RGBD", "clutter-grconvnet-ycb50"),
    ("GG-CNN-D", "clutter-ggcnn"),
    ("GR-ConvNet-RGBD", "clutter-grconvnet"),
    ("geometric oracle", "clutter-geometric-household50"),
    ("geometric oracle, fixed width", "clutter-geometric-fixed-household50"),
    ("example depth heuristic", "clutter-depth-blob"),
]
MU = [
    ("ceiling oracle", "mu-sweep-oracle"),
    ("ceiling oracle, force closing (`--close force`)", "mu-sweep-oracle-force"),
    ("geometric oracle", "mu-sweep-geometric"),
    ("EDINet-RGBD", "mu-sweep-edinet-ycb50"),
    ("GG-CNN-D", "mu-sweep-ggcnn-ycb50"),
    ("GR-ConvNet-RGBD", "mu-sweep-grconvnet-ycb50"),
    ("EDINet-RGBD", "mu-sweep-edinet"),
    ("GG-CNN-D", "mu-sweep-ggcnn"),
    ("GR-ConvNet-RGBD", "mu-sweep-grconvnet"),
    ("geometric oracle", "mu-sweep-geometric-household50"),
]


#: (row label, run name) of each clutter protocol's table (``--protocol``): our policies and the ceiling oracle.
#: Each run is an entry of experiments/configs/bench.json (its command); one not committed yet is "not run yet".
PROTOCOL_RUNS = {
    "edinet": [
        ("ceiling oracle (physics-verified)", "clutter-oracle"),
        ("EDINet-RGBD", "clutter-edinet-ycb50"),
        ("GG-CNN-D", "clutter-ggcnn-ycb50"),
        ("GR-ConvNet-RGBD", "clutter-grconvnet-ycb50"),
    ],
    "vgn-pile": [
        ("ceiling oracle (physics-verified), arm", "clutter-vgn-pile-oracle"),
        ("EDINet-RGBD, arm", "clutter-vgn-pile-edinet-ycb50"),
        ("GG-CNN-D, arm", "clutter-vgn-pile-ggcnn-ycb50"),
        ("GR-ConvNet-RGBD, arm", "clutter-vgn-pile-grconvnet-ycb50"),
        ("ceiling oracle, floating hand (`--carrier floating`)", "clutter-vgn-pile-floating-oracle"),
        ("EDINet-RGBD, floating hand (`--carrier floating`)", "clutter-vgn-pile-floating-edinet-ycb50"),
    ],
    "vgn-packed": [("ceiling oracle (physics-verified), arm", "clutter-vgn-packed-oracle")],
}

#: Where each clutter protocol as we run it differs from the published one, point by point.
DIFFERENCES = {
    "edinet": [
        "robot: the paper's real robot arm and gripper on 15 of its own 50 household objects; ours a simulated "
        "Panda and Franka Hand on `ycb50` (real YCB scans), with damage counted;",
        "count: the paper's 300 = 20 x 15 is one attempt per object (the first 15 attempts of each episode, our "
        "second column); we also count every attempt (an episode goes on until 3 failures in a row or 2 x 15 "
        "attempts: the paper says only that it grasps until the objects are cleared);",
        "success: the paper defines it no further than the robot picking the object up; ours is the object's "
        "centre of mass 10 cm up, still between both fingers at the end of the hold, not damaged;",
        "scene: 15 objects shaken in a box and dumped (ours: released together over a 32 cm box, which is removed).",
    ],
    "vgn-pile": [
        "objects: VGN's pile objects (mesh files of its data download, scaled 0.8 to 1.0) against our `ycb50` scans "
        "at full size;",
        "sensor: VGN's TSDF fused from several depth views with noise; ours one fixed top-down RGB-D camera;",
        "grasp: VGN's and GIGA's 6-DoF grasps from a floating hand in PyBullet; ours planar top-down grasps, "
        "carried by the Panda arm by IK (its IK failures and housing collisions count) in MuJoCo, or, with "
        "`--carrier floating`, by the Franka Hand alone on a floating carrier as VGN's (it comes from a park out of "
        "view and approaches from above, where VGN places its hand at the pre-grasp);",
        "success: VGN's fingers still touch an object after a 10 cm retreat, with a gap over 10 % of the stroke; "
        "ours the object's centre of mass 10 cm up, between both fingers, not damaged (each record carries both "
        "rules where the executor recorded VGN's);",
        "scene, workspace, stop and counts: the same rules (5 objects, pile dropped one by one into a box that is "
        "removed, 30 cm workspace with objects outside it removed, 2 failures in a row end a round, GSR and DR); the "
        "box's own size is assumed (its walls 2 cm inside the workspace's edge);",
        "rounds: GIGA's 100 rounds; the published counts are not given, so their intervals use the counts the "
        "protocol implies (500 objects = 100 x 5, an upper bound; attempts = DR x 500 / GSR): marked *inferred*.",
    ],
    "vgn-packed": [
        "as vgn-pile, with VGN's packed scene: objects stood upright at random yaws near the centre, at most 12 "
        "placements, one that touches another taken out; VGN draws each placement from its whole pool (with "
        "repeats), ours from the episode's 5 drawn objects, each once.",
    ],
}


def _interval(k: int, n: int) -> str:
    from simgrasp.bench.protocols.clutter import figure

    return figure(k, n)


def _clutter_totals(name: str) -> dict | None:
    """A committed clutter run's totals re-derived from its trials.jsonl (so a run summarized before a figure
    existed -- the paper's first-15 count, VGN's success rule -- has it too); None if it is not committed."""
    from simgrasp.bench.protocols.clutter import totals
    from simgrasp.runner import read_results

    path = RESULTS / name / "trials.jsonl"
    if not path.is_file():
        return None
    recs = sorted(read_results(path).values(), key=lambda r: r["id"])
    return totals(recs)[1]


def _vgn_rule(t: dict) -> str:
    if not t["vgn_recorded"]:
        return "not recorded"
    return _interval(t["vgn_successes"], t["vgn_recorded"]) + (
        f" ({t['vgn_not_recorded']} not recorded)" if t["vgn_not_recorded"] else ""
    )


def _gsr(t: dict) -> str:
    out = _interval(t["successes"], t["attempts"])
    if t.get("declined"):
        out += f"; declines as failures {_interval(t['successes'], t['attempts'] + t['declined'])}"
    return out


def _published_vgn(p) -> str:
    k_dr = round(p.dr / 100 * p.n_objects)
    n_gsr = round(k_dr / (p.gsr / 100))
    return (
        f"| **{p.method}**, published | their own | {p.source} | {p.gsr:.1f} % (*inferred* "
        f"{_interval(k_dr, n_gsr)}) | {p.dr:.1f} % (*inferred* {_interval(k_dr, p.n_objects)}) | - | published | - |"
    )


def clutter_protocols_block() -> str:
    """One table per clutter protocol (``--protocol``): our runs and the ceiling beside the published figures of
    the same protocol, each figure with its 95 % Wilson interval, and where the protocols differ."""
    from simgrasp.bench import published

    configs = json.loads((ROOT / "experiments" / "configs" / "bench.json").read_text())["experiments"]
    out = [
        CP_START,
        "",
        "_Generated by `python experiments/readme_results.py` from the committed runs' trials.jsonl; do not edit "
        "by hand. Brackets: 95 % Wilson intervals (`simgrasp.bench.summary.wilson`). Published figures are the "
        "authors' own, with their own robot, sensor and objects: marked **published**, never mixed into our rows._",
        "",
    ]
    for proto, runs in PROTOCOL_RUNS.items():
        vgn = proto != "edinet"
        out += [f"### `--protocol {proto}`", ""]
        if vgn:
            out += [
                "| policy | set | physics | GSR = successes / attempts | DR = removed / at the start | "
                "success by VGN's rule | date (UTC) | command |",
                "|---|---|---|---|---|---|---|---|",
            ]
        else:
            out += [
                "| policy | set | physics | grasp success, every attempt | as the paper counts: first 15 "
                "attempts | declutter, of the start | success by VGN's rule | date (UTC) | command |",
                "|---|---|---|---|---|---|---|---|---|",
            ]
        for label, name in runs:
            s, c = _load(name)
            cmd = _cmd(name) if name in configs else "not in experiments/configs/bench.json"
            t = _clutter_totals(name) if s is not None else None
            if t is None or c is None:
                out.append(f"| {label} | not run yet |" + " |" * (5 if vgn else 6) + f" {cmd} |")
                continue
            if (c["run"].get("preset") or "edinet") != proto:
                raise SystemExit(f"{name} was run with --protocol {c['run'].get('preset') or 'edinet'}, not {proto}")
            if vgn:
                cells = f"{_gsr(t)} | {_interval(t['successes'], t['n_start'])} | {_vgn_rule(t)}"
            else:
                cells = (
                    f"{_gsr(t)} | {_interval(t['first_successes'], t['first_attempts'])} | "
                    f"{_interval(t['removed'], t['n_start'])} | {_vgn_rule(t)}"
                )
            out.append(f"| {label}{_model(c)} | {_set(c)} | {_physics(c)} | {cells} | {_date(c)} | {cmd} |")
        if proto == "edinet":
            p = published.EDINET_CLUTTER
            out.append(
                f"| **{p.method}**, published | their own | real robot | {_interval(p.successes, p.attempts)} | "
                f"{_interval(p.successes, p.attempts)} (20 x 15) | not published | - | published | - |"
            )
        elif proto == "vgn-pile":
            out += [_published_vgn(p) for p in published.VGN_PILE]
        else:
            out.append(f"| **VGN / GIGA's methods**, published | {published.VGN_PACKED_RANGE} | | | | | | |")
        out += ["", "Where our protocol and the published one differ:", ""]
        out += [f"* {d}" for d in DIFFERENCES[proto]]
        out += [""]
    out += [CP_END]
    return "\n".join(out)


def _load(name: str):
    d = RESULTS / name
    try:
        return json.loads((d / "summary.json").read_text()), json.loads((d / "config.json").read_text())
    except (OSError, ValueError):
        return None, None


def _date(cfg: dict) -> str:
    return cfg["provenance"].get("date", "?")[:16]


def _cmd(name: str) -> str:
    return f"`python experiments/bench_results.py {name} --workers 2`"


def _depth(cfg: dict) -> str:
    """The depth the policy saw (run configs before issue 18 have no sensor model: perfect depth)."""
    sensor = cfg["run"].get("sensor")
    return "perfect" if not sensor or sensor["depth_noise"] == "none" else sensor["depth_noise"]


def _set(cfg: dict) -> str:
    return str(cfg["run"].get("objects", "?"))


def _physics(cfg: dict) -> str:
    """Which grasp physics a run was made with: run configs before issue 11 have no grasp force; an image
    policy's run config without ``grasp_depth`` grasped 20 mm below the seen top (simgrasp.grasp.world); a
    ``--check-fingers`` run config without ``clearance`` checked the fingers only, not the hand's housing."""
    force = cfg["run"].get("grasp_force")
    out = f"{force:g} N, flex" if force is not None else "**old: 1750 N/m, rigid**"
    image = (cfg["run"].get("policy") or {}).get("kind") in ("network", "user")
    if image and cfg["run"].get("grasp_depth") is None:
        out += ", **old: grasps 20 mm deep**"
    if cfg["run"].get("check_fingers") and "clearance" not in cfg["run"]:
        out += ", **old: fingers checked, not the housing**"
    version = (cfg.get("identity") or {}).get("physics", 1)
    if version < PHYSICS_VERSION:
        out += f", **old physics: {OLD_PHYSICS.get(version, f'version {version}')}**"
    return out


#: What each grasp physics before today's lacked (simgrasp/cell/rules.py, PHYSICS_VERSION).
OLD_PHYSICS = {
    1: "uncalibrated flex, lowest-point success",
    2: "foam brick, sponge and chips tube out of their cards' band, cups' skin 2 mm proud",
}


@functools.cache
def _shipped() -> dict[str, dict]:
    """sha256 -> provenance of each shipped checkpoint (models/*.pt, models/iw/*.pt), read once."""
    from simgrasp.nets.checkpoint import load_checkpoint

    return {
        hashlib.sha256(f.read_bytes()).hexdigest(): dict(load_checkpoint(f).provenance or {})
        for f in sorted((ROOT / "models").rglob("*.pt"))
    }


def _model(cfg: dict) -> str:
    """For a network's run, which checkpoint answered: the shipped one's training data and selected epoch
    (so a row of a model not yet retrained says so), or that it was an earlier checkpoint."""
    sha = (cfg.get("identity") or {}).get("checkpoint_sha256")
    if not sha:
        return ""
    prov = _shipped().get(sha)
    if prov is None:
        return " *(an earlier checkpoint)*"
    data = Path(str(prov.get("dataset") or "?")).name
    # the folder's name alone would tell two datasets of one name apart by nothing (sim2k was made twice)
    old = retrain_note(prov)
    data += f" of generator {_generator(prov)}, not retrained yet" if old else ""
    return f" *({data}, epoch {prov['epochs']})*" if prov.get("epochs") else f" *({data})*"


def _generator(prov: dict) -> str:
    return str((prov.get("dataset_manifest") or {}).get("generator_version", "?"))


def retrain_note(prov: dict) -> str | None:
    """Why a checkpoint (its provenance) is not trained on today's data, in words; None when it is: its
    dataset's generator version is not :data:`simgrasp.datagen.generate.GENERATOR_VERSION` (bumped whenever
    the generated data change for a seed, with the labels' physics among them: such a checkpoint learned
    grasps that other code judged)."""
    from simgrasp.datagen.generate import GENERATOR_VERSION

    gen = _generator(prov)
    return None if gen == GENERATOR_VERSION else f"trained on generator-{gen} data (today's: {GENERATOR_VERSION})"


def _success(t: dict) -> str:
    return f"{t['success']}/{t['trials']} ({100 * t['success_rate']:.1f} %)"


def _width_r(s: dict) -> str:
    """The run's correlation of w_o with the object's narrowest width and with the width across the executed
    jaw line (simgrasp.bench.width_stats); blank for a summary made before it was computed or a fixed width."""
    wc = s.get("width_correlation") or {}
    r = [wc.get("r_trials"), wc.get("r_line")]
    return "" if r == [None, None] else " / ".join("-" if x is None else f"{x:.2f}" for x in r)


def _clutter_cells(t: dict) -> str:
    return (
        f"{t['successes']}/{t['attempts']} ({100 * t['grasp_success_rate']:.1f} %) | "
        f"{t['removed']}/{t['n_objects']} ({100 * t['declutter_rate']:.1f} %) | "
        f"{t['removed']}/{t['n_start']} ({100 * t['declutter_rate_start']:.1f} %) | {t['damage']} | "
        f"{t['collisions']}"
    )


def _rows(runs: list[tuple[str, str]], cells, n_cells: int, depth: bool = False) -> list[str]:
    """One table row per run: label, set, physics, [depth,] the ``n_cells`` result cells ``cells(summary)``,
    date and command."""
    out = []
    for label, name in runs:
        s, c = _load(name)
        if s is None:  # "not run yet" in the set's column, the rest empty up to the command
            out.append(f"| {label} | not run yet |" + " |" * (1 + depth + n_cells + 1) + f" {_cmd(name)} |")
        else:
            d = f"{_depth(c)} | " if depth else ""
            out.append(
                f"| {label}{_model(c)} | {_set(c)} | {_physics(c)} | {d}{cells(s)} | {_date(c)} | {_cmd(name)} |"
            )
    return out


def sensor_block() -> list[str]:
    """The sensor-realism tables, from experiments/results/sensor_robustness.json."""
    path = RESULTS / "sensor_robustness.json"
    cmd = "`python experiments/sensor_robustness.py --workers 2`"
    head = [
        "",
        "**Sensor realism** (single objects; report `experiments/results/sensor_robustness.md`; "
        f"{cmd}): EDINet on the depth noise it was trained on against perfect depth, and EDINet and the "
        "oracle with an eye-to-hand calibration error of the told camera pose.",
        "",
    ]
    if not path.is_file():
        return head + [f"(not run yet: {cmd})"]
    doc = json.loads(path.read_text())

    def pct(c: dict) -> str:
        return f"{c['success']}/{c['trials']} ({100 * c['success_rate']:.1f} %)" if c["run"] else "not run yet"

    out = head + [f"_{doc['command']}, {doc['generated']} UTC._", "", "| policy | success | damage |", "|---|---|---|"]
    out += [f"| {r['label']} | {pct(r)} | {r.get('damage', '')} |" for r in doc["depth"]]
    out += [
        "",
        "| policy | " + " | ".join(f"{mm} mm / {deg} deg" for mm, deg in doc["levels"]) + " |",
        "|---|" + "---|" * len(doc["levels"]),
    ]
    out += [f"| {r['label']} | " + " | ".join(pct(c) for c in r["cells"]) + " |" for r in doc["calibration"]]
    return out


def block() -> str:
    out = [
        START,
        "",
        "_Generated by `python experiments/readme_results.py` from the committed reports; do not edit by "
        "hand. Machine: this project's 2-core CPU box, no GPU (often shared: wall times are upper bounds): an Intel "
        "CPU with AVX-512 and AMX until 2026-12-17 07:00 UTC, an AMD EPYC with AVX2 only after (the rows dated "
        "2026-12-17 08:00 or later; a run folder records its CPU's instruction set since 1c40ca4, and what another "
        "one changes is measured in `docs/reproducibility.md`)._",
        "",
    ]
    acc_path = ROOT / "experiments" / "rectangle_accuracy.json"
    if acc_path.is_file():
        acc = json.loads(acc_path.read_text())
        out += [
            f"**Grasp detection on held-out simulated scenes** (`{acc['command']}`, {acc['generated']}; "
            "report `experiments/rectangle_accuracy.md`): rectangle accuracy at Jaccard 0.25, and the share "
            "of top grasps that lift their object when executed in the physics on the rebuilt scene (SGT)"
            + (
                ""
                if acc.get("grasp_depth") is not None
                else "; **SGT made with the old 20 mm grasp depth**, before `simgrasp.grasp.world.tcp_depth`"
            )
            + ".",
            "",
            "| model | split | test images | rectangle accuracy (%) | SGT success (%) |",
            "|---|---|---|---|---|",
        ]
        for r in acc["rows"]:
            if r["shipped"]:
                out.append(
                    f"| {r['model']} | {r['split']} | {r['images']} | {100 * r['accuracy']['0.25']:.1f} | "
                    f"{100 * r['sgt_success_rate']:.1f} |"
                )
        out += [""]
    out += [
        "**Single objects** (50 objects x 10 seeded poses = 500 trials, mu 0.4; paper table 5: EDINet 97.2 % "
        "on a real robot; *set*: ycb50 (the default, real YCB scans) or household50; the networks are "
        "re-run as they are retrained (issue 14), and each network's row names the data and epoch of the checkpoint that ran it; *depth*: the sensor model the policy saw, `stereo` = the "
        "training data's noise; *r(w_o, W) / line*: Pearson correlation over the run's grasps of the policy's "
        "own opening (before a fixed-width rule or the hand's 80 mm clip) with the object's narrowest width, "
        "capped at 80 mm, and with its width across the executed jaw line (`simgrasp.bench.width_stats`); "
        "per-object ceiling: `experiments/ycb50/ceiling.md`):",
        "",
        "| policy | set | physics | depth | success | damage | drop | IK failure | r(w_o, W) / line | date (UTC) "
        "| command |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    out += _rows(
        SINGLE,
        lambda s: (
            f"{_success(s['total'])} | {s['total']['damage']} | {s['total']['drop']} | "
            f"{s['total']['ik_failure']} | {_width_r(s)}"
        ),
        5,
        depth=True,
    )
    out += [
        "",
        "**Clutter clearing** (20 episodes x 15 objects dumped from a box; paper table 6: EDINet 93.7 % "
        "grasp success with adaptive width, 88 % with fixed width, real robot):",
        "",
        "| policy | set | physics | grasp success | declutter, of drawn | declutter, of start (VGN) | damage | "
        "collisions | date (UTC) | command |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    out += _rows(CLUTTER, lambda s: _clutter_cells(s["total"]), 5)
    out += ["", "**mu sweep** (w_c = mu w_o; 100 single-object grasps per mu; success % / damage %):", ""]
    # (the sweep's mu values may differ between runs made before and after issue 11: the header is the last's)
    mus = None
    rows = []
    for label, name in MU:
        s, c = _load(name)
        if s is None:
            rows.append(f"| {label} | not run yet | {_cmd(name)} |")
            continue
        mus = s["mus"]
        cells = " | ".join(
            f"{100 * s['per_mu'][str(m)]['success_rate']:.0f} / "
            f"{100 * s['per_mu'][str(m)]['damage'] / s['per_mu'][str(m)]['trials']:.0f}"
            for m in mus
        )
        rows.append(f"| {label}{_model(c)} | {_set(c)} | {_physics(c)} | {cells} | {_date(c)} | {_cmd(name)} |")
    if mus:
        out += [
            "| policy | set | physics | " + " | ".join(f"mu {m}" for m in mus) + " | date (UTC) | command |",
            "|---|---|---|" + "---|" * (len(mus) + 2),
        ]
        out += [
            r if "not run yet" not in r else r.replace(" | not run yet |", " | not run yet" + " |" * (len(mus) + 3))
            for r in rows
        ]
    else:
        out += rows
    out += sensor_block()
    out += ["", END]
    return "\n".join(out)


def quickstart(name: str = "single-edinet-ycb50", full: bool = True, prefix: str = "") -> str:
    """What the default run prints and one of its grasp pictures, from the committed run: its paper-shaped table
    with the ceiling (``full``: every headline table and the frames of its example film).  ``prefix`` leads the
    links from the page's folder to the checkout's root (``"../"`` for a page in docs/)."""
    import re

    from simgrasp.bench.report import headline, headline_tables

    s, c = _load(name)
    out = [QS_START, ""]
    if s is None:
        return "\n".join(out + [f"(not run yet: {_cmd(name)})", "", QS_END])
    report = (RESULTS / name / "report.md").read_text()
    pics = re.findall(r'<img src="(pictures/[^"]+)"[^>]*alt="([^"]+)"', report)
    pic = next((p for p in pics if p[1].endswith("success")), pics[0] if pics else None)
    out += [
        f"_The default run as committed in `experiments/results/{name}/` ({_date(c)} UTC, this project's "
        "2-core CPU; regenerated by `python experiments/readme_results.py`)._ It prints:",
        "",
        "```",
        headline(s),
        "```",
        "",
    ]
    tables = headline_tables(report)
    if not full:  # the first table only (the paper-shaped one, with its ceiling line)
        tables = tables.split("\n## ")[0].rstrip("\n") + "\n"
    out += [tables.replace("## ", "#### ")]
    if pic:
        out += [
            f"One of its grasp pictures (blue: opening width w_o; red: closing width w_c), `{pic[1]}`:",
            "",
            f"![{pic[1]}]({prefix}experiments/results/{name}/{pic[0]})",
            "",
        ]
    if full:
        out += _film(name, prefix)
    return "\n".join(out + [QS_END])


def _film(name: str, prefix: str = "") -> list[str]:
    """Frames of the default run's first example film (a failure if it has one), made from the committed film."""
    from simgrasp.bench.examples import first_film
    from simgrasp.bench.video import frame_strip

    film = first_film(RESULTS / name)
    if film is None or not film[2].is_file():
        return []
    tid, entry, path = film
    strip = frame_strip(path, path.with_suffix(".frames.png"))
    rel = f"experiments/results/{name}"
    return [
        f"Four frames of its example film of `{tid}` ({entry['kind']}; the film: "
        f"[{path.name}]({prefix}{rel}/videos/{path.name}), every film in `{rel}/report.html`), re-simulated from the "
        f"record by `simgrasp bench replay {rel} --trial {tid} --video {tid}.mp4`: side view with the grasp "
        "(w_o blue, w_c red), the RGB-D camera's view, finger gap (green) and squeeze force (orange):",
        "",
        f"![{tid}]({prefix}{rel}/videos/{strip.name})",
        "",
    ]


def _replace(text: str, start: str, end: str, new: str, page: str = "README.md") -> str:
    if start not in text or end not in text:
        raise SystemExit(f"{page} has no {start} ... {end} block")
    head, rest = text.split(start, 1)
    _, tail = rest.split(end, 1)
    return head + new + tail


def main() -> int:
    readme = ROOT / "README.md"
    readme.write_text(_replace(readme.read_text(), QS_START, QS_END, quickstart(full=False)))
    results = ROOT / "docs" / "results.md"
    table = block()
    text = _replace(results.read_text(), START, END, table, "docs/results.md")
    text = _replace(text, CP_START, CP_END, clutter_protocols_block(), "docs/results.md")
    results.write_text(_replace(text, QS_START, QS_END, quickstart(full=True, prefix="../"), "docs/results.md"))
    print(table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
