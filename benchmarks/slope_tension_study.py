"""The factor of safety of a rock slope against the flaws' tensile strength, over seeds.

The slope of examples/slope.toml (10 m, 60 degree face, a non-persistent joint set
dipping 35 degrees out of the face, Voronoi flaws within 3 m of the free surface) with
0.7 m blocks and 0.35 m zones (the example's 1 m blocks in the 3 m zone leave the Voronoi
generators all on the outline and the joints, the same blocks for every seed): its SRM
factor of safety with the flaws' tensile strength at 1.0 down to 0.1 of its 50 kPa, for
several Voronoi seeds (each seed a different block pattern). One command:

    .venv/bin/python benchmarks/slope_tension_study.py [--seeds 3] [--factors 1,0.5,0.25,0.1]

Writes benchmarks/results/slope_tension_study.json and .csv and
docs/figures/slope_tension_study.png (F against the tensile strength, one line per seed
and the mean).
"""

from __future__ import annotations

import argparse
import csv
import json
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "examples" / "slope.toml"
#: the study's changes to the example (module docstring)
STUDY_SETS = ["tessellation.edge_length=0.7", "mesh.zone_size=0.35"]


def run_one(factor: float, seed: int, extra: list[str]) -> dict:
    from dfem.labtests.run import run_scene
    from dfem.scene import load_scene

    s = load_scene(SCENE, ["solver.threads=1", f"tessellation.seed={seed}"] + STUDY_SETS
                   + extra)
    T = s.flaw.tensile_strength * factor
    s = s.with_overrides([f"materials.flaw.tensile_strength={T!r}"])
    t0 = time.perf_counter()
    res = run_scene(s, None, progress=False, pictures=False)
    return {"tension_factor": factor, "tensile_strength": T, "seed": seed,
            "factor_of_safety": res["factor_of_safety"],
            "factor_of_safety_tolerance": res["factor_of_safety_tolerance"],
            "srm_converged": res["srm_converged"], "trials": len(res["trials"]),
            "zones": res["zones"], "cycles": res["cycles"],
            "wall_s": time.perf_counter() - t0}


def figure(rows, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4), dpi=150)
    seeds = sorted({r["seed"] for r in rows})
    for sd in seeds:
        rr = sorted((r for r in rows if r["seed"] == sd), key=lambda r: r["tension_factor"])
        ax.errorbar([r["tension_factor"] for r in rr], [r["factor_of_safety"] for r in rr],
                    yerr=[r["factor_of_safety_tolerance"] for r in rr], marker="o", lw=0.8,
                    capsize=2, label=f"seed {sd}")
    fs = sorted({r["tension_factor"] for r in rows})
    mean = [np.mean([r["factor_of_safety"] for r in rows if r["tension_factor"] == f])
            for f in fs]
    ax.plot(fs, mean, "k-", lw=2, label="mean")
    ax.set_xlabel("flaw tensile strength / 50 kPa")
    ax.set_ylabel("factor of safety (SRM)")
    ax.set_title("10 m slope, 60 deg face, joints dipping 35 deg")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.savefig(path, bbox_inches="tight")
    plt.close(fig)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=3)
    p.add_argument("--factors", default="1,0.5,0.25,0.1")
    p.add_argument("--set", action="append", default=[], help="scene override KEY=VALUE")
    p.add_argument("--out", default=str(ROOT / "benchmarks" / "results"))
    p.add_argument("--figure", default=str(ROOT / "docs" / "figures" /
                                           "slope_tension_study.png"))
    a = p.parse_args(argv)
    factors = [float(f) for f in a.factors.split(",")]
    rows = []
    for seed in range(1, a.seeds + 1):
        for f in factors:
            r = run_one(f, seed, a.set)
            rows.append(r)
            print(f"seed {seed} T x {f:g}: F = {r['factor_of_safety']:.4g} +- "
                  f"{r['factor_of_safety_tolerance']:.2g} ({r['trials']} trials, "
                  f"{r['wall_s']:.0f} s)", flush=True)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "slope_tension_study.json").write_text(json.dumps(
        {"scene": str(SCENE.relative_to(ROOT)), "overrides": STUDY_SETS + a.set,
         "rows": rows}, indent=1))
    with open(out / "slope_tension_study.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    figure(rows, Path(a.figure))
    print("tension factor | mean F | min | max")
    for f in factors:
        v = [r["factor_of_safety"] for r in rows if r["tension_factor"] == f]
        print(f"{f:g} | {np.mean(v):.3f} | {min(v):.3f} | {max(v):.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
