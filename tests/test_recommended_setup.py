"""examples/direct_shear_recommended.toml: Trigon blocks, Eq. 7's flaw stiffness and
softening flaws. Coarsened to 12 mm triangles and 6 mm zones for the suite."""

from pathlib import Path

import pytest

from dfem import load_scene, run_scene

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "examples" / "direct_shear_recommended.toml"
COARSE = ["tessellation.edge_length=0.012", "mesh.zone_size=0.006", "output.vtu_every=0",
          "output.history_every=100", "solver.threads=1"]


def test_recommended_example_is_what_its_comments_say():
    sc = load_scene(SCENE)
    assert sc.tessellation.kind == "trigon"
    assert sc.flaw.normal_stiffness == "auto" and sc.flaw.shear_stiffness == "auto"
    assert sc.flaw.softening == "linear"
    # the calibrated cohesion lies above the softening law's apex T tan(phi) = 0.829 MPa
    assert sc.flaw.cohesion == 847544.0


def test_recommended_example_peaks_and_breaks():
    """The run stops at a confirmed peak within the first 3 mm, with under 0.5 mm of
    dilation at the peak (the same bounds as the Trigon lever's test), and flaws break."""
    res = run_scene(load_scene(SCENE, COARSE), None)
    assert res["peak_reached"]
    assert res["stop_reason"] in ("post_peak_drop", "residual_plateau")
    assert res["shear_displacement_at_peak"] < 3e-3
    assert res["dilation_at_peak"] < 0.5e-3
    assert res["cracks"]["tension"] + res["cracks"]["shear"] > 0


def _intact(extra, f_strength, f_stiffness):
    """Intact, with c, T and sigma_n times ``f_strength``, E times ``f_stiffness`` (Eq. 7's
    kn and ks follow E), and the fracture energies times f_strength^2 / f_stiffness, which
    keeps each bond's softening opening 2 G / T in the same ratio to its elastic opening
    T / kn (the same brittleness)."""
    sc = load_scene(SCENE)
    f, k = f_strength, f_stiffness
    g = f * f / k
    fl = sc.flaw
    return load_scene(SCENE, [
        "joints.0.persistence=0", *COARSE, *extra,
        f"materials.flaw.cohesion={fl.cohesion * f}",
        f"materials.flaw.tensile_strength={fl.tensile_strength * f}",
        f"materials.flaw.fracture_energy_tension={fl.fracture_energy_tension * g}",
        f"materials.flaw.fracture_energy_shear={fl.fracture_energy_shear * g}",
        f"test.normal_stress={1e6 * f}", f"test.shear_velocity_reference_stress={1e6 * f}",
        f"materials.rock.young_modulus={sc.materials['rock'].young_modulus * k}",
        f"materials.joint.normal_stiffness={40e9 * k}",
        f"materials.joint.shear_stiffness={20e9 * k}"])


@pytest.mark.parametrize("extra", [
    [],
    ["tessellation.seed=2", "specimen.width=0.08", "specimen.height=0.04", "joints.0.y=0.02"],
], ids=["100x50_seed1", "80x40_seed2"])
def test_recommended_peak_follows_the_strengths(extra):
    """The peak is the rock's strength: with every strength and stiffness doubled it
    doubles within 2 % (the scene is then the same one in other units but for the
    velocity and the density, kept: only the loading rate differs); with the strengths
    doubled and the stiffnesses kept within 5 % (the fidelity bounds). Measured: 2.018 /
    2.0006 and 2.015 / 2.0003 on the two specimens. With softening bonds the fracture
    energies are part of the strength: with the strengths doubled but G kept, the bonds
    are relatively twice as brittle and the 100 x 50 mm specimen gives 1.849."""
    base = run_scene(_intact(extra, 1, 1), None)
    strong = run_scene(_intact(extra, 2, 1), None)
    both = run_scene(_intact(extra, 2, 2), None)
    for r in (base, strong, both):
        assert r["peak_reached"]
    assert both["peak_shear_stress"] / base["peak_shear_stress"] == pytest.approx(2, rel=0.02)
    assert strong["peak_shear_stress"] / base["peak_shear_stress"] == pytest.approx(2, rel=0.05)
