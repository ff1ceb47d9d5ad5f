"""Outline nodes without a wall contact, and what one does in a coarse model.

Run: ``.venv/bin/python benchmarks/junction_contacts.py [--seed 3] [--grading 0.5]``
(about a minute; not part of ``make bench``). Two measurements on the direct shear example
(k = 0.5 at 0.3 MPa, one thread):

1. In the full model and in the band model (0.2 H band, 16x zones outside, ``mesh.grading``
   as given): the specimen's side-face outline sides (clear of the box gap) whose node has
   no contact with a rigid body carrying that side, i.e. nothing holds that half-edge off
   the shear box wall.
2. The band model sheared step by step through the window where, before the junction fix
   (docs/theory.md, "Junction nodes on the outline"), a wall contact
   appeared late with a deep overlap: for each step the shear stress, the kinetic energy,
   the contact count and the deepest unbonded overlap. Prints the steps where the count
   changes and the largest shear stress of the window.
"""

from __future__ import annotations

import argparse

from dfem.labtests.direct_shear import outline_wall_sides
from dfem.labtests.run import build_test
from dfem.mechanics.contact.driver import run_with_contacts
from dfem.scene import load_scene

SCENE = "examples/direct_shear.toml"
BASE = ["joints.0.persistence=0.5", "test.normal_stress=0.3e6", "output.vtu_every=0",
        "solver.threads=1", "solver.mass_scaling=true"]
BAND = ["tessellation.band_width=0.01", 'tessellation.outer="voronoi"',
        "mesh.outer_zone_size=0.032"]


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seed", type=int, default=3)
    ap.add_argument("--grading", type=float, default=0.5)
    ap.add_argument("--window", default="1.280e-3,1.300e-3",
                    help="shear displacements [m] between which to step one by one")
    a = ap.parse_args(argv)
    seed = [f"tessellation.seed={a.seed}"]
    band = BAND + ([f"mesh.grading={a.grading:g}"] if a.grading else [])
    for name, sets in (("full", []), ("band", band)):
        lab = build_test(load_scene(SCENE, BASE + seed + sets))
        total, bare = outline_wall_sides(lab)
        print(f"{name}: {lab.model.zone_count} zones, {lab.contacts.count} contacts; "
              f"{len(bare)} of {total} side-face outline sides without a wall contact")
    lo, hi = (float(v) for v in a.window.split(","))
    lab.prepare(lab.state)
    st, c = lab.state, lab.contacts
    row = lab.measure(st)
    while row["shear_displacement"] < lo:
        run_with_contacts(lab.solver, st, c, 100, chunk=100)
        row = lab.measure(st)
    top = (row["shear_stress"], row["shear_displacement"])
    count = c.count
    while row["shear_displacement"] < hi:
        run_with_contacts(lab.solver, st, c, 1, chunk=1)
        row = lab.measure(st)
        n = c.count
        un = c.cs[:n, 7]
        open_ = c.cm[:n, 0] == 0
        deep = float(-un[open_].min()) if open_.any() else 0.0
        if n != count:
            print(f"step {st.step}: shear {row['shear_displacement'] * 1e3:.4f} mm, "
                  f"contacts {count} -> {n}, deepest unbonded overlap {deep * 1e3:.3f} mm, "
                  f"shear stress {row['shear_stress'] / 1e6:.3f} MPa, "
                  f"kinetic energy {row['kinetic_energy']:.3g} J/m")
            count = n
        if row["shear_stress"] > top[0]:
            top = (row["shear_stress"], row["shear_displacement"])
    print(f"largest shear stress in the window: {top[0] / 1e6:.3f} MPa at "
          f"{top[1] * 1e3:.4f} mm")


if __name__ == "__main__":
    main()
