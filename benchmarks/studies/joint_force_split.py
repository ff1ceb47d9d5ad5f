"""Where a persistent joint's shear load goes: the contact forces across the shear plane,
split by position along the joint and by contact material, at every history row.

An investigation (docs/theory.md 10.4, "Snags at a persistent joint's ends"; docs/
labtests.md, "A persistent joint does not overshoot"). Runs ``examples/direct_shear.toml``
with the 80 x 40 mm, 5 mm block, 25 degree, 1.9 MPa persistent joint of those sections (or
other ``--set`` overrides after them) and prints, every ``--every``-th history row, the
shear displacement, tau / (measured sigma_n tan phi), and for each group of the contacts
that join the two halves (a node of one half on an edge of the other) the horizontal
force over tan(phi) times the vertical force (1 = sliding at the joint's friction on a
level joint) and the group's share of the vertical force. Groups: the left end (nodes
within ``--end`` of the upper half's left end), the right end (within ``--end`` of the
specimen's right side), the middle; and the joint material against every other one.

    python benchmarks/studies/joint_force_split.py [--every 10] [--end 0.006] [--set KEY=VALUE ...]

The kernel before the fix is reproduced with ``git checkout 9382b61 --
dfem/mechanics/kernels/contacts.py dfem/mechanics/contact/state.py dfem/io/checkpoint.py`` (and
the numba
caches of dfem/mechanics/kernels and dfem/mechanics/contact deleted, docs/theory.md 10.5).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

import dfem.mechanics.contact  # noqa: E402,F401  (before the kernels: a circular import otherwise)
import dfem.mechanics.kernels.contacts as kc  # noqa: E402
from dfem.labtests.run import build_test, run_test  # noqa: E402
from dfem.scene import load_scene  # noqa: E402

CASE = ["specimen.width=0.08", "specimen.height=0.04", "tessellation.edge_length=5e-3",
        "joints.0.persistence=1.0", "joints.0.y=0.02", "materials.joint.friction_angle=25.0",
        "materials.joint.normal_stiffness=50e9", "materials.joint.shear_stiffness=25e9",
        "test.normal_stress=1.9e6", "test.max_shear_displacement=1e-3",
        "output.vtu_every=0", "solver.threads=1"]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--every", type=int, default=10, help="print every N-th history row")
    ap.add_argument("--end", type=float, default=0.006, help="end zone length [m]")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    a = ap.parse_args(argv)
    scene = load_scene(ROOT / "examples" / "direct_shear.toml", CASE + a.set)
    lab = build_test(scene)
    c, m = lab.contacts, lab.model
    et = c.et
    eb = np.asarray(et["edge_block"])
    en = et["edge_nodes"]
    body = np.asarray(m.block_body)
    x0 = np.asarray(m.node_x0)
    ys = lab.info["shear_plane_y"]
    width = scene.specimen.width
    # which half a block lies in: the mean reference height of its boundary nodes
    nblk = len(m.block_loops)
    cy = np.zeros(nblk)
    cnt = np.zeros(nblk)
    np.add.at(cy, eb, x0[en[:, 0], 1])
    np.add.at(cnt, eb, 1)
    upper = cy / np.maximum(cnt, 1) > ys
    tanphi = math.tan(math.radians(scene.materials["joint"].friction_angle))
    joint = c.law_index["joint"]
    out = []
    measure0 = lab.measure

    def measure(st):
        row = measure0(st)
        n = c.count
        node = c.ci[:n, kc.CI_NODE]
        tb = eb[c.ci[:n, kc.CI_EDGE]]
        nb = c.node_block[node]
        cross = (body[tb] < 0) & (body[nb] < 0) & (upper[nb] != upper[tb])
        # force on the upper half: the node's force if the node is in it, else its reaction
        f = c.cfo[:n] * np.where(upper[nb], 1.0, -1.0)[:, None]
        x = st.node_x[node, 0]
        d = row["shear_displacement"]
        groups = {
            "left": cross & (x < d + a.end),
            "middle": cross & (x >= d + a.end) & (x <= width - a.end),
            "right": cross & (x > width - a.end),
            "joint law": cross & (c.ci[:n, kc.CI_MAT] == joint),
            "other laws": cross & (c.ci[:n, kc.CI_MAT] != joint),
        }
        fy_all = f[cross, 1].sum()  # the lower half pushes the upper one up (+y)
        rec = {"d": d, "tau": row["shear_stress"] / (row["normal_stress"] * tanphi)}
        for k, sel in groups.items():
            fx, fy = -f[sel, 0].sum(), f[sel, 1].sum()  # fx: held back (-x)
            rec[k] = (fx / (tanphi * fy) if fy > 0 else math.nan, fy / fy_all)
        out.append(rec)
        return row

    lab.measure = measure
    run_test(lab, None, progress=False, pictures=False)
    names = ["left", "middle", "right", "joint law", "other laws"]
    print("d [mm] | tau / (sigma_n tan phi) | " + " | ".join(
        f"{k}: Fx / (tan phi Fy), share of Fy" for k in names))
    for r in out[:: a.every]:
        print(f"{r['d'] * 1e3:6.3f} | {r['tau']:.4f} | " + " | ".join(
            f"{r[k][0]:.3f} {r[k][1]:.3f}" for k in names))
    return 0


if __name__ == "__main__":
    sys.exit(main())
