"""Quasi-static by construction: halving each template's default loading velocity changes
the peak by under 2 %.

The suite runs coarse versions of the example scenes (12 mm blocks for the direct shear,
9 mm for the Brazilian disc) so that each pair of runs takes seconds; the
same check on the full-size example scenes is measured in docs/labtests.md ("Quasi-static
loading") by `python benchmarks/quasi_static.py`.

The UCS runs at full size (`test_ucs_at_full_size...` below): its coarse versions are no
proxy. Halving the example's 0.005 m/s (after its 0.02 m/s approach stage) changed the
UCS by 0.14-1.04 % on Voronoi seeds 1 and 3-8 with the example's 2 mm zones (1.04 % on seed
1, the example's), and by 3.86 % on seed 2, whose UCS is reproducible at no setting, the
1.6 mm reference's included (`benchmarks/quasi_static.py --only ucs`, docs/performance.md,
"Speed against error"); with the former 2.5 mm zones 0.11-1.60 % on seeds
1-4; halving the former 0.01 m/s changed it by up to 8.9 % (seed 2). With 10 mm blocks
halving changed it by 4.5 % and with the 7 mm blocks in 4 mm zones by 15 %, where the two
velocities broke the specimen along different paths (a brittle specimen's peak is
path-dependent). The full-size pair, two runs side by side, each stopped once a lasting
10 % fall confirms its peak, is the suite's longest test (75 s alone in
`pytest tests/test_quasi_static.py -k full_size`, 97-104 s in `make test` beside the other worker).
"""

from pathlib import Path

import pytest

from dfem.labtests.run import run_scene
from dfem.scene import load_scene

ROOT = Path(__file__).resolve().parents[1]
EX = ROOT / "examples"
QUIET = ["output.vtu_every=0", "output.history_every=100"]

COARSE = {
    "direct_shear": (
        "direct_shear.toml",
        ["tessellation.edge_length=0.012", "mesh.zone_size=0.006",
         "test.max_shear_displacement=1e-3"],
        "shear_velocity", "peak_shear_stress",
    ),
    "brazilian": (
        "brazilian.toml",
        ["tessellation.edge_length=0.009", "mesh.zone_size=0.0045"],
        "platen_velocity", "tensile_strength",
    ),
}


def _run(name, extra=()):
    f, sets, _, key = COARSE[name]
    scene = load_scene(EX / f, sets + QUIET + list(extra))
    return run_scene(scene, None, progress=False, pictures=False), key


@pytest.mark.parametrize("name", sorted(COARSE))
def test_halving_the_default_velocity_changes_the_peak_by_under_2_percent(name):
    f, _, vkey, _ = COARSE[name]
    v = getattr(load_scene(EX / f).test, vkey)
    fast, key = _run(name)
    slow, _ = _run(name, [f"test.{vkey}={v / 2}"])
    assert fast["loading_velocity"] == v and slow["loading_velocity"] == v / 2
    # 2 %: the definition of quasi-static loading
    assert fast[key] == pytest.approx(slow[key], rel=0.02)


def test_ucs_at_full_size_halving_the_default_velocity_changes_the_ucs_by_under_2_percent():
    """The example UCS scene as users run it (7 mm blocks, 2 mm zones), at its default
    platen velocity and at half of it, side by side on two processes."""
    from dfem.studies.sweep import run_tasks, task

    # stopped at a lasting 10 % fall, not the example's 70 %: its UCS is then known. On the
    # example both runs' maximum stress up to that fall is their maximum down to 70 % (to
    # the bit: 3.934 and 3.894 MPa, 1.03 % apart), reached at 0.88 and 0.68 of the cycles
    # (373,300 of 425,500 and 488,800 of 716,600); a 5 % fall came after an early
    # local peak of the fast run (3.922 MPa), which its stress then passed
    scene = load_scene(EX / "ucs.toml", QUIET + ["test.stop_post_peak=0.9"])
    v = scene.test.platen_velocity
    pair = [task(scene, {}, None), task(scene, {"test.platen_velocity": v / 2}, None)]
    fast, slow = run_tasks(pair, workers=2, progress=False)
    assert fast["loading_velocity"] == v and slow["loading_velocity"] == v / 2
    # both runs must have passed their peak, or "UCS" is only the stress at the stop
    assert fast["peak_reached"] and slow["peak_reached"]
    # 2 %: the definition of quasi-static loading
    print(f"UCS {fast['ucs']:.6e} at v, {slow['ucs']:.6e} at v / 2, cycles {fast['cycles']}, "
          f"{slow['cycles']}")
    assert fast["ucs"] == pytest.approx(slow["ucs"], rel=0.02)
