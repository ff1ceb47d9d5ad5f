"""Cost of the explicit cycle per zone: ns per zone-cycle on 1 and 2 threads.

Run: ``.venv/bin/python benchmarks/bench_zones.py`` (or ``make bench``). Writes
``benchmarks/results/zones.json``. A single deformable block (structured triangulation of a
square), local damping 0.8, the bottom-left corner nodes fixed, a traction on the top
edge. Also measures, in the same run: a bare corotational kernel written minimal here
(zone forces + node update + local damping only), the serial/parallel crossover, and the
time a NEW process needs to reach its first step with cached kernels.
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numba
import numpy as np
from numba import njit

from dfem.mechanics import solver as solver_mod
from dfem.mechanics.builder import ModelBuilder
from dfem.mechanics.materials import ElasticMaterial
from dfem.mechanics.solver import Solver
from dfem.meshing.blockmesh import BlockMesh

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "benchmarks" / "results" / "zones.json"
SIZES = [1_000, 10_000, 100_000, 1_000_000]
QUICK = os.environ.get("DFEM_BENCH_QUICK") == "1"
#: timings are the best of REPEAT runs of ~budget/REPEAT s each (the machine is shared)
REPEAT = 5
ROUNDS = 3


def square_mesh(zones: int):
    """(node_x, tris) of a unit square with about ``zones`` triangles."""
    n = max(2, int(round(np.sqrt(zones / 2))))
    xs, ys = np.meshgrid(np.linspace(0, 1, n + 1), np.linspace(0, 1, n + 1))
    x = np.column_stack([xs.ravel(), ys.ravel()])
    idx = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    a, b, c, d = idx[:-1, :-1], idx[:-1, 1:], idx[1:, 1:], idx[1:, :-1]
    t = np.stack([np.stack([a, b, c], -1), np.stack([a, c, d], -1)], axis=2).reshape(-1, 3)
    return x, t


def build(zones: int):
    x, t = square_mesh(zones)
    b = ModelBuilder()
    b.add_blocks(BlockMesh.from_blocks([(x, t)]), material=ElasticMaterial(10e9, 0.25, 2600.0))
    b.fix(lambda x, y: (x < 1e-9) & (y < 0.05))
    top = b.nodes_where(lambda x, y: y > 1 - 1e-9)
    b.apply_force(top, fy=-1e3)
    return b.finalize()


def time_solver(model, threads: int, parallel: bool | None = None, budget: float = 1.0):
    """ns per zone-cycle of Solver.run (chunks of steps per compiled call)."""
    numba.set_num_threads(threads)
    old = solver_mod.PARALLEL_MIN_ZONES
    if parallel is not None:
        solver_mod.PARALLEL_MIN_ZONES = 0 if parallel else 10**12
    try:
        sv = Solver(model)
        st = model.state()
        sv.run(st, 5)  # compile / warm
        steps = 5
        while True:
            t0 = time.perf_counter()
            sv.run(st, steps)
            el = time.perf_counter() - t0
            if el > budget / REPEAT or steps > 10**7:
                break
            steps *= max(2, int(budget / REPEAT / max(el, 1e-4)))
        best = el
        for _ in range(REPEAT - 1):  # best of REPEAT: the machine is shared
            t0 = time.perf_counter()
            sv.run(st, steps)
            best = min(best, time.perf_counter() - t0)
        return 1e9 * best / (steps * model.zone_count), sv.use_parallel()
    finally:
        solver_mod.PARALLEL_MIN_ZONES = old


@njit(cache=True)
def bare_kernel(nsteps, dt, tri, dndx, area, lam, mu, mass, x, v, f, fixed, alpha):
    """The reference: corotational CST forces + node update + local damping, nothing else."""
    for _ in range(nsteps):
        f[:] = 0.0
        for e in range(tri.shape[0]):
            a, b, c = tri[e, 0], tri[e, 1], tri[e, 2]
            g = dndx[e]
            f00 = x[a, 0] * g[0] + x[b, 0] * g[2] + x[c, 0] * g[4]
            f01 = x[a, 0] * g[1] + x[b, 0] * g[3] + x[c, 0] * g[5]
            f10 = x[a, 1] * g[0] + x[b, 1] * g[2] + x[c, 1] * g[4]
            f11 = x[a, 1] * g[1] + x[b, 1] * g[3] + x[c, 1] * g[5]
            p = f00 + f11
            q = f10 - f01
            r = np.sqrt(p * p + q * q)
            cs, sn = p / r, q / r
            exx = cs * f00 + sn * f10 - 1.0
            eyy = -sn * f01 + cs * f11 - 1.0
            exy = 0.5 * (cs * f01 + sn * f11 - sn * f00 + cs * f10)
            tr = lam[e] * (exx + eyy)
            sxx = tr + 2 * mu[e] * exx
            syy = tr + 2 * mu[e] * eyy
            sxy = 2 * mu[e] * exy
            p00 = area[e] * (cs * sxx - sn * sxy)
            p01 = area[e] * (cs * sxy - sn * syy)
            p10 = area[e] * (sn * sxx + cs * sxy)
            p11 = area[e] * (sn * sxy + cs * syy)
            for k, n in ((0, a), (1, b), (2, c)):
                f[n, 0] -= p00 * g[2 * k] + p01 * g[2 * k + 1]
                f[n, 1] -= p10 * g[2 * k] + p11 * g[2 * k + 1]
        for i in range(x.shape[0]):
            if fixed[i]:
                continue
            for d in range(2):
                fd = f[i, d] - alpha * abs(f[i, d]) * np.sign(v[i, d])
                v[i, d] += dt * fd / mass[i]
                x[i, d] += dt * v[i, d]


def time_bare(model, budget: float = 1.0):
    m = model
    args = (np.asarray(m.zone_nodes), np.asarray(m.zone_dndx), np.asarray(m.zone_area),
            np.asarray(m.zone_lam), np.asarray(m.zone_mu), np.asarray(m.node_mass))
    x = np.array(m.node_x0)
    v = np.zeros_like(x)
    f = np.zeros_like(x)
    fixed = np.asarray(m.node_mode[:, 0] == 1)
    dt = Solver(m).dt
    bare_kernel(2, dt, *args, x, v, f, fixed, 0.8)
    steps = 5
    while True:
        t0 = time.perf_counter()
        bare_kernel(steps, dt, *args, x, v, f, fixed, 0.8)
        el = time.perf_counter() - t0
        if el > budget / REPEAT:
            break
        steps *= max(2, int(budget / REPEAT / max(el, 1e-4)))
    best = el
    for _ in range(REPEAT - 1):
        t0 = time.perf_counter()
        bare_kernel(steps, dt, *args, x, v, f, fixed, 0.8)
        best = min(best, time.perf_counter() - t0)
    return 1e9 * best / (steps * m.zone_count)


FIRST_STEP = r"""
import time
t0 = time.perf_counter()
import numpy as np
from dfem.meshing.blockmesh import BlockMesh
from dfem.mechanics.materials import ElasticMaterial
from dfem.mechanics.builder import ModelBuilder
from dfem.mechanics.solver import Solver
x = np.array([[0., 0.], [1., 0.], [1., 1.], [0., 1.]]); t = np.array([[0, 1, 2], [0, 2, 3]])
b = ModelBuilder(); b.add_blocks(BlockMesh.from_blocks([(x, t)]), ElasticMaterial(1e9, .2, 2e3))
b.fix([0, 1]); m = b.finalize(); s = m.state(); sv = Solver(m)
t1 = time.perf_counter(); sv.run(s, 1); t2 = time.perf_counter()
print(t2 - t0, t2 - t1)
"""


def time_first_step():
    """Seconds from interpreter start-up (after Python itself) to the first step done, in
    a new process with warm caches (run twice, the second one counts)."""
    out = []
    for _ in range(2):
        t0 = time.perf_counter()
        r = subprocess.run([sys.executable, "-c", FIRST_STEP], capture_output=True, text=True,
                           check=True, cwd=ROOT)
        wall = time.perf_counter() - t0
        total, call = map(float, r.stdout.split())
        out.append({"process_wall_s": wall, "import_to_first_step_s": total,
                    "first_run_call_s": call})
    return out[-1]


def main():
    sizes = SIZES[:3] if QUICK else SIZES
    models = [build(n) for n in sizes]
    rows = [{"zones": m.zone_count, "nodes": m.node_count, "ns_1_thread": np.inf,
             "ns_2_threads": np.inf, "ns_bare_1_thread": np.inf} for m in models]
    # ROUNDS sweeps, best per entry: a burst of someone else's work spoils one sweep only
    for _ in range(ROUNDS):
        for row, model in zip(rows, models, strict=True):
            row["ns_1_thread"] = min(row["ns_1_thread"], time_solver(model, 1)[0])
            t2, row["parallel_used"] = time_solver(model, 2)
            row["ns_2_threads"] = min(row["ns_2_threads"], t2)
            row["ns_bare_1_thread"] = min(row["ns_bare_1_thread"], time_bare(model))
            row["speedup_2_threads"] = row["ns_1_thread"] / row["ns_2_threads"]
            print(json.dumps(row), flush=True)
    del models
    crossover = []
    for n in (1_000, 2_000, 4_000, 8_000, 16_000):
        model = build(n)
        ser = min(time_solver(model, 2, parallel=False)[0] for _ in range(ROUNDS))
        par = min(time_solver(model, 2, parallel=True)[0] for _ in range(ROUNDS))
        crossover.append({"zones": model.zone_count, "ns_serial_2_threads": ser,
                          "ns_parallel_2_threads": par})
        print(json.dumps(crossover[-1]), flush=True)
    first = time_first_step()
    print(json.dumps(first))
    result = {
        "command": ".venv/bin/python benchmarks/bench_zones.py",
        "date": time.strftime("%Y-%m-%d %H:%M"),
        "machine": {"platform": platform.platform(), "processor": platform.processor(),
                    "cpu_count": os.cpu_count(), "numba": numba.__version__,
                    "threading_layer": numba.threading_layer(),
                    "load_average": os.getloadavg()},
        "parallel_min_zones": solver_mod.PARALLEL_MIN_ZONES,
        "rounds": ROUNDS, "repeat": REPEAT, "sizes": rows, "crossover": crossover,
        "first_step_new_process": first,
    }
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(result, indent=1))
    if not QUICK:
        write_table(result)
    return result


DOC = ROOT / "docs" / "performance.md"
BEGIN, END = "<!-- bench_zones:begin -->", "<!-- bench_zones:end -->"


def write_table(res: dict) -> None:
    """Put the result table between the bench_zones markers of docs/performance.md."""
    mach = res["machine"]
    lines = [BEGIN, "",
             f"Command: `{res['command']}` ({res['date']}; {mach['platform']}, "
             f"{mach['cpu_count']} cores, numba {mach['numba']}, threading layer "
             f"{mach['threading_layer']}, load average at the end "
             f"{', '.join(f'{v:.2f}' for v in mach['load_average'])}).", "",
             "| zones | ns/zone-cycle, 1 thread | 2 threads | speed-up | bare kernel, 1 thread |",
             "|---:|---:|---:|---:|---:|"]
    for r in res["sizes"]:
        lines.append(f"| {r['zones']:,} | {r['ns_1_thread']:.1f} | {r['ns_2_threads']:.1f}"
                     f"{'' if r['parallel_used'] else ' (serial)'} | "
                     f"{r['speedup_2_threads']:.2f} | {r['ns_bare_1_thread']:.1f} |")
    lines += ["", "Serial / parallel crossover on 2 threads (ns per zone-cycle):", "",
              "| zones | serial | parallel |", "|---:|---:|---:|"]
    for r in res["crossover"]:
        lines.append(f"| {r['zones']:,} | {r['ns_serial_2_threads']:.1f} | "
                     f"{r['ns_parallel_2_threads']:.1f} |")
    f = res["first_step_new_process"]
    lines += ["", f"New process, cached kernels: import to first step done "
              f"{f['import_to_first_step_s']:.2f} s (first `Solver.run` call "
              f"{f['first_run_call_s']:.2f} s; whole process {f['process_wall_s']:.2f} s).",
              "", END]
    from docs_section import write_section

    write_section(DOC, BEGIN, END, None, lines)


if __name__ == "__main__":
    main()
