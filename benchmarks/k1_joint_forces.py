"""Where the load goes on a persistent joint (k = 1) in direct shear: the joint contacts'
share of the normal load, their friction in their own frame, and the tilt of the joint's
faces, against the box's reading tau / (sigma_n tan phi_j).

On a persistent joint the box reads tau / (sigma_n tan phi_j) = 1 only if the joint carries
the whole normal load and its faces stay level. Blocks that rotate on soft flaw springs
tilt the faces the upper half slides on by a small angle alpha, and the box then reads
about tan(phi_j - alpha) / tan(phi_j). This script measures each part:

    .venv/bin/python benchmarks/k1_joint_forces.py examples/direct_shear_trigon.toml \
        --normal-stress 2.4e6 [--set KEY=VALUE ...] [--json PATH]

It runs the scene (with the sections 6-8 strengths: flaws and joint at 30 degrees, flaw
T = 1.0 MPa, k = 1) to ``--to`` of shear (default 1.6 mm, past the plateau's start) and
prints, at the last row:

- ``box``: the box's tau / (sigma_n tan phi_j);
- ``joint_share``: the normal force of the joint contacts / the platen's normal force;
- ``joint_friction``: sum |tau| / sum sigma_n of the joint contacts in their own frames
  (1.0 when they all slide);
- ``tilt_deg``: the mean angle of the joint contacts' target edges, weighted by their
  normal force [deg; negative: falling in the shear direction].
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _report import header  # noqa: E402

from dfem.studies.paper_scenes import SERIES_30

#: the sections 6-8 strengths of the paper's studies, with the joint made persistent
K1 = [*SERIES_30, "joints.0.persistence=1.0"]


def measure(scene_path: str, normal_stress: float, sets: list[str], to: float) -> dict:
    from dfem import build_test, load_scene, run_test

    sc = load_scene(scene_path, ["output.vtu_every=0", "solver.threads=1"] + K1
                    + [f"test.normal_stress={normal_stress}",
                       f"test.max_shear_displacement={to}"] + sets)
    lab = build_test(sc)
    run_test(lab, None, progress=False, pictures=False)
    row = lab.rows[-1]
    tphi = math.tan(math.radians(sc.materials["joint"].friction_angle))
    c, st = lab.contacts, lab.state
    x = st.node_x
    joint = (c.material == c.law_index["joint"]) & (c.mode == 1)  # sliding joint contacts
    ln, sn, tau = c.length[joint], c.sigma_n[joint], c.tau[joint]
    ee = c.et["edge_nodes"][c.edge[joint]]
    d = x[ee[:, 1]] - x[ee[:, 0]]
    ang = np.degrees(np.arctan2(d[:, 1], d[:, 0]))
    ang = np.where(ang > 90, ang - 180, np.where(ang < -90, ang + 180, ang))  # edge direction
    fn = sn * ln
    width = sc.specimen.width
    return {
        "scene": scene_path,
        "sets": sets,
        "normal_stress": normal_stress,
        "shear_displacement": row["shear_displacement"],
        "box": row["shear_stress"] / row["normal_stress"] / tphi,
        "joint_share": float(fn.sum() / width / row["normal_stress"]),
        "joint_friction": float(np.abs(tau * ln).sum() / fn.sum() / tphi),
        "tilt_deg": float((ang * fn).sum() / fn.sum()),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scene")
    ap.add_argument("--normal-stress", type=float, default=2.4e6)
    ap.add_argument("--to", type=float, default=1.6e-3, help="shear displacement [m]")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)
    r = measure(a.scene, a.normal_stress, a.set, a.to)
    print(f"{a.scene} {' '.join(a.set)} sigma_n = {a.normal_stress / 1e6:g} MPa:"
          f" box {r['box']:.4f}, joint share {r['joint_share']:.4f},"
          f" joint friction {r['joint_friction']:.4f}, tilt {r['tilt_deg']:+.2f} deg"
          f" (tan(30 + tilt) / tan 30 = "
          f"{math.tan(math.radians(30 + r['tilt_deg'])) / math.tan(math.radians(30)):.4f})")
    if a.json:
        with open(a.json, "w") as fh:
            json.dump({**header(__file__, argv), **r}, fh, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
