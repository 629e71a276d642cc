"""Clutter protocol presets (issue 35): ``--protocol edinet|vgn-pile|vgn-packed``, ``--carrier``, both counts,
both success rules."""

from __future__ import annotations

import json

import numpy as np
import pytest
from helpers import clutter_episode, records

from simgrasp.cli import main

#: a clutter run on the primitives with the geometric oracle (no checkpoint to load)
CLUTTER = ["bench", "clutter", "--policy", "geometric", "--set", "primitives", "--workers", "1"]


def _build(*argv: str):
    from simgrasp.cli import build_parser
    from simgrasp.commands.bench import build

    return build(build_parser().parse_args([*CLUTTER, *argv]))


@pytest.mark.slow
def test_default_preset_is_todays_clutter_config_and_command(tmp_path):
    out = ("--out", str(tmp_path / "r"))
    default = _build(*out)
    edinet = _build(*out, "--protocol", "edinet", "--carrier", "arm")
    # the default's config and command are the ones every clutter run before the presets wrote
    assert default.config.to_dict() == edinet.config.to_dict()
    assert default.command == edinet.command
    run = default.config.to_dict()
    for key in ("preset", "scene", "workspace", "carrier"):
        assert key not in run
    assert "--protocol" not in default.command and "--carrier" not in default.command
    assert (run["episodes"], run["max_consecutive_failures"], run["attempts_factor"]) == (20, 3, 2)
    # an existing committed clutter config reads back to the dict it holds (it resumes)
    from simgrasp.bench.protocols import run_config

    committed = json.loads(open("experiments/results/clutter-oracle/config.json").read())["run"]
    assert run_config(committed).to_dict() == committed


def test_vgn_presets_record_their_frozen_settings(tmp_path):
    b = _build("--out", str(tmp_path / "r"), "--protocol", "vgn-pile")
    run = b.config.to_dict()
    assert run["preset"] == "vgn-pile" and run["scene"] == "pile" and run["workspace"] == pytest.approx(0.30)
    assert (run["n_objects"], run["max_consecutive_failures"], run["episodes"]) == (3, 2, 100)  # primitives: 3 objects
    assert b.command[b.command.index("--protocol") + 1] == "vgn-pile"
    packed = _build("--out", str(tmp_path / "p"), "--protocol", "vgn-packed", "--episodes", "4").config.to_dict()
    assert (packed["scene"], packed["episodes"]) == ("packed", 4)
    # the specs carry the scene rule and the workspace to the workers
    from simgrasp.bench import protocols

    spec = protocols.get("clutter").specs(b.config, b.context)[0]
    assert spec.params["scene"] == "pile" and spec.params["workspace"] == pytest.approx(0.30)
    assert spec.params["max_consecutive_failures"] == 2


@pytest.mark.parametrize(
    "argv, words",
    [
        (["--carrier", "crane"], "--carrier: unknown carrier 'crane'"),
        (["--protocol", "giga"], "--protocol: unknown clutter protocol 'giga'"),
    ],
)
def test_bad_preset_or_carrier_is_one_line_and_writes_nothing(tmp_path, capsys, argv, words):
    out = tmp_path / "r"
    assert main([*CLUTTER, *argv, "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and words in err
    assert not out.exists()


def _summary(recs, *argv):
    from simgrasp.bench import protocols

    b = _build("--out", "/nonexistent/never-written", *argv)
    return protocols.get("clutter").summarize(recs, b.config)


def test_edinet_preset_counts_the_first_n_attempts_as_the_paper():
    # 17 attempts, the first 15 holding 13 of its 14 successes; the other episode ended after 4 attempts, 1 success
    recs = [
        clutter_episode(0, [True] * 10 + [False, True, False, True, True] + [False, True]),
        clutter_episode(1, [True, False, False, False]),
    ]
    t = _summary(recs)["total"]
    assert (t["successes"], t["attempts"]) == (15, 21)
    assert (t["first_successes"], t["first_attempts"]) == (14, 19)
    # the report gives both figures, each with its definition and interval
    from simgrasp.bench.protocols.clutter import paper_count_lines

    text = " ".join(paper_count_lines(t, 15))
    assert "**Per attempt**: successes / every attempt, 15/21 (71.4 %) [" in text
    assert "among the first 15 attempts of each episode, 14/19 (73.7 %) [" in text
    assert "here 19: episodes ended before attempt 15" in text


def test_both_success_rules_are_summed_and_unrecorded_ones_said():
    recs = [
        clutter_episode(0, [True, False, True], [True, True, False], n=5),
        clutter_episode(1, [False, True], [None, None], n=5),  # made before the executor recorded VGN's rule
    ]
    t = _summary(recs, "--protocol", "vgn-pile")["total"]
    assert (t["vgn_successes"], t["vgn_recorded"]) == (2, 3)
    assert t["vgn_not_recorded"] == 2
    # VGN's DR: its successes over the objects at the start (each success removes one object there)
    assert t["n_start"] == 10 and t["vgn_declutter_rate"] == pytest.approx(3 / 10)


def test_an_attempt_never_executed_is_a_failure_by_both_rules_not_an_unrecorded_one():
    """Defect: a grasp outside the workspace (refused before any motion, so no VGN reading) was reported as
    "made before it was recorded", and VGN's GSR had one attempt fewer than ours."""
    ep = clutter_episode(0, [True, False], [True, None], n=5)
    ep["attempt_log"][1].update(ik_failure=True, error="grasp at (0.443, -0.161) is outside the workspace")
    t = _summary([ep], "--protocol", "vgn-pile")["total"]
    assert (t["vgn_successes"], t["vgn_recorded"], t["vgn_not_recorded"]) == (1, 2, 0)


def test_wilson_interval_known_answers():
    from simgrasp.bench.summary import wilson

    lo, hi = wilson(281, 300)
    # Wilson 95 % for 281/300 (z = 1.959964): 0.90321 .. 0.95909, by hand from the formula
    assert lo == pytest.approx(0.9032, abs=1e-4) and hi == pytest.approx(0.9591, abs=1e-4)
    assert wilson(0, 0) == (None, None)
    lo, hi = wilson(10, 10)
    assert hi == 1.0 and lo == pytest.approx(0.7225, abs=1e-4)


@pytest.mark.sim
@pytest.mark.slow
@pytest.mark.parametrize("preset", ["vgn-pile", "vgn-packed"])
def test_vgn_episode_scene_workspace_and_stop(tmp_path, preset):
    """One real episode: the scene is VGN's (its 30 cm workspace, objects outside removed; packed upright
    and not touching), the round stops after 2 failures in a row, and the report gives GSR and DR by VGN's
    definitions and says what stays ours."""
    run = tmp_path / preset
    argv = [*CLUTTER, "--protocol", preset, "--episodes", "1", "--report-videos", "0", "--no-progress"]
    assert main([*argv, "--out", str(run)]) == 0
    (ep,) = records(run)
    dump = ep["dump"]
    assert dump["extra"]["scene"] == ("pile" if preset == "vgn-pile" else "packed")
    half = 0.15
    centre = np.array(dump["extra"]["workspace_center"])
    for name, (pos, quat) in dump["poses"].items():
        assert np.all(np.abs(np.array(pos[:2]) - centre) <= half + 1e-9), name
        if preset == "vgn-packed":
            # upright: the body's z axis within a few degrees of the world's
            w, x, y, z = quat
            assert 1 - 2 * (x * x + y * y) > np.cos(np.deg2rad(10)), name
    # the 2-consecutive-failures stop: no two failures in a row before the end
    s = [a["success"] for a in ep["attempt_log"]]
    for k in range(len(s) - 2):
        assert s[k] or s[k + 1]
    if ep["end_reason"] == "consecutive_failures":
        assert s[-2:] == [False, False]
    report = (run / "report.md").read_text()
    assert "GSR = successes / attempts" in report and "DR = objects removed / objects in the workspace" in report
    assert "camera and the grasp are ours" in report
    assert preset in report


@pytest.mark.slow
def test_results_page_has_one_table_per_clutter_protocol_regenerated(experiment):
    """docs/results.md's clutter-protocol block is the generator's, byte for byte; each protocol's table holds our
    rows and, marked, the published figures of that protocol only; every figure carries its interval."""
    from pathlib import Path

    rr = experiment("readme_results")
    page = (Path(__file__).resolve().parents[1] / "docs" / "results.md").read_text()
    block = rr.clutter_protocols_block()
    assert page.split(rr.CP_START, 1)[1].split(rr.CP_END, 1)[0] == block[len(rr.CP_START) : -len(rr.CP_END)]
    tables = block.split("### `--protocol ")[1:]
    assert [t.split("`", 1)[0] for t in tables] == ["edinet", "vgn-pile", "vgn-packed"]
    edinet, pile, _ = tables
    assert "281/300 (93.7 %) [90.3, 95.9]" in edinet and "60.7" not in edinet
    assert "60.7 %" in pile and "69.3 %" in pile and "281/300" not in pile
    for t in tables:
        for row in t.splitlines():
            if "published |" in row and row.startswith("| **"):
                assert "**, published" in row  # a published figure is never one of our rows
            elif row.startswith("| ") and "/" in row and "not run yet" not in row and "---" not in row:
                if "policy |" not in row:
                    assert "[" in row, row  # our figures come with their Wilson interval
