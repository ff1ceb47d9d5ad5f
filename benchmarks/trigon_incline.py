"""A body of bonded blocks sliding down an incline: acceleration error against the
rigid-body closed form g (sin 40 - cos 40 tan 30) (docs/verification.md, "Trigon").

The case of tests/test_trigon.py::test_bonded_body_slides_down_an_incline for other block
kinds and sizes, zone sizes and flaw stiffnesses; also the ratio of tangential to normal
force on the body's base over the sliding phase (tan 30 = 0.5774 if every base contact
slides at the Coulomb limit).

    .venv/bin/python benchmarks/trigon_incline.py [--case K] [--gain G] [--settle N]

``--case K``: only the K-th row of :data:`CASES` (1 and 6 are the test's Voronoi and
Trigon bodies, 7 its strict xfail); ``--settle N``: N damped steps under the normal load
before the slide (10,000, the test's): the bodies of one zone per block chatter on their
base and their error moves with N;
``--gain immediate``: the contacts with ``solver.contact_gain = "immediate"`` (the default
``gradual``: a touching contact that gains an unloaded side at a rebuild keeps its force).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

from contact_fixtures import ROCK, run, single  # noqa: E402

from dfem.geometry import tessellate  # noqa: E402
from dfem.mechanics.builder import ModelBuilder  # noqa: E402
from dfem.mechanics.contact import ContactLaw, Contacts  # noqa: E402
from dfem.mechanics.solver import Solver  # noqa: E402
from dfem.meshing.zoning import mesh_tessellation  # noqa: E402

G, PHI, THETA, HB = 9.81, 30.0, 40.0, 0.05
#: (kind, block edge [m], zone size [m], flaw kn [Pa/m]; ks = kn / 2)
CASES = [
    ("none", 0.020, 0.025, 2e10),
    ("voronoi", 0.010, 0.025, 2e10),
    ("voronoi", 0.010, 0.025, 1e10),
    ("trigon", 0.010, 0.025, 2e10),
    ("trigon", 0.010, 0.025, 1e10),
    ("trigon", 0.010, 0.025, 2e11),
    ("trigon", 0.010, 0.010, 2e10),
    ("trigon", 0.020, 0.025, 2e10),
    ("trigon", 0.020, 0.020, 2e10),
]


def case(kind, L, zone, kf, gradual=True, settle=10000):
    body = np.array([[0.025, HB], [0.125, HB], [0.125, 2 * HB], [0.025, 2 * HB]])
    t = tessellate(body, L, seed=3, kind=kind, iterations=5)
    upper = mesh_tessellation(t, zone)
    lower = single(0.5, HB, 20, 2)
    laws = {"flaw": ContactLaw(name="flaw", normal_stiffness=kf, shear_stiffness=kf / 2,
                               cohesion=1e12, tensile_strength=1e12, friction_angle=PHI),
            "base": ContactLaw(name="base", normal_stiffness=1e10, shear_stiffness=0.5e10,
                               friction_angle=PHI)}
    tr = math.radians(THETA)

    def model(gx):
        b = ModelBuilder()
        rl = b.add_blocks(lower, ROCK)
        ru = b.add_blocks(upper, ROCK)
        b.fix(np.arange(rl.start, rl.stop), "xy")
        b.set_gravity((gx, -G * math.cos(tr)))
        return b.finalize(), ru

    m0, ru = model(0.0)
    c = Contacts.build(m0, [(upper, ru.start)], laws, default_material="base")
    c.gradual_gain = gradual
    st = m0.state()
    run(Solver(m0), st, c, settle, chunk=5000)
    m1, _ = model(G * math.sin(tr))
    s = Solver(m1, damping="none")
    up = np.arange(ru.start, ru.stop)
    mass = np.asarray(m1.node_mass)[up]
    nb = np.asarray(m1.node_block())
    low = np.unique(nb[: ru.start])

    def probe(st):
        tb, cb = c.target_block(), c.contact_block()
        on_up = np.isin(tb, low) & ~np.isin(cb, low)  # body nodes on the lower block
        on_low = np.isin(cb, low) & ~np.isin(tb, low)  # lower nodes on the body
        f = c.force[on_up].sum(axis=0) - c.force[on_low].sum(axis=0)  # on the body
        return st.time, float((mass * st.node_v[up, 0]).sum() / mass.sum()), f[0], f[1]

    rows = np.array(run(s, st, c, 30000, chunk=100, probe=probe))
    tt, v = rows[:, 0], rows[:, 1]
    late = tt > tt[0] + 0.2 * (tt[-1] - tt[0])
    a = np.polyfit(tt[late], v[late], 1)[0]
    a_exp = G * (math.sin(tr) - math.cos(tr) * math.tan(math.radians(PHI)))
    ratio = -rows[late, 2].mean() / rows[late, 3].mean()
    return t.block_count, a / a_exp - 1.0, ratio


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--case", type=int, help="only this row of CASES")
    ap.add_argument("--gain", choices=("gradual", "immediate"), default="gradual",
                    help="solver.contact_gain")
    ap.add_argument("--settle", type=int, default=10000, help="damped steps before the slide")
    a = ap.parse_args(argv)
    cases = CASES if a.case is None else [CASES[a.case]]
    print("| blocks | edge [mm] | zones [mm] | flaw kn [Pa/m] | acceleration error | "
          "base Ft/Fn |")
    print("|---|---|---|---|---|---|")
    for kind, L, zone, kf in cases:
        n, err, ratio = case(kind, L, zone, kf, a.gain == "gradual", a.settle)
        print(f"| {kind} ({n}) | {L * 1e3:g} | {zone * 1e3:g} | {kf:.0e} | {err:+.2%} | "
              f"{ratio:.4f} |", flush=True)


if __name__ == "__main__":
    main()
