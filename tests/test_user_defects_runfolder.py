"""Issue 36, part B: what a new user broke in run folders, and the trial plan.

A run folder must lose nothing: damaged or torn results files, a config that is not one, two commands on
one folder, an interrupted ``--restart``, extra files in an ``--objects`` folder; ``--trials N`` is a
stratified, seeded draw over the objects that nests (so a finished run can be extended).  Real simulated
trials where the behaviour is about trials (the three primitives, a few trials each).
"""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from helpers import S1_GEOMETRIC, VOLATILE, records

from simgrasp.cli import build_parser, main
from simgrasp.runner import TrialSpec, read_results, run_trials

ROOT = Path(__file__).resolve().parents[1]


def _records(run):
    return records(run, drop=VOLATILE)


def _bench(capsys, *argv):
    rc = main(list(argv))
    out = capsys.readouterr()
    return rc, out.out, out.err


def _one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


def _copy(src: Path, dst: Path) -> Path:
    import shutil

    shutil.copytree(src, dst)
    return dst


# --- 5: --trials N is a stratified, nested, seeded draw ------------------------------------------------


def _plan(*argv):
    from simgrasp.bench.protocols import single
    from simgrasp.commands.bench import build

    b = build(build_parser().parse_args(["bench", "single", "--policy", "geometric", *argv]))
    return b.config, [(s.params["object"], s.params["pose"]) for s in single.specs(b.config, b.context)]


def test_a_few_trials_are_spread_over_the_set_not_its_first_names():
    cfg, plan = _plan("--set", "household50", "--trials", "10")
    names = list(cfg.object_names)
    objs = [o for o, _ in plan]
    assert len(set(objs)) == 10 and [p for _, p in plan] == [0] * 10  # ten objects, each once, first poses
    assert objs != names[:10]  # not the first ten alphabetically
    assert sum(o in names[:10] for o in objs) < 8  # drawn from the whole set
    assert cfg.to_dict()["trial_plan"] == "stratified-v1"


def test_the_draw_nests_and_follows_the_seed():
    _, p50 = _plan("--set", "household50", "--trials", "130")
    _, p10 = _plan("--set", "household50", "--trials", "10")
    _, other = _plan("--set", "household50", "--trials", "10", "--seed", "1")
    assert p50[:10] == p10 and other != p10
    # every round visits every object once, at its next pose: 2 full rounds and 30 of the third
    from collections import Counter

    assert sorted(Counter(o for o, _ in p50[:100]).values()) == [2] * 50
    assert len({o for o, _ in p50[100:]}) == 30 and {p for _, p in p50[100:]} == {2}


def test_the_mu_sweep_and_clutter_plans_nest_too():
    from dataclasses import replace

    from simgrasp.bench.protocols import clutter, mu_sweep

    cfg, _ = _plan("--set", "household50", "--trials", "7")
    cfg = replace(
        cfg, protocol="mu-sweep", params=mu_sweep.Params(mus=(0.2, 0.4), trials=7, trial_plan=cfg.params.trial_plan)
    )
    small = [s.id for s in mu_sweep.specs(cfg, cfg.context())]
    large = [s.id for s in mu_sweep.specs(replace(cfg, params=replace(cfg.params, trials=60)), cfg.context())]
    for mu in ("0.2", "0.4"):
        assert [i for i in large if i.startswith(f"mu{mu}-")][:7] == [i for i in small if i.startswith(f"mu{mu}-")]
    cl = replace(
        cfg,
        protocol="clutter",
        params=clutter.Params(mu=0.4, episodes=2, n_objects=5, max_consecutive_failures=3, attempts_factor=2),
    )
    two = clutter.specs(cl, cl.context())
    five = clutter.specs(replace(cl, params=replace(cl.params, episodes=5)), cl.context())
    assert [(s.id, s.seed) for s in five[:2]] == [(s.id, s.seed) for s in two]


def test_a_full_run_holds_the_same_trials_under_both_plans():
    """Whole rounds of the stratified plan are the old plan's trials (ids and seeds), in another order."""
    from dataclasses import replace

    from simgrasp.bench.protocols import single

    cfg, _ = _plan("--set", "primitives", "--trials", "6")
    ctx = cfg.context()
    new = single.specs(cfg, ctx)
    old = single.specs(replace(cfg, params=replace(cfg.params, trial_plan=None)), ctx)
    assert [s.id for s in old] == ["box-p00", "cylinder-p00", "sphere-p00", "box-p01", "cylinder-p01", "sphere-p01"]
    assert sorted((s.id, s.seed) for s in new) == sorted((s.id, s.seed) for s in old)


def test_committed_runs_keep_their_plan():
    """A committed run made with the alphabetical rule (before stratified-v1) rebuilds exactly its own trials,
    for replay and report."""
    from simgrasp.bench.protocols import run_config, single

    # a committed single-object run still on the alphabetical plan (they are re-made one by one, so the
    # test takes whichever is left; single-geometric was the one until it was re-run)
    old = [
        d
        for d in sorted((ROOT / "experiments" / "results").glob("single-*"))
        if (d / "trials.jsonl").is_file() and "trial_plan" not in json.loads((d / "config.json").read_text())["run"]
    ]
    if not old:
        pytest.skip("no committed run of the alphabetical plan is left")
    run_dir = old[0]
    cfg = run_config(json.loads((run_dir / "config.json").read_text())["run"])
    assert cfg.params.trial_plan is None
    specs = single.specs(cfg, cfg.context())
    ids = [s.id for s in specs]
    assert ids[:2] == [f"{cfg.object_names[0]}-p00", f"{cfg.object_names[1]}-p00"]
    recorded = {}
    with (run_dir / "trials.jsonl").open() as fh:
        for line in fh:
            r = json.loads(line)
            recorded[r["id"]] = r["seed"]
    assert recorded == {s.id: s.seed for s in specs}


@pytest.mark.sim
@pytest.mark.slow
def test_a_run_made_with_the_old_plan_is_not_resumed_with_the_new_one(s1_run, tmp_path, capsys):
    run = _copy(s1_run, tmp_path / "run")
    cfg = json.loads((run / "config.json").read_text())
    del cfg["run"]["trial_plan"]
    (run / "config.json").write_text(json.dumps(cfg))
    before = (run / "trials.jsonl").read_bytes()
    rc, _, err = _bench(capsys, *S1_GEOMETRIC, "--out", str(run))
    line = _one_line(err)
    assert rc == 2 and "trial plan" in line and "--restart" in line
    assert (run / "trials.jsonl").read_bytes() == before


# --- 8: non-UTF-8 bytes in trials.jsonl ----------------------------------------------------------------


@pytest.mark.sim
@pytest.mark.slow
def test_random_bytes_appended_to_trials_are_reported_and_lose_nothing(s1_run, tmp_path, capsys):
    run = _copy(s1_run, tmp_path / "run")
    kept = _records(run)
    with (run / "trials.jsonl").open("ab") as fh:
        fh.write(b"\xff\xfe\x00garbage\x9c\n" + bytes(range(256)) * 4 + b"\n\xc3\x28 tail")
    rc, _, err = _bench(capsys, *S1_GEOMETRIC, "--out", str(run))
    assert rc == 0 and "Traceback" not in err, err
    assert "trials.jsonl line 4 is not a trial record" in err and "kept 3 of 3 trials" in err
    assert _records(run) == kept  # nothing lost, nothing rerun
    # the unreadable bytes are not dropped either: the rewritten file sets them aside, byte for byte
    rejected = (run / "trials.jsonl.rejected").read_bytes()
    assert b"\xff\xfe\x00garbage\x9c\n" in rejected and b"\xc3\x28 tail\n" in rejected
    assert bytes(range(11, 256)) in rejected and "trials.jsonl.rejected" in err
    # a replay and a report read such a file too, and one being written (a torn last line)
    with (run / "trials.jsonl").open("ab") as fh:
        fh.write(b'\xff\xfe\n{"id": "box-p0')
    assert main(["bench", "report", str(run), "--videos", "0"]) == 0
    assert main(["bench", "replay", str(run), "--trial", "box-p00"]) == 0
    assert "Traceback" not in capsys.readouterr().err


@pytest.mark.sim
def test_a_resumed_run_reads_its_trials_once_and_warns_once_per_bad_line(s1_run, tmp_path, capsys):
    run = _copy(s1_run, tmp_path / "run")
    with (run / "trials.jsonl").open("ab") as fh:
        fh.write(b"garbage\n")
    rc, _, err = _bench(capsys, *S1_GEOMETRIC, "--out", str(run))
    assert rc == 0 and err.count("trials.jsonl line 4 is not a trial record") == 1, err


# --- 9: a config.json that is not a config, a trials.jsonl that is not a file ----------------------------


@pytest.mark.sim
@pytest.mark.slow
@pytest.mark.parametrize("text", ["null", "[1, 2]", '{"run": null}', '"run"'])
def test_config_that_is_not_an_object_is_one_line(s1_run, tmp_path, capsys, text):
    run = _copy(s1_run, tmp_path / "run")
    (run / "config.json").write_text(text)
    before = (run / "trials.jsonl").read_bytes()
    for argv in (
        S1_GEOMETRIC + ["--out", str(run)],
        ["bench", "report", str(run)],
        ["bench", "replay", str(run), "--trial", "box-p00"],
    ):
        rc, _, err = _bench(capsys, *argv)
        line = _one_line(err)
        assert rc == 2 and "config.json" in line, line
    assert (run / "trials.jsonl").read_bytes() == before and (run / "config.json").read_text() == text


@pytest.mark.sim
@pytest.mark.slow
def test_trials_that_is_a_directory_is_one_line(s1_run, tmp_path, capsys):
    run = _copy(s1_run, tmp_path / "run")
    (run / "trials.jsonl").unlink()
    (run / "trials.jsonl").mkdir()
    for argv in (
        S1_GEOMETRIC + ["--out", str(run)],
        ["bench", "report", str(run)],
        ["bench", "replay", str(run), "--trial", "box-p00"],
    ):
        rc, _, err = _bench(capsys, *argv)
        line = _one_line(err)
        assert rc == 2 and "trials.jsonl" in line, line


# --- 10: a torn last line ----------------------------------------------------------------------------


def _ok(spec: TrialSpec) -> dict:
    if spec.params.get("interrupt"):
        raise KeyboardInterrupt  # the user's Ctrl-C, in this process (workers=0)
    return {"success": True, "value": spec.seed}


def test_a_torn_last_line_is_cut_off_and_does_not_swallow_the_next_record(tmp_path, capsys):
    out = tmp_path / "t.jsonl"
    specs = [TrialSpec(f"t{i}", i, {}) for i in range(3)]
    run_trials(specs, _ok, out, workers=0, progress=False)
    data = out.read_bytes()
    out.write_bytes(data[:-20])  # killed while writing t2's line
    capsys.readouterr()
    # t2 runs again, then the user interrupts during t3
    with pytest.raises(KeyboardInterrupt):
        run_trials(specs + [TrialSpec("t3", 3, {"interrupt": True})], _ok, out, workers=0, progress=False)
    err = capsys.readouterr().err
    assert sorted(read_results(out)) == ["t0", "t1", "t2"]  # the re-run t2 is not lost
    assert "torn last line" in err and "t.jsonl" in err
    torn = data[:-20].rsplit(b"\n", 1)[1]  # what was cut off is kept aside
    assert torn.startswith(b'{"id": "t2"') and (tmp_path / "t.jsonl.rejected").read_bytes() == torn + b"\n"
    assert out.read_bytes().endswith(b"\n") and out.read_bytes().count(b"\n") == 3


@pytest.mark.sim
@pytest.mark.slow
def test_a_torn_run_folder_reruns_the_torn_trial_to_the_same_record(s1_run, tmp_path, capsys):
    run = _copy(s1_run, tmp_path / "run")
    data = (run / "trials.jsonl").read_bytes()
    (run / "trials.jsonl").write_bytes(data[:-40])
    rc, _, err = _bench(capsys, *S1_GEOMETRIC, "--out", str(run))
    assert rc == 0 and "torn last line" in err and "kept 2 of 3 trials, 1 to run" in err
    assert _records(run) == _records(s1_run)


# --- 11: a run folder is locked -----------------------------------------------------------------------


def _slow_detector(tmp_path: Path) -> str:
    path = tmp_path / "slow.py"
    path.write_text(
        textwrap.dedent("""\
        import time

        def detect(rgb, depth, K):
            time.sleep(4)
            return []
        """)
    )
    return f"{path}:detect"


@pytest.mark.sim
@pytest.mark.slow
def test_a_second_command_on_a_busy_run_folder_names_the_holder(tmp_path, capsys):
    pol = _slow_detector(tmp_path)
    run = tmp_path / "run"
    argv = [
        "bench",
        "single",
        "--policy",
        pol,
        "--set",
        "primitives",
        "--trials",
        "2",
        "--workers",
        "1",
        "--report-videos",
        "0",
        "--no-progress",
        "--out",
        str(run),
    ]
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen(
        [sys.executable, "-m", "simgrasp.cli", *argv[0:]],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.time() + 60
        while time.time() < deadline and not (run / "config.json").exists():
            time.sleep(0.05)
        assert (run / "config.json").exists()
        rc, _, err = _bench(capsys, *argv)
        line = _one_line(err)
        assert rc == 2 and f"PID {proc.pid}" in line and str(run) in line
        # a report rewrites the folder's report files too: it waits its turn (a replay only reads: no lock)
        rc, _, err = _bench(capsys, "bench", "report", str(run))
        assert rc == 2 and f"PID {proc.pid}" in _one_line(err)
        assert proc.poll() is None, "the first command should still be running"
    finally:
        try:
            _, perr = proc.communicate(timeout=120)
        except subprocess.TimeoutExpired:
            proc.kill()
            raise
    assert proc.returncode == 0, perr
    lines = (run / "trials.jsonl").read_text().splitlines()
    assert len(lines) == 2 and len({json.loads(x)["id"] for x in lines}) == 2  # each trial ran once


def test_a_killed_holder_does_not_block_the_folder(tmp_path):
    from simgrasp.bench.runfolder import locked

    run = tmp_path / "run"
    code = (
        f"import os, signal; from pathlib import Path; from simgrasp.bench.runfolder import locked\n"
        f"with locked(Path({str(run)!r})):\n    os.kill(os.getpid(), signal.SIGKILL)\n"
    )
    p = subprocess.run([sys.executable, "-c", code], env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert p.returncode == -signal.SIGKILL
    with locked(run):  # the dead holder's lock went with it
        pass


# --- 12: --restart leaves nothing of the old run -----------------------------------------------------


@pytest.mark.sim
@pytest.mark.slow
def test_restart_removes_every_result_before_the_new_config(tmp_path):
    from simgrasp.bench import runfolder

    run = tmp_path / "run"
    assert main(S1_GEOMETRIC[:-3] + ["--report-videos", "1", "--no-progress", "--out", str(run)]) == 0
    assert (run / "report.html").is_file() and (run / "videos").is_dir()
    cfg = json.loads((run / "config.json").read_text())
    new = dict(cfg["run"], mu=0.3)
    # what an interrupted restart leaves: the new config and nothing of the old run beside it
    runfolder.prepare(run, new, ["simgrasp", "bench", "single"], identity=cfg["identity"], restart=True)
    assert sorted(p.name for p in run.iterdir()) == ["config.json"]
    assert json.loads((run / "config.json").read_text())["run"]["mu"] == 0.3


# --- extending a run ------------------------------------------------------------------------------------


@pytest.mark.sim
@pytest.mark.slow
def test_a_finished_run_is_extended_by_a_larger_trials(s1_run, tmp_path, capsys):
    run = tmp_path / "run"
    two = [a if a != "3" else "2" for a in S1_GEOMETRIC]
    assert main(two + ["--out", str(run)]) == 0
    first = _records(run)
    rc, _, err = _bench(capsys, *S1_GEOMETRIC, "--out", str(run))
    assert rc == 0 and "kept 2 of 3 trials, 1 to run" in err, err
    assert _records(run) == _records(s1_run)  # as if it had been a 3-trial run from the start
    assert _records(run)[:2] == first
    cfg = json.loads((run / "config.json").read_text())
    assert cfg["run"]["trials"] == 3 and "--trials 3" in cfg["provenance"]["command"]
    # a smaller --trials does not shrink a run: one line, nothing lost
    rc, _, err = _bench(capsys, *two, "--out", str(run))
    line = _one_line(err)
    assert rc == 2 and "3 trials" in line and "--trials 2" in line
    assert _records(run) == _records(s1_run) and json.loads((run / "config.json").read_text())["run"]["trials"] == 3


def test_extension_needs_otherwise_identical_settings(tmp_path):
    from simgrasp.bench import runfolder
    from simgrasp.errors import SimgraspError

    run = tmp_path / "run"
    base = {"protocol": "clutter", "episodes": 2, "n_objects": 3, "seed": 0}
    runfolder.prepare(run, base, ["x"])
    runfolder.prepare(run, dict(base, episodes=5), ["x"])  # more episodes: extended
    assert json.loads((run / "config.json").read_text())["run"]["episodes"] == 5
    with pytest.raises(SimgraspError, match="n_objects"):
        runfolder.prepare(run, dict(base, episodes=6, n_objects=4), ["x"])
    with pytest.raises(SimgraspError, match="5 episodes"):
        runfolder.prepare(run, dict(base, episodes=4), ["x"])


# --- 21: an object folder's identity is its objects --------------------------------------------------


@pytest.mark.sim
@pytest.mark.slow
def test_notes_in_an_objects_folder_do_not_block_resume_but_an_edited_object_does(tmp_path, capsys):
    from simgrasp.objects.primitives import box
    from simgrasp.objects.store import save_object

    objs = tmp_path / "objs"
    save_object(box("my_box"), objs)
    run = tmp_path / "run"
    argv = [
        "bench",
        "single",
        "--policy",
        "geometric",
        "--objects",
        str(objs),
        "--trials",
        "1",
        "--no-progress",
        "--report-videos",
        "0",
        "--out",
        str(run),
    ]
    assert main(argv) == 0
    (objs / "NOTES.txt").write_text("bought at the hardware store\n")
    (objs / "sheet.png").write_bytes(b"\x89PNG not really")
    rc, _, err = _bench(capsys, *argv)
    assert rc == 0 and "kept 1 of 1 trials" in err, err
    assert main(["bench", "replay", str(run), "--trial", "my_box-p00"]) == 0
    doc = json.loads((objs / "my_box.json").read_text())
    doc["mass"] *= 2
    (objs / "my_box.json").write_text(json.dumps(doc))
    capsys.readouterr()
    rc, _, err = _bench(capsys, *argv)
    assert rc == 2 and "object set" in _one_line(err)


# --- 23: --workers out of range ----------------------------------------------------------------------


def test_too_many_workers_says_what_is_wrong(tmp_path, capsys):
    rc, _, err = _bench(capsys, "bench", "single", "--workers", "1000", "--out", str(tmp_path / "run"))
    line = _one_line(err)
    assert rc == 2 and "split" not in line and "--workers must be in [1, 256]" in line and "CPU" in line
    assert not (tmp_path / "run").exists()


# --- runs/ under the current directory --------------------------------------------------------------


def test_default_run_folder_is_under_the_current_directory(tmp_path, monkeypatch):
    from simgrasp.commands.bench import build

    monkeypatch.chdir(tmp_path)
    b = build(build_parser().parse_args(["bench", "single", "--policy", "geometric", "--set", "primitives"]))
    assert b.out.parent == (tmp_path / "runs").resolve()


def test_object_set_digest_is_the_old_one_for_a_folder_of_objects_only(tmp_path):
    """Runs recorded before hashed every file: a folder of objects only keeps its digest; a replay of a run whose
    folder held notes then still accepts the digest it recorded."""
    from simgrasp.bench.identity import folder_digest
    from simgrasp.objects.primitives import box
    from simgrasp.objects.store import object_files, save_object

    save_object(box("my_box"), tmp_path)
    assert [f.name for f in object_files(tmp_path)] == ["my_box.json"]
    assert folder_digest(tmp_path) == folder_digest(tmp_path, every_file=True)
    (tmp_path / "NOTES.txt").write_text("x")
    (tmp_path / "left_out.json").write_text('{"not": "an object"}')
    assert folder_digest(tmp_path) != folder_digest(tmp_path, every_file=True)
    assert [f.name for f in object_files(tmp_path)] == ["my_box.json"]
