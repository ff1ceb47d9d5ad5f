"""dfem's explicit run to equilibrium against scikit-fem's implicit static solve, time to
the same accuracy, on the elastic verification cases.

Run: ``.venv/bin/python benchmarks/bench_skfem.py [--quick]`` (part of ``make bench``).
Writes ``benchmarks/results/skfem.json`` and the table between the ``bench_skfem`` markers
of docs/performance.md.

Cases (the set-ups of tests/test_mechanics_static.py and tests/test_mechanics_kirsch.py):

* uniaxial stress: a 1 m x 2 m plane-strain rectangle (gmsh zones of size h), bottom on
  rollers, a traction of 2 MPa on the top; dfem with its quasi-static defaults (local
  damping 0.8) and with mass scaling;
* Kirsch: a quarter plate (20 a) with a hole of radius a under 1 MPa far-field tension,
  zones a/8 and a/16 at the hole; dfem with local damping and mass scaling.

The reference is the static solution of the same mesh by scikit-fem
(:func:`dfem.meshing.fem.static_solve`: assembly of ``linear_elasticity``, ``condense``, sparse
direct ``solve``), timed from the mesh arrays to the displacements (best of 3). dfem's time
runs from ``Solver(model)`` (time step, masses) through ``Solver.run`` in chunks of
``CHECK`` steps; after each chunk the error ``max |u - u_skfem| / max |u_skfem|`` is
evaluated (outside the timer) and the first time it falls below each level is recorded.
One thread (the kernels run serial below 20,000 zones anyway).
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

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT / "tests"))
OUT = HERE / "results" / "skfem.json"
QUICK = "--quick" in sys.argv or os.environ.get("DFEM_BENCH_QUICK") == "1"
LEVELS = (1e-2, 1e-3, 1e-4, 1e-6)
CHECK = 200
TIME_CAP_S = 10.0 if QUICK else 30.0  #: stop a dfem run after this much solver time

from mechanics_fixtures import TOP, gmsh_quarter_hole, gmsh_rect, rect_blockmesh, rock  # noqa: E402

from dfem.mechanics.builder import ModelBuilder  # noqa: E402
from dfem.mechanics.solver import Solver  # noqa: E402
from dfem.meshing.blockmesh import BlockMesh  # noqa: E402
from dfem.meshing.fem import static_solve  # noqa: E402


def uniaxial(h):
    x, t = gmsh_rect(1.0, 2.0, h)
    mesh = rect_blockmesh(x, t, 1.0, 2.0)
    b = ModelBuilder()
    b.add_blocks(mesh, material=rock())
    bottom = b.nodes_where(lambda x, y: y < 1e-9)
    b.fix(bottom, "y")
    b.fix(bottom[np.argmin(mesh.node_x[bottom, 0])], "x")
    b.apply_traction(TOP, (0.0, -2e6))
    return b.finalize()


def kirsch(h_hole, a=1.0, side=20.0):
    x, t = gmsh_quarter_hole(a, side, h_hole, 2.0)
    mesh = BlockMesh.from_blocks([(x, t)])
    b = ModelBuilder()
    b.add_blocks(mesh, material=rock())
    b.fix(lambda x, y: x < 1e-9, "x")
    b.fix(lambda x, y: y < 1e-9, "y")
    loop = mesh.block_loops[0]
    segs = np.column_stack([loop, np.roll(loop, -1)])
    right = segs[np.all(np.abs(mesh.node_x[segs, 0] - side) < 1e-9, axis=1)]
    b.apply_traction(right, (1e6, 0.0))
    return b.finalize()


def skfem_solve(model):
    fixed = np.asarray(model.node_mode) == 1
    best = np.inf
    for _ in range(3):
        t0 = time.perf_counter()
        u = static_solve(model.node_x0, model.zone_nodes, model.zone_lam, model.zone_mu,
                         np.asarray(model.node_fe), fixed)
        best = min(best, time.perf_counter() - t0)
    return u, best


def dfem_to_accuracy(model, u_ref, **solver_kw):
    """(time to each level [s] or None, steps to each level, final error, steps run)."""
    scale = np.abs(u_ref).max()
    t_run = 0.0
    t0 = time.perf_counter()
    sv = Solver(model, **solver_kw)
    st = model.state()
    t_run += time.perf_counter() - t0
    reached = {}
    steps = 0
    err = np.inf
    errs = []
    while len(reached) < len(LEVELS) and t_run < TIME_CAP_S:
        # stagnated (the corotational answer differs from the linear one by O(strain)):
        # no 10 % gain over the last 30 checks
        if len(errs) > 30 and errs[-1] > 0.9 * errs[-31]:
            break
        t0 = time.perf_counter()
        sv.run(st, CHECK)
        t_run += time.perf_counter() - t0
        steps += CHECK
        err = np.abs(st.node_u(model) - u_ref).max() / scale
        errs.append(err)
        for lv in LEVELS:
            if lv not in reached and err < lv:
                reached[lv] = (t_run, steps)
    return ({f"{lv:g}": reached.get(lv, (None, None))[0] for lv in LEVELS},
            {f"{lv:g}": reached.get(lv, (None, None))[1] for lv in LEVELS}, float(err), steps)


def main():
    numba.set_num_threads(1)
    load0 = os.getloadavg()
    # compile / warm the kernels and scikit-fem on a small case first
    m0 = uniaxial(0.5)
    skfem_solve(m0)
    Solver(m0).run(m0.state(), 10)
    cases = [("uniaxial stress, 1 x 2 m, h = 0.05 m", lambda: uniaxial(0.05)),
             ("Kirsch, quarter plate 20a, h = a/8 at the hole", lambda: kirsch(1 / 8))]
    if not QUICK:
        cases.insert(1, ("uniaxial stress, 1 x 2 m, h = 0.025 m", lambda: uniaxial(0.025)))
        cases.append(("Kirsch, quarter plate 20a, h = a/16 at the hole", lambda: kirsch(1 / 16)))
    variants = [("local damping 0.8", {}), ("local damping 0.8 + mass scaling",
                                         {"mass_scaling": True})]
    rows = []
    for name, make in cases:
        model = make()
        u_ref, t_sk = skfem_solve(model)
        for vname, kw in variants:
            t_lv, s_lv, err, steps = dfem_to_accuracy(model, u_ref, **kw)
            row = {"case": name, "dfem": vname, "zones": model.zone_count,
                   "nodes": model.node_count, "skfem_s": t_sk, "dfem_s_to": t_lv,
                   "dfem_steps_to": s_lv, "dfem_final_error": err, "dfem_steps": steps,
                   "ratio_to": {k: (v / t_sk if v else None) for k, v in t_lv.items()}}
            rows.append(row)
            print(json.dumps(row), flush=True)
    res = {
        "command": ".venv/bin/python benchmarks/bench_skfem.py" + (" --quick" if QUICK else ""),
        "date": time.strftime("%Y-%m-%d %H:%M"),
        "machine": {"platform": platform.platform(), "cpu_count": os.cpu_count(),
                    "numba": numba.__version__, "load_average_start": load0,
                    "load_average_end": os.getloadavg()},
        "levels": [f"{lv:g}" for lv in LEVELS], "check_every": CHECK,
        "time_cap_s": TIME_CAP_S, "rows": rows,
    }
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(res, indent=1))
    if not QUICK:
        write_table(res)
    return res


DOC = ROOT / "docs" / "performance.md"
BEGIN, END = "<!-- bench_skfem:begin -->", "<!-- bench_skfem:end -->"
HEADING = "## Explicit against implicit on the elastic cases"


def write_table(res: dict) -> None:
    mach = res["machine"]
    lv = res["levels"]
    lines = [BEGIN, "",
             f"Command: `{res['command']}` ({res['date']}; {mach['platform']}, "
             f"{mach['cpu_count']} cores, numba {mach['numba']}, one thread, load average at "
             f"the start / end {mach['load_average_start'][0]:.2f} / "
             f"{mach['load_average_end'][0]:.2f}). Error = max |u - u_skfem| / max |u_skfem| "
             f"on the same mesh; dfem's time from `Solver(model)` to the first check (every "
             f"{res['check_every']} steps) below the level, in seconds, with the multiple of "
             f"scikit-fem's time in brackets; '-' = not reached (the error stopped falling: "
             f"dfem's corotational zones differ from the linear static solution by O(strain), "
             f"about 1e-5 on the Kirsch plate; or {res['time_cap_s']:.0f} s of solver time "
             f"passed).", "",
             "| case | zones | scikit-fem direct solve [s] | dfem | "
             + " | ".join(f"error < {v}" for v in lv) + " |",
             "|---|---:|---:|---|" + "---:|" * len(lv)]
    for r in res["rows"]:
        cells = []
        for v in lv:
            t = r["dfem_s_to"][v]
            cells.append("-" if t is None else f"{t:.2f} ({r['ratio_to'][v]:.0f}x)")
        lines.append(f"| {r['case']} | {r['zones']:,} | {r['skfem_s']:.3f} | {r['dfem']} | "
                     + " | ".join(cells) + " |")
    lines += ["", END]
    from docs_section import write_section

    write_section(DOC, BEGIN, END, HEADING, lines)


if __name__ == "__main__":
    main()
