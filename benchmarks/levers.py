"""Which set-up makes a direct shear curve peak? The levers measured side by side.

Run: ``.venv/bin/python benchmarks/levers.py`` (not part of ``make bench``; tens of
minutes on two cores). Options: ``--setups fixed,rising`` (names of :data:`SETUPS`),
``--persistence 0,0.5``, ``--normal-stress 0.3e6,1.5e6,2.4e6``, ``--seeds 1,2``,
``--workers 2``, ``--json PATH``; ``--markdown PATH`` prints the tables of a written JSON,
``--combine A.json B.json ...`` one table of several reports side by side, ``--trend
SETUP[,OTHER] A.json ...`` the means over seeds per k with the paired differences between
neighbouring k (and SETUP - OTHER at k = 0), ``--spread SETUP,SETUP,... A.json ...`` the
set-ups' means over seeds at k = 0 and their spread, also by the first peaks (the block sizes).

Every run is the paper run's persistence scene (examples/direct_shear.toml with the
sections 6-8 properties, :data:`dfem.studies.paper.SERIES_30`) at persistence k and
normal stress sigma_n, with a set-up's overrides on top, run to its confirmed peak or to
the default ``max_shear_displacement`` (10 % of the width; dfem.labtests.peak). Per
set-up the report gives the share of runs that peak, each run's peak, where, how it was
confirmed, the first peak, the dilation at the peak and the cycles; then per set-up and k
the mean peak over the seeds at each normal stress and the seed spread.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from _report import cli, header, save  # noqa: E402

from dfem.scene import load_scene  # noqa: E402
from dfem.studies.compare import paired  # noqa: E402
from dfem.studies.paper import SERIES_30  # noqa: E402
from dfem.studies.runcache import RunCache  # noqa: E402
from dfem.studies.sweep import run_tasks, task  # noqa: E402

SCENE = ROOT / "examples" / "direct_shear.toml"
OUT = ROOT / "benchmarks" / "results" / "levers.json"
#: the set-ups compared: scene overrides on the paper run's persistence scenes
SETUPS = {
    "fixed": {},
    "rising": {"test.shear_box": "rising"},
    "trigon": {"tessellation.kind": "trigon"},
    # Trigon with the flaw cohesion calibrated to the plaster's UCS of 4.1 MPa as the paper
    # calibrated its Voronoi blocks (`dfem calibrate examples/ucs.toml --target-ucs 4.1e6
    # --set tessellation.kind='"trigon"'`: 1.44584 MPa, UCS 4.107 MPa)
    "trigon_cal": {"tessellation.kind": "trigon", "materials.flaw.cohesion": 1.44584e6},
    # the same with the flaws' tensile strength halved (the paper's section 7 pair)
    "trigon_cal_T05": {"tessellation.kind": "trigon", "materials.flaw.cohesion": 1.44584e6,
                       "materials.flaw.tensile_strength": 0.5e6},
    "trigon_rising": {"tessellation.kind": "trigon", "test.shear_box": "rising"},
    # the recommended set-up (examples/direct_shear_recommended.toml on the paper's scene):
    # Trigon, Eq. 7's flaw stiffness, linear softening, the cohesion calibrated to 4.1 MPa
    "recommended": {"tessellation.kind": "trigon", "materials.flaw.normal_stiffness": "auto",
                    "materials.flaw.shear_stiffness": "auto",
                    "materials.flaw.softening": "linear",
                    "materials.flaw.fracture_energy_tension": 2.0,
                    "materials.flaw.fracture_energy_shear": 20.0,
                    "materials.flaw.cohesion": 847544.0,
                    # the example's solver: no mass scaling (docs/performance.md, "Speed
                    # against error": with it one intact seed misses its post-peak fall)
                    "solver.mass_scaling": False},
    # the flaws only in a band of 0.3 H about the shear plane, whole elastic blocks outside
    # (an encapsulated specimen whose damage is confined to the band)
    "band_whole": {"tessellation.band_width": 0.015, "tessellation.outer": "whole"},
    "softening": {"materials.flaw.softening": "linear",
                  "materials.flaw.fracture_energy_tension": 30.0,
                  "materials.flaw.fracture_energy_shear": 75.0},
    "softening_rising": {"materials.flaw.softening": "linear",
                         "materials.flaw.fracture_energy_tension": 30.0,
                         "materials.flaw.fracture_energy_shear": 75.0,
                         "test.shear_box": "rising"},
}

# the recommended set-up with the joints as stiff as the flaws (Eq. 7), as the paper's
# section 6 gives them: "the normal and shear stiffness of the joints were the same as the
# flaws"; the recommended scene's joints keep Table 1's 40 / 20 GPa/m, 70-100x softer
SETUPS["recommended_jk"] = {**SETUPS["recommended"], "materials.joint.normal_stiffness": "auto",
                            "materials.joint.shear_stiffness": "auto"}
# the recommended set-up with the joint line cut through the bridges as flaws
# (joints.0.bridge_material = "flaw"): the tessellation conforms to the whole shear plane,
# so each bridge, and at k = 0 the whole plane, has a straight intact path along it
SETUPS["recommended_plane"] = {**SETUPS["recommended"], "joints.0.bridge_material": "flaw"}
# the recommended set-up in the rising box (test.shear_box = "rising": the upper box and its
# platen rise with the specimen's dilation under the normal load, as in a real shear box)
SETUPS["recommended_rising"] = {**SETUPS["recommended"], "test.shear_box": "rising"}
# the recommended set-up with the flaws' tensile strength halved (the section 7 pair)
SETUPS["recommended_T05"] = {**SETUPS["recommended"], "materials.flaw.tensile_strength": 0.5e6}
# the recommended set-up on 5, 9 and 11 mm blocks (7 mm: "recommended"), the zones scaled
# with the blocks as the paper's block-size study scales them (2 mm on 7 mm, at most 6 mm;
# dfem.studies.paper._block_size_sets), the same cohesion: the block-size effect over seeds
for _L in (5, 9, 11):
    SETUPS[f"recommended_L{_L}"] = {**SETUPS["recommended"],
                                    "tessellation.edge_length": _L * 1e-3,
                                    "mesh.zone_size": min(_L * 1e-3 * 2.0 / 7.0, 0.006)}
# the rising box on the other block sizes
for _L in (5, 9, 11):
    SETUPS[f"recommended_rising_L{_L}"] = {**SETUPS[f"recommended_L{_L}"],
                                           "test.shear_box": "rising"}
# the box gap as wide as a block (test.box_gap = L; the template's is 10 % of H, 5 mm, a
# block at 5 mm and 0.45 of one at 11 mm): no block spans the gap between the boxes, as a
# soil box's gap is set wider than its largest grain
SETUPS["recommended_gapL"] = {**SETUPS["recommended"], "test.box_gap": 7e-3}
for _L in (9, 11):
    SETUPS[f"recommended_gapL_L{_L}"] = {**SETUPS[f"recommended_L{_L}"],
                                         "test.box_gap": _L * 1e-3}
# the plane set-up's pair (T = 0.5 MPa) and block sizes
SETUPS["recommended_plane_T05"] = {**SETUPS["recommended_plane"],
                                   "materials.flaw.tensile_strength": 0.5e6}
for _L in (5, 9, 11):
    SETUPS[f"recommended_plane_L{_L}"] = {**SETUPS[f"recommended_L{_L}"],
                                          "joints.0.bridge_material": "flaw"}


def _floats(s: str) -> list[float]:
    return [float(x) for x in s.split(",") if x.strip()]


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--setups", default="fixed,rising")
    ap.add_argument("--persistence", default="0,0.5")
    ap.add_argument("--normal-stress", default="0.3e6,1.5e6,2.4e6")
    ap.add_argument("--seeds", default="1")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", default=str(OUT))
    ap.add_argument("--cache", action="store_true",
                    help="read back and file the runs in dfem's run cache ($DFEM_RUN_CACHE):"
                         " a run another call of this script made is not made again")
    a = ap.parse_args(argv)
    setups = [s for s in a.setups.split(",") if s]
    for s in setups:
        if s not in SETUPS:
            ap.error(f"--setups: {s!r} is not one of {sorted(SETUPS)}")
    base = load_scene(SCENE, [*SERIES_30, "output.vtu_every=0", "solver.threads=1"])
    keys, tasks = [], []
    tmp = Path(tempfile.mkdtemp(prefix="dfem_levers_"))
    for s in setups:
        for k in _floats(a.persistence):
            for sn in _floats(a.normal_stress):
                for seed in [int(x) for x in a.seeds.split(",")]:
                    sets = {**SETUPS[s], "joints.0.persistence": k, "test.normal_stress": sn,
                            "tessellation.seed": seed}
                    keys.append({"setup": s, "k": k, "normal_stress": sn, "seed": seed})
                    tasks.append(task(base, sets, tmp / f"{s}_k{k:g}_{sn:g}_{seed}"))
    results = run_tasks(tasks, workers=a.workers, keep_going=True,
                        cache=RunCache() if a.cache else None)
    rows = []
    for key, res in zip(keys, results, strict=True):
        if "error" in res:
            rows.append({**key, "error": res["error"]})
            continue
        rows.append({**key, **{f: res.get(f) for f in (
            "peak_shear_stress", "shear_displacement_at_peak", "peak_reached",
            "peak_confirmed_by", "first_peak_shear_stress", "shear_displacement_at_first_peak",
            "dilation_at_peak", "cycles", "wall_time_s")}})
    report = {**header(__file__, argv), "setups": {s: SETUPS[s] for s in setups},
              "rows": rows}
    save(report, a.json, markdown(report))
    return report


def markdown(report: dict) -> str:
    rows = report["rows"]
    out = ["| set-up | k | sigma_n [MPa] | seed | peak [MPa] | at [mm] | confirmed by | first "
           "peak [MPa] at [mm] | dilation at peak [mm] | cycles |",
           "|---|---:|---:|---:|---:|---:|---|---|---:|---:|"]
    for r in rows:
        if "error" in r:
            out.append(f"| {r['setup']} | {r['k']:g} | {r['normal_stress'] * 1e-6:g} |"
                       f" {r['seed']} | error: {r['error'][:60]} | | | | | |")
            continue
        fp = ("-" if r["first_peak_shear_stress"] is None else
              f"{r['first_peak_shear_stress'] * 1e-6:.3f} at"
              f" {r['shear_displacement_at_first_peak'] * 1e3:.2f}")
        out.append(
            f"| {r['setup']} | {r['k']:g} | {r['normal_stress'] * 1e-6:g} | {r['seed']} |"
            f" {r['peak_shear_stress'] * 1e-6:.3f} | {r['shear_displacement_at_peak'] * 1e3:.2f} |"
            f" {r['peak_confirmed_by'] or '**no peak**'} | {fp} |"
            f" {r['dilation_at_peak'] * 1e3:.2f} | {r['cycles']:,} |")
    out += ["", "| set-up | runs with a peak | cycles (mean) |", "|---|---:|---:|"]
    for s in report["setups"]:
        mine = [r for r in rows if r["setup"] == s and "error" not in r]
        if mine:
            n = sum(bool(r["peak_reached"]) for r in mine)
            out.append(f"| {s} | {n} of {len(mine)} |"
                       f" {np.mean([r['cycles'] for r in mine]):,.0f} |")
    return "\n".join(out)


def combined(paths: list[str]) -> str:
    """One row per (k, sigma_n), one column per set-up: peak [MPa] at [mm] (dilation at
    the peak [mm]), over the rows of several reports."""
    rows = [r for p in paths for r in json.loads(Path(p).read_text())["rows"]
            if "error" not in r]
    setups = list(dict.fromkeys(r["setup"] for r in rows))
    cases = sorted({(r["k"], r["normal_stress"]) for r in rows})
    out = ["| k | sigma_n [MPa] | " + " | ".join(setups) + " |",
           "|---:|---:|" + "---|" * len(setups)]
    for k, sn in cases:
        cells = []
        for s in setups:
            mine = [r for r in rows if r["setup"] == s and r["k"] == k
                    and r["normal_stress"] == sn]
            cells.append("; ".join(
                f"{r['peak_shear_stress'] * 1e-6:.2f} at"
                f" {r['shear_displacement_at_peak'] * 1e3:.1f}"
                f" ({r['dilation_at_peak'] * 1e3:.2f})"
                + ("" if r["peak_reached"] else " no peak")
                for r in mine) or "-")
        out.append(f"| {k:g} | {sn * 1e-6:g} | " + " | ".join(cells) + " |")
    return "\n".join(out)


def trends(paths: list[str], setup: str, other: str | None = None) -> str:
    """Over the seeds of several reports, for one set-up: the mean peak per k and normal
    stress with its standard error, and the paired difference (same seed) between
    neighbouring k, with how many seeds order them; with ``other``, the paired difference
    ``setup`` - ``other`` at k = 0 (the tensile-strength pair)."""
    rows = [r for p in paths for r in json.loads(Path(p).read_text())["rows"]
            if "error" not in r]
    peak = {(r["setup"], r["k"], r["normal_stress"], r["seed"]): r["peak_shear_stress"]
            for r in rows}
    ks = sorted({k for s, k, _, _ in peak if s == setup})
    sns = sorted({sn for s, _, sn, _ in peak if s == setup})
    out = ["| sigma_n [MPa] | " + " | ".join(f"k = {k:g}" for k in ks) + " | "
           + " | ".join(f"k = {a:g} - {b:g}" for a, b in zip(ks[:-1], ks[1:], strict=True))
           + " |", "|---:|" + "---|" * (2 * len(ks) - 1)]
    for sn in sns:
        cells = []
        for k in ks:
            v = [peak[key] for key in peak if key[:3] == (setup, k, sn)]
            se = np.std(v, ddof=1) / np.sqrt(len(v)) if len(v) > 1 else float("nan")
            cells.append(f"{np.mean(v) * 1e-6:.3f} +- {se * 1e-6:.3f} ({len(v)})")
        for a, b in zip(ks[:-1], ks[1:], strict=True):
            seeds = sorted({key[3] for key in peak if key[:3] == (setup, a, sn)}
                           & {key[3] for key in peak if key[:3] == (setup, b, sn)})
            p = paired([peak[setup, a, sn, x] for x in seeds], [peak[setup, b, sn, x]
                                                                for x in seeds])
            se = p["difference_standard_error"]
            cells.append(f"{p['difference_mean'] * 1e-6:+.3f} +- "
                         f"{(se or float('nan')) * 1e-6:.3f}, {p['a_larger']} of {len(seeds)}")
        out.append(f"| {sn * 1e-6:g} | " + " | ".join(cells) + " |")
    if other:
        out += ["", f"| sigma_n [MPa] | {setup} - {other} at k = 0 (paired) |", "|---:|---|"]
        for sn in sns:
            seeds = sorted({key[3] for key in peak if key[:3] == (setup, 0.0, sn)}
                           & {key[3] for key in peak if key[:3] == (other, 0.0, sn)})
            if not seeds:
                continue
            p = paired([peak[setup, 0.0, sn, x] for x in seeds],
                       [peak[other, 0.0, sn, x] for x in seeds])
            se = p["difference_standard_error"]
            out.append(f"| {sn * 1e-6:g} | {p['difference_mean'] * 1e-6:+.3f} +-"
                       f" {(se or float('nan')) * 1e-6:.3f} MPa, {p['a_larger']} of"
                       f" {len(seeds)} seeds |")
    return "\n".join(out)


def spread(paths: list[str], setups: list[str], k: float = 0.0) -> str:
    """Over the seeds of several reports, at persistence ``k``: each set-up's mean peak per
    normal stress with its standard error, and the spread of those means, (max - min) /
    mean of the means (the block-size effect when the set-ups differ in block size only)."""
    rows = [r for p in paths for r in json.loads(Path(p).read_text())["rows"]
            if "error" not in r and r["k"] == k]
    sns = sorted({r["normal_stress"] for r in rows if r["setup"] in setups})
    out = ["| sigma_n [MPa] | " + " | ".join(setups) + " | spread of the means | of the"
           " first peaks |", "|---:|" + "---|" * (len(setups) + 2)]

    def rel(m):
        return f"{100 * (max(m) - min(m)) / np.mean(m):.0f} %" if len(m) > 1 else "-"

    for sn in sns:
        cells, means, firsts = [], [], []
        for s in setups:
            mine = [r for r in rows if r["setup"] == s and r["normal_stress"] == sn]
            if not mine:
                cells.append("-")
                continue
            v = [r["peak_shear_stress"] for r in mine]
            se = np.std(v, ddof=1) / np.sqrt(len(v)) if len(v) > 1 else float("nan")
            means.append(np.mean(v))
            # the first peak (a bridge failing) where the curve rose past it, else the peak
            firsts.append(np.mean([r["first_peak_shear_stress"] or r["peak_shear_stress"]
                                   for r in mine]))
            cells.append(f"{np.mean(v) * 1e-6:.3f} +- {se * 1e-6:.3f} ({len(v)})")
        out.append(f"| {sn * 1e-6:g} | " + " | ".join(cells) + f" | {rel(means)} |"
                   f" {rel(firsts)} |")
    return "\n".join(out)


if __name__ == "__main__":
    if len(sys.argv) > 3 and sys.argv[1] == "--spread":
        # --spread SETUP,SETUP,... A.json B.json ...
        print(spread(sys.argv[3:], sys.argv[2].split(",")))
    elif len(sys.argv) > 3 and sys.argv[1] == "--trend":
        # --trend SETUP[,OTHER] A.json B.json ...
        names = sys.argv[2].split(",")
        print(trends(sys.argv[3:], names[0], names[1] if len(names) > 1 else None))
    elif len(sys.argv) > 2 and sys.argv[1] == "--combine":
        print(combined(sys.argv[2:]))
    else:
        cli(main, markdown)
