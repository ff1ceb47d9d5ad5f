"""Cost of a slope: the coarse far field against flaws everywhere, and a large slope.

    .venv/bin/python benchmarks/slope_scale.py far_field   # example slope, both ways (SRM)
    .venv/bin/python benchmarks/slope_scale.py large       # >= 50,000 zones
    .venv/bin/python benchmarks/slope_scale.py large --out out/slope_large  # + history.csv

``far_field``: examples/slope.toml as it is (Voronoi flaws within slope.detail_width = 3 m
of the free surface, whole blocks zoned at mesh.outer_zone_size beyond) and with flaws and
fine zones everywhere (slope.detail_width and mesh.outer_zone_size unset): zones, contacts,
cycles, wall time, ns per zone-cycle and the factor of safety of each.
``large``: the same slope zoned at 0.07 m in the near-face zone (blocks of 0.4 m) and 0.2 m
beyond: more than 50,000 zones; gravity equilibrium, then the tensile-strength
degradation at 1.0, 0.3 and 0.1 of the flaws' strength (until one fails) with a
150,000-step cap per step, mass-scaled (solver.mass_scaling).
``large_equilibrium``: the same not mass-scaled, the real strengths switched on once,
the cap at its default. ``mass_scaling``: 0.12 m zones (20,604), the real strengths
once, without and with solver.mass_scaling. Serial (solver.threads = 1).
Writes benchmarks/results/slope_<case>.json.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "examples" / "slope.toml"

LARGE = ["mesh.zone_size=0.07", "mesh.outer_zone_size=0.2", "tessellation.edge_length=0.4",
         "slope.max_elastic_steps=400000", "slope.check_every=1000"]
# mass scaling: the contacts' stiff nodes (and a sliver zone) would set a step 4.5 x
# below the median node's; scaled to the median's (14 % mass added, gravity on the real
# mass), a trial settles in fewer steps (docs/slopes.md)
MASS_SCALED = ["solver.mass_scaling=true"]
MEDIUM = ["mesh.zone_size=0.12", "mesh.outer_zone_size=0.3", "tessellation.edge_length=0.4",
          "slope.max_elastic_steps=400000", "slope.check_every=1000"]

CASES = {
    "far_field": {
        "far_field": [],
        "detailed_everywhere": ["slope.detail_width=null", "mesh.outer_zone_size=null"],
    },
    "large": {
        "large": LARGE + MASS_SCALED + ["slope.procedure=tension_degradation",
                                        "slope.tension_factors=[1.0, 0.3, 0.1]",
                                        "slope.max_trial_steps=150000"],
    },
    # the real strengths switched on once, not mass-scaled, the trial cap left at its
    # default (4 x the elastic stage's steps)
    "large_equilibrium": {"large_equilibrium": LARGE + ["slope.procedure=equilibrium"]},
    # why a trial of a finely zoned slope takes so long: 0.12 m zones (20,604), the real
    # strengths once, without and with mass scaling (the trial cap at its default)
    "mass_scaling": {
        "unscaled": MEDIUM + ["slope.procedure=equilibrium"],
        "mass_scaled": MEDIUM + MASS_SCALED + ["slope.procedure=equilibrium"],
    },
}

KEYS = ("stable", "blocks", "zones", "nodes", "contacts", "cycles", "elastic_steps",
        "elastic_settled",
        "wall_time_s", "setup_time_s", "factor_of_safety", "factor_of_safety_tolerance",
        "stop_reason", "tensile_strength_at_failure", "far_field_blocks", "cracks",
        "time_step", "mass_scaling")


def run(sets: list[str], outdir: Path | None = None) -> dict:
    from dfem.labtests.run import run_scene
    from dfem.scene import load_scene

    s = load_scene(SCENE, ["solver.threads=1"] + sets)
    t0 = time.perf_counter()
    res = run_scene(s, outdir, progress=False, pictures=False)
    out = {k: res.get(k) for k in KEYS}
    out["total_s"] = time.perf_counter() - t0
    out["ns_per_zone_cycle"] = 1e9 * res["wall_time_s"] / (res["cycles"] * res["zones"])
    out["overrides"] = sets
    if "trials" in res:
        out["trials"] = [{k: t[k] for k in ("factor", "stable", "reason", "steps")}
                         for t in res["trials"]]
    if "steps" in res:
        out["steps"] = [{k: t[k] for k in ("tension_factor", "stable", "reason", "steps",
                                           "displacement", "ratio", "cracks")}
                        for t in res["steps"]]
    return out


def main(argv=None) -> int:
    args = list(argv or sys.argv[1:])
    out_root = None
    if "--out" in args:  # a run folder per run (history.csv, result.json) under this
        i = args.index("--out")
        out_root = Path(args[i + 1])
        del args[i:i + 2]
    case = (args or ["far_field"])[0]
    if case not in CASES:
        print(f"error: case must be one of {sorted(CASES)}", file=sys.stderr)
        return 2
    from dfem.environment import environment

    results = {"case": case, "environment": environment(), "runs": {}}
    for name, sets in CASES[case].items():
        r = run(sets, None if out_root is None else out_root / name)
        results["runs"][name] = r
        print(name, json.dumps({k: r[k] for k in KEYS + ("ns_per_zone_cycle",)}), flush=True)
    out = ROOT / "benchmarks" / "results" / f"slope_{case}.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(results, indent=1))
    print(f"-> {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
