"""Cost of ``solver.contact_integration = "consistent"`` against "lumped": the contact
kernel alone and a whole direct shear cycle, measured interleaved in one run.

Run: ``.venv/bin/python benchmarks/studies/contact_integration.py`` (about a minute; not part of
``make bench``). One thread. Writes ``benchmarks/results/contact_integration.json``.

1. ``kernel``: :func:`dfem.mechanics.kernels.contacts.contact_step` on the bonded Voronoi assembly
of
   ``bench_contacts.py`` (0.3 x 0.3 m, 7 mm blocks, 2.5 mm zones), ns per contact-cycle,
   best of ROUNDS rounds; each round times lumped then consistent on the same state.
2. ``direct_shear``: the example (examples/direct_shear.toml) built once per integration,
   then ``Solver.run`` chunks of CHUNK steps from its consolidated state, alternating the
   two; ns per zone-cycle of the whole cycle, best of ROUNDS.
"""

from __future__ import annotations

import json
import platform
import sys
import time
from pathlib import Path

import numba
import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "benchmarks"))
OUT = ROOT / "benchmarks" / "results" / "contact_integration.json"
ROUNDS = 5
CHUNK = 2000  #: direct shear steps per timed chunk (~0.4 s)
MODES = ("lumped", "consistent")


def kernel() -> dict:
    from bench_contacts import bonded_model, voronoi_mesh

    from dfem.mechanics.kernels.contacts import repeat_contact_step

    mesh = voronoi_mesh(0.3, 0.3, 7e-3, 2.5e-3)
    model, c = bonded_model(mesh)
    rng = np.random.default_rng(0)
    st = model.state()
    st.node_v[:] = rng.normal(0, 1e-6, st.node_v.shape)  # small motions, all bonded
    fc = np.zeros_like(st.node_x)
    c.set_run(1e-7)
    n = max(20, int(2e7 / max(c.count, 1)))
    best = dict.fromkeys(MODES, np.inf)
    for mode in MODES:  # compile / warm both
        c.set_integration(mode)
        repeat_contact_step(2, st.node_x, st.node_v, fc, c.kernel_args())
    for _ in range(ROUNDS):
        for mode in MODES:
            c.set_integration(mode)
            args = c.kernel_args()
            t0 = time.perf_counter()
            repeat_contact_step(n, st.node_x, st.node_v, fc, args)
            best[mode] = min(best[mode], time.perf_counter() - t0)
    ns = {m: 1e9 * best[m] / (n * c.count) for m in MODES}
    return {"contacts": c.count, "ns_per_contact_cycle": ns,
            "ratio": ns["consistent"] / ns["lumped"]}


def direct_shear() -> dict:
    from dfem.labtests.run import build_test
    from dfem.scene import load_scene

    labs = {}
    for mode in MODES:
        sc = load_scene(ROOT / "examples" / "direct_shear.toml",
                        ["solver.threads=1", "output.vtu_every=0",
                         f'solver.contact_integration="{mode}"'])
        lab = build_test(sc)
        if lab.prepare is not None:
            lab.prepare(lab.state)
        labs[mode] = lab
    from dfem.mechanics.contact.driver import run_with_contacts

    best = dict.fromkeys(MODES, np.inf)
    for mode in MODES:  # compile / warm
        lab = labs[mode]
        run_with_contacts(lab.solver, lab.state, lab.contacts, 200)
    for _ in range(ROUNDS):
        for mode in MODES:
            lab = labs[mode]
            t0 = time.perf_counter()
            run_with_contacts(lab.solver, lab.state, lab.contacts, CHUNK)
            best[mode] = min(best[mode], time.perf_counter() - t0)
    zones = len(labs["lumped"].model.zone_nodes)
    ns = {m: 1e9 * best[m] / (CHUNK * zones) for m in MODES}
    return {"zones": zones, "contacts": labs["lumped"].contacts.count,
            "ns_per_zone_cycle": ns, "ratio": ns["consistent"] / ns["lumped"]}


def main() -> dict:
    numba.set_num_threads(1)
    res = {"command": "python benchmarks/studies/contact_integration.py",
           "date": time.strftime("%Y-%m-%d %H:%M"), "platform": platform.platform(),
           "kernel": kernel(), "direct_shear": direct_shear()}
    OUT.write_text(json.dumps(res, indent=1) + "\n")
    print(json.dumps(res, indent=1))
    return res


if __name__ == "__main__":
    main()
