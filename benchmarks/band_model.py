"""The band model of the direct shear test against the full model: peak and wall time.

Run: ``.venv/bin/python benchmarks/band_model.py`` (about 20 minutes per repeat on one
core; not part of ``make bench``). Options: ``--normal-stress 0.3e6,1.2e6,2.4e6``,
``--k 0.5,0``, ``--settings voronoi:0.5:2,...`` (each ``OUTER:BAND:FACTOR``: the
``tessellation.outer`` mode -- ``whole`` blocks outside the band or the ``voronoi`` blocks
kept there and only zoned coarser --, the band width as a fraction of the specimen height H
and ``mesh.outer_zone_size`` as a multiple of ``mesh.zone_size``; then optionally
``:EDGE`` (``tessellation.outer_edge_length`` / ``edge_length``), ``:gG``
(``mesh.grading`` = G) and ``:qQ`` (``solver.mass_scaling_quantile`` = Q)), ``--seeds 1``,
``--repeat N`` (run each case N times and keep the shortest loop time: the machine is
shared, the peak is deterministic and checked equal), ``--out DIR`` (run folders; default a
temporary one), ``--set KEY=VALUE`` (repeatable: added to every case, the full model's
too), ``--full-from JSON[,JSON]`` (read the full model's rows from earlier reports
instead of running them: the full model repeats to the digit, and the first case's full
model is still run and must give the report's peak exactly, or the script stops; the
report's row, times included, is then the one used).

Every case is one ``dfem run examples/direct_shear.toml -o DIR --set ... --quiet`` in its own
process, one at a time, on one thread (``solver.threads=1``), with ``solver.mass_scaling=true``
and no VTU frames; the peak (``peak_shear_stress``) and the loop time (``wall_time_s``) are
read from ``result.json``; the CPU time of each ``dfem run`` process is measured too, and
a second run of each case to 1 um of shear gives its overhead (import, setup, pictures), so
``loop_cpu_s`` is the CPU time of the loop alone, which unlike ``wall_time_s`` does not grow
when other jobs share the cores. k = 0 is ``joints.0.persistence=0`` (the non-persistent joint with
k = 0 is no joint). The band model is ``tessellation.band_width`` (and
``mesh.outer_zone_size``); its error is against the full model with the same normal stress,
k and seed. Writes ``benchmarks/results/band_model.json``.

``--markdown JSON`` prints a report's table, ``--cost-model JSON`` its speed-ups from the
counted zones, contacts and cycles, and ``--seed-summary JSON [JSON ...]`` each setting's
bias and speed-ups over the seeds of one or more reports, ``--full-versus BASE.json[,...]
OTHER.json[,...]`` the full and band models of the other reports against the base reports'
full model (e.g. another ``--set``).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "examples" / "direct_shear.toml"
OUT = ROOT / "benchmarks" / "results" / "band_model.json"
DFEM = Path(sys.executable).with_name("dfem")
H = 0.05  #: specimen height of examples/direct_shear.toml [m]
_EX = tomllib.loads(SCENE.read_text())
ZONE = _EX["mesh"]["zone_size"]  #: its mesh.zone_size [m]
EDGE = _EX["tessellation"]["edge_length"]  #: its tessellation.edge_length [m]
#: OUTER:BAND:FACTOR settings compared with the full model
STUB = 1e-6  #: test.max_shear_displacement of the overhead runs [m] (~100 cycles)
DEFAULT_SETTINGS = "voronoi:0.5:2,voronoi:0.5:4,voronoi:0.3:4,whole:0.5:4"
BASE = [
    "solver.mass_scaling=true",
    "solver.threads=1",
    "output.vtu_every=0",
]


def _floats(text: str) -> list[float]:
    return [float(v) for v in text.split(",") if v.strip()]


def run_case(outdir: Path, sets: list[str]) -> dict:
    """One ``dfem run`` in its own process; the keys of result.json this study needs."""
    cmd = [str(DFEM), "run", str(SCENE), "-o", str(outdir), "--quiet"]
    for s in BASE + sets:
        cmd += ["--set", s]
    env = {**os.environ, "NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    load = os.getloadavg()[0]
    c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, env=env)
    c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    res = json.loads((outdir / "result.json").read_text())
    keys = ("peak_shear_stress", "shear_displacement_at_peak", "residual_shear_stress",
            "wall_time_s", "setup_time_s", "cycles", "time_step", "blocks", "zones", "contacts",
            "cracks")
    # CPU seconds of the whole child process (import, setup, loop, pictures): unlike the
    # loop's wall time it does not grow when other jobs share the cores
    cpu = (c1.ru_utime - c0.ru_utime) + (c1.ru_stime - c0.ru_stime)
    return {**{k: res[k] for k in keys}, "process_s": time.perf_counter() - t0,
            "process_cpu_s": cpu, "load_average_before": load}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--normal-stress", default="0.3e6,1.2e6,2.4e6")
    ap.add_argument("--k", default="0.5,0")
    ap.add_argument("--settings", default=DEFAULT_SETTINGS)
    ap.add_argument("--seeds", default="1")
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--out", default=None)
    ap.add_argument("--json", default=str(OUT))
    ap.add_argument("--full-from", default=None)
    ap.add_argument("--set", action="append", default=[], dest="extra",
                    help="KEY=VALUE for every case, full and band (e.g. "
                         "solver.contact_integration=\"consistent\")")
    a = ap.parse_args(argv)
    known = {}  # case -> the full model's row of an earlier report (--full-from)
    for f in [x for x in (a.full_from or "").split(",") if x.strip()]:
        for r in json.loads(Path(f).read_text())["rows"]:
            if r["band_width_H"] is None:
                known[r["case"]] = r
    out = Path(a.out) if a.out else Path(tempfile.mkdtemp(prefix="dfem_band_"))
    cases = []
    for k in _floats(a.k):
        for sn in _floats(a.normal_stress):
            for seed in [int(s) for s in _floats(a.seeds)]:
                common = [f"test.normal_stress={sn}", f"joints.0.persistence={k}",
                          f"tessellation.seed={seed}", *a.extra]
                tag = f"k{k:g}_sn{sn / 1e6:g}_s{seed}"
                cases.append((tag, "full", None, None, common, None))
                for item in [x.strip() for x in a.settings.split(",") if x.strip()]:
                    # kind:band width/H:outer zone factor[:coarse block edge factor]
                    # [:gGRADING] (mesh.grading, e.g. g0.5)
                    mode, bw, ox, *rest = item.split(":")
                    grading = [float(x[1:]) for x in rest if x.startswith("g")]
                    quantile = [float(x[1:]) for x in rest if x.startswith("q")]
                    ef = [x for x in rest if not x.startswith(("g", "q"))]
                    bw, ox = float(bw), float(ox)
                    sets = common + [f"tessellation.band_width={bw * H:.6g}",
                                     f"mesh.outer_zone_size={ox * ZONE:.6g}",
                                     f'tessellation.outer="{mode}"']
                    setting = f"{mode} {bw:g}H, outer {ox:g}x"
                    if ef:
                        sets.append(f"tessellation.outer_edge_length={float(ef[0]) * EDGE:.6g}")
                        setting += f", blocks {float(ef[0]):g}x"
                    if grading:
                        sets.append(f"mesh.grading={grading[0]:g}")
                        setting += f", graded {grading[0]:g}"
                    if quantile:
                        sets.append(f"solver.mass_scaling_quantile={quantile[0]:g}")
                        setting += f", step quantile {quantile[0]:g}"
                    cases.append((tag, setting, bw, ox, sets, mode))
    rows = []
    report = {
        "command": "python benchmarks/band_model.py " + " ".join(argv or sys.argv[1:]),
        "date": time.strftime("%Y-%m-%d %H:%M"),
        "platform": platform.platform(),
        "cpus": os.cpu_count(),
        "scene": str(SCENE.relative_to(ROOT)),
        "base_sets": BASE,
        "rows": rows,
    }
    best: dict[str, dict] = {}
    for rep in range(max(1, a.repeat)):
        rows.clear()
        full = {}
        # every repeat runs the whole list, so a busy spell of the shared machine slows
        # one run of each case rather than all runs of one case
        checked = False
        for tag, setting, bw, ox, sets, mode in cases:
            name = tag + "_" + setting.replace(" ", "").replace(",", "_")
            if bw is None and tag in known:
                how = "read from --full-from"
                if not checked:  # the first one is run again: the full model must repeat
                    peak = run_case(out / name, sets)["peak_shear_stress"]
                    if peak != known[tag]["peak_shear_stress"]:
                        raise RuntimeError(f"{tag}: the full model's peak {peak!r} differs "
                                           f"from --full-from's "
                                           f"{known[tag]['peak_shear_stress']!r}")
                    checked = True
                    how = "repeats --full-from's peak to the digit"
                # the rerun only checks: the timings stay the report's, measured with the
                # rest of its rows (this run shares the cores with whatever runs beside it)
                full[tag] = known[tag]
                rows.append(known[tag])
                print(f"{tag:22s} full: {how}", flush=True)
                continue
            r = run_case(out / name, sets)
            # the same process with (almost) no shearing: import, setup, consolidation and
            # pictures, so process_cpu_s - overhead_cpu_s is the CPU time of the shear loop
            stub = run_case(out / (name + "_stub"), sets + [f"test.max_shear_displacement={STUB}"])
            r["overhead_cpu_s"] = stub["process_cpu_s"]
            prev = best.get(name)
            if prev is not None and r["peak_shear_stress"] != prev["peak_shear_stress"]:
                raise RuntimeError(f"{name}: the peak differs between repeats")
            if prev is not None:  # the shortest of the repeats, each measure on its own
                times = {k: min(prev[k], r[k])
                         for k in ("wall_time_s", "process_cpu_s", "overhead_cpu_s")}
                r = {**prev, **times}
            r["loop_cpu_s"] = r["process_cpu_s"] - r["overhead_cpu_s"]
            r = {**r, "repeats": rep + 1}
            best[name] = r
            r.update({"case": tag, "setting": setting, "outer": mode, "band_width_H": bw,
                      "outer_factor": ox, "sets": sets})
            if bw is None:
                full[tag] = r
            else:
                f = full[tag]
                r["peak_error"] = r["peak_shear_stress"] / f["peak_shear_stress"] - 1.0
                r["speed_up"] = f["wall_time_s"] / r["wall_time_s"]
                r["cpu_speed_up"] = f["process_cpu_s"] / r["process_cpu_s"]
                r["loop_cpu_speed_up"] = f["loop_cpu_s"] / r["loop_cpu_s"]
            rows.append(r)
            print(f"{tag:22s} {setting:26s} peak {r['peak_shear_stress'] / 1e6:7.3f} MPa"
                  f" err {100 * r.get('peak_error', 0.0):+6.1f} %"
                  f"  wall {r['wall_time_s']:6.1f} s  x{r.get('speed_up', 1.0):4.2f}"
                  f"  cpu {r['process_cpu_s']:6.1f} s  x{r.get('cpu_speed_up', 1.0):4.2f}"
                  f"  loop cpu {r['loop_cpu_s']:6.1f} s"
                  f"  x{r.get('loop_cpu_speed_up', 1.0):4.2f}"
                  f"  zones {r['zones']}  (best of {rep + 1})", flush=True)
            report["load_average_end"] = os.getloadavg()
            Path(a.json).parent.mkdir(parents=True, exist_ok=True)
            Path(a.json).write_text(json.dumps(report, indent=1) + "\n")
    print(markdown(report))
    return report


def markdown(report: dict) -> str:
    """The table of docs/performance.md "Band model" from a report (or its JSON file)."""
    out = ["| case | setting | zones | contacts | cycles | peak [MPa] | error vs full |"
           " wall [s] | speed-up (wall) | loop CPU [s] | speed-up (loop CPU) |",
           "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in report["rows"]:
        err = "" if r["band_width_H"] is None else f"{100 * r['peak_error']:+.1f} %"
        sw = "" if r["band_width_H"] is None else f"{r['speed_up']:.2f}"
        sc = "" if r["band_width_H"] is None else f"{r['loop_cpu_speed_up']:.2f}"
        k, sn = r["case"].split("_")[:2]
        out.append(
            f"| k = {k[1:]}, {sn[2:]} MPa | {r['setting']} | {r['zones']:,} | {r['contacts']:,}"
            f" | {r['cycles']:,} | {r['peak_shear_stress'] / 1e6:.3f} | {err}"
            f" | {r['wall_time_s']:.1f} | {sw} | {r['loop_cpu_s']:.1f} | {sc} |"
        )
    return "\n".join(out)


#: per-cycle loop CPU per zone and per contact [ns]: the least-squares fit over the 30 runs
#: of benchmarks/results/band_model.json (docs/performance.md, "Band model")
NS_PER_ZONE, NS_PER_CONTACT = 29.0, 44.0


def cost(r: dict) -> float:
    """The loop CPU the cost model gives a run [ns]: zones, contacts and cycles counted."""
    return (NS_PER_ZONE * r["zones"] + NS_PER_CONTACT * r["contacts"]) * r["cycles"]


def cost_model(report: dict) -> str:
    """Speed-up of each band row over its full model from the counted zones, contacts and
    cycles alone (free of the machine's timing noise)."""
    full = {r["case"]: r for r in report["rows"] if r["band_width_H"] is None}
    out = ["| case | setting | speed-up (cost model) |", "|---|---|---:|"]
    for r in report["rows"]:
        if r["band_width_H"] is not None:
            out.append(f"| {r['case']} | {r['setting']} | "
                       f"{cost(full[r['case']]) / cost(r):.2f} |")
    return "\n".join(out)


def seed_summary(reports: list[dict]) -> str:
    """Each band setting against the full model over the seeds of one or more reports: the
    bias (mean signed per-seed error) with its standard error, the mean and largest
    |error|, and the speed-ups of the summed loop CPU and of the summed cost model."""
    rows = [r for rep in reports for r in rep["rows"]]
    full = {r["case"]: r for r in rows if r["band_width_H"] is None}
    groups: dict[tuple, list] = {}
    for r in rows:
        if r["band_width_H"] is None:
            continue
        k, sn, _seed = r["case"].split("_")
        groups.setdefault((k, sn, r["setting"]), []).append(r)
    out = ["| case | setting | seeds | bias (standard error) | error mean (max) | per seed [%] |"
           " speed-up (loop CPU) | speed-up (cost model) |",
           "|---|---|---:|---:|---:|---|---:|---:|"]
    for (k, sn, setting), rs in sorted(groups.items(), key=lambda g: (g[0][0], float(
            g[0][1][2:]), g[0][2])):
        errs = [r["peak_error"] for r in rs]
        se = statistics.stdev(errs) / len(errs) ** 0.5 if len(errs) > 1 else float("nan")
        fs = [full[r["case"]] for r in rs]
        cpu = sum(f["loop_cpu_s"] for f in fs) / sum(r["loop_cpu_s"] for r in rs)
        cm = sum(cost(f) for f in fs) / sum(cost(r) for r in rs)
        per = ", ".join(f"{100 * e:+.1f}" for e in errs)
        out.append(f"| k = {k[1:]}, {sn[2:]} MPa | {setting} | {len(rs)} | "
                   f"{100 * statistics.mean(errs):+.2f} % ({100 * se:.2f}) | "
                   f"{100 * statistics.mean(map(abs, errs)):.2f} % "
                   f"({100 * max(map(abs, errs)):.2f} %) | {per} | {cpu:.2f} | {cm:.2f} |")
    return "\n".join(out)


def full_versus(base: list[dict], other: list[dict]) -> str:
    """The full model and the band settings of ``other`` reports against the full model of
    ``base`` reports (e.g. another solver option), case by case over the seeds both hold:
    the mean signed error with its standard error."""
    ref = {r["case"]: r for rep in base for r in rep["rows"] if r["band_width_H"] is None}
    groups: dict[tuple, list] = {}
    for rep in other:
        for r in rep["rows"]:
            if r["case"] in ref:
                k, sn, _seed = r["case"].split("_")
                e = r["peak_shear_stress"] / ref[r["case"]]["peak_shear_stress"] - 1.0
                groups.setdefault((k, sn, r["setting"]), []).append(e)
    out = ["| case | model | seeds | against the base full model (standard error) |",
           "|---|---|---:|---:|"]
    for (k, sn, setting), es in sorted(groups.items(), key=lambda g: (g[0][0], float(
            g[0][1][2:]), g[0][2])):
        se = statistics.stdev(es) / len(es) ** 0.5 if len(es) > 1 else float("nan")
        out.append(f"| k = {k[1:]}, {sn[2:]} MPa | {setting} | {len(es)} | "
                   f"{100 * statistics.mean(es):+.2f} % ({100 * se:.2f}) |")
    return "\n".join(out)


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] in ("--markdown", "--cost-model"):
        fn = markdown if sys.argv[1] == "--markdown" else cost_model
        print(fn(json.loads(Path(sys.argv[2]).read_text())))
    elif len(sys.argv) >= 3 and sys.argv[1] == "--seed-summary":
        print(seed_summary([json.loads(Path(f).read_text()) for f in sys.argv[2:]]))
    elif len(sys.argv) == 4 and sys.argv[1] == "--full-versus":
        def _load(arg):
            return [json.loads(Path(f).read_text()) for f in arg.split(",")]
        print(full_versus(_load(sys.argv[2]), _load(sys.argv[3])))
    else:
        main()
