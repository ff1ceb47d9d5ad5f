"""Where the band model saves time: the parts of one cycle, full model against band model.

Run: ``.venv/bin/python benchmarks/band_parts.py [--seeds 2] [--normal-stress 1.2e6]
[--k 0.5] [--at 1e-3] [--band 0.2:16[:gG]] [--rounds 5] [--steps 2000] [--json PATH]`` (about
a minute per case and state; not part of ``make bench``; ``--markdown JSON`` prints a
report's table). ``--seeds``, ``--normal-stress``
and ``--at`` take comma-separated lists; every combination is a case, measured at every
state.

Both models are ``examples/direct_shear.toml`` as ``benchmarks/band_model.py`` runs them
(one thread, mass scaling, no VTU frames; the band model with ``tessellation.band_width =
BAND x H``, ``mesh.outer_zone_size = FACTOR x mesh.zone_size`` and, with ``:gG``,
``mesh.grading = G``), each run to ``--at``
metres of shear so that the contacts are in the state of a test under way (flaws broken,
joints sliding). On that state each part of the step is timed alone, ``--steps`` steps in
one compiled loop on copies of the state (``benchmarks/cycle_parts.py``: zone forces, node
update, contacts, the whole compiled step, the bare kernel); the full and band models
alternate in ``--rounds`` rounds and each figure is the best round, so both see the same
spells of the shared machine.

The speed-up of a whole run is the ratio of the cost per cycle times the ratio of the
cycles; the cycles go as 1 / time step (the same shear displacement at the same velocity),
so the table gives the time-step ratio too, and their product as the predicted loop
speed-up. With several states (``--at 5e-4,1e-3,1.5e-3,2e-3``) a case's cost per cycle is
the mean over them (equal shares of the shear, hence of the cycles), and the summary line
sums the cases' predicted loop times (full over band), as ``band_model.py --seed-summary``
sums the measured ones.

Why this and not whole runs: single whole-run timings of the same work move by up to 45 %
on this shared machine (docs/performance.md, "Band model"), and a spell of a slower host
hits the full and the band run of a pair unequally; here both models alternate within
seconds.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _report import cli  # noqa: E402
from band_model import BASE, SCENE, ZONE, H, _floats  # noqa: E402
from cycle_parts import Parts, serial  # noqa: E402

from dfem.labtests.run import build_test, run_test  # noqa: E402
from dfem.scene import load_scene  # noqa: E402

PARTS = ("zones", "nodes", "contact", "cycle", "bare")
LABELS = {"zones": "zone forces", "nodes": "node update", "contact": "contacts",
          "cycle": "whole compiled step", "bare": "bare kernel"}


def build(sets: list[str]):
    """The direct shear test of the example with ``sets``, run to its max shear."""
    lab = build_test(load_scene(SCENE, sets))
    run_test(lab, None, progress=False, pictures=False)
    return lab


def measure(seed: int, sn: float, k: float, at: float, bw: float, fac: float, rounds: int,
            steps: int, grading: float = 0.0) -> dict:
    """One case at one state: both models built and run to ``at``, parts timed."""
    common = [*BASE, f"tessellation.seed={seed}", f"test.normal_stress={sn}",
              f"joints.0.persistence={k}", f"test.max_shear_displacement={at}"]
    models = {"full": common,
              "band": common + [f"tessellation.band_width={bw * H:.6g}",
                                f"mesh.outer_zone_size={fac * ZONE:.6g}"]
              + ([f"mesh.grading={grading:g}"] if grading else [])}
    labs = {name: build(sets) for name, sets in models.items()}
    best: dict[tuple, float] = {}
    for _ in range(max(1, rounds)):
        for name, lab in labs.items():
            p = Parts(lab.solver, lab.state, lab.contacts)
            for part in PARTS:
                r = serial(getattr(p, part))(steps)
                t = r[0] / r[1] if isinstance(r, tuple) else r / steps
                best[(name, part)] = min(best.get((name, part), float("inf")), t)
    info = {}
    for name, lab in labs.items():
        m = lab.model
        info[name] = {"zones": int(m.zone_count), "nodes": int(m.deformable_node_count),
                      "contacts": int(lab.contacts.count), "time_step": float(lab.solver.dt),
                      **{f"{part}_us": 1e6 * best[(name, part)] for part in PARTS}}
    f, b = info["full"], info["band"]
    per_cycle = f["cycle_us"] / b["cycle_us"]
    dt_ratio = b["time_step"] / f["time_step"]
    return {"seed": seed, "normal_stress": sn, "k": k, "at": at, "models": info,
            "per_cycle_speed_up": per_cycle, "time_step_ratio": dt_ratio,
            "predicted_loop_speed_up": per_cycle * dt_ratio}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", default="2")
    ap.add_argument("--normal-stress", default="1.2e6")
    ap.add_argument("--k", type=float, default=0.5)
    ap.add_argument("--at", default="1e-3", help="shear displacement(s) [m]")
    ap.add_argument("--band", default="0.2:16",
                    help="BAND:FACTOR[:gG] (fraction of H, x zones, mesh.grading G)")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)
    bw, fac, *rest = a.band.split(":")
    bw, fac = float(bw), float(fac)
    grading = float(rest[0][1:]) if rest and rest[0].startswith("g") else 0.0
    rows = []
    report = {
        "command": "python benchmarks/band_parts.py " + " ".join(argv or sys.argv[1:]),
        "date": time.strftime("%Y-%m-%d %H:%M"),
        "platform": platform.platform(),
        "band": a.band,
        "rows": rows,
    }
    for sn in _floats(a.normal_stress):
        for seed in (int(v) for v in _floats(a.seeds)):
            for at in _floats(a.at):
                rows.append(measure(seed, sn, a.k, at, bw, fac, a.rounds, a.steps, grading))
                print(markdown_row(rows[-1]), flush=True)
                if a.json:
                    report["load_average_end"] = list(os.getloadavg())
                    Path(a.json).write_text(json.dumps(report, indent=1) + "\n")
    print(markdown(report))
    return report


def markdown_row(r: dict) -> str:
    f, b = r["models"]["full"], r["models"]["band"]
    parts = " | ".join(
        f"{f[p + '_us']:.1f} / {b[p + '_us']:.1f} ({f[p + '_us'] / b[p + '_us']:.2f})"
        for p in PARTS)
    return (f"| k = {r['k']:g}, {r['normal_stress'] / 1e6:g} MPa, seed {r['seed']} | "
            f"{1e3 * r['at']:g} | {f['zones']:,} / {b['zones']:,} | "
            f"{f['contacts']:,} / {b['contacts']:,} | {parts} | {r['time_step_ratio']:.3f} | "
            f"{r['predicted_loop_speed_up']:.2f} |")


def markdown(report: dict) -> str:
    """Per case and state: full / band [us per cycle] (ratio) of every part; then per
    normal stress the speed-up of the summed predicted loop times over the seeds."""
    head = ("| case | at [mm] | zones | contacts | "
            + " | ".join(LABELS[p] for p in PARTS)
            + " | time-step ratio | predicted speed-up |")
    out = [head, "|---" * (6 + len(PARTS)) + "|"]
    out += [markdown_row(r) for r in report["rows"]]
    cases: dict[tuple, list] = {}
    for r in report["rows"]:
        cases.setdefault((r["normal_stress"], r["seed"]), []).append(r)
    by_stress: dict[float, list] = {}
    for (sn, _seed), rs in cases.items():
        # the case's cost per cycle: the mean over its states; cycles ~ 1 / time step
        full = sum(r["models"]["full"]["cycle_us"] for r in rs) / len(rs)
        band = sum(r["models"]["band"]["cycle_us"] for r in rs) / len(rs)
        dtr = rs[0]["time_step_ratio"]
        by_stress.setdefault(sn, []).append((full, band / dtr))
    rows = report["rows"]
    out.append("")

    def summed(model: str, part: str) -> float:
        return sum(r["models"][model][part + "_us"] for r in rows)

    out.append("- every row, summed: " + ", ".join(
        f"{LABELS[p]} {summed('full', p) / summed('band', p):.2f}x" for p in PARTS)
        + " (full over band per cycle)")
    out.append("- the contacts, every row summed: " + ", ".join(
        f"{m} {100 * summed(m, 'contact') / summed(m, 'cycle'):.0f} % of the whole step, "
        f"{1e3 * summed(m, 'contact') / sum(r['models'][m]['contacts'] for r in rows):.1f} "
        "ns per contact" for m in ("full", "band")))
    for sn, v in sorted(by_stress.items()):
        out.append(f"- {sn / 1e6:g} MPa, {len(v)} seed(s): predicted loop speed-up "
                   f"**{sum(x for x, _ in v) / sum(y for _, y in v):.2f}x** (summed over "
                   f"the seeds, each the mean over its states)")
    return "\n".join(out)


if __name__ == "__main__":
    cli(main, markdown)
