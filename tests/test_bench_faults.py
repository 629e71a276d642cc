"""Faults a user hits first: detectors that raise, hang, exit, kill their process or return garbage;
stale resumes; damaged results files; a full disk; bad arguments found late.

Each uses a tiny detector (written to a file here) on the three primitives, and short timeouts, so
the suite stays fast.  Trials run in real supervised worker processes.
"""

import errno
import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from helpers import records

from simgrasp.bench.protocols.single import trial_plan
from simgrasp.cli import main
from simgrasp.runner import TrialSpec, read_results, run_trials

# --- the runner alone (no simulation) ---------------------------------------------------------


def _faulty(spec: TrialSpec) -> dict:
    """A trial function that misbehaves as its spec says."""
    kind = spec.params["kind"]
    if kind == "exit":
        os._exit(7)
    if kind == "kill":
        os.kill(os.getpid(), signal.SIGKILL)
    if kind == "segv":
        import ctypes

        ctypes.string_at(0)
    if kind == "hang":
        time.sleep(3600)
    if kind == "sysexit":
        sys.exit(3)
    return {"success": True, "value": spec.seed * 2}


def _specs(kinds):
    return [TrialSpec(f"t{i}", 100 + i, {"kind": k, "object": f"obj{i}"}) for i, k in enumerate(kinds)]


def _strip(recs):
    return [{k: v for k, v in r.items() if k != "wall_time"} for r in recs]


@pytest.mark.sim
@pytest.mark.slow
@pytest.mark.parametrize("workers", [1, 2])
def test_dead_and_hung_workers_are_recorded_and_replaced(tmp_path, workers):
    kinds = ["ok", "exit", "kill", "segv", "hang", "sysexit", "ok"]
    res = run_trials(
        _specs(kinds), _faulty, tmp_path / "t.jsonl", workers=workers, isolate=True, trial_timeout=3, progress=False
    )
    status = [r.get("status") for r in res]
    assert status == [None, "worker_died", "worker_died", "worker_died", "timeout", "crash", None]
    assert res[1]["exitcode"] == 7 and "exited with code 7" in res[1]["error"]
    assert "signal 9 (SIGKILL)" in res[2]["error"] and "SIGSEGV" in res[3]["error"]
    assert res[1]["object"] == "obj1"  # the spec's scalars keep the trial in its table row
    assert res[4]["timeout_s"] == 3 and "SystemExit: 3" in res[5]["error"]
    assert res[6]["value"] == 212  # the run went on after every fault
    assert [r["id"] for r in read_results(tmp_path / "t.jsonl").values()] == [f"t{i}" for i in range(7)]


@pytest.mark.slow
def test_fault_records_are_the_same_for_any_worker_count(tmp_path):
    specs = _specs(["exit", "ok", "kill", "ok"])
    a = run_trials(specs, _faulty, tmp_path / "a.jsonl", workers=1, isolate=True, progress=False)
    b = run_trials(specs, _faulty, tmp_path / "b.jsonl", workers=2, isolate=True, progress=False)
    assert _strip(a) == _strip(b)
    assert (tmp_path / "a.jsonl").read_text().count("\n") == 4


def test_null_and_garbage_lines_are_skipped_with_a_warning_and_rerun(tmp_path, capsys):
    out = tmp_path / "t.jsonl"
    specs = _specs(["ok", "ok", "ok"])
    run_trials(specs, _faulty, out, workers=0, progress=False)
    lines = out.read_text().splitlines()
    out.write_text("\n".join([lines[0], "null", "[1, 2]", '{"no": "id"}', lines[2], "{broken"]) + "\n")
    assert sorted(read_results(out)) == ["t0", "t2"]
    assert capsys.readouterr().err.count("warning") == 4
    res = run_trials(specs, _faulty, out, workers=0, progress=False)
    assert [r["id"] for r in res] == ["t0", "t1", "t2"]
    assert out.read_text().count("\n") == 3 and "null" not in out.read_text()


# --- the bench command, real trials --------------------------------------------------------------

BENCH = ["single", "--policy", "{policy}", "--set", "primitives", "--no-progress"]


def _detector(tmp_path: Path, body: str, name: str = "det.py") -> str:
    """A detector file: ``body`` is the function's body; ``i`` is its call number over all processes."""
    path = tmp_path / name
    path.write_text(
        textwrap.dedent(f"""\
        import os, signal, sys, time
        from pathlib import Path
        from simgrasp.grasp import Grasp
        CALLS = Path({str(tmp_path / (name + ".calls"))!r})

        def detect(rgb, depth, K):
            with CALLS.open("a") as fh:
                fh.write("x\\n")
            i = len(CALLS.read_text().splitlines()) - 1
        """)
        + textwrap.indent(textwrap.dedent(body), "    ")
    )
    return f"{path}:detect"


def _bench(capsys, policy, *argv):
    rc = main(["bench"] + [a.format(policy=policy) for a in BENCH] + list(argv))
    out = capsys.readouterr()
    return rc, out.out, out.err


def _records(run):
    return records(run)


@pytest.mark.sim
@pytest.mark.slow
def test_policy_errors_are_recorded_shown_and_reported(tmp_path, capsys):
    """Raising, returning garbage, a negative width, sys.exit and KeyboardInterrupt: one policy_error each."""
    pol = _detector(
        tmp_path,
        """\
        h, w = depth.shape
        if i == 0:
            raise RuntimeError("detector exploded")
        if i == 1:
            return 5
        if i == 2:
            return [Grasp("a", 1, 0.0, 30, 0)]
        if i == 3:
            return [Grasp(w / 2, h / 2, 0.0, -40, 0)]
        if i == 4:
            sys.exit()
        raise KeyboardInterrupt
        """,
    )
    run = tmp_path / "run"
    rc, out, err = _bench(capsys, pol, "--trials", "6", "--out", str(run))
    recs = _records(run)
    assert [r["status"] for r in recs] == ["policy_error"] * 6
    # The trials follow the run's seeded plan (simgrasp.bench.protocols.single.trial_plan): every object in each round.
    plan = trial_plan(["box", "cylinder", "sphere"], 6, 0)
    assert [(r["object"], r["pose"]) for r in recs] == plan
    assert sorted(o for o, _ in plan[:3]) == ["box", "cylinder", "sphere"] == sorted(o for o, _ in plan[3:])
    assert not any(r.get("sim_error") for r in recs)  # not a simulation error any more
    # The detector counts its calls; a worker runs an object's poses one after another
    # (simgrasp.runner.schedule: the objects in the order they first appear in the plan), so call i
    # is the i-th trial in that order, not in spec order.
    by_id = {r["id"]: r["error"] for r in recs}
    msgs = [by_id[f"{o}-p{p:02d}"] for o in dict.fromkeys(o for o, _ in plan) for p in (0, 1)]
    assert msgs[0] == "RuntimeError: detector exploded"
    assert "got int" in msgs[1] and "x='a'" in msgs[2] and "negative opening" in msgs[3]
    assert msgs[4].startswith("SystemExit") and msgs[5].startswith("KeyboardInterrupt")
    # On screen: the count and the first message with its traceback; every trial failed: exit code 1.
    assert rc == 1
    assert "errors: 6 of 6 trials failed (policy_error 6)" in err
    assert "RuntimeError: detector exploded" in err and "Traceback" in err and err.count("Traceback") == 1
    report = (run / "report.md").read_text()
    assert "## Errors" in report and "| policy_error | 1 | RuntimeError: detector exploded |" in report
    s = json.loads((run / "summary.json").read_text())
    assert s["total"]["status"] == {"policy_error": 6} and s["errors"]["trials"] == 6


@pytest.mark.sim
@pytest.mark.slow
def test_policy_error_ends_a_clutter_episode_without_counting_an_attempt(tmp_path, capsys):
    pol = _detector(tmp_path, 'raise RuntimeError("no clutter today")\n')
    run = tmp_path / "run"
    rc = main(
        [
            "bench",
            "clutter",
            "--policy",
            pol,
            "--set",
            "primitives",
            "--episodes",
            "1",
            "--n-objects",
            "3",
            "--out",
            str(run),
            "--no-progress",
        ]
    )
    err = capsys.readouterr().err
    (ep,) = _records(run)
    assert ep["end_reason"] == "policy_error" and ep["status"] == "policy_error" and ep["attempts"] == 0
    assert ep["policy_errors"] == 1 and ep["error"] == "RuntimeError: no clutter today"
    assert rc == 1 and "RuntimeError: no clutter today" in err
    assert "| policy_error | 1 | RuntimeError: no clutter today |" in (run / "report.md").read_text()


@pytest.mark.sim
@pytest.mark.slow
def test_a_few_policy_errors_do_not_fail_the_run(tmp_path, capsys):
    pol = _detector(
        tmp_path,
        """\
        if i == 1:
            raise ValueError("only once")
        return []
        """,
    )
    rc, out, err = _bench(capsys, pol, "--trials", "3", "--out", str(tmp_path / "run"))
    assert rc == 0 and "errors: 1 of 3 trials failed (policy_error 1)" in err and "ValueError: only once" in err


@pytest.mark.sim
@pytest.mark.slow
def test_detector_that_exits_or_kills_its_process_does_not_hang_the_run(tmp_path, capsys):
    pol = _detector(
        tmp_path,
        """\
        if i == 0:
            os._exit(9)
        if i == 1:
            os.kill(os.getpid(), signal.SIGKILL)
        return []
        """,
    )
    run = tmp_path / "run"
    rc, out, err = _bench(capsys, pol, "--trials", "3", "--out", str(run))
    recs = _records(run)
    assert [r["status"] for r in recs] == ["worker_died", "worker_died", "no_grasp"]
    assert "exited with code 9" in recs[0]["error"] and "SIGKILL" in recs[1]["error"]
    assert rc == 0 and "worker_died 2" in err


@pytest.mark.sim
@pytest.mark.slow
def test_detector_that_never_returns_times_out(tmp_path, capsys):
    pol = _detector(tmp_path, "time.sleep(3600)\n")
    run = tmp_path / "run"
    rc, out, err = _bench(capsys, pol, "--trials", "2", "--workers", "2", "--trial-timeout", "4", "--out", str(run))
    assert [r["status"] for r in _records(run)] == ["timeout", "timeout"]
    assert rc == 1 and "timeout 2" in err


@pytest.mark.sim
@pytest.mark.slow
def test_edited_detector_is_not_silently_resumed(tmp_path, capsys):
    pol = _detector(tmp_path, "return []\n")
    run = tmp_path / "run"
    assert _bench(capsys, pol, "--trials", "1", "--out", str(run))[0] == 0
    rc, out, err = _bench(capsys, pol, "--trials", "1", "--out", str(run))
    assert rc == 0 and "kept 1 of 1 trials" in err  # unchanged: an allowed resume says so
    det = Path(pol.rsplit(":", 1)[0])
    det.write_text(det.read_text().replace("return []", "return None"))
    rc, out, err = _bench(capsys, pol, "--trials", "1", "--out", str(run))
    assert rc == 2 and len(err.strip().splitlines()) == 1
    assert f"policy source {det}" in err and "--restart" in err
    rc, out, err = _bench(capsys, pol, "--trials", "1", "--out", str(run), "--restart")
    assert rc == 0 and "kept" not in err
    assert json.loads((run / "config.json").read_text())["identity"]["policy_sources"][str(det)]


def test_policy_source_covers_the_module_and_the_file_of_the_function(tmp_path):
    from simgrasp.policies.registry import policy_sources, resolve_policy

    (tmp_path / "impl.py").write_text("def detect(rgb, depth, K):\n    return []\n")
    (tmp_path / "front.py").write_text(f"import sys\nsys.path.insert(0, {str(tmp_path)!r})\nfrom impl import detect\n")
    srcs = policy_sources(resolve_policy(f"{tmp_path / 'front.py'}:detect"))
    assert sorted(srcs) == [str(tmp_path / "front.py"), str(tmp_path / "impl.py")]


@pytest.fixture(scope="module")
def nograsp_run(tmp_path_factory):
    """A finished 2-trial run of a detector that finds nothing (fast: nothing is executed)."""
    root = tmp_path_factory.mktemp("nograsp")
    pol = _detector(root, "return []\n")
    run = root / "run"
    assert main(["bench"] + [a.format(policy=pol) for a in BENCH] + ["--trials", "2", "--out", str(run)]) == 0
    return pol, run


def _copy(run, tmp_path):
    dst = tmp_path / "run"
    shutil.copytree(run, dst)
    cfg = json.loads((dst / "config.json").read_text())
    cfg["provenance"]["command"] = cfg["provenance"]["command"].replace(str(run), str(dst))
    return dst


@pytest.mark.sim
@pytest.mark.slow
def test_null_line_in_trials_is_skipped_on_resume_and_in_report(nograsp_run, tmp_path, capsys):
    pol, src = nograsp_run
    run = _copy(src, tmp_path)
    lines = (run / "trials.jsonl").read_text().splitlines()
    (run / "trials.jsonl").write_text(lines[0] + "\nnull\n")
    capsys.readouterr()
    assert main(["bench", "report", str(run)]) == 0
    assert "line 2 is not a trial record" in capsys.readouterr().err
    rc, out, err = _bench(capsys, pol, "--trials", "2", "--out", str(run))
    assert rc == 0 and "kept 1 of 2 trials" in err and "line 2 is not a trial record" in err
    assert [r["id"] for r in _records(run)] == [r["id"] for r in _records(src)]


@pytest.mark.sim
@pytest.mark.slow
def test_full_disk_is_one_line_and_keeps_finished_trials(nograsp_run, tmp_path, capsys, monkeypatch):
    pol, _ = nograsp_run
    run = tmp_path / "run"
    real_open = Path.open
    writes = []

    def full_after_one(self, mode="r", *a, **kw):
        if self.name == "trials.jsonl" and mode == "a":
            writes.append(1)
            if len(writes) > 1:
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(self))
        return real_open(self, mode, *a, **kw)

    monkeypatch.setattr(Path, "open", full_after_one)
    rc, out, err = _bench(capsys, pol, "--trials", "3", "--out", str(run))
    assert rc == 2 and len(err.strip().splitlines()) == 1 and "No space left on device" in err
    assert len(_records(run)) == 1 and (run / "config.json").is_file()  # the finished trial is kept
    monkeypatch.setattr(Path, "open", real_open)
    rc, out, err = _bench(capsys, pol, "--trials", "3", "--out", str(run))
    assert rc == 0 and "kept 1 of 3 trials" in err


@pytest.mark.sim
@pytest.mark.slow
def test_unwritable_out_is_one_line(nograsp_run, tmp_path, capsys):
    pol, _ = nograsp_run
    (tmp_path / "afile").write_text("")
    rc, out, err = _bench(capsys, pol, "--trials", "1", "--out", str(tmp_path / "afile" / "run"))
    assert rc == 2 and len(err.strip().splitlines()) == 1 and "cannot create run folder" in err


@pytest.mark.sim
@pytest.mark.slow
def test_other_mujoco_version_refuses_resume_and_report_warns(nograsp_run, tmp_path, capsys):
    pol, src = nograsp_run
    run = _copy(src, tmp_path)
    cfg = json.loads((run / "config.json").read_text())
    installed = cfg["identity"]["mujoco"]
    cfg["identity"]["mujoco"] = "4.0.1"
    (run / "config.json").write_text(json.dumps(cfg))
    rc, out, err = _bench(capsys, pol, "--trials", "2", "--out", str(run))
    assert rc == 2 and f"mujoco version 4.0.1 -> {installed}" in err and "--restart" in err
    assert main(["bench", "report", str(run)]) == 0
    assert f"simulated with mujoco 4.0.1, mujoco {installed} is installed" in capsys.readouterr().err


@pytest.mark.sim
@pytest.mark.slow
def test_resuming_on_a_cpu_of_another_instruction_set_warns_and_records_both(nograsp_run, tmp_path, capsys):
    from simgrasp.runner.cpu import cpu_isa

    pol, src = nograsp_run
    here = cpu_isa()
    if here is None:
        pytest.skip("no x86 CPU flags in /proc/cpuinfo")
    run = _copy(src, tmp_path)
    cfg = json.loads((run / "config.json").read_text())
    assert cfg["provenance"]["machine"]["isa"] == here and cfg["provenance"]["isas"] == [here]
    other = "baseline" if here != "baseline" else "avx2"
    cfg["provenance"]["isas"] = [other]
    (run / "config.json").write_text(json.dumps(cfg))
    rc, out, err = _bench(capsys, pol, "--trials", "2", "--out", str(run))
    assert rc == 0 and f"was run on a CPU with {other} and continues on one with {here}" in err
    assert json.loads((run / "config.json").read_text())["provenance"]["isas"] == [other, here]
    rc, out, err = _bench(capsys, pol, "--trials", "2", "--out", str(run))  # both recorded: no new warning
    assert rc == 0 and "continues on one with" not in err
    rc, out, err = _bench(capsys, pol, "--trials", "2", "--out", str(run), "--restart")
    assert rc == 0 and json.loads((run / "config.json").read_text())["provenance"]["isas"] == [here]


# --- validation before any work --------------------------------------------------------------


def _no_checkpoint(monkeypatch):
    import simgrasp.policies.registry as registry

    def refuse(*a, **kw):
        raise AssertionError("the policy was resolved (checkpoint loaded) before the cheap checks")

    monkeypatch.setattr(registry, "resolve_policy", refuse)


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["single", "--seed", "-1"], "--seed must be in [0, 4294967295], got -1"),
        (["single", "--trials", "0"], "--trials must be at least 1"),
        (["single", "--trials", "1000000"], "--trials must be at most 100000"),
        (["clutter", "--episodes", "1000000"], "--episodes must be at most 100000"),
        (["single", "--workers", "0"], "--workers must be at least 1"),
        (["single", "--trial-timeout", "-5"], "--trial-timeout must be a number of seconds >= 0"),
    ],
)
def test_bounded_values_are_refused_before_the_checkpoint_loads(capsys, tmp_path, monkeypatch, argv, needle):
    _no_checkpoint(monkeypatch)
    rc = main(["bench"] + argv + ["--out", str(tmp_path / "run"), "--no-progress"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and needle in err, err
    assert not (tmp_path / "run").exists()


def test_negative_seed_in_trial_and_dataset_is_one_line(capsys, tmp_path):
    assert main(["trial", "--seed", "-1"]) == 2
    assert "--seed must be in" in capsys.readouterr().err
    out = tmp_path / "ds"
    assert main(["dataset", "generate", "--out", str(out), "--scenes", "1", "--seed", "-1", "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--seed must be in" in err
    assert not (out / "manifest.json").exists()


def test_wrong_shape_checkpoint_is_refused_before_the_run_folder_exists(tmp_path, capsys):
    from dataclasses import asdict

    import torch

    from simgrasp.data.preprocess import PreprocessConfig
    from simgrasp.nets.checkpoint import Checkpoint, save_checkpoint
    from simgrasp.nets.registry import ModelConfig, build_model

    cfg = ModelConfig(name="edinet", input_mode="rgbd")
    sd = build_model(cfg).state_dict()
    key = next(k for k, v in sd.items() if v.ndim == 4)
    sd[key] = torch.zeros(tuple(sd[key].shape[:-1]) + (sd[key].shape[-1] + 2,))
    ckpt = save_checkpoint(
        tmp_path / "bad.pt",
        Checkpoint(
            model=cfg, input_size=224, state_dict=sd, preprocess=asdict(PreprocessConfig(mode="rgbd", output_size=224))
        ),
    )
    rc = main(
        [
            "bench",
            "single",
            "--policy",
            "edinet",
            "--checkpoint",
            str(ckpt),
            "--set",
            "primitives",
            "--out",
            str(tmp_path / "run"),
            "--no-progress",
        ]
    )
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and "weights do not fit" in err
    assert not (tmp_path / "run").exists()  # a rerun with the right checkpoint at this --out is not refused


def test_a_huge_run_announces_its_plan():
    from simgrasp.bench.protocol import plan

    line = plan("single", 100_000, 2)
    assert line.startswith("plan: 100000 single trials on 2 worker(s), about ") and "min" in line
    assert plan("single", 4, 1) is None


@pytest.mark.parametrize(
    "protocol, expected", [("single", "DEFAULT_TRIAL_TIMEOUT_S"), ("clutter", "DEFAULT_EPISODE_TIMEOUT_S")]
)
def test_default_time_limit_fits_the_protocol(monkeypatch, tmp_path, protocol, expected):
    """A clutter episode (up to 30 grasps on a pile) gets the episode limit, not a single trial's."""
    import simgrasp.limits as limits
    from simgrasp.bench import protocol as runner
    from simgrasp.cli import main

    seen = {}

    def fake_execute(config, specs, fn, out, opts, score=None):
        seen["timeout"] = opts.trial_timeout
        raise SystemExit(0)

    monkeypatch.setattr(runner, "execute", fake_execute)
    with pytest.raises(SystemExit):
        main(["bench", protocol, "--policy", "geometric", "--set", "primitives", "--out", str(tmp_path / "r")])
    assert seen["timeout"] == getattr(limits, expected)


def _git(repo, *args):
    subprocess.run(
        ["git", "-C", str(repo), "-c", "user.email=t@t", "-c", "user.name=t", *args], check=True, capture_output=True
    )


def test_exported_reports_do_not_make_the_commit_dirty(tmp_path, monkeypatch):
    """A run exported into experiments/results (and the README regenerated from it) changes no code: the next
    run from the same checkout must still carry the clean commit, or it refuses to resume its own folder."""
    import simgrasp
    from simgrasp.bench import identity

    repo = tmp_path / "repo"
    state = "training/v2/object/ggcnn/last.pt"  # a training run's resumable state, rewritten every epoch
    for rel in ("simgrasp/rules.py", "README.md", "experiments/results/a/summary.json", "models/curves/m.json", state):
        (repo / rel).parent.mkdir(parents=True, exist_ok=True)
        (repo / rel).write_text("0\n")
    _git(repo, "init", "-q")
    _git(repo, "add", "-A")
    _git(repo, "commit", "-q", "-m", "x")
    monkeypatch.setattr(simgrasp, "ROOT", repo)
    clean = identity.git_commit()
    assert clean and not clean.endswith("-dirty")
    for rel in ("README.md", "experiments/results/a/summary.json", "models/curves/m.json", state):
        (repo / rel).write_text("1\n")
    assert identity.git_commit() == clean
    (repo / "simgrasp/rules.py").write_text("1\n")
    assert identity.git_commit() == clean + "-dirty"
