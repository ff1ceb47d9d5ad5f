"""The UCS template's approach stage (``test.approach_velocity``, docs/labtests.md).

The platen moves at the approach velocity until the first flaw fails, then slows to
``platen_velocity`` over ``APPROACH_RAMP_STEPS`` steps. Checked on a coarse Voronoi
specimen (9 mm blocks, 4.5 mm zones) against the same scene at ``platen_velocity``
throughout: the platen speeds of each stage, and the elastic branch before the first
failure, which must not depend on the rate.
"""

from pathlib import Path

import numpy as np
import pytest

from dfem.labtests.base import APPROACH_RAMP_STEPS, run_lab
from dfem.labtests.run import build_test
from dfem.scene import load_scene

ROOT = Path(__file__).resolve().parents[1]
V, VA = 0.02, 0.05  # [m/s]: the coarse specimen pair runs in about 20 s
SETS = ["tessellation.edge_length=0.009", "mesh.zone_size=0.0045", "output.vtu_every=0",
        "output.history_every=100", f"test.platen_velocity={V}"]


def _run(extra=()):
    scene = load_scene(ROOT / "examples" / "ucs.toml", SETS + list(extra))
    lab = build_test(scene)
    res = run_lab(lab, None, progress=False)
    h = {k: np.array([r[k] for r in lab.rows]) for k in lab.rows[0]}
    return res, h, lab


@pytest.fixture(scope="module")
def runs():
    return _run(), _run([f"test.approach_velocity={VA}"])


def test_the_platen_moves_at_the_approach_velocity_until_the_first_failure(runs):
    (_, _, _), (res, h, lab) = runs
    H = lab.scene.specimen.height
    end = lab.stage["approach_end_step"]
    assert end is not None and res["approach_end_strain"] is not None
    assert res["approach_velocity"] == VA and res["loading_velocity"] == V
    cracks = h["cracks_tension"] + h["cracks_shear"]
    speed = np.diff(h["axial_strain"] * H) / np.diff(h["time"])
    before = (h["step"][1:] <= end) & (h["step"][1:] > h["step"][1])
    after = h["step"][:-1] >= end + APPROACH_RAMP_STEPS
    # the stage ends at the first history row with a failed flaw (the control runs
    # between chunks of history_every steps)
    first = int(np.argmax(cracks > 0))
    assert h["step"][first] == end
    # rigid platen under a prescribed velocity: its displacement per time is the velocity
    # to round-off (1e-9 relative for sums of ~1e3 steps of 1e-7 s)
    assert speed[before] == pytest.approx(VA, rel=1e-9)
    assert after.any() and speed[after] == pytest.approx(V, rel=1e-9)
    # the last velocity set on the platen is the loading velocity
    assert lab.solver.model.body_vpres[1, 1] == pytest.approx(-V)


def test_the_elastic_branch_does_not_depend_on_the_approach(runs):
    (res0, h0, _), (res1, h1, _) = runs
    # before the first failure the specimen is elastic and the stress at a given strain
    # must not depend on the platen speed, once the start-up wave of the platen's impact
    # has been damped out (at 25 % of the first-failure strain the two differ by 2 %).
    # 1 %: measured +0.04 % and +0.35 % at 75 % and 95 % (with 4x, 0.05 against 0.2 m/s,
    # 1.45 % and 1.25 %, the inertia of the faster platen)
    e_end = res1["approach_end_strain"]
    for frac in (0.75, 0.95):
        e = frac * e_end
        s0 = np.interp(e, h0["axial_strain"], h0["axial_stress"])
        s1 = np.interp(e, h1["axial_strain"], h1["axial_stress"])
        assert s1 == pytest.approx(s0, rel=0.01), frac
    # the approach takes fewer cycles to the same end
    assert res1["cycles"] < res0["cycles"]


def test_approach_velocity_is_validated():
    from dfem.errors import DfemInputError

    with pytest.raises(DfemInputError, match="test.approach_velocity"):
        load_scene(ROOT / "examples" / "ucs.toml", ["test.approach_velocity=-1"])


def test_a_run_without_approach_reports_none(runs):
    (res0, _, lab0), _ = runs
    assert res0["approach_velocity"] == V
    assert res0["approach_end_strain"] is None
    assert lab0.stage.get("approach_end_step") is None


def test_an_approach_below_the_platen_velocity_is_no_approach():
    import warnings

    from dfem.mechanics.guards import DfemWarning

    scene = load_scene(ROOT / "examples" / "ucs.toml", SETS + [f"test.approach_velocity={V / 2}"])
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        lab = build_test(scene)
    assert lab.control is None and lab.info["approach_velocity"] == V
    assert any(issubclass(x.category, DfemWarning) and "no approach stage" in str(x.message)
               for x in w)


def test_the_run_summary_names_the_approach(runs):
    from dfem.labtests.run import summary_text

    (res0, _, _), (res1, _, _) = runs
    assert summary_text(res0).splitlines()[-1] == f"  loading velocity {V:g} m/s"
    last = summary_text(res1).splitlines()[-1]
    assert f"{V:g} m/s after a {VA:g} m/s approach" in last


def test_an_approach_velocity_on_another_test_is_ignored_with_a_warning():
    from dfem.mechanics.guards import scene_warnings
    from dfem.meshing.scene_mesh import mesh_scene

    scene = load_scene(ROOT / "examples" / "brazilian.toml",
                       ["tessellation.edge_length=0.009", "mesh.zone_size=0.0045",
                        "test.approach_velocity=0.1"])
    msgs = scene_warnings(scene, mesh_scene(scene))
    assert any("test.approach_velocity" in m and "ignored" in m for m in msgs)
