"""The elastic shear stiffness of the band model against the full model.

Run: ``.venv/bin/python benchmarks/band_stiffness.py`` (about 30 s for two seeds on two
cores; not part of ``make bench``). Options: ``--seeds 1`` (comma list), ``--json PATH``.

Why: most peaks of the band study (``benchmarks/band_model.py``) are read at the end of
the 2 mm of shear, where the curve still rises, so a band model that is stiffer than the
full model reads higher there. This study takes the flaws' strength away (cohesion and
tensile strength 1 GPa: no flaw breaks) and shears the example at 2.4 MPa, k = 0, to
0.3 mm, so the shear stress at a given shear displacement measures the specimen's elastic
stiffness and nothing else. Each model's stress is compared with the full model's of the
same variant:

- ``full`` (the example), ``band 1x`` (a 0.3 H band with the example's zones outside too:
  the same mesh, so it must give the full model to the digit), ``band 4x`` / ``band 16x``
  (0.3 H band, 4x / 16x zones outside), ``band 16x g0.1`` (with ``mesh.grading = 0.1``),
  ``full 4 mm`` (4 mm zones everywhere);
- the same full / band 16x pair with the rock 10x stiffer (``E x 10``: the blocks nearly
  rigid, only the flaws' springs deform) and with the flaws' springs 10x stiffer
  (``k x 10``);
- full, band 16x (also graded) and 4 mm zones with ``solver.contact_integration =
  "consistent"`` (``consistent``);
- full and band 16x (also graded) with ``solver.contact_integration = "coarse"``
  (consistent only on the segments the coarser zones made longer), against the example's
  full model: ``full coarse`` must give it to the digit.

Every case is examples/direct_shear.toml with these ``--set`` overrides, one thread, no VTU
frames, two side by side (:func:`dfem.studies.sweep.run_tasks`); the shear stress is read
from its ``history.csv``. Writes
``benchmarks/results/band_stiffness.json`` and prints the table of docs/performance.md.
"""

from __future__ import annotations

import argparse
import csv
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from _report import cli, header, save  # noqa: E402

from dfem.scene import load_scene  # noqa: E402
from dfem.studies.sweep import run_tasks, task  # noqa: E402

SCENE = ROOT / "examples" / "direct_shear.toml"
OUT = ROOT / "benchmarks" / "results" / "band_stiffness.json"
H = 0.05  #: specimen height of examples/direct_shear.toml [m]
ZONE = 2.0e-3  #: its mesh.zone_size [m]
READ_AT = (0.1e-3, 0.3e-3)  #: shear displacements the stress is read at [m]
BASE = [
    "solver.mass_scaling=true",
    "solver.threads=1",
    "output.vtu_every=0",
    "test.normal_stress=2.4e6",
    "joints.0.persistence=0",
    # no flaw breaks: the response is the elastic assembly's (bonded flaws' springs and
    # the blocks)
    "materials.flaw.cohesion=1e9",
    "materials.flaw.tensile_strength=1e9",
    f"test.max_shear_displacement={READ_AT[-1]:g}",
]


def _band(factor: float, grading: float | None = None) -> list[str]:
    out = [f"tessellation.band_width={0.3 * H:g}", f"mesh.outer_zone_size={factor * ZONE:g}"]
    return out + ([f"mesh.grading={grading:g}"] if grading else [])


E10 = ["materials.rock.young_modulus=4.5e10"]
K10 = ["materials.flaw.normal_stiffness=4e11", "materials.flaw.shear_stiffness=2e11"]
CONS = ['solver.contact_integration="consistent"']
COARSE = ['solver.contact_integration="coarse"']
#: the band rows without a named integration were measured with lumped points, the default
#: before "coarse" was (the full models are the same with either: no segment is long enough)
LUMPED = ['solver.contact_integration="lumped"']
#: (variant, model, sets): each model is compared with the "full" model of its variant
MODELS = [
    ("example", "full", []),
    ("example", "band 1x", LUMPED + _band(1.0)),
    ("example", "band 4x", LUMPED + _band(4.0)),
    ("example", "band 16x", LUMPED + _band(16.0)),
    ("example", "band 16x g0.1", LUMPED + _band(16.0, 0.1)),
    ("example", "full 4 mm", ["mesh.zone_size=0.004"]),
    # consistent only on the coarsened segments: the full model must repeat "full" exactly
    ("example", "full coarse", COARSE),
    ("example", "band 16x coarse", COARSE + _band(16.0)),
    ("example", "band 16x g0.1 coarse", COARSE + _band(16.0, 0.1)),
    ("E x 10", "full", E10),
    ("E x 10", "band 16x", E10 + LUMPED + _band(16.0)),
    ("k x 10", "full", K10),
    ("k x 10", "band 16x", K10 + LUMPED + _band(16.0)),
    ("consistent", "full", CONS),
    ("consistent", "band 16x", CONS + _band(16.0)),
    ("consistent", "band 16x g0.1", CONS + _band(16.0, 0.1)),
    ("consistent", "full 4 mm", CONS + ["mesh.zone_size=0.004"]),
]


def read(res: dict, outdir: Path) -> dict:
    """The row of one finished run: its counts and the shear stress at READ_AT."""
    with open(outdir / "history.csv", newline="") as f:
        hist = [(float(r["shear_displacement"]), float(r["shear_stress"]))
                for r in csv.DictReader(f)]
    taus = []
    for d in READ_AT:  # the history row nearest to d (rows every 100 cycles: ~1 um apart)
        taus.append(min(hist, key=lambda h, d=d: abs(h[0] - d))[1])
    return {"zones": res["zones"], "contacts": res["contacts"], "cycles": res["cycles"],
            "energy_balance_error": res["energy_balance_error"], "shear_stress": taus}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", default="1")
    ap.add_argument("--json", default=str(OUT))
    a = ap.parse_args(argv)
    out = Path(tempfile.mkdtemp(prefix="dfem_band_stiffness_"))
    jobs = [(seed, variant, model, sets, out / f"s{seed}_{variant}_{model}".replace(" ", ""))
            for seed in [int(s) for s in a.seeds.split(",") if s.strip()]
            for variant, model, sets in MODELS]
    # each scene as `dfem run --set` reads it; two runs side by side, one thread each
    results = run_tasks([task(load_scene(SCENE, BASE + sets + [f"tessellation.seed={seed}"]),
                              {}, d) for seed, _, _, sets, d in jobs], workers=2)
    rows = []
    full = {}
    for (seed, variant, model, sets, d), res in zip(jobs, results, strict=True):
        r = read(res, d)
        r.update({"seed": seed, "variant": variant, "model": model, "sets": sets})
        if model == "full":  # MODELS lists each variant's full model first
            full[(seed, variant)] = r
        f = full[(seed, variant)]
        r["ratio"] = [t / tf for t, tf in zip(r["shear_stress"], f["shear_stress"],
                                               strict=True)]
        rows.append(r)
        print(f"seed {seed} {variant:8s} {model:14s} zones {r['zones']:5d} contacts "
              f"{r['contacts']:5d}  tau " + "  ".join(
                  f"{t / 1e6:.4f} MPa ({100 * (q - 1):+.1f} %)"
                  for t, q in zip(r["shear_stress"], r["ratio"], strict=True)),
              flush=True)
    report = {**header(__file__, argv), "scene": str(SCENE.relative_to(ROOT)),
              "base_sets": BASE, "read_at_m": list(READ_AT), "rows": rows}
    save(report, a.json, markdown(report))
    return report


def markdown(report: dict) -> str:
    """The table of docs/performance.md from a report."""
    mm = [f"{1e3 * d:g} mm" for d in report["read_at_m"]]
    out = ["| seed | variant | model | zones | contacts | " + " | ".join(
        f"shear stress at {m} [MPa] (against full)" for m in mm) + " |",
        "|---:|---|---|---:|---:|" + "---:|" * len(mm)]
    for r in report["rows"]:
        cells = " | ".join(f"{t / 1e6:.4f} ({100 * (q - 1):+.1f} %)"
                           for t, q in zip(r["shear_stress"], r["ratio"], strict=True))
        out.append(f"| {r['seed']} | {r['variant']} | {r['model']} | {r['zones']:,} | "
                   f"{r['contacts']:,} | {cells} |")
    return "\n".join(out)


if __name__ == "__main__":
    cli(main, markdown)
