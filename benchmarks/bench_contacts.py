"""Cost of the contact layer: ns per active contact-cycle, detection share, full cycle.

Run: ``.venv/bin/python benchmarks/bench_contacts.py`` (or ``make bench``). Writes
``benchmarks/results/contacts.json``. Three measurements:

1. ``contact_cycle``: the per-step contact kernel alone (update + law + serial scatter +
   the rebuild check) on bonded assemblies: a Voronoi tessellation meshed with gmsh and a
   grid of square blocks, 1e4 to 1e5 contacts, 1 and 2 threads, best of REPEAT runs.
2. ``sliding_detection``: share of the wall time spent in broad-phase rebuilds
   (``Contacts.refresh``) while a block slides 10 zone lengths over another.
3. ``direct_shear_cycle``: the whole cycle (zones + contacts + nodes) per zone on the
   paper's direct shear specimen: 100 mm x 50 mm, 7 mm Voronoi blocks, zone size 2.5 mm.
"""

from __future__ import annotations

import json
import os
import platform
import sys
import time
from pathlib import Path

import numba
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
OUT = ROOT / "benchmarks" / "results" / "contacts.json"
QUICK = os.environ.get("DFEM_BENCH_QUICK") == "1"
REPEAT = 3 if QUICK else 5

from dfem.mechanics.builder import ModelBuilder  # noqa: E402
from dfem.mechanics.contact import ContactLaw, Contacts  # noqa: E402
from dfem.mechanics.contact.driver import run_with_contacts  # noqa: E402
from dfem.mechanics.kernels.contacts import repeat_contact_step  # noqa: E402
from dfem.mechanics.materials import ElasticMaterial  # noqa: E402
from dfem.mechanics.solver import Solver  # noqa: E402

ROCK = ElasticMaterial(young_modulus=4.5e9, poisson_ratio=0.2, density=1200.0)
FLAW = ContactLaw(name="flaw", normal_stiffness="auto", shear_stiffness="auto",
                  cohesion=1.2e6, friction_angle=37.0, tensile_strength=1.1e6)


def voronoi_mesh(width, height, edge, zone):
    from dfem.geometry import tessellate
    from dfem.meshing.zoning import mesh_tessellation

    region = np.array([[0, 0], [width, 0], [width, height], [0, height]], float)
    tess = tessellate(region, edge, iterations=20, seed=1)
    return mesh_tessellation(tess, zone)


def grid_mesh(nbx, nby, per, size):
    """nbx x nby square blocks of ``per`` x ``per`` cells of ``size`` [m]."""
    from contact_fixtures import structured

    from dfem.meshing.zoning import split_blocks

    x, t = structured(nbx * per * size, nby * per * size, nbx * per, nby * per)
    c = x[t].mean(axis=1)
    blk = (c[:, 1] // (per * size)).astype(int) * nbx + (c[:, 0] // (per * size)).astype(int)
    return split_blocks(x, t, blk)


def bonded_model(mesh):
    b = ModelBuilder()
    r = b.add_blocks(mesh, ROCK)
    b.fix(lambda x, y: y < 1e-9)
    model = b.finalize()
    c = Contacts.build(model, [(mesh, r.start)], {"flaw": FLAW})
    return model, c


def time_contact_kernel(model, c, threads):
    numba.set_num_threads(threads)
    rng = np.random.default_rng(0)
    st = model.state()
    st.node_v[:] = rng.normal(0, 1e-6, st.node_v.shape)  # small motions, all bonded
    fc = np.zeros_like(st.node_x)
    c.set_run(1e-7, parallel=threads > 1)
    args = c.kernel_args()
    repeat_contact_step(2, st.node_x, st.node_v, fc, args)  # compile / warm
    n = max(20, int(2e7 / max(c.count, 1)))  # ~0.5-1 s per run
    best = np.inf
    for _ in range(REPEAT):
        t0 = time.perf_counter()
        repeat_contact_step(n, st.node_x, st.node_v, fc, args)
        best = min(best, time.perf_counter() - t0)
    return 1e9 * best / (n * c.count)


def contact_cycle():
    rows = []
    cases = [("voronoi 0.3 x 0.3 m, 7 mm blocks, 2.5 mm zones",
              lambda: voronoi_mesh(0.3, 0.3, 7e-3, 2.5e-3))]
    if not QUICK:
        cases.append(("grid 70 x 70 blocks of 4 x 4 cells", lambda: grid_mesh(70, 70, 4, 2.5e-3)))
    for name, make in cases:
        t0 = time.perf_counter()
        mesh = make()
        model, c = bonded_model(mesh)
        setup = time.perf_counter() - t0
        row = {"case": name, "contacts": c.count, "zones": model.zone_count,
               "setup_s": round(setup, 2)}
        for th in (1, 2):
            if th <= numba.config.NUMBA_NUM_THREADS:
                row[f"ns_per_contact_cycle_{th}t"] = round(time_contact_kernel(model, c, th), 2)
        rows.append(row)
        print(row, flush=True)
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    return rows


def sliding_detection():
    from contact_fixtures import single

    numba.set_num_threads(1)
    zone = 2.5e-3
    lower = single(0.4, 0.02, 160, 8)
    upper = single(0.1, 0.02, 40, 8, x0=0.01, y0=0.02)
    b = ModelBuilder()
    rl = b.add_blocks(lower, ROCK)
    ru = b.add_blocks(upper, ROCK)
    b.fix(np.arange(rl.start, rl.stop), "xy")
    up = np.arange(ru.start, ru.stop)
    b.set_velocity(up, x=2.0)
    lp = upper.block_loops[0]
    seg = np.column_stack([lp, np.roll(lp, -1)])
    seg = seg[np.isclose(upper.node_x[seg].mean(axis=1)[:, 1], 0.04)]
    b.apply_traction(seg + ru.start, (0.0, -1e6))
    model = b.finalize()
    law = ContactLaw(name="flaw", normal_stiffness=1e11, shear_stiffness=5e10,
                     friction_angle=30.0)
    c = Contacts.build(model, [], {"flaw": law})
    s = Solver(model)
    st = model.state()
    run_with_contacts(s, st, c, 200, chunk=200)  # compile
    c.detect_seconds = 0.0
    c.refresh_count = 0
    steps = int(10 * zone / (2.0 * s.dt))
    t0 = time.perf_counter()
    run_with_contacts(s, st, c, steps, chunk=5000)
    wall = time.perf_counter() - t0
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    return {"steps": steps, "contacts": c.count, "rebuilds": c.refresh_count,
            "detection_s": round(c.detect_seconds, 4), "wall_s": round(wall, 3),
            "detection_share": round(c.detect_seconds / wall, 4),
            "ns_per_contact_cycle_total": round(1e9 * wall / (steps * c.count), 1)}


def direct_shear_cycle():
    mesh = voronoi_mesh(0.1, 0.05, 7e-3, 2.5e-3)
    model, c = bonded_model(mesh)
    out = {"zones": model.zone_count, "nodes": model.node_count, "contacts": c.count,
           "blocks": model.block_count}
    for th in (1, 2):
        if th > numba.config.NUMBA_NUM_THREADS:
            continue
        numba.set_num_threads(th)
        s = Solver(model)
        st = model.state()
        b = st.node_x[:, 1] > 0.05 - 1e-9
        st.node_v[b, 0] = 1e-3  # a small disturbance so that contacts work
        run_with_contacts(s, st, c, 100, chunk=100)
        n = 4000 if QUICK else 20000
        best = np.inf
        for _ in range(REPEAT):
            t0 = time.perf_counter()
            run_with_contacts(s, st, c, n, chunk=n)
            best = min(best, time.perf_counter() - t0)
        out[f"ns_per_zone_cycle_{th}t"] = round(1e9 * best / (n * model.zone_count), 1)
        out[f"us_per_cycle_{th}t"] = round(1e6 * best / n, 2)
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    return out


DOC = ROOT / "docs" / "performance.md"
BEGIN, END = "<!-- bench_contacts:begin -->", "<!-- bench_contacts:end -->"
HEADING = """## Contacts

`benchmarks/bench_contacts.py` (run by `make bench`; JSON in
`benchmarks/results/contacts.json`). Targets: at most 50 ns per active contact-cycle on one
thread (bonded Voronoi assembly, 1e4-1e5 contacts), broad-phase detection at most 15 % of
the cycle time while sliding, whole cycle (zones + contacts) at most 60 ns per zone on the
paper's direct shear specimen (100 mm x 50 mm, 7 mm blocks, 2.5 mm zones). The machine's
2 cores are shared: timings are the best of several runs, and the 2-thread numbers in
particular move with the load (quoted; at load 2.8 the same assemblies measured 138 and
52 ns on 2 threads). On the direct shear specimen (2,630 zones, just above the solver's
2,000-zone parallel threshold) 2 threads do not pay off yet."""


def write_table(res: dict) -> None:
    """Put the result table between the bench_contacts markers of docs/performance.md."""
    lines = [BEGIN, "", f"Command: `.venv/bin/python benchmarks/bench_contacts.py` "
             f"({res['date']}; {res['threads']} threads, threading layer "
             f"{res['threading_layer']}, load average at the start / end "
             f"{res['load_start']:.2f} / {res['load_end']:.2f}).", "",
             "| bonded assembly | contacts | zones | ns/contact-cycle, 1 thread | 2 threads |",
             "|---|---:|---:|---:|---:|"]
    for r in res["contact_cycle"]:
        lines.append(f"| {r['case']} | {r['contacts']:,} | {r['zones']:,} | "
                     f"{r.get('ns_per_contact_cycle_1t', float('nan')):.1f} | "
                     f"{r.get('ns_per_contact_cycle_2t', float('nan')):.1f} |")
    d = res["sliding_detection"]
    lines += ["", f"Sliding (a 0.1 m block over a 0.4 m one, 10 zone lengths, 1 thread): "
              f"{d['steps']:,} steps, {d['rebuilds']} broad-phase rebuilds, detection "
              f"{d['detection_s']:.3f} s of {d['wall_s']:.2f} s = "
              f"{100 * d['detection_share']:.1f} % of the cycle time.", ""]
    q = res["direct_shear_cycle"]
    lines += [f"Direct shear specimen ({q['blocks']} Voronoi blocks, {q['zones']:,} zones, "
              f"{q['contacts']:,} bonded contacts), whole cycle: "
              f"{q.get('ns_per_zone_cycle_1t', float('nan')):.1f} ns per zone-cycle on 1 "
              f"thread ({q.get('us_per_cycle_1t', float('nan')):.0f} us per cycle), "
              f"{q.get('ns_per_zone_cycle_2t', float('nan')):.1f} on 2.", "",
              END]
    from docs_section import write_section

    write_section(DOC, BEGIN, END, HEADING, lines)


def main():
    res = {"machine": platform.processor() or platform.machine(),
           "date": time.strftime("%Y-%m-%d %H:%M"),
           "load_start": os.getloadavg()[0],
           "threads": numba.config.NUMBA_NUM_THREADS,
           "threading_layer": None,
           "targets": {"ns_per_contact_cycle_1t": 50, "detection_share": 0.15,
                       "ns_per_zone_cycle": 60}}
    res["contact_cycle"] = contact_cycle()
    try:
        res["threading_layer"] = numba.threading_layer()
    except ValueError:
        pass
    res["sliding_detection"] = sliding_detection()
    print(res["sliding_detection"], flush=True)
    res["direct_shear_cycle"] = direct_shear_cycle()
    print(res["direct_shear_cycle"], flush=True)
    res["load_end"] = os.getloadavg()[0]
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(res, indent=2))
    if not QUICK:
        write_table(res)
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
