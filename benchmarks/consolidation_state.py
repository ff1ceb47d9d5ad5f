"""The direct shear specimen's state when shearing starts: is the consolidation settled?

Run: ``.venv/bin/python benchmarks/consolidation_state.py`` (about 2 minutes on two
cores; not part of ``make bench``). Options: ``--seeds 1,2,3,4``, ``--normal-stress 1e6``
(comma lists), ``--json PATH``.

The template takes the platen's height at the end of the consolidation as the zero of the
normal displacement. If the specimen is still moving then, the platen goes on settling (or
rebounding) once the box moves, and that motion is booked as dilation. Before the
settling rule the consolidation ended at the first 200-step chunk whose normal stress was
within 1 % of the target (``dfem.labtests.direct_shear.CONSOLIDATION_TOL``), and it was not settled
then; since, the platen's movement over the chunk must also be within 1 % of its
settlement (docs/labtests.md, "The zero of the normal displacement"), and this script
measured both. For each run this reads from ``result.json`` and
``history.csv``: the consolidation steps, the kinetic energy of the first history row
(at the start of shearing) against its median between 0.1 and 0.5 mm of shear, the
normal displacement after 20 um and 100 um of shear (a settled specimen barely dilates
there) and ``dilation_at_peak``. The runs are examples/direct_shear.toml with no VTU
frames, single-threaded, two side by side (:func:`dfem.studies.sweep.run_tasks`). Writes
``benchmarks/results/consolidation_state.json`` and prints a markdown table.
"""

from __future__ import annotations

import argparse
import csv
import statistics
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from _report import cli, header, save  # noqa: E402

from dfem.scene import load_scene  # noqa: E402
from dfem.studies.sweep import run_tasks, task  # noqa: E402

SCENE = ROOT / "examples" / "direct_shear.toml"
OUT = ROOT / "benchmarks" / "results" / "consolidation_state.json"
EARLY = (20e-6, 100e-6)  #: shear displacements the normal displacement is read at [m]
SHEARING = (0.1e-3, 0.5e-3)  #: shear displacement range of the shearing kinetic energy [m]


def state(res: dict, outdir: Path, seed: int, sn: float) -> dict:
    """The row of one finished run: its result and its ``history.csv``."""
    with open(outdir / "history.csv", newline="") as f:
        rows = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(f)]

    def nearest(d):
        return min(rows, key=lambda r: abs(r["shear_displacement"] - d))

    ke_shear = statistics.median(r["kinetic_energy"] for r in rows
                                 if SHEARING[0] <= r["shear_displacement"] <= SHEARING[1])
    return {"seed": seed, "normal_stress": sn, "prepare_steps": res["prepare_steps"],
            "kinetic_energy_at_start": rows[0]["kinetic_energy"],
            "kinetic_energy_shearing": ke_shear,
            "normal_displacement_early": [nearest(d)["normal_displacement"] for d in EARLY],
            "dilation_at_peak": res["dilation_at_peak"],
            "peak_shear_stress": res["peak_shear_stress"]}


def markdown(report: dict) -> str:
    out = ["| normal stress [MPa] | seed | consolidation steps | kinetic energy at the start "
           "/ while shearing | normal displacement at " + " / ".join(
               f"{1e6 * d:g} um" for d in report["early_m"]) + " of shear [um] | dilation at "
           "peak [mm] | peak [MPa] |",
           "|---:|---:|---:|---:|---:|---:|---:|"]
    for r in report["rows"]:
        ratio = r["kinetic_energy_at_start"] / r["kinetic_energy_shearing"]
        early = " / ".join(f"{1e6 * u:+.1f}" for u in r["normal_displacement_early"])
        out.append(f"| {r['normal_stress'] / 1e6:g} | {r['seed']} | {r['prepare_steps']} | "
                   f"{r['kinetic_energy_at_start']:.3g} / {r['kinetic_energy_shearing']:.3g} "
                   f"({ratio:.2g}x) | {early} | {1e3 * r['dilation_at_peak']:.4f} | "
                   f"{r['peak_shear_stress'] / 1e6:.4f} |")
    return "\n".join(out)


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", default="1,2,3,4")
    ap.add_argument("--normal-stress", default="1e6")
    ap.add_argument("--json", default=str(OUT))
    a = ap.parse_args(argv)
    seeds = [int(s) for s in a.seeds.split(",") if s.strip()]
    stresses = [float(s) for s in a.normal_stress.split(",") if s.strip()]
    tmp = Path(tempfile.mkdtemp(prefix="dfem_consolidation_"))
    jobs = [(sn, s, tmp / f"sn{sn:g}_s{s}") for sn in stresses for s in seeds]
    scene = load_scene(SCENE)
    results = run_tasks([task(scene, {"tessellation.seed": s, "test.normal_stress": sn,
                                      "output.vtu_every": 0}, d) for sn, s, d in jobs],
                        workers=2)
    rows = [state(res, d, s, sn) for res, (sn, s, d) in zip(results, jobs, strict=True)]
    report = {**header(__file__, argv), "scene": str(SCENE.relative_to(ROOT)),
              "early_m": list(EARLY), "shearing_m": list(SHEARING), "rows": rows}
    save(report, a.json, markdown(report))
    return report


if __name__ == "__main__":
    cli(main, markdown)
