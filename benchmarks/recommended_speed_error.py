"""Speed against error of the recommended direct shear set-up (``make demo``'s scene).

Runs examples/direct_shear_recommended.toml at its defaults and at a quasi-static reference
on the same mesh, for k = 0.5 and 0 at 0.3, 1.2 and 2.4 MPa over several seeds, each to its
confirmed peak, and reports per case the bias (the mean over seeds of peak / reference peak
- 1, with its standard error), the largest single-seed error and the CPU of both.

The reference is the same model loaded 4x slower (``test.shear_velocity`` 0.01 m/s at 1 MPa,
scaled with sqrt(sigma_n) as the default) with mass scaling off (2.2x more cycles again):
the error it measures is that of the loading rate and the mass scaling. It keeps the 2 mm
zones on purpose: with Eq. 7's stiffness the zone size is part of the model (the flaws'
stiffness is (K + 4G/3) / dZ_min of each interface), so finer zones would make another rock,
not a converged one. ``--check`` adds a reference at damping 0.8 and at 8x slower loading
on the first seed of the first case: both must agree with the reference for it to be one.

    .venv/bin/python benchmarks/recommended_speed_error.py [--seeds 1,2,3,4]
        [--cases k0.5_0.3,k0_0.3,...] [--check] [--workers 1] [--json PATH]
        [--set KEY=VALUE ...]   (the default runs with a key changed; the reference as is)
    .venv/bin/python benchmarks/recommended_speed_error.py --markdown PATH

(about 40 min on one core for the default 24 pairs.)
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
sys.path.insert(0, str(Path(__file__).resolve().parent))

from _report import cli, header, save  # noqa: E402

from dfem.errors import DfemInputError  # noqa: E402
from dfem.scene import load_scene  # noqa: E402
from dfem.studies.sweep import run_tasks, task  # noqa: E402

SCENE = ROOT / "examples" / "direct_shear_recommended.toml"
OUT = ROOT / "benchmarks" / "results" / "recommended_speed_error.json"
CASES = {f"k{k:g}_{sn / 1e6:g}": (k, sn) for k in (0.5, 0.0) for sn in (0.3e6, 1.2e6, 2.4e6)}
#: the quasi-static reference on the same mesh
REFERENCE = {"test.shear_velocity": 0.01, "solver.mass_scaling": False}
#: the checks of the reference (first seed, first case)
CHECKS = {"reference, damping 0.8": {**REFERENCE, "solver.damping_coefficient": 0.8},
          "reference, 2x slower": {**REFERENCE, "test.shear_velocity": 0.005}}
FIELDS = ("peak_shear_stress", "shear_displacement_at_peak", "peak_reached", "cycles",
          "wall_time_s")


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", default="1,2,3,4")
    ap.add_argument("--cases", default=",".join(CASES))
    ap.add_argument("--check", action="store_true")
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a scene key of the default runs only (e.g. solver.mass_scaling=false);"
                         " the reference keeps its own")
    ap.add_argument("--json", default=str(OUT))
    ap.add_argument("--reference-from", default=None, metavar="JSON",
                    help="read the reference runs (and checks) from an earlier report of this"
                         " script instead of making them again (the default runs are made)")
    a = ap.parse_args(argv)
    cases = [c for c in a.cases.split(",") if c]
    for c in cases:
        if c not in CASES:
            ap.error(f"--cases: {c!r} is not one of {sorted(CASES)}")
    try:
        seeds = [int(s) for s in a.seeds.split(",") if s]
    except ValueError:
        ap.error(f"--seeds: {a.seeds!r} is not a comma-separated list of integers")
    run = ["output.vtu_every=0", "solver.threads=1"]
    base = load_scene(SCENE, run)
    try:  # a bad --set is a clear error naming the key, before any run
        default = load_scene(SCENE, run + a.set)
    except DfemInputError as e:
        ap.error(f"--set: {e}")
    tmp = Path(tempfile.mkdtemp(prefix="dfem_rec_speed_error_"))
    earlier = _earlier(a.reference_from, ap)
    keys, tasks, kept = [], [], []
    for c in cases:
        k, sn = CASES[c]
        for seed in seeds:
            for name, extra in (("default", {}), ("reference", REFERENCE)):
                if (c, seed, name) in earlier:
                    kept.append(earlier[(c, seed, name)])
                    continue
                sets = {"joints.0.persistence": k, "test.normal_stress": sn,
                        "tessellation.seed": seed, **extra}
                keys.append({"case": c, "seed": seed, "run": name})
                tasks.append(task(default if name == "default" else base, sets,
                                  tmp / f"{c}_{seed}_{name}"))
    if a.check:
        k, sn = CASES[cases[0]]
        for name, extra in CHECKS.items():
            if (cases[0], seeds[0], name) in earlier:
                kept.append(earlier[(cases[0], seeds[0], name)])
                continue
            sets = {"joints.0.persistence": k, "test.normal_stress": sn,
                    "tessellation.seed": seeds[0], **extra}
            keys.append({"case": cases[0], "seed": seeds[0], "run": name})
            tasks.append(task(base, sets, tmp / f"check_{len(keys)}"))
    results = run_tasks(tasks, workers=a.workers, keep_going=True)
    rows = [{**key, **({"error": res["error"]} if "error" in res else
                       {f: res.get(f) for f in FIELDS})}
            for key, res in zip(keys, results, strict=True)]
    report = {**header(__file__, argv), "reference": REFERENCE, "default_sets": a.set,
              "reference_from": a.reference_from, "rows": kept + rows}
    save(report, a.json, markdown(report))
    return report


def _earlier(path: str | None, ap) -> dict:
    """The reference and check rows of an earlier report, by (case, seed, run); its
    reference must be this one."""
    if path is None:
        return {}
    try:
        old = json.loads(Path(path).read_text())
    except (OSError, ValueError) as e:
        ap.error(f"--reference-from: {path!r} is not a report of this script ({e})")
    if old.get("reference") != REFERENCE:
        ap.error(f"--reference-from: {path!r} has another reference ({old.get('reference')})")
    return {(r["case"], r["seed"], r["run"]): r for r in old["rows"]
            if r["run"] != "default" and "error" not in r}


def markdown(report: dict) -> str:
    rows = [r for r in report["rows"] if "error" not in r]
    by = {(r["case"], r["seed"], r["run"]): r for r in rows}
    out = ["| case | seeds | peak [MPa] | reference [MPa] | bias (standard error) | largest"
           " seed | per seed | CPU / reference CPU [s] | speed-up |",
           "|---|---:|---:|---:|---:|---:|---|---:|---:|"]
    for c in dict.fromkeys(r["case"] for r in rows):
        pairs = [(by[(c, s, "default")], by[(c, s, "reference")])
                 for s in sorted({r["seed"] for r in rows if r["case"] == c})
                 if (c, s, "default") in by and (c, s, "reference") in by]
        if not pairs:
            continue
        err = np.array([d["peak_shear_stress"] / r["peak_shear_stress"] - 1 for d, r in pairs])
        se = err.std(ddof=1) / np.sqrt(len(err)) if len(err) > 1 else float("nan")
        cd = sum(d["wall_time_s"] for d, _ in pairs)
        cr = sum(r["wall_time_s"] for _, r in pairs)
        k, sn = CASES[c]
        worst = err[np.argmax(np.abs(err))]
        out.append(f"| k = {k:g}, {sn / 1e6:g} MPa | {len(pairs)} |"
                   f" {np.mean([d['peak_shear_stress'] for d, _ in pairs]) * 1e-6:.3f} |"
                   f" {np.mean([r['peak_shear_stress'] for _, r in pairs]) * 1e-6:.3f} |"
                   f" {100 * err.mean():+.2f} % ({100 * se:.2f}) | {100 * worst:+.2f} % |"
                   f" {', '.join(f'{100 * e:+.1f}' for e in err)} % |"
                   f" {cd / len(pairs):.1f} / {cr / len(pairs):.1f} | {cr / cd:.1f}x |")
    checks = [r for r in rows if r["run"] in CHECKS]
    if checks:
        ref = by.get((checks[0]["case"], checks[0]["seed"], "reference"))
        out += ["", "| check of the reference | peak [MPa] | against the reference |",
                "|---|---:|---:|"]
        for r in checks:
            rel = ("-" if ref is None else
                   f"{100 * (r['peak_shear_stress'] / ref['peak_shear_stress'] - 1):+.2f} %")
            out.append(f"| {r['run']} ({r['case']}, seed {r['seed']}) |"
                       f" {r['peak_shear_stress'] * 1e-6:.3f} | {rel} |")
    bad = [r for r in rows if not r["peak_reached"]]
    if bad:
        out.append("")
        out.append("no peak: " + ", ".join(f"{r['case']} seed {r['seed']} {r['run']}"
                                            for r in bad))
    return "\n".join(out)


if __name__ == "__main__":
    cli(main, markdown)
