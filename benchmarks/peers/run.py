"""dfem's zone kernel against a peer, Kratos Multiphysics' explicit structural solver, on
the same 2D linear-triangle elastic mesh: ns per element-step, 1 and 2 threads, one run.

Run: ``make peers`` (makes ``.venv-peers`` with the peer, then runs this), or
``.venv/bin/python benchmarks/peers/run.py --peer-python PATH`` with PATH a Python that
has ``KratosMultiphysics`` and ``KratosStructuralMechanicsApplication``. Writes
``benchmarks/results/peers.json`` and prints the table. ``--quick`` runs a small mesh only
(its JSON goes to the temporary folder unless ``--out`` says where). Exit status 0 when
both codes ran and passed the checks, 1 when a check failed, 2 when the peer did not run
(dfem's side still runs and is written).

The specimen (``bar.py``): a plane-strain bar pulled at one end from rest, undamped, both
codes from the same nodes, triangles, loads, supports and time step (dfem's undamped
critical step x 0.8). Per mesh size and thread count, interleaved: the peer with its
small-strain element (``SmallDisplacementElement2D3N``) and its total Lagrangian one
(``TotalLagrangianElement2D3N``), each in a new process started with ``OMP_NUM_THREADS``;
then dfem in this process with numba's thread count set. Each code runs ``warm`` untimed
steps, then ``repeat`` timed segments of ``steps`` steps; the best segment counts (dfem
times ``dfem_extra`` more segments after the state that is compared: its segments are
~100x shorter than the peer's, so a burst of another job spoils more of them). Set-up
and compile are outside the timed part for both (see ``kratos_worker.py`` and
``dfem_side.py`` for what each times). ``OMP_WAIT_POLICY`` is the same for both (both
thread through OpenMP here: numba's ``omp`` layer, Kratos' OpenMP build); PASSIVE by
default, since on a loaded 2-core machine spinning threads wait a time slice at every
barrier (the peer's 2-thread run measured 10x slower with the default policy).

Sanity, so that both did real work: after the same number of steps the two codes'
displacement fields agree (relative L2 difference and mean tip displacement; dfem starts
its leapfrog with the peer's first half step, ``dfem_side.peer_start``), and each code's
energy books balance (external work = strain + kinetic energy).

Also (unless ``--no-cycle``): dfem's all-in cost per zone-cycle against its bare kernel,
from ``benchmarks/bench_cycle.py --quick`` run in a new process (its JSON kept apart, so
``benchmarks/results/cycle.json`` is left as it is).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(ROOT))
OUT = ROOT / "benchmarks" / "results" / "peers.json"
ELEMENTS = {"SmallDisplacementElement2D3N": "small strain",
            "TotalLagrangianElement2D3N": "total Lagrangian"}
#: the fields of both codes agree within this after the same steps. dfem starts with the
#: peer's first half step (dfem_side.peer_start; without it the start-up offset gave 2.4 %
#: after 35 steps on a 200-element bar, fading as 1/steps); what is left is dfem's
#: corotational strain against the peer's small strain, a relative difference of the
#: order of the strain (1e-4 here), and rounding: measured 1e-5 on the 200-element bar
FIELD_TOL = 1e-3
#: energy books close within this: the kinetic energy is taken from each code's stored
#: velocity, which for dfem's leapfrog is half a step behind the displacements (an O(dt)
#: error); measured below 1 %
ENERGY_TOL = 0.03


def parse(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--peer-python", default=os.environ.get("DFEM_PEER_PYTHON",
                                                         str(ROOT / ".venv-peers/bin/python")))
    p.add_argument("--sizes", default="10000,100000", help="elements, comma separated")
    p.add_argument("--threads", default="1,2")
    p.add_argument("--steps", type=int, default=100, help="steps per timed segment")
    p.add_argument("--warm", type=int, default=5, help="untimed steps first")
    p.add_argument("--repeat", type=int, default=2, help="timed segments (best counts)")
    p.add_argument("--dfem-extra", type=int, default=8,
                   help="more timed segments for dfem after the compared state")
    p.add_argument("--elements", default=",".join(ELEMENTS))
    p.add_argument("--omp-wait-policy", default="PASSIVE",
                   help="OMP_WAIT_POLICY for both codes ('' leaves it unset)")
    p.add_argument("--no-cycle", action="store_true", help="skip the all-in / bare ratio")
    p.add_argument("--quick", action="store_true", help="one small mesh, few steps")
    p.add_argument("--out", default=None, help=f"JSON path (default {OUT.relative_to(ROOT)})")
    a = p.parse_args(argv)
    if a.quick:
        a.sizes, a.steps, a.repeat = "2000", 30, 1
    if a.out is None:
        a.out = str(Path(tempfile.gettempdir()) / "dfem_peers_quick.json" if a.quick else OUT)
    return a


def run_peer(python, case_path, threads, policy):
    """One worker process; returns its npz as a dict or {"error": text}."""
    env = {**os.environ, "OMP_NUM_THREADS": str(threads)}
    if policy:
        env["OMP_WAIT_POLICY"] = policy
    out = Path(case_path).with_suffix(f".out{threads}.npz")
    r = subprocess.run([python, str(HERE / "kratos_worker.py"), str(case_path), str(out)],
                       env=env, capture_output=True, text=True)
    if r.returncode:
        return {"error": f"exit {r.returncode}: " + r.stderr.strip()[-2000:]}
    import numpy as np

    d = np.load(out)
    return {k: d[k] for k in d.files}


def compare(mesh, u_ref, u):
    import numpy as np

    tip = mesh["tip"]
    t_ref, t = float(u_ref[tip, 0].mean()), float(u[tip, 0].mean())
    return {"tip_ux": t, "tip_diff": abs(t - t_ref) / abs(t_ref),
            "field_diff": float(np.linalg.norm(u - u_ref) / np.linalg.norm(u_ref))}


def peer_check(python):
    """None if ``python`` imports the peer, else what failed."""
    if not Path(python).exists():
        return f"no peer Python at {python} (make peers creates .venv-peers)"
    r = subprocess.run([python, "-c", "import KratosMultiphysics, "
                        "KratosMultiphysics.StructuralMechanicsApplication"],
                       capture_output=True, text=True)
    return None if r.returncode == 0 else r.stderr.strip()[-2000:]


def cycle_ratio():
    """dfem all-in / bare kernel from bench_cycle.py --quick in a new process."""
    code = ("import sys, json; from pathlib import Path; sys.argv = ['bench_cycle.py', "
            "'--quick']; sys.path.insert(0, 'benchmarks'); import bench_cycle as b; "
            f"b.OUT = Path({tempfile.gettempdir()!r}) / 'dfem_peers_cycle.json'; "
            "r = b.main(); print('RESULT ' + json.dumps({k: r[k] for k in ("
            "'zones', 'contacts', 'all_in_ns_per_zone_cycle', 'bare_ns_per_zone_cycle', "
            "'all_in_over_bare', 'all_in_over_bare_round_median', 'command')}))")
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                       env={**os.environ, "NUMBA_NUM_THREADS": "1"})
    for line in r.stdout.splitlines():
        if line.startswith("RESULT "):
            return json.loads(line[7:])
    return {"error": f"exit {r.returncode}: " + r.stderr.strip()[-2000:]}


def main(argv=None):
    a = parse(argv)
    if a.omp_wait_policy:
        os.environ["OMP_WAIT_POLICY"] = a.omp_wait_policy  # before numba starts OpenMP
    import dfem_side
    import numba
    import numpy as np
    from bar import bar_mesh, energy_check, static_tip

    sizes = [int(float(s)) for s in a.sizes.split(",")]
    threads = [int(t) for t in a.threads.split(",")]
    elements = [e for e in a.elements.split(",") if e]
    peer_error = peer_check(a.peer_python)
    if peer_error:
        print(f"peer not run: {peer_error}", file=sys.stderr)
    load0 = os.getloadavg()
    rows, checks = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for n in sizes:
            mesh = bar_mesh(n)
            m = len(mesh["tris"])
            model = dfem_side.build_model(mesh)
            dt = dfem_side.time_step(model)
            v0 = dfem_side.peer_start(mesh, dt)
            case = Path(tmp) / f"case{m}.npz"
            total = a.warm + a.repeat * a.steps
            for th in threads:
                peers = {}
                for el in ([] if peer_error else elements):
                    np.savez(case, **mesh, dt=dt, steps=a.steps, warm=a.warm,
                             repeat=a.repeat, element=el)
                    r = run_peer(a.peer_python, case, th, a.omp_wait_policy)
                    peers[el] = r
                    if "error" in r:
                        print(f"peer {el} failed: {r['error']}", file=sys.stderr)
                        continue
                    rows.append({"code": f"Kratos {ELEMENTS[el]}", "element": el,
                                 "elements": m, "threads": int(r["threads"]),
                                 "threads_asked": th,
                                 "ns_per_element_step": 1e9 * float(r["wall"]) / (a.steps * m),
                                 "setup_s": float(r["setup"])})
                d = dfem_side.run(model, dt, a.steps, a.warm, a.repeat, th, v0=v0,
                                  extra=a.dfem_extra)
                rows.append({"code": "dfem", "elements": m, "threads": th,
                             "parallel_kernels": bool(d["parallel"]),
                             "ns_per_element_step": 1e9 * d["wall"] / (a.steps * m)})
                if th > 1 and not d["parallel"]:  # below PARALLEL_MIN_ZONES: also forced
                    dp = dfem_side.run(model, dt, a.steps, a.warm, a.repeat, th, True, v0,
                                       a.dfem_extra)
                    rows.append({"code": "dfem, parallel kernels forced", "elements": m,
                                 "threads": th, "parallel_kernels": True,
                                 "ns_per_element_step": 1e9 * dp["wall"] / (a.steps * m)})
                chk = {"elements": m, "threads": th, "steps": total, "dt": dt,
                       "u_static_tip": static_tip(),
                       "dfem_tip_ux": float(d["u"][mesh["tip"], 0].mean()),
                       "dfem_energy": energy_check(mesh["x"], mesh["tris"], d["u"], d["v"]),
                       "dfem_own_balance_error": float(d["balance_error"])}
                for el, r in peers.items():
                    if "error" not in r:
                        chk[el] = {**compare(mesh, d["u"], r["u"]),
                                   "energy": energy_check(mesh["x"], mesh["tris"], r["u"],
                                                          r["v"])}
                checks.append(chk)
                print(json.dumps({k: v for k, v in chk.items() if k != "dt"}), flush=True)
            zp = dfem_side.zone_pass(model, a.steps, a.repeat + a.dfem_extra)
            rows.append({"code": "dfem zone pass alone", "elements": m, "threads": 1,
                         "ns_per_element_step": 1e9 * zp / (a.steps * m)})
    ratios(rows)
    ok = sanity(checks)
    cyc = None if a.no_cycle else cycle_ratio()
    res = {"command": "make peers  (.venv/bin/python benchmarks/peers/run.py "
                      + " ".join(argv if argv is not None else sys.argv[1:]) + ")",
           "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
           "machine": {"platform": platform.platform(), "cpu_count": os.cpu_count(),
                       "numba": numba.__version__, "threading_layer": _layer(numba),
                       "load_average_start": load0, "load_average_end": os.getloadavg(),
                       "omp_wait_policy": a.omp_wait_policy or "(unset)"},
           "peer": {"python": a.peer_python, "error": peer_error,
                    "version": _peer_version(a.peer_python) if not peer_error else None},
           "specimen": "benchmarks/peers/bar.py", "steps": a.steps, "warm": a.warm,
           "repeat": a.repeat, "dfem_extra": a.dfem_extra, "rows": rows, "checks": checks,
           "sane": ok,
           "dfem_all_in_over_bare": cyc}
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text(json.dumps(res, indent=1, default=float))
    print(table(res))
    print(f"written: {a.out}")
    return res


def _layer(numba):
    try:
        return numba.threading_layer()
    except ValueError:  # no parallel region ran
        return "(none ran)"


def _peer_version(python):
    r = subprocess.run([python, "-m", "pip", "show", "KratosMultiphysics"],
                       capture_output=True, text=True)
    return next((ln.split(":", 1)[1].strip() for ln in r.stdout.splitlines()
                 if ln.startswith("Version:")), None)


def ratios(rows):
    """Each dfem row's ratio to each peer row of the same size and thread count."""
    for r in rows:
        if not r["code"].startswith("dfem"):
            continue
        for p in rows:
            if (p["code"].startswith("Kratos") and p["elements"] == r["elements"]
                    and p["threads"] == r["threads"]):
                r[f"ratio_to_{p['element']}"] = r["ns_per_element_step"] / p["ns_per_element_step"]


def sanity(checks) -> bool:
    ok = True
    for c in checks:
        ok &= c["dfem_energy"]["balance_error"] < ENERGY_TOL
        for el in ELEMENTS:
            if el in c:
                ok &= c[el]["field_diff"] < FIELD_TOL and c[el]["tip_diff"] < FIELD_TOL
                ok &= c[el]["energy"]["balance_error"] < ENERGY_TOL
    return bool(ok)


def table(res) -> str:
    lines = ["| code | elements | threads | ns per element-step | dfem / peer (small strain) "
             "| dfem / peer (total Lagrangian) |", "|---|---:|---:|---:|---:|---:|"]
    for r in res["rows"]:
        rs = r.get("ratio_to_SmallDisplacementElement2D3N")
        rt = r.get("ratio_to_TotalLagrangianElement2D3N")
        code = r["code"] + (" (serial kernels)" if r.get("parallel_kernels") is False
                            and r["threads"] > 1 else "")
        lines.append(f"| {code} | {r['elements']:,} | {r['threads']} | "
                     f"{r['ns_per_element_step']:.1f} | {'' if rs is None else f'{rs:.3g}'} | "
                     f"{'' if rt is None else f'{rt:.3g}'} |")
    lines.append("")
    for c in res["checks"]:
        s = (f"{c['elements']:,} elements, {c['threads']} thread(s), {c['steps']} steps: dfem "
             f"tip ux {c['dfem_tip_ux']:.4e} m ({c['dfem_tip_ux'] / c['u_static_tip']:.3f} "
             f"x static), energy error {100 * c['dfem_energy']['balance_error']:.2f} %")
        for el in ELEMENTS:
            if el in c:
                s += (f"; {ELEMENTS[el]} peer: field differs {c[el]['field_diff']:.1e}, "
                      f"tip {c[el]['tip_diff']:.1e}, energy error "
                      f"{100 * c[el]['energy']['balance_error']:.2f} %")
        lines.append(s)
    lines.append(f"sane (fields within {100 * FIELD_TOL:.1f} %, energy within "
                 f"{100 * ENERGY_TOL:.0f} %): {res['sane']}")
    cyc = res["dfem_all_in_over_bare"]
    if cyc and "error" not in cyc:
        lines.append(f"dfem all-in / bare kernel ({cyc['command']}, {cyc['zones']:,} zones, "
                     f"{cyc['contacts']:,} contacts): {cyc['all_in_ns_per_zone_cycle']:.1f} / "
                     f"{cyc['bare_ns_per_zone_cycle']:.1f} ns = {cyc['all_in_over_bare']:.2f}x "
                     f"(round median {cyc['all_in_over_bare_round_median']:.2f}x; target 2.5x)")
    elif cyc:
        lines.append(f"dfem all-in / bare kernel: not measured ({cyc['error'][-300:]})")
    if res["peer"]["error"]:
        lines.append(f"peer not run: {res['peer']['error']}")
    return "\n".join(lines)


if __name__ == "__main__":
    r = main()
    sys.exit(2 if r["peer"]["error"] else 0 if r["sane"] else 1)
