"""The Brazilian example over Voronoi seeds: its tensile strength, mean and spread.

Run: ``.venv/bin/python benchmarks/brazilian_seeds.py`` (about a minute on two cores; not
part of ``make bench``). Options: ``--seeds 8`` (seeds 1 to N), ``--set KEY=VALUE``
(repeatable, as ``dfem run --set``, e.g. ``test.stop_post_peak=0.7``), ``--json PATH``;
``--markdown PATH`` prints the table of a written JSON.

``examples/brazilian.toml`` (a 50 mm disc of 7 mm Voronoi blocks with Table 1's flaws,
flat rigid platens at 0.02 m/s) on each seed: the tensile strength 2 P / (pi D t) from the
peak load, the diametral strain at the peak, the largest fall of the load below its
running maximum before the peak (a split that the run went on past shows here), the
cracks at the end of the run (tension and shear) and the loop time. The summary gives the
mean, the sample standard deviation, the standard error of the mean and the ratio of the
mean to the flaws' own tensile strength (``materials.flaw.tensile_strength``). Runs
single-threaded, two side by side (:func:`dfem.studies.sweep.run_tasks`). Writes
``benchmarks/results/brazilian_seeds.json``.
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

SCENE = ROOT / "examples" / "brazilian.toml"
OUT = ROOT / "benchmarks" / "results" / "brazilian_seeds.json"


def markdown(rep: dict) -> str:
    out = [f"Command: `{rep['command']}` ({rep['date']}).", "",
           "| seed | tensile strength [MPa] | diametral strain at peak [10^-3] | largest "
           "fall before the peak [%] | cracks tension / shear | cycles | loop time [s] |",
           "|---:|---:|---:|---:|---|---:|---:|"]
    for r in rep["rows"]:
        out.append(f"| {r['seed']} | {r['tensile_strength'] / 1e6:.3f} | "
                   f"{1e3 * r['diametral_strain_at_peak']:.1f} | "
                   f"{100 * r['fall_before_peak']:.1f} | {r['cracks_tension']} / "
                   f"{r['cracks_shear']} | {r['cycles']} | {r['loop_time_s']:.1f} |")
    s = rep["summary"]
    out += ["", f"Mean {s['mean'] / 1e6:.3f} MPa, standard deviation {s['std'] / 1e6:.3f} MPa "
            f"({100 * s['cv']:.1f} %), standard error {s['sem'] / 1e6:.3f} MPa over "
            f"{s['n']} seeds; range {s['min'] / 1e6:.3f}-{s['max'] / 1e6:.3f} MPa; mean / flaw "
            f"tensile strength ({s['flaw_tensile_strength'] / 1e6:g} MPa) = "
            f"{s['ratio_to_flaw_tensile_strength']:.3f}."]
    return "\n".join(out)


def fall_before_peak(outdir: Path) -> float:
    """The largest fall of the run's load below its running maximum before the peak, as a
    fraction of that maximum (0 for a curve that only rose to its peak)."""
    with open(outdir / "history.csv", newline="") as f:
        P = [float(r["load"]) for r in csv.DictReader(f)]
    ip = max(range(len(P)), key=P.__getitem__)
    top, worst = 0.0, 0.0
    for p in P[:ip]:
        top = max(top, p)
        if top > 0:
            worst = max(worst, 1.0 - p / top)
    return worst


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=8)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--json", default=str(OUT))
    a = ap.parse_args(argv)
    if a.seeds < 2:
        raise SystemExit(f"error: --seeds = {a.seeds}: at least 2 for a spread")
    scene = load_scene(SCENE, a.set)
    tmp = Path(tempfile.mkdtemp(prefix="dfem_brazilian_seeds_"))
    seeds = list(range(1, a.seeds + 1))
    tasks = [task(scene, {"tessellation.seed": s, "output.vtu_every": 0, "solver.threads": 1},
                  tmp / f"seed_{s}") for s in seeds]
    results = run_tasks(tasks, workers=2)
    D = scene.specimen.diameter
    rows = [{"seed": s, "tensile_strength": r["tensile_strength"],
             "diametral_strain_at_peak": r["platen_displacement_at_peak"] / D,
             "fall_before_peak": fall_before_peak(tmp / f"seed_{s}"),
             "peak_reached": r["peak_reached"], "cracks_tension": r["cracks"]["tension"],
             "cracks_shear": r["cracks"]["shear"], "cycles": r["cycles"],
             "loop_time_s": r["wall_time_s"]} for s, r in zip(seeds, results, strict=True)]
    ts = [r["tensile_strength"] for r in rows]
    mean, std = statistics.fmean(ts), statistics.stdev(ts)
    flaw_t = scene.materials["flaw"].tensile_strength
    summary = {"n": len(ts), "mean": mean, "std": std, "cv": std / mean,
               "sem": std / len(ts) ** 0.5, "min": min(ts), "max": max(ts),
               "flaw_tensile_strength": flaw_t, "ratio_to_flaw_tensile_strength": mean / flaw_t,
               "all_peaked": all(r["peak_reached"] for r in rows)}
    rep = {**header(__file__, argv), "scene": str(SCENE.relative_to(ROOT)), "sets": a.set,
           "rows": rows,
           "summary": summary}
    save(rep, a.json, markdown(rep))
    return rep


if __name__ == "__main__":
    cli(main, markdown)
