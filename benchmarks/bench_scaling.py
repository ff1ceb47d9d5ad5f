"""Cost of the whole cycle against model size: the paper's direct shear test in ever larger
specimens, 1e3 to 1e6 zones.

Run: ``.venv/bin/python benchmarks/bench_scaling.py [--quick]`` (part of ``make bench``;
``--quick`` or ``DFEM_BENCH_QUICK=1``: 1e3 and 1e4 zones only). Writes
``benchmarks/results/scaling.json`` and the table between the ``bench_scaling`` markers of
docs/performance.md.

Each size is ``examples/direct_shear.toml`` with the specimen scaled (aspect 2:1, the joint
on the shear plane at mid-height), the same 7 mm Voronoi blocks and the example's zones
(2 mm; 2.5 mm when this benchmark was written), 20 Lloyd
relaxation steps (set here, whatever the example uses: the example had 100 when this was
written, 5 since; 20 keeps the tessellation of ~15,000 blocks near a minute, and block
shapes do not change the cost of a cycle), built by the direct shear template (box,
platen with its servo, contacts), as ``dfem run`` builds it. Measured, one size after the
other, on the built state (from rest, servo loading the platen):

* **whole cycle**: ``run_with_contacts`` in chunks of ``output.history_every`` steps with a
  history row measured after each (``dfem run``'s loop without files), 1 thread; best of
  3 runs interleaved with the bare kernel on the same zones (zone forces + node update +
  local damping only, benchmarks/cycle_parts.py);
* **2 threads**: the same cycle with 2 threads (the parallel kernels from
  ``dfem.mechanics.solver.PARALLEL_MIN_ZONES`` zones up, serial below);
* **detection**: one broad-phase rebuild (compaction + detect) on the state; its share of
  the cycle time is modelled as ``t_rebuild / (K t_cycle + t_rebuild)`` with K the cycles
  per rebuild of a whole default direct shear run (``benchmarks/results/cycle.json``,
  written by bench_cycle.py, which ``make bench`` runs first).
"""

from __future__ import annotations

import json
import math
import os
import platform
import sys
import time
import tomllib
from pathlib import Path

import numba
import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))
OUT = HERE / "results" / "scaling.json"
SCENE = ROOT / "examples" / "direct_shear.toml"
QUICK = "--quick" in sys.argv or os.environ.get("DFEM_BENCH_QUICK") == "1"
TARGETS = [1_000, 10_000] if QUICK else [1_000, 10_000, 100_000, 1_000_000]
#: zones per m2 of the paper's specimen (0.10 x 0.05 m) with 20 relaxation iterations:
#: 2,702 with 2.5 mm zones, and as 1 / zone size^2 for the example's (4,029 with 2 mm)
ZONES_PER_M2 = 2702 / (0.10 * 0.05) * (2.5e-3 / tomllib.loads(SCENE.read_text())["mesh"][
    "zone_size"]) ** 2
ROUNDS = 3
BUDGET_S = 0.6 if QUICK else 1.5  #: seconds per timed run

from cycle_parts import Parts  # noqa: E402

import dfem.mechanics.solver as solver_mod  # noqa: E402
from dfem.mechanics.contact.driver import run_with_contacts  # noqa: E402


def build(target: int):
    from dfem.labtests.run import build_test
    from dfem.scene import load_scene

    area = target / ZONES_PER_M2
    h = math.sqrt(area / 2.0)
    w = 2.0 * h
    sets = [f"specimen.width={w:.6g}", f"specimen.height={h:.6g}", f"joints.0.y={h / 2:.6g}",
            "tessellation.iterations=20", "solver.threads=1"]
    t0 = time.perf_counter()
    lab = build_test(load_scene(SCENE, sets))
    return lab, time.perf_counter() - t0, (w, h)


def whole_cycle(lab, steps, threads):
    """Seconds per cycle of dfem run's loop (no files) over ``steps`` steps."""
    numba.set_num_threads(threads)
    try:
        every = min(lab.scene.output.history_every, steps)
        done = 0
        t0 = time.perf_counter()
        while done < steps:
            n = min(every, steps - done)
            run_with_contacts(lab.solver, lab.state, lab.contacts, n, chunk=n)
            lab.measure(lab.state)
            done += n
        return (time.perf_counter() - t0) / steps
    finally:
        numba.set_num_threads(1)


def cycles_per_rebuild():
    p = HERE / "results" / "cycle.json"
    try:
        fr = json.loads(p.read_text())["full_run"]
        return fr["cycles"] / max(fr["rebuilds"], 1), "bench_cycle.py full run"
    except (OSError, KeyError, ValueError):
        return None, "no full run in results/cycle.json"


def main():
    numba.set_num_threads(1)
    load0 = os.getloadavg()
    two = numba.config.NUMBA_NUM_THREADS >= 2
    k_reb, k_src = cycles_per_rebuild()
    rows = []
    t_start = time.perf_counter()
    for target in TARGETS:
        lab, t_build, (w, h) = build(target)
        m = lab.model
        nz = m.zone_count
        parts = Parts(lab.solver, lab.state, lab.contacts)
        whole_cycle(lab, 5, 1)  # compile / warm
        t1 = whole_cycle(lab, 5, 1)
        steps = max(10, int(BUDGET_S / max(t1, 1e-9)))
        parts.bare(2)
        best = {"cycle_1t": np.inf, "cycle_2t": np.inf, "bare": np.inf, "detection": np.inf,
                "zones": np.inf, "nodes": np.inf, "contacts": np.inf}
        for f in (parts.zones, parts.nodes, parts.contact):
            f(2)  # compile / warm
        for _ in range(ROUNDS):
            best["cycle_1t"] = min(best["cycle_1t"], whole_cycle(lab, steps, 1))
            best["bare"] = min(best["bare"], parts.bare(steps) / steps)
            # the serial step's parts, each alone (cycle_parts.Parts), to see which grows
            for k, f in (("zones", parts.zones), ("nodes", parts.nodes),
                         ("contacts", parts.contact)):
                best[k] = min(best[k], f(steps) / steps)
            if two:
                best["cycle_2t"] = min(best["cycle_2t"], whole_cycle(lab, steps, 2))
            best["detection"] = min(best["detection"], parts.detection())
        row = {
            "target_zones": target, "width_m": w, "height_m": h, "zones": nz,
            "nodes": m.node_count, "blocks": lab.meshed.mesh.block_count,
            "contacts": lab.contacts.count, "build_s": t_build, "steps_timed": steps,
            "ns_per_zone_cycle_1t": 1e9 * best["cycle_1t"] / nz,
            "ns_per_zone_cycle_2t": 1e9 * best["cycle_2t"] / nz if two else None,
            "parallel_kernels_2t": nz >= solver_mod.PARALLEL_MIN_ZONES,
            "bare_ns_per_zone_cycle": 1e9 * best["bare"] / nz,
            "over_bare": best["cycle_1t"] / best["bare"],
            "us_per_cycle_1t": 1e6 * best["cycle_1t"],
            "detection_ms_per_rebuild": 1e3 * best["detection"],
            "detection_ns_per_zone": 1e9 * best["detection"] / nz,
            "parts_ns_per_zone_cycle": {k: 1e9 * best[k] / nz
                                        for k in ("zones", "nodes", "contacts")},
            "contacts_ns_per_contact_cycle": 1e9 * best["contacts"] / max(1, lab.contacts.count),
        }
        if two:
            row["speedup_2t"] = best["cycle_1t"] / best["cycle_2t"]
        if k_reb:
            row["detection_share"] = best["detection"] / (k_reb * best["cycle_1t"]
                                                          + best["detection"])
        rows.append(row)
        print(json.dumps(row), flush=True)
        del lab, parts
    ns = [r["ns_per_zone_cycle_1t"] for r in rows]
    res = {
        "command": ".venv/bin/python benchmarks/bench_scaling.py" + (" --quick" if QUICK else ""),
        "date": time.strftime("%Y-%m-%d %H:%M"),
        "machine": {"platform": platform.platform(), "cpu_count": os.cpu_count(),
                    "numba": numba.__version__, "load_average_start": load0,
                    "load_average_end": os.getloadavg()},
        "parallel_min_zones": solver_mod.PARALLEL_MIN_ZONES,
        "cycles_per_rebuild": k_reb, "cycles_per_rebuild_source": k_src,
        "sizes": rows,
        "cost_factor_max_over_min": max(ns) / min(ns),
        "detection_share_max": max((r.get("detection_share") or 0.0) for r in rows)
        if k_reb else None,
        "total_s": time.perf_counter() - t_start,
    }
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(res, indent=1))
    if not QUICK:
        write_table(res)
    print(f"cost per zone-cycle max/min = {res['cost_factor_max_over_min']:.2f}; "
          f"total {res['total_s']:.0f} s")
    return res


DOC = ROOT / "docs" / "performance.md"
BEGIN, END = "<!-- bench_scaling:begin -->", "<!-- bench_scaling:end -->"
HEADING = "## Cost against model size"


def _parts(r: dict) -> str:
    """The parts columns of a size row ("n/a" for JSON written before they existed)."""
    p = r.get("parts_ns_per_zone_cycle")
    if p is None:
        return "n/a | n/a | "
    return (f"{p['zones']:.1f} / {p['nodes']:.1f} / {p['contacts']:.1f} | "
            f"{r['contacts_ns_per_contact_cycle']:.1f} | ")


def write_table(res: dict) -> None:
    mach = res["machine"]
    lines = [BEGIN, "",
             f"Command: `{res['command']}` ({res['date']}; {mach['platform']}, "
             f"{mach['cpu_count']} cores, numba {mach['numba']}, load average at the start / "
             f"end {mach['load_average_start'][0]:.2f} / {mach['load_average_end'][0]:.2f}; "
             f"{res['total_s']:.0f} s in all).", "",
             "| specimen [m] | blocks | zones | contacts | ns/zone-cycle, 1 thread | "
             "2 threads | speed-up | bare kernel | all-in / bare | parts, 1 thread: zones / "
             "nodes / contacts [ns per zone-cycle] | contacts [ns per contact-cycle] | "
             "one rebuild [ms] | detection share |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in res["sizes"]:
        two = r.get("ns_per_zone_cycle_2t")
        two_s = "n/a" if two is None else (f"{two:.1f}" + ("" if r["parallel_kernels_2t"]
                                                           else " (serial)"))
        share = r.get("detection_share")
        lines.append(
            f"| {r['width_m']:.3g} x {r['height_m']:.3g} | {r['blocks']:,} | {r['zones']:,} | "
            f"{r['contacts']:,} | {r['ns_per_zone_cycle_1t']:.1f} | {two_s} | "
            f"{r.get('speedup_2t', float('nan')):.2f} | {r['bare_ns_per_zone_cycle']:.1f} | "
            f"{r['over_bare']:.2f} | " + _parts(r) +
            f"{r['detection_ms_per_rebuild']:.2f} | "
            + ("n/a" if share is None else f"{100 * share:.2f} %") + " |")
    k = res["cycles_per_rebuild"]
    # worst case: a rebuild after every chunk of 100 cycles (the most run_with_contacts can
    # ask for within dfem run's loop is one per step; the kernel asks far less often)
    worst = max(r["detection_ms_per_rebuild"] / (1e-3 * r["us_per_cycle_1t"] * 100
                                                 + r["detection_ms_per_rebuild"])
                for r in res["sizes"])
    lines += ["", f"Cost per zone-cycle, largest / smallest over the sizes: "
              f"**{res['cost_factor_max_over_min']:.2f}** (target at most 2). Detection "
              f"share: one rebuild every "
              + (f"{k:,.0f} cycles ({res['cycles_per_rebuild_source']})" if k else "n/a")
              + (f", at most **{100 * res['detection_share_max']:.2f} %** of the cycle time"
                 if res["detection_share_max"] is not None else "")
              + f" (target under 15 %); even with a rebuild after every 100-cycle chunk it "
              f"would be at most {100 * worst:.1f} %.", "", END]
    from docs_section import write_section

    write_section(DOC, BEGIN, END, HEADING, lines)


if __name__ == "__main__":
    if "--table" in sys.argv:  # rewrite the docs table from the saved JSON
        write_table(json.loads(OUT.read_text()))
    else:
        main()
