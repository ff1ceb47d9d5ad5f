"""Which time-step safety factors stay stable with local damping and mass scaling.

The critical step is a Gershgorin bound of the undamped system, so any safety < 1 is stable
without damping. Cundall's local damping adds -alpha |F| sign(v) to each node's force:
while a node decelerates the force grows to (1 + alpha) |F|, as if the stiffness were up to
(1 + alpha) times larger for part of the cycle. Mass scaling puts half the nodes at the
critical ratio, so that is where it shows. This script runs the direct shear example for
0.2 mm of shear at each (damping coefficient, safety) pair, with and without mass scaling,
and records whether it finished or stopped with an instability error.

    python benchmarks/stability_map.py

writes benchmarks/results/stability_map.json and prints a table.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from dfem.scene import load_scene  # noqa: E402
from dfem.studies.sweep import run_tasks, task  # noqa: E402

RESULTS = ROOT / "benchmarks" / "results" / "stability_map.json"
ALPHAS = (0.5, 0.7, 0.8, 0.9)
SAFETIES = (0.8, 0.85, 0.9, 0.95)


def one_dof_limit(alpha: float, steps: int = 4000) -> float:
    """The largest dt / dt_crit (dt_crit = 2 sqrt(m / k)) at which one spring-mass with
    Cundall's local damping ``alpha`` stays bounded under the central-difference update
    dfem uses (damping force -alpha |F| sign(v) on the previous half-step velocity); by
    bisection, to 1e-6."""
    import math

    def bounded(r: float) -> bool:
        dt, x, v = 2.0 * r, 1.0, 0.0
        for _ in range(steps):
            f = -x
            v += dt * (f - alpha * abs(f) * math.copysign(1.0, v) * (v != 0.0))
            x += dt * v
            if abs(x) > 1e6:
                return False
        return True

    lo, hi = 0.3, 1.2
    while hi - lo > 1e-6:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if bounded(mid) else (lo, mid)
    return lo


def main() -> int:
    sc = load_scene(ROOT / "examples" / "direct_shear.toml",
                    ["output.vtu_every=0", "test.max_shear_displacement=2e-4"])
    cases = [(ms, a, s) for ms in (True, False) for a in ALPHAS for s in SAFETIES]
    tasks = [task(sc, {"solver.mass_scaling": ms, "solver.damping_coefficient": a,
                       "solver.time_step_safety": s}, None) for ms, a, s in cases]
    res = run_tasks(tasks, workers=2, progress=False, keep_going=True)
    out = [{"mass_scaling": ms, "damping_coefficient": a, "time_step_safety": s,
            "stable": "error" not in r, "cycles": r.get("cycles"),
            "error": r.get("error", "")[:160]} for (ms, a, s), r in zip(cases, res, strict=True)]
    one_dof = {f"{a:g}": one_dof_limit(a) for a in (0.0, *ALPHAS)}
    RESULTS.write_text(json.dumps({"runs": out, "one_dof_limit": one_dof}, indent=1) + "\n")
    print("one degree of freedom, largest stable dt / dt_crit against 1 / sqrt(1 + alpha):")
    for a, r in one_dof.items():
        print(f"  alpha {a}: {r:.4f} ({1 / (1 + float(a)) ** 0.5:.4f})")
    for ms in (True, False):
        print(f"\nmass scaling {'on' if ms else 'off'}\n")
        print("| damping coefficient | " + " | ".join(f"safety {s:g}" for s in SAFETIES) + " |")
        print("|---|" + "---|" * len(SAFETIES))
        for a in ALPHAS:
            cells = ["stable" if o["stable"] else "**unstable**" for o in out
                     if o["mass_scaling"] == ms and o["damping_coefficient"] == a]
            print(f"| {a:g} | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
