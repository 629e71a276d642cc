"""A benchmark run folder: config.json, trials.jsonl, summary.json, timing.json, report.md, plots, pictures.

``config.json`` holds two parts: ``run``, everything that determines the
results (protocol, policy and checkpoint hash, object set, mu, width, seed,
counts), and ``provenance``, how and where it was run (the command line to
rerun it, version, git commit, machine, dates), and ``identity``, the digests
and versions of the code and data behind the results (:mod:`.identity`).
Starting a command again on an existing folder resumes it only when ``run``
and ``identity`` are identical; a changed setting, detector or physics engine
would otherwise mix two experiments in one results file.  The one setting that
may change is the count that grows (the protocol's own, :attr:`~simgrasp.bench.protocols.base.Protocol.count_key`:
``trials``, ``episodes``): the trial plans nest, so a finished run is extended by the trials it lacks.

A command that writes into a folder holds its lock (:func:`locked`) for as long
as it works there, so two commands never run the same trials into one file.
"""

from __future__ import annotations

import datetime as _dt
import fcntl
import json
import os
import platform
import shlex
import shutil
import sys
from collections.abc import Iterator
from contextlib import contextmanager, suppress
from pathlib import Path
from typing import Any

import simgrasp
from simgrasp.bench.identity import changes, git_commit
from simgrasp.bench.summary import counted_by
from simgrasp.errors import SimgraspError
from simgrasp.runner import REJECTED_SUFFIX, warn
from simgrasp.runner.cpu import cpu_isa, cpu_model

CONFIG = "config.json"
TRIALS = "trials.jsonl"
SUMMARY = "summary.json"
TIMING = "timing.json"
REPORT = "report.md"
REPORT_HTML = "report.html"
PICTURES = "pictures"
PLOTS = "plots"
VIDEOS = "videos"
#: Each trial's film states (simgrasp.bench.film_states), until the report has filmed the ones it shows.
FILM_STATES = "film_states"
#: Held (flock) by the command working in the folder; holds its PID.
LOCK = ".lock"


def write_text_atomic(path: Path, text: str) -> Path:
    """Write ``path`` through a temporary file renamed over it: a failure (a full disk) leaves the old
    file, or none, never a truncated one; a one-line error that names the file."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    try:
        tmp.write_text(text)
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        kept = "the previous one is kept" if path.exists() else "nothing was written"
        raise SimgraspError(f"cannot write {path}: {exc.strerror or exc}; {kept}") from None
    return path


def write_json(path: Path, obj: Any) -> None:
    """Deterministic JSON (sorted keys, fixed indent), written atomically."""
    write_text_atomic(path, json.dumps(obj, indent=2, sort_keys=True) + "\n")


def read_json(path: Path) -> Any:
    try:
        return json.loads(Path(path).read_text())
    except FileNotFoundError:
        raise SimgraspError(f"not found: {path}") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise SimgraspError(f"{path} is not valid JSON: {exc}") from None
    except OSError as exc:  # a directory, no permission
        raise SimgraspError(f"cannot read {path}: {exc.strerror or exc}") from None


def _kind(x: Any) -> str:
    return "null" if x is None else f"a JSON {type(x).__name__.replace('dict', 'object').replace('list', 'array')}"


def read_config(run_dir: Path) -> dict:
    """A run folder's config.json, checked to be one: an object whose ``run`` (and ``provenance`` and
    ``identity``, where present) are objects.  One-line error otherwise, before anything reads a key."""
    path = Path(run_dir) / CONFIG
    if not path.exists():
        raise SimgraspError(f"{run_dir} is not a simgrasp run folder (no {CONFIG})")
    cfg = read_json(path)
    if not isinstance(cfg, dict):
        raise SimgraspError(f"{path} is not a simgrasp run config: it holds {_kind(cfg)}, not an object")
    for key in ("run", "provenance", "identity"):
        if (key == "run" or key in cfg) and not isinstance(cfg.get(key), dict):
            raise SimgraspError(
                f"{path} is not a simgrasp run config: its {key!r} is {_kind(cfg.get(key))}, not an object"
            )
    if not isinstance(cfg["run"].get("protocol"), str):
        raise SimgraspError(f"{path} is not a simgrasp run config: its 'run' names no protocol")
    return cfg


def _holder(fd: int) -> str:
    try:
        pid = os.pread(fd, 32, 0).decode().strip()
    except (OSError, UnicodeDecodeError):
        pid = ""
    return f"PID {pid}" if pid.isdigit() else "PID unknown"


@contextmanager
def locked(out_dir: Path) -> Iterator[Path]:
    """Hold ``out_dir``'s lock (created with the folder) while a command writes into it.

    A second command gets a one-line error naming the holder's PID instead of running the same
    trials into the same file.  ``flock``: the kernel drops the lock when its holder dies, so a
    killed run never blocks its folder.  The lock file is removed on release, while still locked;
    a command that opened it just before checks that it locked the file now at that path, else
    tries again.  Where the file system has no locks (some network mounts) the command warns and
    goes on unlocked.
    """
    out_dir = Path(out_dir)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise SimgraspError(f"cannot create run folder {out_dir}: {exc.strerror or exc}") from None
    path = out_dir / LOCK
    while True:
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise SimgraspError(f"cannot create the lock file {path}: {exc.strerror or exc}") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _holder(fd)
            os.close(fd)
            raise SimgraspError(
                f"{out_dir} is in use by another simgrasp command ({holder}): wait for it to "
                f"finish, or choose another --out"
            ) from None
        except OSError as exc:
            os.close(fd)
            warn(f"cannot lock {out_dir} ({exc.strerror or exc}): make sure no other command writes into it")
            yield out_dir
            return
        try:
            if os.fstat(fd).st_ino == os.stat(path).st_ino:
                break
        except FileNotFoundError:
            pass
        os.close(fd)  # its holder removed the file between our open and our lock
    try:
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        yield out_dir
    finally:
        with suppress(OSError):
            path.unlink()
        os.close(fd)


def provenance(command: list[str]) -> dict:
    versions = {"python": platform.python_version()}
    for mod in ("mujoco", "numpy", "torch"):
        m = sys.modules.get(mod)
        if m is not None:
            versions[mod] = getattr(m, "__version__", "?")
    return {
        "command": shlex.join(command),
        "argv": shlex.join(sys.argv),
        "cwd": os.getcwd(),
        "simgrasp_version": simgrasp.__version__,
        "git_commit": git_commit(),
        "versions": versions,
        "machine": {
            "host": platform.node(),
            "platform": platform.platform(),
            "cpus": os.cpu_count(),
            "processor": platform.processor() or platform.machine(),
            "cpu": cpu_model(),
            "isa": cpu_isa(),
        },
        "date": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M:%S UTC"),
    }


def _diff(a: dict, b: dict, prefix: str = "") -> list[str]:
    out = []
    for k in sorted(set(a) | set(b)):
        va, vb = a.get(k, "<unset>"), b.get(k, "<unset>")
        if isinstance(va, dict) and isinstance(vb, dict):
            out += _diff(va, vb, f"{prefix}{k}.")
        elif isinstance(va, list) and isinstance(vb, list) and va != vb and len(va) + len(vb) > 8:
            gone, new = sorted(set(map(str, va)) - set(map(str, vb))), sorted(set(map(str, vb)) - set(map(str, va)))
            out.append(f"{prefix}{k}: -{gone[:3]} +{new[:3]}" if gone or new else f"{prefix}{k}: reordered")
        elif va != vb:
            out.append(f"{prefix}{k}: {va} -> {vb}")
    return out


def _isas(out_dir: Path, old: dict, isa: str | None) -> list[str]:
    """The instruction sets of the CPUs that ran a folder (``provenance.isas``), this one added; ``old``: the
    provenance of the run resumed ({} for a new or restarted one).

    Resuming on another is allowed (the results stay valid) but warned about: its records will not be
    byte-for-byte those one kind of CPU makes (:mod:`simgrasp.runner.cpu`).  Only the CPU that runs the
    command is seen, not a Ray cluster's other nodes.
    """
    seen = list(old.get("isas") or [x for x in [(old.get("machine") or {}).get("isa")] if x])
    if isa and seen and isa not in seen:
        warn(
            f"{out_dir} was run on a CPU with {', '.join(seen)} and continues on one with {isa}: its records "
            f"will not be bit-identical to a run made on one kind of CPU (rerun with --restart for that)"
        )
    return seen + [isa] if isa and isa not in seen else seen


#: What ``--restart`` removes from a run folder: everything a run writes except config.json (rewritten by
#: :func:`prepare`) and the lock the command holds; and every ``*.tmp`` a killed writer left.
RESULTS = (TRIALS, TRIALS + REJECTED_SUFFIX, SUMMARY, TIMING, REPORT, REPORT_HTML, PICTURES, PLOTS, VIDEOS, FILM_STATES)


def discard_results(out_dir: Path) -> None:
    """Remove a run's results (``--restart``), before the new config is written: a restart cut short leaves
    the old config or the new one alone, never old results beside a new config."""
    out_dir = Path(out_dir)
    for p in [out_dir / name for name in RESULTS] + sorted(out_dir.glob("*.tmp")):
        try:
            if p.is_dir() and not p.is_symlink():
                shutil.rmtree(p)
            elif p.exists() or p.is_symlink():
                p.unlink()
        except OSError as exc:
            raise SimgraspError(f"--restart cannot remove {p}: {exc.strerror or exc}") from None


def _counts(old: dict, new: dict) -> tuple[dict, list[str], str | None]:
    """(``old`` with the grown count of ``new``, what grows in words, the refusal of a shrinking count).

    The count is the protocol's :attr:`~simgrasp.bench.protocols.base.Protocol.count_key`: every protocol's
    trial plan nests (the first N trials of a plan for N + k are the plan for N), so the trials a folder
    holds are the first ones of the larger run."""
    same, grown, shrunk = dict(old), [], None
    # the registry as the counts see it (summary.COUNTED): the registry itself imports the protocols, which
    # import this module
    k = counted_by(new).count_key
    a, b = old.get(k), new.get(k)
    if isinstance(a, int) and isinstance(b, int) and a != b:
        same[k] = b
        if b > a:
            grown.append(f"{a} -> {b} {k}")
        else:
            shrunk = (
                f"holds a run of {a} {k}: --{k} {b} does not shrink it (its {a} results are kept); "
                f"rerun with --{k} {a} to resume it (or more to extend it), --restart to start again "
                f"with {b}, or choose another --out"
            )
    return same, grown, shrunk


def _old_plan(old: dict, new: dict) -> bool:
    """The folder was made with the alphabetical trial plan (no ``trial_plan``) and this run would use another."""
    return "trial_plan" in new and "trial_plan" not in old


#: Identity keys a committed result does not depend on by themselves: the commit and the package version
#: that ran it change with every edit, and what of the code decides outcomes is the grasp physics version's
#: to say (:data:`simgrasp.cell.rules.PHYSICS_VERSION`).
NOT_DECIDING = ("git_commit", "simgrasp_version")


def stale_reasons(old: dict, run: dict, identity: dict, ignore: tuple[str, ...] = NOT_DECIDING) -> list[str]:
    """Why a run folder's results (its config.json, ``old``) are not what ``run`` with ``identity`` would give
    today, in words; [] when a new run of the same command would run under the same conditions.

    The same comparison as :func:`prepare`'s refusal to resume, but for the identity keys in ``ignore``: by
    default the commit and the package version (:data:`NOT_DECIDING`), so that a committed result is current
    until its checkpoint, policy code, objects, grasp physics, settings or engine versions change;
    ``ignore=()`` asks whether :func:`prepare` would resume the folder (a larger count aside)."""
    new_run = json.loads(json.dumps(run))
    if _old_plan(old["run"], new_run):
        return [f"trial plan: alphabetical -> {new_run['trial_plan']}"]
    mine = None if old.get("identity") is None else {k: v for k, v in old["identity"].items() if k not in ignore}
    return changes(mine, {k: v for k, v in identity.items() if k not in ignore}) + _diff(old["run"], new_run)


def prepare(out_dir: Path, run: dict, command: list[str], identity: dict | None = None, restart: bool = False) -> Path:
    """Create or reopen ``out_dir`` for ``run``.

    An existing folder is resumed only when its settings (``run``) and its
    identity (checkpoint, policy source, objects, versions: :mod:`.identity`)
    are unchanged, but for a larger count (the protocol's ``count_key``: the run is extended);
    otherwise the refusal names what changed.  ``restart`` discards the folder's
    results and starts again.
    """
    out_dir = Path(out_dir)
    cfg_path = out_dir / CONFIG
    trials = out_dir / TRIALS
    if trials.exists() and not trials.is_file():
        raise SimgraspError(f"{trials} is not a file: move it away (or choose another --out)")
    prov = provenance(command)
    resumed: dict = {}
    if cfg_path.exists() and restart:
        discard_results(out_dir)  # even when the old config is unreadable: the user asked to discard it
        prov["created"] = prov["date"]
    elif cfg_path.exists():
        try:
            old = read_config(out_dir)
        except SimgraspError as exc:
            raise SimgraspError(
                f"{exc}; rerun with --restart to discard the folder's results and start again, or choose another --out"
            ) from None
        new_run = json.loads(json.dumps(run))
        if _old_plan(old["run"], new_run):
            raise SimgraspError(
                f"{out_dir} was made with the old trial plan (the objects in alphabetical order); this version "
                f"draws trials with the {new_run['trial_plan']} plan and does not mix the two in one run: its "
                f"results stay readable (bench report, bench replay); rerun with --restart to start it again, or "
                f"choose another --out"
            )
        same, grown, shrunk = _counts(old["run"], new_run)
        changed = _diff(same, new_run)
        if identity is not None:
            changed = changes(old.get("identity"), identity) + changed
        if changed:
            raise SimgraspError(
                f"{out_dir} holds a run with other settings or code ({'; '.join(changed[:3])}): rerun with "
                f"--restart to discard its results and start again, or choose another --out"
            )
        if shrunk:
            raise SimgraspError(f"{out_dir} {shrunk}")
        if grown:
            print(f"extending {out_dir}: {', '.join(grown)}", file=sys.stderr)
        resumed = old.get("provenance", {})
        prov["created"] = resumed.get("created", resumed.get("date"))
    else:
        if out_dir.exists() and trials.exists():
            raise SimgraspError(f"{out_dir} has {TRIALS} but no {CONFIG}: not a simgrasp run folder")
        try:
            out_dir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise SimgraspError(f"cannot create run folder {out_dir}: {exc.strerror or exc}") from None
        prov["created"] = prov["date"]
    prov["isas"] = _isas(out_dir, resumed, prov["machine"]["isa"])
    cfg = {"run": run, "provenance": prov}
    if identity is not None:
        cfg["identity"] = identity
    try:
        write_json(cfg_path, cfg)
    except OSError as exc:
        raise SimgraspError(f"cannot write {cfg_path}: {exc.strerror or exc}") from None
    return out_dir
