"""The biaxial template (test.kind = "biaxial") against closed forms, and its input errors.

Elastic specimen: ``tessellation.kind = "none"`` makes the specimen one elastic block
between smooth platens, so the stress is uniform: sigma_xx = -sigma_3 (the follower
pressure on the sides) and sigma_yy = -sigma_1 (the platen). Hooke's law then gives the
strains (compression and shortening positive, lateral expansion positive):

- plane strain: e_a = ((1 - nu^2) s1 - nu (1 + nu) s3) / E, e_l = (nu (1 + nu) s1 -
  (1 - nu^2) s3) / E;
- plane stress: e_a = (s1 - nu s3) / E, e_l = (nu s1 - s3) / E.

The template's axial strain is the platen's displacement / H, so it also holds the two
platen contacts' closure, s1 / kn each (the platen law has the flaw material's normal
stiffness kn [Pa/m]); the strains read off the specimen's own end nodes have none.

Single plane of weakness: a persistent joint at beta to the horizontal through the
centre, intact elsewhere. Slip needs Jaeger's

    sigma_1 = sigma_3 + 2 (c + sigma_3 tan phi) / ((1 - tan phi cot beta) sin 2 beta),

exact here for the reason tests/test_ucs_single_plane.py gives for sigma_3 = 0 (the
uniform stress is an exact static solution; the upper block's equilibrium fixes the
platen force at full slip), the side pressure being uniform on both blocks' sides.
"""

import math
from pathlib import Path

import numpy as np
import pytest

from dfem.errors import DfemInputError
from dfem.labtests.run import build_test, run_scene, run_test
from dfem.scene import load_scene

ROOT = Path(__file__).resolve().parents[1]
EX = ROOT / "examples"
H, W = 0.10, 0.05  # examples/ucs.toml's specimen [m]
KN = 40e9  # the example's flaw normal stiffness, the platen contacts' [Pa/m]


def elastic_lab(s3, E, nu, plane):
    scene = load_scene(EX / "biaxial.toml", [
        f"test.confining_stress={s3}",
        'tessellation.kind="none"',
        "mesh.zone_size=0.01",
        f"materials.rock.young_modulus={E}",
        f"materials.rock.poisson_ratio={nu}",
        f'materials.rock.plane="{plane}"',
        # no approach stage: the elastic specimen never has a first failure
        "test.approach_velocity=0.005",
        "output.vtu_every=0",
        "output.history_every=100",
        "solver.threads=1",
    ])
    return build_test(scene)


def hooke(s1, s3, E, nu, plane):
    """(axial, lateral) strain of the uniform state (s1, s3), signs as the template's."""
    if plane == "strain":
        return ((1 - nu**2) * s1 - nu * (1 + nu) * s3) / E, \
            (nu * (1 + nu) * s1 - (1 - nu**2) * s3) / E
    return (s1 - nu * s3) / E, (nu * s1 - s3) / E


def end_node_strains(lab):
    """Total (axial, lateral) strain from the specimen's own end and side nodes."""
    m, st = lab.model, lab.state
    n = m.deformable_node_count
    x = np.asarray(m.node_x0[:n])
    u = st.node_x[:n] - x
    tol = 1e-9
    top, bot = np.abs(x[:, 1] - H) < tol, np.abs(x[:, 1]) < tol
    left, right = np.abs(x[:, 0]) < tol, np.abs(x[:, 0] - W) < tol
    return (-(u[top, 1].mean() - u[bot, 1].mean()) / H,
            (u[right, 0].mean() - u[left, 0].mean()) / W)


ELASTIC = [  # (sigma_3 [Pa], E [Pa], nu, plane): two confinements, two moduli, both planes
    (0.5e6, 4.5e9, 0.2, "strain"),
    (2.0e6, 4.5e9, 0.2, "strain"),
    (0.5e6, 20e9, 0.3, "strain"),
    (2.0e6, 20e9, 0.3, "stress"),
]


@pytest.mark.parametrize("s3, E, nu, plane", ELASTIC)
def test_elastic_strains_match_hooke(s3, E, nu, plane):
    lab = elastic_lab(s3, E, nu, plane)
    # 20,000 steps of the axial stage at 0.005 m/s: 1.3-2.7 x 10^-3 axial strain, sigma_1
    # 2-4 MPa above sigma_3
    lab.max_steps = 20_000
    res = run_test(lab, None, pictures=False)
    assert res["isotropic_settled"] and res["cracks"] == {"tension": 0, "shear": 0}
    row = lab.rows[-1]
    s1 = row["axial_stress"]
    assert s1 > s3 + 1e6  # the axial stage loaded the specimen well past the isotropic state
    # 1 %: the closed form is small-strain and static; the model is corotational and
    # dynamic. At these strains (<= 3 x 10^-3) the geometric terms are O(strain), and the
    # platen's 0.005 m/s lags the static answer by rho c_p v ~ 0.01 MPa (0.3 % of s1);
    # measured on the four cases: strains within 0.31 %, the lateral stress within 0.11 %,
    # the secant modulus within 0.53 % (it is read on the first rows, where the
    # platen's start-up wave is largest)
    tol = 0.01
    # the isotropic stage against Hooke at (s3, s3); the template's axial strain holds the
    # two platen contacts' closure s3 / kn each
    ea0, el0 = hooke(s3, s3, E, nu, plane)
    assert res["isotropic_lateral_strain"] == pytest.approx(el0, rel=tol)
    assert res["isotropic_axial_strain"] == pytest.approx(ea0 + 2 * s3 / KN / H, rel=tol)
    # the axial stage: increments at (s1 - s3, 0), from the template's own history columns
    dea, del_ = hooke(s1 - s3, 0.0, E, nu, plane)
    assert row["axial_strain"] == pytest.approx(dea + 2 * (s1 - s3) / KN / H, rel=tol)
    assert row["lateral_strain"] == pytest.approx(del_, rel=tol)
    # the total state from the specimen's nodes (no contact closure) against (s1, s3)
    ea, el = hooke(s1, s3, E, nu, plane)
    na, nl = end_node_strains(lab)
    assert na == pytest.approx(ea, rel=tol)
    # the total lateral strain is a difference of two terms and can be small: the
    # tolerance is relative to the larger of them
    assert nl == pytest.approx(el, abs=tol * max(abs(del_), abs(el0)))
    # the stress the confinement put into the zones is sigma_3 (sigma_xx's mean)
    assert row["lateral_stress"] == pytest.approx(s3, rel=tol)
    # the modulus the template reports is the secant of deviator against platen strain
    e_platen = 1.0 / ((1 - nu**2) / E + 2 / (KN * H)) if plane == "strain" \
        else 1.0 / (1 / E + 2 / (KN * H))
    assert math.isnan(res["young_modulus"]) or res["young_modulus"] == pytest.approx(
        e_platen, rel=tol)


def test_max_axial_strain_ends_a_run_without_a_peak():
    """The elastic specimen never peaks: test.max_axial_strain ends it at that strain."""
    scene = load_scene(EX / "biaxial.toml", [
        "test.confining_stress=0.5e6", 'tessellation.kind="none"', "mesh.zone_size=0.01",
        "test.approach_velocity=0.005", "test.max_axial_strain=5e-4",
        "output.vtu_every=0", "output.history_every=100", "solver.threads=1"])
    lab = build_test(scene)
    res = run_test(lab, None, pictures=False)
    e = [r["axial_strain"] for r in lab.rows]
    assert e[-1] >= 5e-4 > e[-2]  # the first row at or past the cap is the last
    assert not res["peak_reached"]


C, PHI = 0.5e6, 30.0


def jaeger(beta, s3, c=C, phi=PHI):
    b, p = math.radians(beta), math.radians(phi)
    return s3 + 2.0 * (c + s3 * math.tan(p)) / ((1.0 - math.tan(p) / math.tan(b))
                                                 * math.sin(2.0 * b))


def single_plane(beta, s3, velocity=0.005):
    scene = load_scene(EX / "biaxial.toml", [
        f"test.confining_stress={s3}",
        'tessellation.kind="none"',
        f'joints=[{{kind="nonpersistent", y=0.05, angle={beta}, persistence=1.0, '
        'material="joint"}]',
        f"materials.joint.cohesion={C}",
        f"materials.joint.friction_angle={PHI}",
        # T = c as in tests/test_ucs_single_plane.py: the plane is in compression at
        # failure, T does not enter the answer, and T = 0 breaks it on round-off gaps
        f"materials.joint.tensile_strength={C}",
        "materials.joint.normal_stiffness=40e9",
        "materials.joint.shear_stiffness=20e9",
        "mesh.zone_size=0.01",
        f"test.platen_velocity={velocity}",
        # the peak is the first failure: an approach would load it at the approach velocity
        f"test.approach_velocity={velocity}",
        "output.vtu_every=0",
        "output.history_every=20",
        "solver.threads=1",
    ])
    return run_scene(scene, None, progress=False, pictures=False)


@pytest.mark.parametrize("beta, s3", [(60.0, 0.5e6), (60.0, 1.0e6), (60.0, 2.0e6),
                                      (45.0, 0.25e6), (45.0, 1.0e6)])
def test_single_plane_of_weakness_jaeger_confined(beta, s3):
    res = single_plane(beta, s3)
    # 1 %, as for the unconfined case (tests/test_ucs_single_plane.py): the error is the
    # loading rate's (inertia and damping of the sliding block), +0.46 % / +0.17 % there
    # at 45 / 60 deg; measured here -0.06 % to +0.37 %, largest at the lowest confinement
    assert res["peak_axial_stress"] == pytest.approx(jaeger(beta, s3), rel=0.01)
    assert res["confining_stress"] == s3
    # the whole plane slips in shear (none opens), and with c = 0 after slip the deviator
    # falls to 2 s3 tan(phi) / ((1 - tan(phi) cot(beta)) sin(2 beta)): a post-peak stop
    assert res["cracks"]["tension"] == 0 and res["cracks"]["shear"] > 0
    assert res["peak_reached"] and res["isotropic_settled"]


def test_unconfined_biaxial_is_the_ucs():
    """confining_stress = 0: no pressure and no isotropic stage, the UCS's run step for step."""
    common = ['tessellation.kind="none"',
              'joints=[{kind="nonpersistent", y=0.05, angle=60, persistence=1.0, '
              'material="joint"}]',
              f"materials.joint.cohesion={C}", f"materials.joint.tensile_strength={C}",
              "mesh.zone_size=0.01", "test.approach_velocity=0.005",
              "output.vtu_every=0", "output.history_every=20", "solver.threads=1"]
    ucs = run_scene(load_scene(EX / "ucs.toml", common), None, progress=False, pictures=False)
    bx = run_scene(load_scene(EX / "biaxial.toml", [*common, "test.confining_stress=0"]),
                   None, progress=False, pictures=False)
    assert bx["peak_axial_stress"] == ucs["ucs"]  # to the bit
    for k in ("young_modulus", "poisson_ratio", "axial_strain_at_peak", "cycles",
              "peak_reached"):
        assert bx[k] == ucs[k], k
    assert bx["prepare_steps"] == 0


def test_confined_example_runs_isotropic_then_axial():
    """The example scene, coarse (12 mm blocks, 6 mm zones) and a fast platen: every stage
    of the template runs and result.json / history.csv carry what docs/labtests.md says."""
    scene = load_scene(EX / "biaxial.toml", [
        "tessellation.edge_length=0.012", "mesh.zone_size=0.006",
        "test.platen_velocity=0.02", "output.vtu_every=0", "output.history_every=200",
        "solver.threads=1"])
    lab = build_test(scene)
    res = run_test(lab, None, pictures=False)
    s3 = scene.test.confining_stress
    assert res["confining_stress"] == s3 and res["prepare_steps"] > 0
    assert res["peak_axial_stress"] > s3
    r0 = lab.rows[0]
    # the first row is the isotropic state: the platen holds s3 (the stage's 1 % rule)
    assert r0["axial_strain"] == 0.0 and r0["axial_stress"] == pytest.approx(s3, rel=0.01)
    for r in lab.rows:
        assert r["deviatoric_stress"] == r["axial_stress"] - s3
        assert r["volumetric_strain"] == r["axial_strain"] - r["lateral_strain"]
    assert max(r["deviatoric_stress"] for r in lab.rows) == res["peak_deviatoric_stress"]


BAD = [
    (["test.confining_stress=-1e6"], "test.confining_stress"),
    (['specimen.shape="disc"', "specimen.diameter=0.05"], "specimen.shape"),
    (['test.kind="ucs"', "test.confining_stress=1e6"], "test.confining_stress"),
    (['test.kind="ucs"', "test.confining_stress=0", "test.max_axial_strain=0.05"],
     "test.max_axial_strain"),
    (["test.max_axial_strain=0"], "test.max_axial_strain"),
    (["test.confining_stress=1e6", "tessellation.band_width=0.02",
      'tessellation.outer="rigid"'], "tessellation.outer"),
]


@pytest.mark.parametrize("sets, field", BAD, ids=[f for _, f in BAD])
def test_input_errors_name_the_field(sets, field):
    with pytest.raises(DfemInputError) as exc:
        build_test(load_scene(EX / "biaxial.toml", ["solver.threads=1", *sets]))
    assert exc.value.key == field


def test_resume_after_the_isotropic_stage_repeats_the_run(tmp_path):
    """A confined run resumed from a checkpoint of its axial stage gives the same rows: the
    platen's switch from servo to velocity (a model control) and the stage's zero are in
    the checkpoint."""
    import shutil

    from dfem.io.checkpoint import list_checkpoints

    sets = ['tessellation.kind="none"',
            'joints=[{kind="nonpersistent", y=0.05, angle=60, persistence=1.0, '
            'material="joint"}]',
            f"materials.joint.cohesion={C}", f"materials.joint.tensile_strength={C}",
            "mesh.zone_size=0.01", "test.confining_stress=1e6",
            "test.approach_velocity=0.005", "output.vtu_every=0",
            "output.history_every=100", "solver.threads=1"]
    scene = load_scene(EX / "biaxial.toml", sets)
    a, b = tmp_path / "a", tmp_path / "b"
    ra = run_test(build_test(scene), a, pictures=False, checkpoint_every=10_000)
    cks = list_checkpoints(a)
    assert cks
    (b / "checkpoints").mkdir(parents=True)
    shutil.copy(a / "history.csv", b / "history.csv")
    shutil.copy(cks[0], b / "checkpoints" / cks[0].name)
    rb = run_test(build_test(scene), b, pictures=False, resume=True)
    for k in ("peak_axial_stress", "axial_strain_at_peak", "cycles", "young_modulus",
              "isotropic_axial_strain", "isotropic_lateral_strain"):
        assert ra[k] == rb[k], k
    assert (a / "history.csv").read_bytes() == (b / "history.csv").read_bytes()


def test_a_dip_before_any_failure_does_not_stop_the_run():
    """Trigon blocks with Table 1's soft flaws, sigma_3 = 1 MPa: after the isotropic stage
    the deviator rises to 46 kPa and dips to 32 kPa while the axial wave settles, with no
    flaw failed. That is not a post-peak fall: the run goes on to its strain cap (it
    stopped there at 6,800 cycles, "peak" 1.046 MPa, and the rock's envelope read it)."""
    scene = load_scene(EX / "biaxial.toml", [
        'tessellation.kind="trigon"', "materials.flaw.normal_stiffness=40e9",
        "materials.flaw.shear_stiffness=20e9", 'materials.flaw.softening="linear"',
        "materials.flaw.fracture_energy_tension=30.25",
        "materials.flaw.fracture_energy_shear=302.5", "materials.flaw.cohesion=1006823.85",
        "materials.flaw.friction_angle=30.0", "materials.flaw.tensile_strength=1.0e6",
        "test.confining_stress=1e6", "test.max_axial_strain=4e-4", "output.vtu_every=0",
        "solver.threads=1"])
    res = run_scene(scene, None, progress=False, pictures=False)
    print(f"cycles {res['cycles']}, peak {res['peak_axial_stress'] / 1e6:.4f} MPa at "
          f"{res['axial_strain_at_peak']:.2e}, cracks {res['cracks']}")
    assert res["cracks"]["tension"] + res["cracks"]["shear"] == 0
    # ran on to the cap: the last row's strain at 4e-4 (one history row past it at most)
    assert res["axial_strain_at_peak"] > 3e-4
    assert not res["peak_reached"]
