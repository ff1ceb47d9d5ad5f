"""``joints.N.bridge_material``: the bridges cut along the joint line as flaws (docs/setups.md,
"The bridges cut along the plane"), on the recommended set-up coarsened to 12 mm triangles
and 6 mm zones with the paper's sections 6-8 properties (flaws and joints at 30 degrees)."""

import math
from pathlib import Path

import pytest

from dfem import load_scene, run_scene
from dfem.studies.paper_scenes import SERIES_30

SCENE = Path(__file__).resolve().parents[1] / "examples" / "direct_shear_recommended.toml"
PLANE = [*SERIES_30, "tessellation.edge_length=0.012", "mesh.zone_size=0.006",
         "output.vtu_every=0", "solver.threads=1", 'joints.0.bridge_material="flaw"']


def _peak(*sets) -> float:
    res = run_scene(load_scene(SCENE, [*PLANE, *sets]), None)
    assert res["peak_reached"]
    return res["peak_shear_stress"]


@pytest.mark.parametrize("sn, seed", [(0.5e6, 2), (2.0e6, 1)])
def test_cut_bridges_read_the_sum_of_the_plane_and_the_joints(sn, seed):
    """With the bridges cut, k = 0.5 reads Jennings' sum of half the intact plane's peak and
    half the joints' friction, sigma_n tan 30: the bridge shears along the plane."""
    at = [f"test.normal_stress={sn}", f"tessellation.seed={seed}"]
    intact = _peak("joints.0.persistence=0", *at)
    half = _peak("joints.0.persistence=0.5", *at)
    friction = sn * math.tan(math.radians(30.0))
    jennings = 0.5 * intact + 0.5 * friction
    assert half < intact
    # 3 %: the full-size runs (4 seeds, 0.3-2.4 MPa, k = 0.25-0.7) read within 2.1 % of the sum,
    # these coarse ones 0.991-1.022 of it (seeds 1-2 at 0.5 and 2 MPa); bridges left to their
    # blocks' stepped path read 1.108 of it at 0.5 MPa (0.976 at 2 MPa)
    assert half / jennings == pytest.approx(1.0, abs=0.03)
    # the cut bridges carry the flaws' law: their cohesion lifts the peak to 2.4x (0.5 MPa) and
    # 1.34x (2 MPa) the joints' friction; bridges of the joints' law would read 1.00x (and sum
    # exactly above)
    assert half > 1.2 * friction
