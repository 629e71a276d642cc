"""Calibrate every deformable's flex against its material card, squeezed by the hand's pads.

    python experiments/physics/calibrate.py            # measure what is missing or stale, write both files
    python experiments/physics/calibrate.py --all      # measure every deformable again
    python experiments/physics/calibrate.py --report-only

For each deformable of ycb50 and household50 (``material.deformable``): compression tests
(:mod:`simgrasp.datagen.calibration`) at 4 jaw yaws and 2 heights, the force cap ramped to
the default grasp force or 1.5 x the card's first-yield force, whichever is larger.  The
flex's Young's modulus factor starts at its last calibration's (1 for a new object); each
round multiplies it by card k / measured k (the median over the tests: the force is linear
in E; x10 where no test has an elastic window, a flex that gives way under the contact force
alone) until the median is within
:data:`CONVERGED` of the card or :data:`ROUNDS` are spent; then the tests are run once more
with the final factor (unless the last round was at it), and those are the committed fit.  The only target is the card.

Each object's flex form (its trilinear grid and pinned nodes) is :data:`FORMS`' where it has
one, else the default (:data:`simgrasp.objects.flexcal.DEFAULT_FORM`), with the measured
reason beside it.

Writes ``assets/objects/flex_calibration.json`` (the factors and forms the flex build reads,
:mod:`simgrasp.objects.flexcal`, with the fit and the card beside each) and
``experiments/physics/calibration.md`` (card, measured, ratio, per yaw and height).
Resumable: an object whose card and form are the ones its entry was measured with is kept
(``--all`` measures it again).
"""

from __future__ import annotations

import argparse
import copy
import json
import platform
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from simgrasp.datagen import calibration as cal  # noqa: E402
from simgrasp.embodiments import default_hand  # noqa: E402
from simgrasp.objects import flexcal  # noqa: E402
from simgrasp.objects.geometry import squeeze_width  # noqa: E402
from simgrasp.objects.household import load_household50  # noqa: E402
from simgrasp.objects.ycb50 import load_ycb50  # noqa: E402

HERE = Path(__file__).resolve().parent
REPORT = HERE / "calibration.md"
COMMAND = "python experiments/physics/calibrate.py"
#: The band the issue asks for (card within +-25 %), checked by tests/test_calibration.py.
BAND = 0.25
#: A round stops when the median stiffness is this close to the card's.
CONVERGED = 0.05
ROUNDS = 6
#: The factors a calibration may use: below them the flex is no longer a material (a 50 kPa foam
#: at 1/100 is 500 Pa, softer than its own weight allows), and a measured stiffness that has not
#: come to the card by then does not follow E (the pads meet the pinned base): not converged.  The
#: top is high because MuJoCo takes a surface flex's skin radius as its elements' thickness: a thin
#: cup's skin of half its wall (simgrasp/objects/mjcf.py, flex_radius) makes the flex 3-6x softer
#: than the 2 mm skin (065-j at factor 15.6: 3.35 kN/m at 2 mm, 0.62 kN/m at 0.88 mm; docs/facts.md).
FACTOR_RANGE = (0.01, 1000.0)
#: The force cap's top: at least the default grasp force, and past the card's first yield.
YIELD_MARGIN = 1.5


#: Flex forms other than the default, each with the measured reason (experiments/physics/calibration.md;
#: the default form's ratios and each form's are in docs/physics.md).  Tall bodies keep the pinned base;
#: a low foam block squeezed near its pinned base meets a stiffer body than near its top, which no one
#: factor undoes, while the real block rests on the table, free to spread at its base.
FORMS: dict[str, tuple[flexcal.FlexForm, str]] = {
    "061_foam_brick": (
        flexcal.FlexForm((2, 2, 2), "base_ends"),
        "51 mm foam block: with its base pinned the pads met 0.4-0.7x the card 17.5 mm below the top and "
        "1.3-3.3x at 32.5 mm; pinned only at the base's ends along its 77 mm side, 0.37-0.46x at factor 1.14 "
        "at every yaw and height (one factor brings that into the band)",
    ),
    "sponge": (
        flexcal.FlexForm((2, 2, 2), "base_ends"),
        "30 mm sponge: with its base pinned 0.25x the card 8.5 mm below the top and 1.8-2.1x at 16 mm "
        "(finer grids, 1 x 1 x 6 cells, kept 0.23x and 1.0x); pinned only at the base's ends along its 110 mm "
        "side, 0.082-0.096x at factor 0.15 at both heights",
    ),
    "chips_can": (
        flexcal.FlexForm((1, 1, 8), "base"),
        "253 mm tube: two cells of 127 mm put the pads 17.5 mm below the top by the free top nodes (0.66x) "
        "and at 32.5 mm nearer the mid nodes (1.33x); eight cells of 32 mm, 0.46-0.48x at both heights "
        "at factor 3.8",
    ),
}


def form_of(name: str) -> flexcal.FlexForm:
    """The flex form the calibration gives an object (:data:`FORMS`, else the default)."""
    return FORMS[name][0] if name in FORMS else flexcal.DEFAULT_FORM


def deformables() -> list[tuple[str, object]]:
    """(set name, object) of every deformable of ycb50 and household50."""
    out = []
    for set_name, load in (("ycb50", load_ycb50), ("household50", load_household50)):
        out += [(set_name, o) for o in load() if o.material.deformable]
    return out


def _with_factor(obj, factor: float):
    o = copy.deepcopy(obj)
    o.meta[flexcal.OVERRIDE] = float(factor)
    o.meta[flexcal.OVERRIDE_FORM] = form_of(obj.name).to_dict()
    return o


def _median_k(tests) -> float | None:
    ks = [t.stiffness for t in tests if t.stiffness is not None and t.stiffness > 0]
    return float(np.median(ks)) if ks else None


def beyond_one_yaw(obj, top: float) -> list[dict]:
    """Tests of a body the default hand opens around at one yaw only (all its fit's tests at one yaw: 026_sponge,
    78.9 mm across its scan in an 80 mm stroke), so that its flex is seen at more than one yaw and height.

    Yaws: :data:`simgrasp.datagen.calibration.N_YAWS` over the contiguous range around its narrowest direction
    where its whole extent fits the widest hand shipped (its opening, no clearance: the range some hand can
    grasp it over), on a bench opening that far plus the clearance on both sides.  Heights: the bench's deepest
    (its fit's) and the lowest TCP itself, at which every grasp on a body this low is executed (the oracle plans
    no lower, an image grasp is raised to it).  Not part of the fit: reported beside it.
    """
    from simgrasp import embodiments
    from simgrasp.objects.mjcf import object_vertices

    hand = default_hand()
    widest = max(embodiments.get(n).hand.max_width for n in embodiments.names())
    # yaws_for keeps the clearance inside the stroke it is given: a bench that much wider fits ``widest``
    stroke = widest + 2 * cal.CLEARANCE
    height = float(np.ptp(object_vertices(obj)[:, 2]))
    depths = [cal.depths_for(obj, hand.min_tcp_height, hand.pad_height)[-1], height - hand.min_tcp_height]
    return [cal.squeeze(obj, y, dep, top, stroke).summary() for dep in depths for y in cal.yaws_for(obj, stroke)]


def calibrate(obj, progress, start: float = 1.0) -> dict:
    """Measure ``obj``'s factor (module doc), from ``start`` (the factor of its last calibration, where it has one:
    the measurement converges to the same factor from any start, in fewer rounds from a near one)."""
    hand = default_hand()
    card_k = float(obj.material.stiffness)
    f_y = cal.card_yield_force(obj)
    top = max(hand.default_force, YIELD_MARGIN * f_y) if f_y is not None else hand.default_force
    factor, rounds = float(start), []
    last: tuple[float, list] | None = None  # the factor of the last round and its tests
    for r in range(ROUNDS):
        t0 = time.time()
        last = (factor, cal.measure(_with_factor(obj, factor), top, hand.max_width))
        k = _median_k(last[1])
        rounds.append({"young_factor": round(factor, 5), "median_stiffness": None if k is None else round(k, 2)})
        progress(f"  round {r}: factor {factor:.4g}, median k {k} N/m (card {card_k:g}), {time.time() - t0:.1f} s")
        if k is None:  # no elastic window: the flex gave way past 30 % of its width under the contact force
            if factor * 10.0 > FACTOR_RANGE[1]:
                break
            factor *= 10.0
            continue
        if abs(k / card_k - 1.0) <= CONVERGED:
            break
        nxt = factor * card_k / k
        if not FACTOR_RANGE[0] <= nxt <= FACTOR_RANGE[1]:
            progress(f"  stopped: the next factor {nxt:.3g} leaves {FACTOR_RANGE}; the stiffness does not follow E")
            break
        factor = nxt
    # the committed fit: the tests at the final factor (the last round's, when it ended on that factor)
    tests = (
        last[1]
        if last is not None and last[0] == factor
        else cal.measure(_with_factor(obj, factor), top, hand.max_width)
    )
    rows = []
    for t in tests:
        s = t.summary()
        f, x = np.asarray(t.force), np.asarray(t.compression)
        at = np.flatnonzero(f >= hand.default_force)
        s["compression_at_default_force"] = round(float(x[at[0]]), 6) if len(at) else None
        rows.append(s)
    form = form_of(obj.name)
    one_yaw = len({round(t.yaw_deg, 6) for t in tests}) == 1
    return {
        "young_factor": round(factor, 6),
        **({"beyond_one_yaw": beyond_one_yaw(_with_factor(obj, factor), top)} if one_yaw else {}),
        **({} if form == flexcal.DEFAULT_FORM else {"flex_form": form.to_dict(), "form_reason": FORMS[obj.name][1]}),
        "card_stiffness": card_k,
        "card_yield_strain": obj.material.yield_strain,
        "card_yield_force": None if f_y is None else round(f_y, 3),
        "squeeze_width": round(squeeze_width(obj), 5),
        "force_cap": round(top, 3),
        "rounds": rounds,
        "tests": rows,
    }


def write(doc: dict) -> None:
    flexcal.CALIBRATION.write_text(json.dumps(doc, indent=1) + "\n")


def report(doc: dict) -> str:
    lines = [
        "# Deformables: the flex against its material card",
        "",
        f"_Generated by `{COMMAND}` ({doc['machine']}; MuJoCo {doc['mujoco']}), last measured "
        f"{doc['date']}. Regenerate, never edit._",
        "",
        "Each deformable of ycb50 and household50 stands alone on the cell's table and is squeezed by the "
        "default hand's pads on the floating-hand rig (`simgrasp/datagen/calibration.py`): the jaws close "
        "onto it at 0.5 N, then the force cap is ramped geometrically over 0.6 s to the force cap below. "
        "Measured stiffness: the slope of squeeze on compression up to 30 % of the width. Yield force: the "
        "squeeze when the body's ovalisation (its width through its centre along the jaw axis, from the "
        "flex) crosses the card's yield strain. Card: `k` and `F_y = k * yield strain * W`, W the body's "
        "width under the pads. The flex's Young's modulus is the block formula times the object's measured "
        f"factor (`assets/objects/flex_calibration.json`). Band: +-{BAND:.0%} of the card (`tests/test_calibration.py`).",
        "",
        "| object | set | factor | card k (N/m) | card F_y (N) | yaw (deg) | depth (mm) | measured k (N/m) | k ratio | "
        "measured F_y (N) | F_y ratio | compression at 40 N (mm) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, e in doc["objects"].items():
        for t in e["tests"]:
            k, fy = t["stiffness"], t["yield_force"]
            kr = "" if k is None else f"{k / e['card_stiffness']:.2f}"
            cfy = e["card_yield_force"]
            fyr = "" if (fy is None or cfy is None) else f"{fy / cfy:.2f}"
            c40 = t["compression_at_default_force"]
            lines.append(
                f"| {name} | {e['set']} | {e['young_factor']:.4g} | {e['card_stiffness']:.0f} | "
                f"{'recovers' if cfy is None else f'{cfy:.1f}'} | {t['yaw_deg']:.0f} | {t['depth'] * 1e3:.1f} | "
                f"{'' if k is None else f'{k:.0f}'} | {kr} | "
                f"{'not crossed' if fy is None else f'{fy:.1f}'} | {fyr} | "
                f"{'' if c40 is None else f'{c40 * 1e3:.1f}'} |"
            )
    lines += ["", "Summary (worst ratio over the yaws and heights):", ""]
    lines += [
        "| object | flex: cells, pinned nodes | k ratio, min - max | F_y ratio, min - max | in band |",
        "|---|---|---|---|---|",
    ]
    for name, e in doc["objects"].items():
        kr = [t["stiffness"] / e["card_stiffness"] for t in e["tests"] if t["stiffness"] is not None] or [float("nan")]
        fr = (
            [t["yield_force"] / e["card_yield_force"] for t in e["tests"] if t["yield_force"] is not None]
            if e["card_yield_force"]
            else []
        )
        ok = in_band(e)
        form = flexcal.FlexForm.from_dict(e.get("flex_form", flexcal.DEFAULT_FORM.to_dict()))
        lines.append(
            f"| {name} | {' x '.join(map(str, form.cells))}, {form.pins.replace('_', ' ')} | {min(kr):.2f} - {max(kr):.2f} | "
            + (
                f"{min(fr):.2f} - {max(fr):.2f}"
                if fr
                else ("recovers (no yield)" if not e["card_yield_force"] else "not crossed")
            )
            + f" | {'yes' if ok else 'NO'} |"
        )
    beyond = [(n, e) for n, e in doc["objects"].items() if "beyond_one_yaw" in e]
    if beyond:
        lines += [
            "",
            "Bodies the default hand opens around at one yaw only, so that their fit above is one yaw and one "
            "height repeated: squeezed again at their factor (not refitted) over the yaws where the widest hand "
            "shipped opens around them, at the fit's height and at the lowest TCP, where every grasp on a body "
            "this low is executed (`beyond_one_yaw` in calibrate.py).",
            "",
            "| object | yaw (deg) | depth (mm) | measured k (N/m) | k ratio | in band |",
            "|---|---|---|---|---|---|",
        ]
        for name, e in beyond:
            for t in e["beyond_one_yaw"]:
                k = t["stiffness"]
                r = None if k is None else k / e["card_stiffness"]
                ok = r is not None and abs(r - 1.0) <= BAND
                lines.append(
                    f"| {name} | {round(t['yaw_deg']):d} | {t['depth'] * 1e3:.1f} | {'' if k is None else f'{k:.0f}'} | "
                    f"{'' if r is None else f'{r:.2f}'} | {'yes' if ok else 'NO'} |"
                )
    reasons = [(n, e["form_reason"]) for n, e in doc["objects"].items() if "form_reason" in e]
    if reasons:
        lines += ["", "Flex forms other than the default (1 x 1 x 2 cells, the base pinned), and why:", ""]
        lines += [f"- {n}: {r}." for n, r in reasons]
    return "\n".join(lines) + "\n"


def in_band(e: dict, band: float = BAND) -> bool:
    """Every test's stiffness, and its yield force where the card has one, within ``band`` of the card."""
    for t in e["tests"]:
        k = t["stiffness"]
        if k is None or abs(k / e["card_stiffness"] - 1.0) > band:
            return False
        if e["card_yield_force"] is not None:
            fy = t["yield_force"]
            if fy is None or abs(fy / e["card_yield_force"] - 1.0) > band:
                return False
    return True


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--all", action="store_true", help="measure every deformable again")
    ap.add_argument("--only", nargs="*", default=None, help="measure only these objects")
    ap.add_argument("--report-only", action="store_true", help="write calibration.md from the stored file")
    args = ap.parse_args(argv)
    old = json.loads(flexcal.CALIBRATION.read_text()) if flexcal.CALIBRATION.exists() else {"objects": {}}
    doc = {
        "command": COMMAND,
        "date": old.get("date", ""),
        "machine": old.get("machine", ""),
        "mujoco": old.get("mujoco", mujoco.__version__),
        "objects": dict(old["objects"]),
    }
    if not args.report_only:
        for set_name, obj in deformables():
            if args.only is not None and obj.name not in args.only:
                continue
            e = doc["objects"].get(obj.name)
            same_form = (
                e is not None and e.get("flex_form", flexcal.DEFAULT_FORM.to_dict()) == form_of(obj.name).to_dict()
            )
            if not args.all and args.only is None and same_form and e["card_stiffness"] == obj.material.stiffness:
                continue
            print(f"{obj.name} ({set_name})", flush=True)
            t0 = time.time()
            start = e["young_factor"] if e is not None else 1.0
            entry = {"set": set_name, **calibrate(obj, lambda m: print(m, flush=True), start)}
            entry["seconds"] = round(time.time() - t0, 1)
            doc["objects"][obj.name] = entry
            doc["date"] = datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
            doc["machine"] = f"{platform.machine()}, {__import__('os').cpu_count()} cores"
            doc["mujoco"] = mujoco.__version__
            write(doc)  # after every object: an interrupted run resumes
    REPORT.write_text(report(doc))
    print(f"wrote {flexcal.CALIBRATION} and {REPORT}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
