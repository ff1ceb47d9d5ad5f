"""Does slowing the platen during bond-failure bursts make the UCS quasi-static?

An experiment, not a template option. The UCS default's peak changes with the platen
velocity on some tessellations (seed 2: 5.063 MPa at 0.01 m/s, 4.648 at 0.005). The
first candidate cure is the one explicit codes use: load fast while the specimen is
near equilibrium and slow down while it is in motion of its own. This script measures
the specimen's motion as

    D = sqrt(sum m |v - v_ref|^2 / sum m) / v_platen

(the mass-weighted rms speed of the deformable nodes relative to their damping reference,
over the nominal platen speed; about 0.58 while the specimen deforms elastically, since
the speed grows linearly from the fixed to the moving platen, and 4-25 in the bursts that
follow bond failures), and before every history chunk scales the platen velocity by

    f <- clamp(f * min(1.1, D_target / D), f_min, 1)

so a burst slows the platen at once and the platen speeds up again by at most 10 % per
chunk when the burst has died down. With ``--target 0`` the platen moves at constant
velocity and D is only recorded.

    python benchmarks/rate_controller.py --seed 2 --target 0 1.0 1.4
        [--min-fraction 0.05] [--velocity 0.01] [--workers 2]

prints, for each target, the UCS, the strain at the peak, the cycles and the loop time,
and writes benchmarks/results/rate_controller.json. docs/performance.md quotes it.
"""

from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

OUT = ROOT / "benchmarks" / "results" / "rate_controller.json"
#: the platen speeds up by at most this factor per history chunk (100 steps) after a
#: burst: a step change of the platen velocity is itself a dynamic load
GROWTH = 1.1


def run_one(seed: int, target: float, fmin: float, velocity: float) -> dict:
    from dfem.labtests.base import run_lab
    from dfem.labtests.run import build_test
    from dfem.scene import load_scene

    sc = load_scene(ROOT / "examples" / "ucs.toml",
                    ["output.vtu_every=0", "solver.threads=1", f"tessellation.seed={seed}",
                     f"test.platen_velocity={velocity}",
                     # no approach stage: the controller alone sets the platen's speed
                     f"test.approach_velocity={velocity}"])
    lab = build_test(sc)
    sv = lab.solver
    nominal = {"b": np.array(sv.model.body_vpres), "n": np.array(sv.model.node_vpres),
               "f": 1.0}
    d_max = [0.0]

    def control(st):
        m = sv.model
        n = m.deformable_node_count
        free = m.node_mode[:n] == 0
        vrel = st.node_v[:n] - np.where(free, nominal["n"][:n] * nominal["f"], 0.0)
        mass = sv.node_mass[:n]
        d = float(np.sqrt((mass[:, None] * vrel**2).sum() / mass.sum()) / velocity)
        d_max[0] = max(d_max[0], d)
        if target > 0:
            f = nominal["f"]
            f_new = min(1.0, max(fmin, f * min(GROWTH, target / max(d, 1e-12))))
            if f_new != f:
                nominal["f"] = f_new
                sv.model = m.with_controls(body_vpres=nominal["b"] * f_new,
                                           node_vpres=nominal["n"] * f_new)

    lab.control = control
    if target > 0:  # the same strain limit at the slowest platen speed
        lab.max_steps = int(np.ceil(lab.max_steps / fmin))
    r = run_lab(lab, None, progress=False)
    return {"seed": seed, "target": target, "min_fraction": fmin, "velocity": velocity,
            "ucs": r["ucs"], "axial_strain_at_peak": r["axial_strain_at_peak"],
            "cycles": r["cycles"], "wall_time_s": r["wall_time_s"], "D_max": d_max[0]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=2)
    ap.add_argument("--target", type=float, nargs="+", default=[0.0, 1.0])
    ap.add_argument("--min-fraction", type=float, default=0.05)
    ap.add_argument("--velocity", type=float, default=0.01, help="nominal platen speed [m/s]")
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args(argv)
    with ProcessPoolExecutor(a.workers) as ex:
        futs = [ex.submit(run_one, a.seed, t, a.min_fraction, a.velocity) for t in a.target]
        rows = [f.result() for f in futs]
    print("| D target | UCS [MPa] | strain at peak [%] | cycles | loop [s] | largest D |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        t = "constant velocity" if r["target"] <= 0 else f"{r['target']:g}"
        print(f"| {t} | {r['ucs'] * 1e-6:.3f} | {100 * r['axial_strain_at_peak']:.2f} |"
              f" {r['cycles']} | {r['wall_time_s']:.1f} | {r['D_max']:.1f} |")
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
