"""Quasi-static check of every template on its full-size example scene.

Runs each example (examples/direct_shear.toml, ucs.toml, brazilian.toml) at its default
loading velocity v and at v/2 (and v/4 with --quarter), single-threaded, two runs side by
side, and writes benchmarks/results/quasi_static.json and a markdown table on stdout:
the peak at each velocity, the change on halving, and the loop time.

    python benchmarks/quasi_static.py [--quarter] [--only ucs,brazilian] [--seeds N]

``--seeds N`` repeats each pair on Voronoi seeds 1..N (default: the example's own seed
only), ``--seed-list 5,6,7,8`` on the seeds listed (not both); the JSON then keeps each
seed's rows under ``"<template>|seed=<s>"``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from dfem.scene import load_scene  # noqa: E402
from dfem.studies.sweep import run_tasks, task  # noqa: E402

CASES = {
    "direct_shear": ("direct_shear.toml", "shear_velocity", "peak_shear_stress"),
    "ucs": ("ucs.toml", "platen_velocity", "ucs"),
    "brazilian": ("brazilian.toml", "platen_velocity", "tensile_strength"),
}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quarter", action="store_true", help="also run at v/4")
    ap.add_argument("--only", default=",".join(CASES))
    ap.add_argument("--workers", type=int, default=2)
    which = ap.add_mutually_exclusive_group()
    which.add_argument("--seeds", type=int, default=0,
                       help="Voronoi seeds 1..N (0: the example scene's own seed)")
    which.add_argument("--seed-list", default="",
                       help="comma-separated Voronoi seeds instead of 1..N (e.g. 5,6,7,8)")
    ap.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                    help="scene override applied to every example (repeatable), as dfem "
                         "run --set")
    ap.add_argument("--json", default=None,
                    help="results JSON (default benchmarks/results/quasi_static.json; "
                         "give another one with --set, so the example's rows stay)")
    a = ap.parse_args(argv)
    names = [n for n in a.only.split(",") if n]
    tasks, meta = [], []
    for name in names:
        f, vkey, key = CASES[name]
        scene = load_scene(ROOT / "examples" / f, ["output.vtu_every=0", *a.sets])
        v = getattr(scene.test, vkey)
        seeds = ([int(x) for x in a.seed_list.split(",") if x] if a.seed_list
                 else list(range(1, a.seeds + 1)))
        for seed in seeds or [None]:
            label = name if seed is None else f"{name}|seed={seed}"
            extra = {} if seed is None else {"tessellation.seed": seed}
            # the example's own seed also gives the template's plain row
            plain_name = name if seed == scene.tessellation.seed else None
            for div in (1, 2, 4) if a.quarter else (1, 2):
                tasks.append(task(scene, {f"test.{vkey}": v / div, **extra}, None))
                meta.append((label, key, v / div, plain_name))
    res = run_tasks(tasks, workers=a.workers, progress=False)
    out: dict = {}
    plain: dict = {}
    for (name, key, v, plain_name), r in zip(meta, res, strict=True):
        out.setdefault(name, []).append(
            {"velocity": v, "peak": r[key], "wall_time_s": r["wall_time_s"],
             "cycles": r["cycles"], "peak_reached": r.get("peak_reached")})
        if plain_name is not None:
            plain.setdefault(plain_name, []).append(out[name][-1])
    print("| template | velocity [m/s] | peak [MPa] | change vs half velocity | loop time [s] |")
    print("|---|---|---|---|---|")
    for name, rows in out.items():
        for i, row in enumerate(rows):
            ch = ""
            if i + 1 < len(rows):
                ch = f"{100 * (row['peak'] / rows[i + 1]['peak'] - 1):+.2f} %"
                row["change_vs_half"] = row["peak"] / rows[i + 1]["peak"] - 1
            shown = name.replace("|", ", ")  # the JSON key's "|" would split the cell
            print(f"| {shown} | {row['velocity']:g} | {row['peak'] * 1e-6:.3f} | {ch} |"
                  f" {row['wall_time_s']:.1f} |")
    dest = Path(a.json) if a.json else ROOT / "benchmarks" / "results" / "quasi_static.json"
    prev = json.loads(dest.read_text()) if dest.exists() else {}
    for name, rows in {**out, **plain}.items():  # a template's rows are replaced
        prev[name] = sorted(rows, key=lambda r: -r["velocity"])
    dest.write_text(json.dumps(prev, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
