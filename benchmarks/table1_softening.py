"""The recommended direct shear set-up at Table 1's flaw stiffness: the intact box against
its own synthetic rock's biaxial envelope.

Run: ``.venv/bin/python benchmarks/table1_softening.py`` (50 min on one core: 14 the
calibration, 32 the rock, 3.4 the box;
the runs go through the run cache, so a second call reads them back). Options:
``--setups recommended_table1`` (names of :data:`SETUPS`), ``--workers 1``, ``--seeds 1``
(box tessellations per normal stress: the distance is then their mean's, with seed 1's
beside it), ``--json PATH``; ``--markdown PATH`` prints the table of a written JSON.

Per set-up, three steps, each the CLI command docs/setups.md gives ("The contact stiffness
and the softening law"), with the set-up's keys:

1. the flaw cohesion calibrated to the plaster's UCS of 4.1 MPa on examples/ucs.toml
   (:func:`dfem.studies.calibrate.calibrate`, as ``dfem calibrate``);
2. the synthetic rock's Mohr-Coulomb envelope from examples/biaxial.toml at sigma_3 = 0,
   0.5, 1, 2 MPa with the sections 6-8 flaws (friction 30 deg, T = 1.0 MPa; as ``dfem
   biaxial-envelope``);
3. the intact box (examples/direct_shear_trigon.toml, persistence 0) at 0.3-2.4 MPa with
   the same flaws (as ``dfem envelope``),

and the distance of each box peak from the rock's envelope, tau_box / (c + sigma_n tan
phi) - 1.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from _report import cli, header, save  # noqa: E402

from dfem.scene import load_scene  # noqa: E402
from dfem.studies.biaxial_envelope import biaxial_envelope, shear_strength  # noqa: E402
from dfem.studies.calibrate import calibrate  # noqa: E402
from dfem.studies.envelope import envelope  # noqa: E402
from dfem.studies.runcache import RunCache  # noqa: E402

OUT = ROOT / "benchmarks" / "results" / "table1_softening.json"
TARGET_UCS = 4.1e6
CONFINING = [0.0, 0.5e6, 1.0e6, 2.0e6]
NORMAL = [0.3e6, 0.9e6, 1.5e6, 2.1e6, 2.4e6]
#: every run: no VTU frames, one thread
RUN = {"output.vtu_every": 0, "solver.threads": 1}
#: the sections 6-8 flaws of the rock and the box (the calibration keeps Table 1's 37 deg
#: and 1.1 MPa, the plaster's UCS test)
SECTIONS_6_8 = {"materials.flaw.friction_angle": 30.0, "materials.flaw.tensile_strength": 1.0e6}
#: the set-ups: flaw keys on top of the three scenes; the cohesion is calibrated
SETUPS = {
    # the recommended set-up (examples/direct_shear_recommended.toml): Eq. 7's stiffness,
    # linear softening with G_I = 2, G_II = 20 J/m^2
    "recommended": {"tessellation.kind": "trigon", "materials.flaw.normal_stiffness": "auto",
                    "materials.flaw.shear_stiffness": "auto",
                    "materials.flaw.softening": "linear",
                    "materials.flaw.fracture_energy_tension": 2.0,
                    "materials.flaw.fracture_energy_shear": 20.0},
    # the same at Table 1's 40 / 20 GPa/m. The linear law needs G_I > T^2 / (2 kn) (15.1
    # J/m^2 at T = 1.1 MPa): G_I is twice that, G_II = 10 G_I as in the recommended set-up.
    # Keeping the recommended set-up's brittleness instead (G over the elastic energy at the
    # peak, T^2 / (2 kn) with Eq. 7's median kn of about 4,000 GPa/m on these meshes: 13 for
    # G_I, 220 for G_II) would need G_I = 200 and G_II = 4,000 J/m^2, a slip to failure 2
    # G_II / c of about 9 mm, as long as the whole test.
    "recommended_table1": {"tessellation.kind": "trigon",
                           "materials.flaw.normal_stiffness": 40e9,
                           "materials.flaw.shear_stiffness": 20e9,
                           "materials.flaw.softening": "linear",
                           "materials.flaw.fracture_energy_tension": 30.25,
                           "materials.flaw.fracture_energy_shear": 302.5},
    # the other flaw laws and stiffnesses on the same Trigon blocks, each calibrated: the
    # brittle Coulomb law at Table 1's and at Eq. 7's stiffness, and the linear softening
    # law at Eq. 7 with G_I = 10 J/m^2 (about plaster's K_IC^2 / E), G_II = 10 G_I
    "brittle_table1": {"tessellation.kind": "trigon"},
    "brittle_eq7": {"tessellation.kind": "trigon", "materials.flaw.normal_stiffness": "auto",
                    "materials.flaw.shear_stiffness": "auto"},
    "linear10_eq7": {"tessellation.kind": "trigon", "materials.flaw.normal_stiffness": "auto",
                     "materials.flaw.shear_stiffness": "auto",
                     "materials.flaw.softening": "linear",
                     "materials.flaw.fracture_energy_tension": 10.0,
                     "materials.flaw.fracture_energy_shear": 100.0},
}


#: the biaxial runs' strain cap per set-up (test.max_axial_strain; default 0.10): a
#: confined specimen of unbreakable triangles hardens after its first peak; at Eq. 7's
#: stiffness every peak of the rock lies below 0.7 % axial strain (sigma_3 = 2 MPa: 10.65
#: MPa at 0.62 %), so 2 % ends the runs that never fall to 70 % of their peak (1 and 2
#: MPa) there instead of at 10 % (a run whose peak is the cap says peak_reached false)
ROCK_STRAIN_CAP = {"recommended": 0.02, "brittle_eq7": 0.02, "linear10_eq7": 0.02}
#: keys of the box runs only: the recommended direct shear scene's solver
#: (examples/direct_shear_recommended.toml: no mass scaling; the UCS and biaxial examples
#: keep theirs)
BOX_ONLY = {"recommended": {"solver.mass_scaling": False}}


def _sets(d: dict) -> list[str]:
    return [f"{k}={v!r}" if isinstance(v, str) else f"{k}={v}"
            for k, v in d.items()]


def measure(name: str, workers: int, tmp: Path, cache, seeds: int = 1) -> dict:
    """Calibrate, the rock's envelope, the box (over ``seeds`` tessellations, seed 1 and
    on), and the distances of the box's seed mean and of its seed 1, for one set-up."""
    keys = {**SETUPS[name], **RUN}
    t0 = time.perf_counter()
    cal = calibrate(load_scene(ROOT / "examples" / "ucs.toml", _sets(keys)), TARGET_UCS,
                    tmp / f"{name}_cal", workers=workers, progress=False, cache=cache)
    t1 = time.perf_counter()
    keys = {**keys, "materials.flaw.cohesion": cal["value"], **SECTIONS_6_8}
    cap = ({"test.max_axial_strain": ROCK_STRAIN_CAP[name]} if name in ROCK_STRAIN_CAP
           else {})
    rock = biaxial_envelope(load_scene(ROOT / "examples" / "biaxial.toml",
                                       _sets({**keys, **cap})),
                            CONFINING, tmp / f"{name}_rock", workers=workers,
                            progress=False, cache=cache)
    t2 = time.perf_counter()
    box = envelope(load_scene(ROOT / "examples" / "direct_shear_trigon.toml",
                              _sets({**keys, **BOX_ONLY.get(name, {}),
                                     "joints.0.persistence": 0.0})),
                   NORMAL, tmp / f"{name}_box", seeds=seeds, workers=workers, progress=False,
                   cache=cache)
    steps = {"calibration": t1 - t0, "rock": t2 - t1, "box": time.perf_counter() - t2}
    fit = rock["fit"]
    m = box["mean"]
    dist = [p / shear_strength(fit, sn) - 1.0 if fit["valid"] else None
            for sn, p in zip(m["normal_stress"], m["peak_mean"], strict=True)]
    # the scene's own tessellation (seed 1), the one a single-seed run measures
    s0 = min(int(r["seed"]) for r in box["rows"])
    first = {float(r["normal_stress"]): float(r["peak_shear_stress"]) for r in box["rows"]
             if int(r["seed"]) == s0}
    dist1 = [first[sn] / shear_strength(fit, sn) - 1.0 if fit["valid"] else None
             for sn in m["normal_stress"]]
    # the standard error of the seed mean [Pa] (0 with one seed)
    se = [sd / np.sqrt(n) for sd, n in zip(m["peak_std"], m["runs"], strict=True)]
    return {
        "setup": name,
        "keys": keys,
        "calibration": {"cohesion": cal["value"], "ucs": cal["ucs"],
                        "converged": cal["converged"], "error": cal.get("error"),
                        "evaluations": cal["evaluations"]},
        "rock": {"fit": fit, "rows": rock["rows"]},
        "box": {"rows": box["rows"]},
        "normal_stress": m["normal_stress"],
        "box_peak": m["peak_mean"],
        "box_peaked": m["peaked"],
        "seeds": seeds,
        "box_peak_standard_error": se,
        "envelope_shear_strength": [shear_strength(fit, sn) if fit["valid"] else None
                                    for sn in m["normal_stress"]],
        "distance": dist,
        "within_15_percent": [d is not None and abs(d) <= 0.15 for d in dist],
        "distance_seed_1": dist1,
        # the steps' wall time here (near 0 for runs read from the cache) and the runs' own
        # (as first run)
        "step_wall_time_s": steps,
        "calibration_runs_cached": cal["runs_cached"],
        "run_wall_time_s": {"rock": sum(float(r["wall_time_s"]) for r in rock["rows"]),
                            "box": sum(float(r["wall_time_s"]) for r in box["rows"])},
    }


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--setups", default="recommended_table1")
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--json", default=str(OUT))
    ap.add_argument("--no-cache", action="store_true", help="run every test again")
    ap.add_argument("--seeds", type=int, default=1,
                    help="box tessellations per normal stress (the distance is their mean's)")
    a = ap.parse_args(argv)
    names = [s for s in a.setups.split(",") if s]
    for s in names:
        if s not in SETUPS:
            ap.error(f"--setups: {s!r} is not one of {sorted(SETUPS)}")
    tmp = Path(tempfile.mkdtemp(prefix="dfem_table1_"))
    cache = None if a.no_cache else RunCache()
    if a.seeds < 1:
        ap.error(f"--seeds: {a.seeds} must be at least 1")
    rows = [measure(s, a.workers, tmp, cache, a.seeds) for s in names]
    report = {**header(__file__, argv), "rows": rows}
    save(report, a.json, markdown(report))
    return report


def markdown(report: dict) -> str:
    sns = report["rows"][0]["normal_stress"]
    out = ["| set-up | cohesion [MPa] (UCS [MPa]) | rock: c [MPa], phi, R^2 | "
           + " | ".join(f"{s * 1e-6:g}" for s in sns) + " |",
           "|---|---|---|" + "---:|" * len(sns)]
    for r in report["rows"]:
        f, c = r["rock"]["fit"], r["calibration"]
        one = r.get("distance_seed_1", [None] * len(r["distance"]))
        cells = [("-" if d is None else f"{100 * d:+.1f} %")
                 + ("" if r.get("seeds", 1) == 1 or d1 is None else f" (seed 1 {100 * d1:+.1f} %)")
                 for d, d1 in zip(r["distance"], one, strict=True)]
        out.append(f"| {r['setup']} | {c['cohesion'] * 1e-6:.6g} ({c['ucs'] * 1e-6:.3f}) |"
                   f" {f['cohesion'] * 1e-6:.3f}, {f['friction_angle']:.1f} deg,"
                   f" {f['r_squared']:.4g} | " + " | ".join(cells) + " |")
    return "\n".join(out)


if __name__ == "__main__":
    cli(main, markdown)
