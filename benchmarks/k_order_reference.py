"""Is the persistence order at 0.3 MPa a numerical error of the defaults?

Run: ``.venv/bin/python benchmarks/k_order_reference.py`` (about 10 minutes on two cores;
not part of ``make bench``). Options: ``--seeds 1``, ``--persistence 0.5,0.7``,
``--normal-stress 0.3e6``, ``--json PATH``; ``--markdown PATH`` prints the table of a
written JSON.

On the paper run's persistence scenes (examples/direct_shear.toml with the sections 6-8
properties of :data:`dfem.studies.paper.SERIES_30`) the strength does not fall from
k = 0.5 to k = 0.7 at 0.3 MPa on seed 1 (docs/labtests.md, "The paper's studies,
measured"). This runs those scenes with the example's settings and with the converged
reference of docs/performance.md ("Speed against error": 1.6 mm zones, a constant
0.005 m/s, local damping 0.6; ``benchmarks/speed_error.py``), and reads from each run the
peak, where it is, whether the curve peaked within ``max_shear_displacement``, and the
shear stress at a few shear displacements (``history.csv``). If the reference orders
k = 0.5 above k = 0.7 where the defaults do not, the defaults' discretisation is what
reverses the order; if it does not, the model itself does. Runs single-threaded, two side
by side (:func:`dfem.studies.sweep.run_tasks`). Writes
``benchmarks/results/k_order_reference.json``.

Over many tessellations (``--settings example --seeds 1,2,...``) the table ends with the
mean peak per k and the paired differences between neighbouring k (the same tessellation
in both; docs/setups.md, "The four-seed trends", for the recommended set-up). ``--combine A.json
B.json ...`` prints that summary over the rows of several reports (e.g. two batches of
seeds) without running anything.
"""

from __future__ import annotations

import argparse
import csv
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
from dfem.studies.sweep import run_tasks, task  # noqa: E402

SCENE = ROOT / "examples" / "direct_shear.toml"
OUT = ROOT / "benchmarks" / "results" / "k_order_reference.json"
#: the converged reference at 0.3 MPa of docs/performance.md (speed_error.py's
#: "0.005 m/s, damping 0.6"), at a constant velocity
SETTINGS = {
    "example": {},
    "reference": {"mesh.zone_size": 0.0016, "test.shear_velocity": 0.005,
                  "test.shear_velocity_reference_stress": None,
                  "solver.damping_coefficient": 0.6},
}
READ_AT = (0.6e-3, 1.0e-3, 1.3e-3, 1.6e-3, 2.0e-3)  #: shear displacements read [m]


def row(res: dict, outdir: Path, **key) -> dict:
    with open(outdir / "history.csv", newline="") as f:
        rows = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(f)]

    def at(d):
        return min(rows, key=lambda r: abs(r["shear_displacement"] - d))["shear_stress"]

    return {**key, "peak_shear_stress": res["peak_shear_stress"],
            "shear_displacement_at_peak": res["shear_displacement_at_peak"],
            "peak_reached": res["peak_reached"],
            "shear_stress_at": [at(d) for d in READ_AT],
            "cycles": res["cycles"], "loop_time_s": res["wall_time_s"]}


def markdown(report: dict) -> str:
    head = " / ".join(f"{1e3 * d:g}" for d in report["read_at_m"])
    out = [f"| settings | seed | k | peak [MPa] | at [mm] | peaked | shear stress at {head} mm "
           "[MPa] | cycles | loop time [s] |", "|---|---:|---:|---:|---:|---|---|---:|---:|"]
    for r in report["rows"]:
        taus = " / ".join(f"{t / 1e6:.3f}" for t in r["shear_stress_at"])
        out.append(f"| {r['settings']} | {r['seed']} | {r['persistence']:g} | "
                   f"{r['peak_shear_stress'] / 1e6:.3f} | "
                   f"{1e3 * r['shear_displacement_at_peak']:.2f} | "
                   f"{'yes' if r['peak_reached'] else 'no'} | {taus} | {r['cycles']} | "
                   f"{r['loop_time_s']:.0f} |")
    for name in dict.fromkeys(r["settings"] for r in report["rows"]):
        summary = ordering(report["rows"], name, report["read_at_m"])
        out += ["", *summary] if summary else []
    return "\n".join(out)


def ordering(rows: list[dict], settings: str, read_at=()) -> list[str]:
    """With two or more seeds: per k the mean and standard deviation of the peak over the
    seeds, and for each pair of neighbouring k the mean over the seeds of the paired
    difference (lower k minus higher k, the same tessellation in both), its standard
    error (standard deviation / sqrt(seeds)) and on how many seeds the lower k is the
    stronger. Seeds without a run of both k are left out of that pair. With ``read_at``
    (the report's shear displacements) the same paired differences of the shear stress at
    each of them: mean ± standard error [MPa] (seeds with the lower k stronger)."""
    peak = {(r["seed"], r["persistence"]): r["peak_shear_stress"] / 1e6 for r in rows
            if r["settings"] == settings}
    rising = {(r["seed"], r["persistence"]): not r["peak_reached"] for r in rows
              if r["settings"] == settings}
    seeds = sorted({s for s, _ in peak})
    ks = sorted({k for _, k in peak})
    if len(seeds) < 2:
        return []
    out = [f"{settings}, over seeds {', '.join(map(str, seeds))}:", "",
           "| k | seeds | peak mean ± sd [MPa] | still rising at the end |",
           "|---:|---:|---|---:|"]
    for k in ks:
        v = np.array([peak[s, k] for s in seeds if (s, k) in peak])
        up = sum(rising[s, k] for s in seeds if (s, k) in peak)
        out.append(f"| {k:g} | {v.size} | {v.mean():.3f} ± {v.std(ddof=1):.3f} | "
                   f"{up} of {v.size} |")
    out += ["", "| pair | seeds | paired difference mean [MPa] | standard error [MPa] | "
            "mean / standard error | seeds with the lower k stronger | the others: the higher "
            "k still rising at the end |",
            "|---|---:|---:|---:|---:|---:|---|"]
    for lo, hi in zip(ks[:-1], ks[1:], strict=True):
        both = [s for s in seeds if (s, lo) in peak and (s, hi) in peak]
        if len(both) < 2:
            continue
        st = paired([peak[s, lo] for s in both], [peak[s, hi] for s in both])
        m, se = st["difference_mean"], st["difference_standard_error"]
        inverted = [s for s in both if peak[s, lo] - peak[s, hi] <= 0]
        climb = ", ".join(f"seed {s}: {'yes' if rising[s, hi] else 'no'}" for s in inverted)
        out.append(f"| k = {lo:g} - {hi:g} | {len(both)} | {m:+.3f} | {se:.3f} | "
                   f"{m / se:+.1f} | {st['a_larger']} of {len(both)} | "
                   f"{climb or '-'} |")
    if read_at:
        # the same pairs on the shear stress at fixed shear displacements: the order the
        # test would give if it stopped there (max_shear_displacement) instead of at 2 mm
        tau = {(r["seed"], r["persistence"]): r["shear_stress_at"] for r in rows
               if r["settings"] == settings}
        out += ["", "| pair | " + " | ".join(f"at {1e3 * x:g} mm" for x in read_at) + " |",
                "|---|" + "---|" * len(read_at)]
        for lo, hi in zip(ks[:-1], ks[1:], strict=True):
            both = [s for s in seeds if (s, lo) in tau and (s, hi) in tau]
            if len(both) < 2:
                continue
            cells = []
            for i in range(len(read_at)):
                st = paired([tau[s, lo][i] / 1e6 for s in both],
                            [tau[s, hi][i] / 1e6 for s in both])
                cells.append(f"{st['difference_mean']:+.3f} ± "
                             f"{st['difference_standard_error']:.3f}"
                             f" ({st['a_larger']} of {len(both)})")
            out.append(f"| k = {lo:g} - {hi:g} | " + " | ".join(cells) + " |")
    return out


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", default="1")
    ap.add_argument("--persistence", default="0.5,0.7")
    ap.add_argument("--normal-stress", type=float, default=0.3e6)
    ap.add_argument("--settings", default="example,reference")
    ap.add_argument("--json", default=str(OUT))
    a = ap.parse_args(argv)
    seeds = [int(s) for s in a.seeds.split(",") if s.strip()]
    ks = [float(k) for k in a.persistence.split(",") if k.strip()]
    names = [s for s in a.settings.split(",") if s.strip()]
    for n in names:
        if n not in SETTINGS:
            raise SystemExit(f"error: --settings: {n!r} is not one of {sorted(SETTINGS)}")
    scene = load_scene(SCENE, SERIES_30)
    tmp = Path(tempfile.mkdtemp(prefix="dfem_k_order_"))
    # the slow reference runs first, so that the two workers finish together
    jobs = [(n, s, k, tmp / f"{n}_s{s}_k{k:g}") for n in reversed(names) for s in seeds
            for k in ks]
    tasks = [task(scene, {**SETTINGS[n], "tessellation.seed": s, "joints.0.persistence": k,
                          "test.normal_stress": a.normal_stress, "output.vtu_every": 0,
                          "solver.threads": 1}, d) for n, s, k, d in jobs]
    results = run_tasks(tasks, workers=2)
    rows = [row(res, d, settings=n, seed=s, persistence=k)
            for res, (n, s, k, d) in zip(results, jobs, strict=True)]
    rows.sort(key=lambda r: (names.index(r["settings"]), r["seed"], r["persistence"]))
    report = {**header(__file__, argv), "scene": str(SCENE.relative_to(ROOT)),
              "series": SERIES_30, "normal_stress": a.normal_stress,
              "settings": SETTINGS, "read_at_m": list(READ_AT), "rows": rows}
    save(report, a.json, markdown(report))
    return report


def combine(paths: list[str]) -> str:
    """The ordering summary over the rows of the reports at ``paths``, per settings."""
    reports = [json.loads(Path(p).read_text()) for p in paths]
    rows = [r for rep in reports for r in rep["rows"]]
    keys = [(r["settings"], r["seed"], r["persistence"]) for r in rows]
    if len(set(keys)) != len(keys):
        raise SystemExit("error: --combine: the reports share a (settings, seed, k) run")
    read_at = reports[0]["read_at_m"]
    if any(rep["read_at_m"] != read_at for rep in reports):
        raise SystemExit("error: --combine: the reports read the shear stress at different"
                         " displacements")
    out = [f"Combined: {', '.join(rep['command'] for rep in reports)}", ""]
    for name in dict.fromkeys(r["settings"] for r in rows):
        out += [*ordering(rows, name, read_at), ""]
    return "\n".join(out)


if __name__ == "__main__":
    if len(sys.argv) > 2 and sys.argv[1] == "--combine":
        print(combine(sys.argv[2:]))
    else:
        cli(main, markdown)
