"""A run's identity: digests and versions of everything that decides its results besides its settings.

The settings (``config.json`` ``run``: protocol, policy name, mu, seed...) say
what was asked for; the identity says what answered: the checkpoint's bytes,
the source of a user's detector and of the local modules it imports, the versions of the installed
packages it imports, its settings and the files they name, the object set's full specification, the
simgrasp version and commit, and the mujoco and torch versions.  A run
folder is resumed only when both are unchanged, so one results file never
mixes the output of two detectors or two physics engines.
"""

from __future__ import annotations

import dataclasses
import hashlib
import subprocess
from collections.abc import Iterable
from importlib import metadata
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

import simgrasp
from simgrasp import embodiments, plugin_source
from simgrasp.cell import rules
from simgrasp.policies.registry import PolicySpec, policy_snapshot, settings_files

if TYPE_CHECKING:
    from simgrasp.objects.spec import ObjectSpec

#: Identity keys in the words a refusal uses.
LABELS = {
    "checkpoint_sha256": "checkpoint",
    "policy_sources": "policy source",
    "policy_settings": "policy settings",
    "policy_files": "file named by a --policy-arg",
    "policy_packages": "installed package the policy imports",
    "objects_sha256": "object set",
    "physics": "grasp physics version",
    "simgrasp_version": "simgrasp version",
    "git_commit": "simgrasp commit",
    "mujoco": "mujoco version",
    "torch": "torch version",
}


def package_version(name: str) -> str | None:
    """The installed version of a distribution (without importing it), or None."""
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return None


def _feed(h: Any, x: Any) -> None:
    """Feed ``x`` to the hash in a canonical form: dataclass fields, sorted dicts, array bytes."""
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        h.update(type(x).__name__.encode() + b"(")
        for f in dataclasses.fields(x):
            h.update(f.name.encode() + b"=")
            _feed(h, getattr(x, f.name))
        h.update(b")")
    elif isinstance(x, dict):
        h.update(b"{")
        for k in sorted(x, key=str):
            _feed(h, k)
            _feed(h, x[k])
        h.update(b"}")
    elif isinstance(x, (list, tuple)):
        h.update(b"[")
        for v in x:
            _feed(h, v)
        h.update(b"]")
    elif isinstance(x, np.ndarray):
        a = np.ascontiguousarray(x)
        h.update(f"array{a.dtype.str}{a.shape}".encode() + a.tobytes())
    else:
        h.update(f"{type(x).__name__}:{x!r};".encode())


def objects_digest(objects: Iterable[ObjectSpec]) -> str:
    """sha256 over the full specification of every object (geometry, mass, friction, material...), by name."""
    h = hashlib.sha256()
    for obj in sorted(objects, key=lambda o: o.name):
        _feed(h, obj)
    return h.hexdigest()


def folder_digest(folder: Path, every_file: bool = False) -> str:
    """sha256 over the files that define an object folder's objects (names and bytes): a resumed run must see
    the same objects.  Only those (:func:`simgrasp.objects.store.object_files`): a NOTES.txt is not an object.
    A folder that holds nothing else has the digest it had when every file was hashed; ``every_file``: that
    older digest (runs recorded before 2026-12-21), for a replay of such a run."""
    from simgrasp.objects.store import object_files  # lazy: ~0.15 s, and `simgrasp --help` imports this module

    folder = Path(folder)
    h = hashlib.sha256()
    for f in sorted(p for p in folder.rglob("*") if p.is_file()) if every_file else object_files(folder):
        h.update(str(f.relative_to(folder)).encode() + b"\0" + f.read_bytes())
    return h.hexdigest()


#: Tracked files the benchmark's own exporters write (experiments/bench_results.py, the README and report
#: generators, experiments/rectangle_accuracy.py's curves) and the trainers write (training/): they change no
#: result, so a checkout whose only changes are these is not ``-dirty`` (else every run after the first export
#: refused to resume its folder).
GENERATED_PATHSPECS = (
    ":(exclude,glob)**/*.md",
    ":(exclude)experiments/results",
    ":(exclude)models/curves",
    ":(exclude)experiments/rectangle_accuracy.json",
    # unfinished training runs' resumable state, rewritten every epoch while benchmarks run beside them; no
    # run reads it (a network policy reads models/, whose checkpoint's sha256 is in the identity)
    ":(exclude)training",
)


def git_commit() -> str | None:
    """The checkout's commit (with ``-dirty`` when tracked files other than generated reports changed:
    :data:`GENERATED_PATHSPECS`), or None outside git."""
    try:
        rev = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=simgrasp.ROOT, capture_output=True, text=True, timeout=10
        )
        if rev.returncode != 0:
            return None
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no", "--", ".", *GENERATED_PATHSPECS],
            cwd=simgrasp.ROOT,
            capture_output=True,
            text=True,
            timeout=10,
        )
        return rev.stdout.strip() + ("-dirty" if dirty.stdout.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return None


def run_identity(
    policy: PolicySpec, objects: Iterable[ObjectSpec], source: dict | None = None, embodiment: str | None = None
) -> dict:
    """The identity of a run of ``policy`` (a PolicySpec) on ``objects`` with this installation.

    ``source``: the user policy's code as the run snapshotted it (:func:`~simgrasp.policies.registry.policy_snapshot`,
    taken here if not given): the digests of its files (``policy_sources``: the plug-in and every local
    module it imports) and the versions of the installed packages it imports (``policy_packages``).
    """
    if source is None:
        source = policy_snapshot(policy)
    return {
        "checkpoint_sha256": policy.checkpoint_sha256,
        "policy_sources": plugin_source.digests(source) if source else {},
        "policy_packages": (source or {}).get("packages") or None,
        "policy_settings": policy.settings,
        "policy_files": settings_files(policy) or None,
        "objects_sha256": objects_digest(objects),
        "physics": rules.PHYSICS_VERSION,  # an identity without it was made on version 1
        # the robot (simgrasp.embodiments); a change is the run config's ("embodiment"), so not in LABELS
        "embodiment": embodiment or embodiments.DEFAULT,
        "simgrasp_version": simgrasp.__version__,
        "git_commit": git_commit(),
        "mujoco": package_version("mujoco"),
        "torch": package_version("torch"),
    }


def changes(old: dict | None, new: dict) -> list[str]:
    """What differs between two identities, in words ('policy source /x/det.py', 'mujoco version 4.0.1 -> 4.1.0')."""
    if old is None:
        return ["identity (the folder was made before simgrasp recorded one)"]
    out = []
    for key, label in LABELS.items():
        a, b = old.get(key, 1 if key == "physics" else None), new.get(key)
        if a == b:
            continue
        if isinstance(a, dict) and isinstance(b, dict):
            files = sorted(k for k in set(a) | set(b) if a.get(k) != b.get(k))
            out.append(f"{label} {', '.join(files)}")
        elif key in ("checkpoint_sha256", "objects_sha256"):
            out.append(f"{label} (sha256 {str(a)[:12]} -> {str(b)[:12]})")
        else:
            out.append(f"{label} {a} -> {b}")
    return out
