"""Block overlaps and missing contacts at the peak of a UCS run (docs/verification.md, "UCS of
a broken Voronoi assembly").

Runs examples/ucs.toml (with the given --set overrides; default the cohesionless flaws
c = T = 0) chunk by chunk through the Python API, keeps the node positions and the contact
arrays at the highest axial stress, and reports there:

* every boundary node that lies inside another block (shapely polygons of the deformed
  ``model.block_loops``): its depth against sigma_peak / kn (the elastic overlap the
  contact law prescribes), whether it sits at a corner of its own block, and whether it has
  a contact with the block it is in;
* touching contacts whose node lies inside a third block it has no contact with (a missing
  cross-block hand-over);
* the contacts clamped at a target vertex (corner rounding) and their share of the force.

    python benchmarks/ucs_overlaps.py [--set key=value ...]

One run, single-threaded (~1 min at 0.02 m/s on the 2-core machine).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import shapely

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import dfem.mechanics.contact  # noqa: E402,F401  (import order: the contact package before the kernels)
from dfem.labtests.run import build_test  # noqa: E402
from dfem.mechanics.contact.driver import run_with_contacts  # noqa: E402
from dfem.scene import load_scene  # noqa: E402

BASE = ["materials.flaw.cohesion=0", "materials.flaw.tensile_strength=0",
        "output.vtu_every=0", "solver.threads=1"]


def run_to_peak(sets):
    lab = build_test(load_scene(ROOT / "examples" / "ucs.toml", BASE + list(sets)))
    every = lab.scene.output.history_every
    rows = [lab.measure(lab.state)]
    best = None
    end = lab.state.step + lab.max_steps
    while lab.state.step < end:
        run_with_contacts(lab.solver, lab.state, lab.contacts, every, chunk=every)
        r = lab.measure(lab.state)
        rows.append(r)
        if best is None or r["axial_stress"] > best["stress"]:
            c = lab.contacts
            best = {"stress": r["axial_stress"], "strain": r["axial_strain"],
                    "lateral": r["lateral_strain"], "x": lab.state.node_x.copy(),
                    "node": c.node.copy(), "tb": c.target_block().copy(), "un": c.un.copy(),
                    "sn": c.sigma_n.copy(), "xi": c.xi.copy(), "lw": c.length.copy(),
                    "mode": c.mode.copy()}
        if lab.stop(rows):
            break
    return lab, best


def turning_angles(x, loops):
    """(n,) [deg] turning angle of every loop node (about 0 along a straight flaw)."""
    turn = np.zeros(len(x))
    for lp in loops:
        p = x[lp]
        u = p - np.roll(p, 1, 0)
        v = np.roll(p, -1, 0) - p
        cross = u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]
        turn[lp] = np.degrees(np.abs(np.arctan2(cross, (u * v).sum(1))))
    return turn


def analyse(lab, best) -> dict:
    m = lab.model
    x = best["x"]
    loops = [np.asarray(lp) for lp in m.block_loops]
    polys = [shapely.Polygon(x[lp]) for lp in loops]
    tree = shapely.STRtree(polys)
    nblk = m.node_block()
    have = set(zip(best["node"].tolist(), best["tb"].tolist(), strict=True))
    turn = turning_angles(x, loops)
    edge = np.median([np.hypot(*(x[lp[(k + 1) % len(lp)]] - x[lp[k]]))
                      for lp in loops for k in range(len(lp))])
    scale = best["stress"] / lab.scene.flaw.normal_stiffness  # sigma_peak / kn [m]
    pen = []  # (depth, node, own block, block it is in, own turning angle, has a contact)
    for a in range(len(polys)):
        for b in tree.query(polys[a]):
            if b <= a:
                continue
            for s, t in ((a, int(b)), (int(b), a)):
                pts = shapely.points(x[loops[s]])
                for k in np.flatnonzero(shapely.contains(polys[t], pts)):
                    i = int(loops[s][k])
                    pen.append((polys[t].exterior.distance(pts[k]), i, s, t, turn[i],
                                (i, t) in have))
    pen.sort(reverse=True)
    depth = np.array([p[0] for p in pen])
    touching = best["un"] <= 0.0
    third = 0
    for k in np.flatnonzero(touching):
        i, tb = int(best["node"][k]), int(best["tb"][k])
        pt = shapely.Point(x[i])
        for b in tree.query(pt):
            if b not in (tb, nblk[i]) and polys[b].contains(pt) and (i, int(b)) not in have:
                third += 1
                break
    clamped = touching & ((best["xi"] <= 0.0) | (best["xi"] >= 1.0))
    f = best["sn"] * best["lw"]
    return {
        "ucs": best["stress"], "strain": best["strain"], "lateral": best["lateral"],
        "edge": edge, "scale": scale, "penetrating": len(pen),
        "depth_quantiles": {q: float(np.quantile(depth, q)) / scale
                            for q in (0.5, 0.9, 0.99, 1.0)} if len(pen) else {},
        "deepest": pen[:5], "without_contact": sum(not p[5] for p in pen),
        "touching": int(touching.sum()), "third_block": third,
        "clamped": int(clamped.sum()),
        "clamped_force_share": float(f[clamped].sum() / f[touching].sum()),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--set", action="append", default=[], dest="sets")
    a = ap.parse_args(argv)
    t0 = time.perf_counter()
    lab, best = run_to_peak(a.sets)
    r = analyse(lab, best)
    print(f"UCS {r['ucs'] / 1e6:.3f} MPa at {100 * r['strain']:.2f} % axial, "
          f"{100 * r['lateral']:.2f} % lateral strain ({time.perf_counter() - t0:.0f} s)")
    print(f"median boundary edge {r['edge']:.2e} m, sigma_peak / kn = {r['scale']:.2e} m")
    print(f"boundary nodes inside another block: {r['penetrating']}; depth / (sigma_peak / kn): "
          + ", ".join(f"q{q:g} {v:.2f}" for q, v in r["depth_quantiles"].items()))
    for d, i, s, t, ang, has in r["deepest"]:
        print(f"  node {i} of block {s} in block {t}: {d:.2e} m, own turning angle "
              f"{ang:.0f} deg, contact with block {t}: {has}")
    print(f"penetrating nodes without a contact on the block they are in: {r['without_contact']}")
    print(f"touching contacts: {r['touching']}; node inside a third block without a contact "
          f"on it: {r['third_block']}")
    print(f"touching contacts clamped at a target vertex: {r['clamped']}, "
          f"{100 * r['clamped_force_share']:.1f} % of the normal force")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
