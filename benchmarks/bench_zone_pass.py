"""The zone forces of the direct shear example: the scalar kernel against the vectorised one.

Run: ``.venv/bin/python benchmarks/bench_zone_pass.py [--rounds N] [--json FILE]`` (part of
``make bench``; writes ``benchmarks/results/zone_pass.json``).

Builds ``examples/direct_shear.toml`` as ``dfem run`` does (one thread), consolidates and
shears it for 3,000 cycles, then times, on that state, ``n`` calls in one compiled loop of
:func:`dfem.mechanics.kernels.zones.zone_forces_scatter` (one loop over the zones, the former serial
step) and of :func:`dfem.mechanics.kernels.zones.zone_forces_soa` (gather, vectorised
pass, scatter: the serial step since), interleaved, ``--rounds`` times each, and checks
that their forces and strain energies are bit-identical.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings
from pathlib import Path

import numpy as np
from numba import njit

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from bench_cycle import build_lab  # noqa: E402

from dfem.mechanics.contact.driver import run_with_contacts  # noqa: E402
from dfem.mechanics.kernels import zones as kz  # noqa: E402


@njit(cache=True)
def _rep_scalar(n, zone_nodes, zone_dndx, zone_area, zone_lam, zone_mu, node_x, node_f):
    e = 0.0
    for _ in range(n):
        e = kz.zone_forces_scatter(zone_nodes, zone_dndx, zone_area, zone_lam, zone_mu,
                                   node_x, node_f)
    return e


@njit(cache=True)
def _rep_vec(n, zone_nodes, zone_in, zone_out, node_x, node_f):
    e = 0.0
    for _ in range(n):
        e = kz.zone_forces_soa(zone_nodes, zone_in, zone_out, node_x, node_f)
    return e


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--calls", type=int, default=2000, help="calls per timing")
    ap.add_argument("--json", default=str(HERE / "results" / "zone_pass.json"),
                    help="write the result here (default benchmarks/results/zone_pass.json)")
    a = ap.parse_args(argv)
    warnings.simplefilter("ignore")
    lab = build_lab(1)
    run_with_contacts(lab.solver, lab.state, lab.contacts, 3000, chunk=100)
    m = lab.model
    x = np.array(lab.state.node_x)
    zin, zout = kz.zone_soa_arrays(m.zone_dndx, m.zone_area, m.zone_lam, m.zone_mu)
    zargs = (m.zone_nodes, m.zone_dndx, m.zone_area, m.zone_lam, m.zone_mu)
    f1, f2 = np.zeros_like(x), np.zeros_like(x)
    e1 = _rep_scalar(1, *zargs, x, f1)
    e2 = _rep_vec(1, m.zone_nodes, zin, zout, x, f2)
    identical = bool(np.array_equal(f1, f2) and e1 == e2)
    t = {"scalar": [], "vectorised": []}
    for _ in range(a.rounds):
        t0 = time.perf_counter()
        _rep_scalar(a.calls, *zargs, x, f1)
        t["scalar"].append(1e6 * (time.perf_counter() - t0) / a.calls)
        t0 = time.perf_counter()
        _rep_vec(a.calls, m.zone_nodes, zin, zout, x, f2)
        t["vectorised"].append(1e6 * (time.perf_counter() - t0) / a.calls)
    ratio = [s / v for s, v in zip(t["scalar"], t["vectorised"], strict=True)]
    res = {
        "command": "benchmarks/bench_zone_pass.py " + " ".join(argv or sys.argv[1:]),
        "date": time.strftime("%Y-%m-%d %H:%M"), "zones": m.zone_count,
        "us_per_call": t, "best_scalar": min(t["scalar"]),
        "best_vectorised": min(t["vectorised"]), "ratio_round_median": float(np.median(ratio)),
        "bit_identical": identical,
    }
    print(f"{m.zone_count} zones: scalar best {res['best_scalar']:.1f} us per call, "
          f"vectorised {res['best_vectorised']:.1f} us; scalar / vectorised by round "
          f"(median) {res['ratio_round_median']:.2f}; bit-identical: {identical}")
    Path(a.json).write_text(json.dumps(res, indent=1))
    return res


if __name__ == "__main__":
    main()
