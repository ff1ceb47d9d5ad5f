"""The UCS at (c, T) and at (2c, 2T), contact by contact (docs/theory.md 10.4, "Bonds at a
flaw's end").

Runs examples/ucs.toml at the two strengths through the Python API in chunks of 500 steps,
keeps every contact's state after each chunk, and reports: the first bond failures of
each run (step, scaled axial strain, mode, node), and for the first bond to fail in the
doubled run, its sigma_n / f and tau / f against the x1 run's same contact (same node and
target block) at the same scaled strain (axial strain / f), as the largest relative
difference up to a few scaled strains. The laws are homogeneous in (c, T, sigma), so the
two should agree until geometry (a fixed length) or inertia tells them apart.

    python benchmarks/studies/ucs_scaled_contacts.py

Two runs side by side, single-threaded, each to the template's stop rule (about 4 minutes
on the 2-core machine). The peak is read every 500 steps, so it can fall a little below
the run's own (history every 100 steps).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

C, T = 1.2e6, 1.1e6
CHUNK = 500


def record(f: float) -> dict:
    """Run the UCS with c, T times f: the contact states after every chunk, the first
    failures (scaled values: stresses / f, strain / f)."""
    import dfem.mechanics.contact  # noqa: F401  (the contact package before the kernels)
    from dfem.labtests.run import build_test
    from dfem.mechanics.contact.driver import run_with_contacts
    from dfem.scene import load_scene

    lab = build_test(load_scene(ROOT / "examples" / "ucs.toml", [
        "output.vtu_every=0", "solver.threads=1", f"materials.flaw.cohesion={f * C}",
        f"materials.flaw.tensile_strength={f * T}"]))
    step0 = lab.state.step
    rows = [lab.measure(lab.state)]
    snaps = []
    end = step0 + lab.max_steps
    while lab.state.step < end:
        run_with_contacts(lab.solver, lab.state, lab.contacts, CHUNK, chunk=CHUNK)
        r = lab.measure(lab.state)
        rows.append(r)
        c = lab.contacts
        snaps.append({"strain": r["axial_strain"] / f, "node": c.node.copy(),
                      "tb": c.target_block().copy(), "bonded": c.bonded.copy(),
                      "sn": c.sigma_n / f, "tau": c.tau / f})
        if lab.stop(rows):  # the template's stop rule after the peak
            break
    cr = lab.contacts.cracks
    first = []
    for k in range(min(5, len(cr["step"]))):
        i = min((int(cr["step"][k]) - step0) // CHUNK, len(snaps) - 1)  # chunk it failed in
        first.append({"node": int(cr["node"][k]), "mode": str(cr["mode"][k]),
                      "strain": snaps[i]["strain"]})
    return {"snaps": snaps, "first": first, "peak": max(r["axial_stress"] for r in rows) / f}


def series(rec: dict, node: int):
    """(scaled strain, sigma_n / f, tau / f, target block) of the first bonded contact of
    ``node`` to break, up to its failure."""
    tb = None
    e, sn, tau = [], [], []
    for s in rec["snaps"]:
        k = np.flatnonzero((s["node"] == node) & (s["bonded"] == 1)
                           & ((s["tb"] == tb) if tb is not None else True))
        if len(k) == 0:
            break
        if tb is None:
            tb = int(s["tb"][k[0]])
        e.append(s["strain"])
        sn.append(s["sn"][k[0]])
        tau.append(s["tau"][k[0]])
    return np.array(e), np.array(sn), np.array(tau), tb


def main() -> int:
    from concurrent.futures import ProcessPoolExecutor
    from multiprocessing import get_context

    with ProcessPoolExecutor(max_workers=2, mp_context=get_context("spawn")) as pool:
        x1, x2 = pool.map(record, (1.0, 2.0))
    print(f"UCS / f: x1 {x1['peak'] / 1e6:.3f} MPa, x2 {x2['peak'] / 1e6:.3f} MPa")
    for name, rec in (("x1", x1), ("x2", x2)):
        print(f"first bond failures, {name}:")
        for r in rec["first"]:
            print(f"  node {r['node']}: {r['mode']} at scaled axial strain "
                  f"{100 * r['strain']:.3f} %")
    node = x2["first"][0]["node"]
    e2, sn2, tau2, tb = series(x2, node)
    e1, sn1, tau1, _ = series(x1, node)
    print(f"first to fail in x2: node {node} on block {tb}; x1 / x2 of sigma_n / f, tau / f:")
    m0 = e2 > 0.1 * e2[-1]  # past the start-up transient of the first chunks
    for lim in (0.5 * e2[-1], e2[-1]):
        m = m0 & (e2 <= lim)
        dsn = np.abs(np.interp(e2[m], e1, sn1) / sn2[m] - 1).max()
        dtau = np.abs(np.interp(e2[m], e1, tau1) / tau2[m] - 1).max()
        print(f"  up to {100 * lim:.3f} % scaled strain: largest difference "
              f"{100 * dsn:.1f} % (sigma_n), {100 * dtau:.1f} % (tau)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
