"""The direct shear peak against the zone size, with lumped and with consistent contact
points: does either change less as the zones coarsen?

Run: ``.venv/bin/python benchmarks/zone_convergence.py`` (about 25 minutes on two cores;
not part of ``make bench``). Options: ``--zones 2.5e-3,2e-3,1.6e-3`` (the last is the
finest, the one the others are compared with), ``--cases k0.5_sn0.3,k0_sn0.3,k0_sn2.4``,
``--seeds 1,2,3,4``, ``--workers 2``, ``--json PATH``, ``--set KEY=VALUE`` (a scene key of
every run).

Every run is examples/direct_shear.toml (its velocity, damping and mass scaling) with
``mesh.zone_size``, ``solver.contact_integration``, the case's normal stress, persistence
and seed set, one thread, no VTU frames (:func:`dfem.studies.sweep.run_tasks`). For each
integration, case and zone size the table gives the bias (mean over the seeds of the peak
against the same seed's peak at the finest zones of the same integration) with its
standard error, and the mean loop time (wall; the two workers share the machine). A second
table gives the consistent peak against the lumped one at each zone size. ``--table
JSON`` prints both from a report.
Writes ``benchmarks/results/zone_convergence.json``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from _report import cli, header, save  # noqa: E402

from dfem.errors import DfemInputError  # noqa: E402
from dfem.scene import load_scene  # noqa: E402
from dfem.studies.sweep import run_tasks, task  # noqa: E402

SCENE = ROOT / "examples" / "direct_shear.toml"
OUT = ROOT / "benchmarks" / "results" / "zone_convergence.json"
MODES = ("lumped", "consistent")
BASE = {"output.vtu_every": 0}  #: and one thread per run (run_tasks)
#: the keys of result.json each row keeps
KEEP = ("peak_shear_stress", "shear_displacement_at_peak", "cycles", "zones", "contacts",
        "wall_time_s", "process_cpu_s")


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--zones", default="2.5e-3,2e-3,1.6e-3")
    ap.add_argument("--cases", default="k0.5_sn0.3,k0_sn0.3,k0_sn2.4")
    ap.add_argument("--seeds", default="1,2,3,4")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", default=str(OUT))
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a scene key of every run (e.g. test.max_shear_displacement=2e-3: "
                         "each run read at 2 mm rather than at its confirmed peak)")
    a = ap.parse_args(argv)
    try:  # a bad --set is a clear error naming the key, before any run
        scene = load_scene(SCENE, a.set)
    except DfemInputError as e:
        ap.error(f"--set: {e}")
    zones = [float(z) for z in a.zones.split(",")]
    seeds = [int(s) for s in a.seeds.split(",")]
    out = Path(tempfile.mkdtemp(prefix="dfem_zone_convergence_"))
    jobs = []
    for case in a.cases.split(","):
        k, sn = case.split("_")
        for mode in MODES:
            for z in zones:
                for seed in seeds:
                    # the values as the --set text of the earlier version gave them
                    # (0.3 x 1e6 is not 3e5 to the last bit)
                    sets = {**BASE, "mesh.zone_size": z, "solver.contact_integration": mode,
                            "test.normal_stress": float(f"{float(sn[2:]) * 1e6:g}"),
                            "joints.0.persistence": float(k[1:]), "tessellation.seed": seed}
                    jobs.append(({"case": case, "mode": mode, "zone_size": z, "seed": seed},
                                 sets))
    # the finest and slowest first, so the two workers end together
    jobs.sort(key=lambda j: j[0]["zone_size"])
    names = [f"{key['case']}_{key['mode']}_{key['zone_size']:g}_s{key['seed']}"
             for key, _ in jobs]
    head = header(__file__, argv)  # dated at the start
    results = run_tasks([task(scene, sets, out / name)
                         for (_, sets), name in zip(jobs, names, strict=True)],
                        workers=a.workers)
    rows = [{**key, **{f: res[f] for f in KEEP}, "sets": sets}
            for (key, sets), res in zip(jobs, results, strict=True)]
    report = {**head, "date_end": time.strftime("%Y-%m-%d %H:%M"),
              "scene": str(SCENE.relative_to(ROOT)), "base_sets": BASE, "scene_sets": a.set,
              "rows": rows}
    save(report, a.json, tables(report))
    return report


def tables(report: dict) -> str:
    """Both tables of docs/performance.md from a report."""
    return table(report) + "\n\n" + versus(report)


def table(report: dict) -> str:
    rows = report["rows"]
    finest = min(r["zone_size"] for r in rows)
    ref = {(r["case"], r["mode"], r["seed"]): r["peak_shear_stress"] for r in rows
           if r["zone_size"] == finest}
    groups: dict[tuple, list] = {}
    for r in rows:
        groups.setdefault((r["case"], r["mode"], r["zone_size"]), []).append(r)
    out = ["| case | integration | zone size [mm] | seeds | bias against the finest "
           "(standard error) | per seed [%] | loop time [s] (mean) |",
           "|---|---|---:|---:|---:|---|---:|"]
    for (case, mode, z), rs in sorted(groups.items(), key=lambda g: (g[0][0], g[0][1],
                                                                     -g[0][2])):
        rs = sorted(rs, key=lambda r: r["seed"])
        errs = [r["peak_shear_stress"] / ref[(case, mode, r["seed"])] - 1.0 for r in rs]
        se = statistics.stdev(errs) / len(errs) ** 0.5 if len(errs) > 1 else float("nan")
        k, sn = case.split("_")
        out.append(f"| k = {k[1:]}, {sn[2:]} MPa | {mode} | {1e3 * z:g} | {len(rs)} | "
                   f"{100 * statistics.mean(errs):+.2f} % ({100 * se:.2f}) | "
                   + ", ".join(f"{100 * e:+.1f}" for e in errs)
                   + f" | {statistics.mean(r['wall_time_s'] for r in rs):.1f} |")
    return "\n".join(out)


def versus(report: dict) -> str:
    """Consistent against lumped points at each zone size: the mean over the seeds of the
    consistent peak against the lumped one of the same case, zone size and seed."""
    rows = report["rows"]
    peak = {(r["case"], r["mode"], r["zone_size"], r["seed"]): r["peak_shear_stress"]
            for r in rows}
    out = ["| case | zone size [mm] | seeds | consistent against lumped (standard error) |",
           "|---|---:|---:|---:|"]
    keys = sorted({(r["case"], r["zone_size"]) for r in rows}, key=lambda k: (k[0], -k[1]))
    for case, z in keys:
        seeds = sorted(s for (c, m, zz, s) in peak if c == case and zz == z and m == "lumped"
                       and (c, "consistent", zz, s) in peak)
        errs = [peak[(case, "consistent", z, s)] / peak[(case, "lumped", z, s)] - 1.0
                for s in seeds]
        se = statistics.stdev(errs) / len(errs) ** 0.5 if len(errs) > 1 else float("nan")
        k, sn = case.split("_")
        out.append(f"| k = {k[1:]}, {sn[2:]} MPa | {1e3 * z:g} | {len(seeds)} | "
                   f"{100 * statistics.mean(errs):+.2f} % ({100 * se:.2f}) |")
    return "\n".join(out)


if __name__ == "__main__":
    cli(main, tables, "--table")
