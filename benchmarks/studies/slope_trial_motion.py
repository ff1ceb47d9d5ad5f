"""Where a slope trial moves while it is undecided: the slope procedure as
benchmarks/slope_scale.py runs it, with a line every ``--every`` checks of each trial or
degradation step.

    .venv/bin/python benchmarks/studies/slope_trial_motion.py large
    .venv/bin/python benchmarks/studies/slope_trial_motion.py medium --every 2
    .venv/bin/python benchmarks/studies/slope_trial_motion.py large --cap 100000 --step-damping 0.3

``large`` / ``medium``: slope_scale.py's ``large`` degradation (mass-scaled) and its
``mass_scaling`` case's unscaled 0.12 m slope (the real strengths once). Each line: the
step, the unbalanced force ratio, the kinetic energy [J/m] and the share of it in the 1,
20 and 200 most energetic nodes, the fastest node (where, its speed), the nodes moving
faster than 10 % of it, the largest displacement of any node since the trial began
(where), the crack counts. Ends with the box and mean displacement of the nodes that moved
more than half the largest displacement (a block sliding out shows as a compact box).
``--step-damping A``: the local damping coefficient from the second degradation step
on (does the creeping wedge accelerate with less damping?); ``--cap N``: slope.max_trial_steps.
Quoted in docs/slopes.md, "A slope of 51,847 zones".
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))


def main(argv=None) -> int:
    from slope_scale import CASES, SCENE

    from dfem.labtests import slope as sl
    from dfem.labtests import srm
    from dfem.scene import load_scene

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("case", choices=["large", "medium"])
    ap.add_argument("--every", type=int, default=5, help="checks between lines")
    ap.add_argument("--step-damping", type=float, default=None)
    ap.add_argument("--cap", type=int, default=None)
    a = ap.parse_args(argv)
    sets = CASES["large"]["large"] if a.case == "large" else CASES["mass_scaling"]["unscaled"]
    if a.cap is not None:
        sets = sets + [f"slope.max_trial_steps={a.cap}"]
    lab = sl.build(load_scene(SCENE, ["solver.threads=1"] + sets))
    gm = lab.gm
    n = gm.model.deformable_node_count
    run_trial = srm.run_trial
    last = {}
    trials = [0]

    def watched(solver, state, contacts, monitors, criteria, **kw):
        cb = kw.pop("callback", None)
        x0 = np.array(state.node_x[:n])
        count = [0]
        trials[0] += 1
        if a.step_damping is not None and trials[0] >= 2:
            solver.damping_coefficient = a.step_damping
            print(f"step {trials[0]}: local damping {a.step_damping:g}", flush=True)

        def line(st):
            if cb is not None:
                cb(st)
            count[0] += 1
            if count[0] % a.every:
                return
            m = solver.node_mass
            v = np.asarray(st.node_v[:n])
            ke = 0.5 * m * (v**2).sum(axis=1)
            o = np.argsort(ke)[::-1]
            tot = max(ke.sum(), 1e-300)
            speed = np.hypot(*v.T)
            f = int(np.argmax(speed))
            d = np.hypot(*(st.node_x[:n] - x0).T)
            i = int(np.argmax(d))
            c = contacts.crack_counts()
            print(f"{st.step} ratio {solver.unbalanced_ratio():.2e} KE {tot:.2e} "
                  f"share {ke[o[0]] / tot:.2f}/{ke[o[:20]].sum() / tot:.2f}/"
                  f"{ke[o[:200]].sum() / tot:.2f} fastest ({x0[f, 0]:.2f}, {x0[f, 1]:.2f}) "
                  f"{speed[f]:.2e} m/s, {np.count_nonzero(speed > 0.1 * speed[f])} nodes "
                  f"> 10 %; dmax {d[i]:.3e} m at ({x0[i, 0]:.2f}, {x0[i, 1]:.2f}); "
                  f"cracks {c['tension']} T {c['shear']} S", flush=True)
            last.update(x0=x0, u=np.array(st.node_x[:n]) - x0, d=d)

        return run_trial(solver, state, contacts, monitors, criteria, callback=line, **kw)

    sl.srm.run_trial = watched
    res = lab.run_procedure(None)
    print({k: res.get(k) for k in ("stop_reason", "cycles", "elastic_steps",
                                   "tensile_strength_at_failure")})
    for s in res["steps"]:
        print({k: s[k] for k in ("tension_factor", "stable", "reason", "steps",
                                 "displacement", "ratio")})
    if last:
        sel = last["d"] > 0.5 * last["d"].max()
        x = last["x0"][sel]
        print(f"last step: {sel.sum()} nodes moved > half the largest displacement, box "
              f"x {x[:, 0].min():.2f}-{x[:, 0].max():.2f} m, y {x[:, 1].min():.2f}-"
              f"{x[:, 1].max():.2f} m, mean displacement {last['u'][sel].mean(axis=0)} m")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
