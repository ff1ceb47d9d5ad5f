"""Where a persistent joint's reading leaves its friction line: the contact rebuilds and the
contacts on inclined edges of the recommended set-up, k = 1.

Run: ``.venv/bin/python benchmarks/k1_rebuilds.py --normal-stress 0.9e6 --window
0.935e-3,0.945e-3 [--set KEY=VALUE]`` (under a minute on one core; not part of ``make
bench``; ``--set 'solver.contact_gain="immediate"'`` shows the gains loaded at once). The
recommended scene (examples/direct_shear_recommended.toml) with ``joints.0.persistence=1``
is sheared to the window's start, then 100 steps at a time through it. For each row it
prints tau / (sigma_n tan 30) and the measured normal stress over the applied one; for each
contact rebuild in the window, the node-block pairs whose unbonded contacts changed their
tributary length with the normal force that change adds (kn |un| Lw); with ``--inclined``,
at every row, the shear force on the upper half from unbonded contacts across the joint on
edges steeper than 6 degrees (on a level joint they should carry nothing) and the largest
of them.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from dfem.labtests.run import build_test
from dfem.mechanics.contact.driver import run_with_contacts
from dfem.mechanics.kernels import contact_layout as L
from dfem.scene import load_scene

SCENE = "examples/direct_shear_recommended.toml"


def _pairs(c) -> dict:
    """(node, its block, target block) -> [lw, normal force] of the unbonded contacts."""
    out: dict = {}
    eb = c.et["edge_block"]
    for k in range(c.count):
        if c.cm[k, L.CM_BONDED]:
            continue
        i = int(c.ci[k, L.CI_NODE])
        key = (i, int(c.node_block[i]), int(eb[c.ci[k, L.CI_EDGE]]))
        lw = float(c.cp[k, L.CP_LW])
        f = -min(float(c.cs[k, L.CS_UN]), 0.0) * float(c.cp[k, L.CP_KN]) * lw
        a = out.setdefault(key, [0.0, 0.0])
        a[0] += lw
        a[1] += f
    return out


def _inclined(lab, c, upper) -> tuple[float, list]:
    """Shear force [N/m] on the upper half from unbonded cross-joint contacts on edges
    steeper than 6 degrees, and those contacts (fx, node, target block, un [um])."""
    x = lab.state.node_x
    en, eb, nb = c.et["edge_nodes"], c.et["edge_block"], c.node_block
    total, rows = 0.0, []
    for k in range(c.count):
        i, e = c.ci[k, L.CI_NODE], c.ci[k, L.CI_EDGE]
        if c.cm[k, L.CM_BONDED] or eb[e] >= len(upper) or upper[nb[i]] == upper[eb[e]]:
            continue
        t = x[en[e, 1]] - x[en[e, 0]]
        if abs(t[1]) < 0.1 * math.hypot(*t):
            continue
        fx = float(c.cfo[k, 0]) * (1.0 if upper[nb[i]] else -1.0)
        total += fx
        rows.append((fx, int(i), int(eb[e]), float(c.cs[k, L.CS_UN]) * 1e6))
    return total, sorted(rows, key=lambda r: -abs(r[0]))


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--normal-stress", type=float, default=0.9e6)
    ap.add_argument("--window", default="0.935e-3,0.945e-3", help="shear displacements [m]")
    ap.add_argument("--inclined", action="store_true")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a scene override, as dfem run --set")
    a = ap.parse_args(argv)
    s = a.normal_stress
    sets = ["joints.0.persistence=1.0", f"test.normal_stress={s}", "solver.threads=1",
            "output.vtu_every=0", *a.set]
    scene = load_scene(SCENE, sets)
    lab = build_test(scene)
    lab.prepare(lab.state)
    st, c = lab.state, lab.contacts
    x0, nb = c.model.node_x0, c.node_block
    nblk = int(nb.max()) + 1
    ok = nb >= 0
    cy = np.bincount(nb[ok], x0[ok, 1], nblk) / np.maximum(np.bincount(nb[ok], None, nblk), 1)
    upper = cy > scene.joints[0].y  # the blocks above the joint
    ref = s * math.tan(math.radians(30.0))
    lo, hi = (float(v) for v in a.window.split(","))
    refresh, log, watch = c.refresh, [], [False]

    def logged(state):
        before = _pairs(c) if watch[0] else None
        refresh(state)
        if watch[0]:
            log.append((state.step, before, _pairs(c)))

    c.refresh = logged
    row = lab.measure(st)
    while row["shear_displacement"] < lo:
        near = row["shear_displacement"] > lo - 0.05e-3
        run_with_contacts(lab.solver, st, c, 100 if near else 1000, chunk=100)
        row = lab.measure(st)
    watch[0] = True
    while row["shear_displacement"] < hi:
        n = len(log)
        run_with_contacts(lab.solver, st, c, 100, chunk=100)
        row = lab.measure(st)
        line = (f"{row['shear_displacement'] * 1e3:.4f} mm: tau / (sigma_n tan 30) "
                f"{row['shear_stress'] / ref:.4f}, sigma_n measured / applied "
                f"{row['normal_stress'] / s:.4f}")
        if a.inclined:
            fx, rows = _inclined(lab, c, upper)
            line += f"; inclined contacts {len(rows)}, shear {fx:.0f} N/m"
            if rows:
                fx1, node, _b, un = rows[0]
                line += f" (largest {fx1:.0f} N/m, node {node}, un {un:.1f} um)"
        print(line)
        for step, b, after in log[n:]:
            ch = [(k, b.get(k, [0, 0]), after.get(k, [0, 0])) for k in set(b) | set(after)]
            ch = [(k, u, v) for k, u, v in ch if abs(v[0] - u[0]) > 1e-7]
            gained = sum(v[1] - u[1] for _k, u, v in ch if v[0] > u[0])
            print(f"  rebuild at step {step}: {len(ch)} node-block pairs changed their "
                  f"tributary length; those that gained add {gained:.0f} N/m of normal force "
                  f"(the box carries {s * 0.1:.0f} N/m)")


if __name__ == "__main__":
    main()
