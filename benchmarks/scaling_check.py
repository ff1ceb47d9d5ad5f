"""Strength scaling on the full-size example scenes (docs/labtests.md, "Scaling").

Doubling the flaw cohesion, tensile strength and the normal stress together should double
the direct shear peak (the Coulomb / tension-cutoff laws are homogeneous of degree one in
(c, T, sigma); with the elastic stiffnesses unchanged the displacement at failure doubles,
so the doubled run gets twice the shear displacement); the same for the UCS with c and T.
Only geometric nonlinearity (finite displacements, block rotation, contact overlap) and
inertia break it. Writes benchmarks/results/scaling_check.json and a table on stdout.

    python benchmarks/scaling_check.py
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from dfem.scene import load_scene  # noqa: E402
from dfem.studies.sweep import run_tasks, task  # noqa: E402

C, T, SN = 1.2e6, 1.1e6, 1.2e6


def main() -> int:
    ds = load_scene(ROOT / "examples" / "direct_shear.toml",
                    ["output.vtu_every=0", "joints.0.persistence=0.0"])
    ucs = load_scene(ROOT / "examples" / "ucs.toml", ["output.vtu_every=0"])
    cases = []
    for f in (1.0, 2.0):
        cases.append(("direct_shear k=0", "peak_shear_stress", f, task(ds, {
            "materials.flaw.cohesion": f * C, "materials.flaw.tensile_strength": f * T,
            "test.normal_stress": f * SN, "test.max_shear_displacement": f * 2e-3}, None)))
        cases.append(("ucs", "ucs", f, task(ucs, {
            "materials.flaw.cohesion": f * C, "materials.flaw.tensile_strength": f * T}, None)))
    res = run_tasks([c[3] for c in cases], workers=2, progress=False)
    out = {}
    for (name, key, f, _), r in zip(cases, res, strict=True):
        out.setdefault(name, {})[f"x{f:g}"] = {"peak": r[key], "wall_time_s": r["wall_time_s"],
                                              "peak_reached": r.get("peak_reached")}
    print("| test | peak x1 [MPa] | peak x2 [MPa] | ratio | error vs 2 |")
    print("|---|---|---|---|---|")
    for name, d in out.items():
        ratio = d["x2"]["peak"] / d["x1"]["peak"]
        d["ratio"] = ratio
        print(f"| {name} | {d['x1']['peak'] * 1e-6:.3f} | {d['x2']['peak'] * 1e-6:.3f} |"
              f" {ratio:.3f} | {100 * (ratio / 2 - 1):+.1f} % |")
    (ROOT / "benchmarks" / "results" / "scaling_check.json").write_text(
        json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
