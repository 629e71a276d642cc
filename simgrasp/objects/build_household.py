"""Build household50 once and write it to ``assets/objects/household50/``.

    nice -n 10 python -m simgrasp.objects.build_household [--only NAME ...]
    python -m simgrasp.objects.build_household --cards   # the material cards again, on the stored shapes

Decomposes the concave objects with CoACD (a few seconds each) and writes
every object in the :mod:`simgrasp.objects.store` format.  Run it again only
when a definition in :mod:`simgrasp.objects.household` changes; the result is
committed so that loading never decomposes.
"""

from __future__ import annotations

import argparse
import time

from simgrasp.objects import household, store
from simgrasp.objects.decompose import coacd_parts

#: Household meshes are clean and watertight: threshold 0.05 (the common
#: default), with a cap on the number of hulls to keep a 15-object pile fast (24 keeps
#: the hull volume of a 2-4 mm walled bowl within 1.45x the wall volume; 16 gave 2.1x
#: by bridging the cavity).
THRESHOLD = 0.05
MAX_HULLS = 24


def _decompose(mesh, max_convex_hull: int = MAX_HULLS):
    # Our meshes are clean and watertight: no remeshing, which would erase 2 mm cup walls.
    return coacd_parts(mesh, threshold=THRESHOLD, max_convex_hull=max_convex_hull, preprocess="off")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", nargs="*", help="rebuild only these objects")
    ap.add_argument(
        "--cards",
        action="store_true",
        help="rewrite only the stored objects' material cards from the definitions (no decomposition)",
    )
    args = ap.parse_args(argv)
    out = household.asset_dir()
    if args.cards:
        by_name = {d.name: d for d in household.DEFS}
        for obj in store.load_folder(out):
            if args.only and obj.name not in args.only:
                continue
            if obj.material != by_name[obj.name].material:
                obj.material = by_name[obj.name].material
                store.save_object(obj, out)
                print(f"{obj.name:16s} card rewritten", flush=True)
        return 0
    for d in household.DEFS:
        if args.only and d.name not in args.only:
            continue
        t0 = time.time()
        obj = household.build(d, _decompose)
        obj.meta["coacd"] = (
            {"threshold": THRESHOLD, "max_convex_hull": MAX_HULLS} if obj.visual_vertices is not None else None
        )
        store.save_object(obj, out)
        print(f"{d.name:16s} {len(obj.parts):3d} parts  {time.time() - t0:5.1f} s", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
