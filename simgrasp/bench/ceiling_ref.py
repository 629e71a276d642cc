"""The ceiling beside the policy under test: the committed ceiling-oracle run on the same trials.

Every report prints the benchmark's measured upper bound (the ceiling oracle,
``--policy oracle``) next to its own result when a committed ceiling run of the
same trials exists in ``experiments/results/`` (``python experiments/bench_results.py
single-oracle`` and the like): the same trial specs (:data:`SAME`: with a clutter preset's scenes,
workspace and carrier) and the same conditions the trials ran under (:data:`SAME_CONDITIONS`: grasp
force, grasp depth, island sleeping, the robot and its closing, and the sensor model: camera, depth
noise, calibration error).  A run on other settings says which setting differs, or
that no ceiling of its trials is committed.
"""

from __future__ import annotations

import json
from pathlib import Path

import simgrasp

#: Run-config fields that must agree for the ceiling to be "the same trials" (the trial specs): with a
#: clutter preset's scene kind, workspace and carrier (a vgn-pile run with the arm is not the packed
#: scenes' or the floating hand's; absent: the arm and the protocol's own scenes) and the trial plan.
SAME = (
    "protocol",
    "objects",
    "objects_sha256",
    "seed",
    "trials",
    "episodes",
    "n_objects",
    "mu",
    "mus",
    "width",
    "max_consecutive_failures",
    "attempts_factor",
    "trial_plan",
    "preset",
    "scene",
    "workspace",
    "carrier",
)
#: Run-config fields of the conditions the trials ran under, which must agree too: a run with another
#: sensor, robot or hand setting is not set beside a ceiling made without it.  ``grasp_depth`` is
#: compared only where both configs record it (ceiling runs made before it was recorded planned their
#: own depth); ``embodiment`` and ``close`` are recorded only when not the default (the Panda with the
#: Franka Hand, position-controlled closing).
SAME_CONDITIONS = ("grasp_force", "sleep", "sensor", "grasp_depth", "embodiment", "close")
#: Absent in configs of runs made without these (recorded only when on or once they existed).
_ONLY_IF_BOTH = frozenset({"grasp_depth"})
_OFF_WHEN_ABSENT = {"sleep": False}


def _show(v: object) -> str:
    """A condition's value in a refusal: a hand's close settings by their mode, absent as the default."""
    if v is None:
        return "default"
    if isinstance(v, dict) and "mode" in v:
        return str(v["mode"])
    return str(v)


def results_dir() -> Path:
    return simgrasp.ROOT / "experiments" / "results"


def condition_differences(ceiling: dict, run: dict) -> list[str]:
    """The conditions (:data:`SAME_CONDITIONS`) in which two run configs differ, as "name ceiling's vs run's"."""
    out = []
    for k in SAME_CONDITIONS:
        a, b = ceiling.get(k, _OFF_WHEN_ABSENT.get(k)), run.get(k, _OFF_WHEN_ABSENT.get(k))
        if a == b or (k in _ONLY_IF_BOTH and (a is None or b is None)):
            continue
        if k != "sensor":
            out.append(f"{k} {_show(a)} vs {_show(b)}")
        elif isinstance(a, dict) and isinstance(b, dict):  # the sensor: name the parts that differ
            out += [
                f"{k} {sub} {a.get(sub)} vs {b.get(sub)}"
                for sub in sorted(set(a) | set(b))
                if a.get(sub) != b.get(sub) and not sub.endswith("_params")
            ]
            if not any(x.startswith(f"{k} ") for x in out):  # only a preset's parameters differ
                out.append(f"{k} parameters")
        elif isinstance(a, dict) or isinstance(b, dict):  # one config predates the sensor model
            out.append(f"{k} {'recorded' if a else 'not recorded'} vs {'recorded' if b else 'not recorded'}")
        else:
            out.append(f"{k} {a} vs {b}")
    return out


def _ceilings(run: dict) -> list[tuple[str, dict, Path]]:
    """(folder name, config, folder) of every committed ceiling run on the same trial specs as ``run``."""
    root = results_dir()
    if not root.is_dir():
        return []
    found = []
    for d in sorted(root.iterdir()):
        try:
            cfg = json.loads((d / "config.json").read_text())
            if cfg["run"].get("policy", {}).get("kind") == "ceiling" and all(
                cfg["run"].get(k) == run.get(k) for k in SAME
            ):
                found.append((d.name, cfg, d))
        except (OSError, ValueError, KeyError):
            continue
    return found


def _matching(ceilings: list[tuple[str, dict, Path]], run: dict) -> tuple[str, dict, dict] | None:
    """(folder name, summary, config) of the first of ``ceilings`` ran under the conditions of ``run``, or None."""
    for name, cfg, d in ceilings:
        if not condition_differences(cfg["run"], run):
            try:
                return name, json.loads((d / "summary.json").read_text()), cfg
            except (OSError, ValueError):
                continue
    return None


def find_ceiling(run: dict) -> tuple[str, dict, dict] | None:
    """(folder name, summary, config) of a committed ceiling run on the same trials and conditions, or None."""
    if run.get("policy", {}).get("kind") == "ceiling":
        return None
    return _matching(_ceilings(run), run)


def ceiling_lines(run: dict, result: str) -> list[str]:
    """Report lines: the ceiling's figure beside ``result`` (this run's), or why there is none."""
    if run.get("policy", {}).get("kind") == "ceiling":
        return [
            "This run is the ceiling oracle: the benchmark's measured upper bound (candidates tried in a copy "
            "of the physics state before one is executed).",
            "",
        ]
    ceilings = _ceilings(run)  # the folder scanned once: for the match, else for why none matches
    found = _matching(ceilings, run)
    if found is None:
        if ceilings:
            name, ccfg, _ = ceilings[0]
            why = ", ".join(condition_differences(ccfg["run"], run))
            return [
                f"Ceiling: not shown: the committed ceiling-oracle run on these trials (`experiments/results/{name}`) "
                f"ran under other conditions ({why}; the ceiling's first), so none is set beside this run.",
                "",
            ]
        return [
            "Ceiling: no committed ceiling-oracle run on the same trials (`--policy oracle`, same set, seed, "
            "trials, mu, grasp force and sensor) to print beside this one.",
            "",
        ]
    name, s, cfg = found
    t = s.get("total", {})  # a mu sweep's summary has none: it is per mu
    if "success_rate" in t:
        ceil = f"{t['success']}/{t['trials']} ({100 * t['success_rate']:.1f} %)"
    elif "grasp_success_rate" in t:
        ceil = (
            f"grasp success {t['successes']}/{t['attempts']} ({100 * t['grasp_success_rate']:.1f} %), declutter "
            f"{100 * t['declutter_rate']:.1f} % of the objects drawn"
        )
        if t.get("declutter_rate_start") is not None:
            ceil += f", {100 * t['declutter_rate_start']:.1f} % of those at the start"
    else:
        ceil = ", ".join(f"mu {m}: {100 * c['success_rate']:.0f} %" for m, c in sorted(s["per_mu"].items()))
    commit = str(cfg.get("provenance", {}).get("git_commit") or "?")[:12]
    return [
        f"**Ceiling** on the same trials (ceiling oracle, `experiments/results/{name}`, commit `{commit}`): "
        f"{ceil}; this run: {result}.",
        "",
    ]
