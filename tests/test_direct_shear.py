"""Direct shear template physics: a persistent frictional joint slides at sigma_n tan(phi)."""

import functools
import math
import statistics
from pathlib import Path

import pytest

from dfem.labtests.run import run_scene
from dfem.scene import load_scene

ROOT = Path(__file__).resolve().parents[1]
#: coarse blocks and zones and sparse rows: the persistent-joint cases in seconds
COARSE = ["tessellation.edge_length=0.012", "mesh.zone_size=0.006", "output.history_every=200"]


def _persistent_joint_scene(sn: float, sets: list[str]):
    """The example scene with a persistent 30 degree joint (k = 1, c = T = 0) and 30 degree
    flaws at normal stress ``sn``, plus ``sets``; no VTU frames."""
    return load_scene(ROOT / "examples" / "direct_shear.toml", [
        "materials.flaw.friction_angle=30.0",
        "materials.flaw.tensile_strength=1.0e6",
        "materials.joint.friction_angle=30.0",
        "joints.0.persistence=1.0",
        f"test.normal_stress={sn}",
        "output.vtu_every=0",
        *sets,
    ])


@pytest.mark.parametrize("loading", ["platen", "tilting_platen", "traction"])
def test_persistent_joint_peak_is_friction(loading):
    """k = 1, c = T = 0, 30 degrees: peak and residual shear stress = sigma_n tan 30, with
    the normal stress held by the servo platen (kept from rotating or free to tilt) and as
    a dead traction on the top.

    Coarse blocks (12 mm) and 0.8 mm of shear keep it to seconds. Without damping relative
    to the imposed motion of the upper half, this peak measured 1.065 sigma_n tan 30 (local
    damping drag on the translating half); with it 0.998.
    """
    sn = 0.5e6
    scene = _persistent_joint_scene(sn, [
        "test.max_shear_displacement=8e-4",
        "tessellation.edge_length=0.012",
        "mesh.zone_size=0.006",
        "output.history_every=200",
        f'test.normal_loading="{loading}"',
    ])
    from dfem.labtests.run import build_test, run_test

    lab = build_test(scene)
    res = run_test(lab, None, progress=False, pictures=False)
    assert res["normal_loading"] == loading
    friction = sn * math.tan(math.radians(30.0))
    print(f"{loading}: peak {res['peak_shear_stress'] / friction:.4f}, residual "
          f"{res['residual_shear_stress'] / friction:.4f} sigma_n tan 30")
    # 3 %: the tolerance for the persistent-joint peak
    assert res["peak_shear_stress"] == pytest.approx(friction, rel=0.03)
    assert res["residual_shear_stress"] == pytest.approx(friction, rel=0.03)
    # the platen's share of the shear load: a history column only where there is a platen,
    # and never more than its Coulomb limit (the platen touches the specimen with the flaw
    # material's 30 degrees) over the platen's own normal force of the same row; the 1 %
    # is for the rigid body's inertia and damping in that force balance (measured largest
    # ratio 0.64 with the fixed platen, 0.60 tilting: the platen does not slide here)
    if loading == "traction":
        assert "platen_shear_stress" not in lab.rows[-1]
    else:
        share = [r["platen_shear_stress"] / (r["normal_stress"] * math.tan(math.radians(30.0)))
                 for r in lab.rows[1:]]
        assert max(share) < 1.01
        assert lab.rows[-1]["platen_shear_stress"] > 0.0


def test_persistent_joint_does_not_snag_at_block_junctions():
    """The example specimen (7 mm blocks, 2 mm zones) with k = 1 on Voronoi seed 3 at
    0.9 MPa: a Voronoi vertex lies on the joint there, and without the corner rules
    (docs/theory.md 10.4, "Snags at block junctions") a node of the lower half
    caught on the side face of an upper block, and the shear stress rose from 0.99 to
    1.156 sigma_n tan 30 between 0.4 and 0.85 mm (this test on the old kernel). Checked over
    the whole sliding stretch, not only at the peak, so a snag anywhere shows."""
    import numpy as np

    sn = 0.9e6
    scene = _persistent_joint_scene(sn, [
        "tessellation.seed=3", "test.max_shear_displacement=8.5e-4", "solver.threads=1"])
    from dfem.labtests.run import build_test, run_test

    lab = build_test(scene)
    run_test(lab, None, progress=False, pictures=False)
    d = np.array([r["shear_displacement"] for r in lab.rows])
    tau = np.array([r["shear_stress"] for r in lab.rows])
    ratio = tau[d > 0.3e-3] / (sn * math.tan(math.radians(30.0)))
    print(f"seed 3, 0.3-0.85 mm: {ratio.min():.4f}-{ratio.max():.4f} sigma_n tan 30")
    # 3 %: the tolerance for the persistent joint, here at every history row once
    # the joint slides (from 0.3 mm on; measured 0.98-1.00 with the corner rules)
    assert ratio.max() < 1.03 and ratio.min() > 0.97


def test_constant_normal_stiffness_follows_dilation(tmp_path):
    """test.normal_stiffness = k: the normal stress becomes sigma_n0 + k * dilation.

    An intact coarse specimen dilates as it shears; with k = 10 MPa/mm the normal stress
    has to rise well above its initial value, and the measured platen stress must track
    the moving target.
    """
    sn0, kcns = 0.5e6, 1.0e10
    scene = load_scene(
        ROOT / "examples" / "direct_shear.toml",
        [
            "joints.0.persistence=0.0",
            f"test.normal_stress={sn0}",
            f"test.normal_stiffness={kcns}",
            "test.max_shear_displacement=1.5e-3",
            "tessellation.edge_length=0.012",
            "mesh.zone_size=0.006",
            "solver.mass_scaling=true",
            "output.vtu_every=0",
            "output.history_every=200",
            # the constant 0.04 m/s this test was measured with (the example scales its
            # velocity with the normal stress)
            "test.shear_velocity_reference_stress=null",
        ],
    )
    res = run_scene(scene, tmp_path, progress=False, pictures=False)
    import csv

    rows = list(csv.DictReader(open(tmp_path / "history.csv")))
    dil = [float(r["normal_displacement"]) for r in rows]
    target = [sn0 + kcns * d for d in dil]
    assert target[-1] > 1.2 * sn0, f"the specimen hardly dilated ({dil[-1]:.2e} m): no CNS test"
    # the servo's tracking error over the second half of the shear, row by row
    half = len(rows) // 2
    err = [
        (float(r["normal_stress"]) - t) / t
        for r, t in zip(rows[half:], target[half:], strict=True)
    ]
    # 0.1 %: the target moves with the platen every step and the PI servo has no steady
    # lag, so both the median error and its signed mean (a lag would bias it) are small
    # (measured with the settled consolidation: median |error| 0.033 %, mean -0.024 %); a
    # target set once per history row needed 3 % here. The rows of the whole second half
    # are read, not the last row alone: a single row samples the servo's fluctuation about
    # the target, up to 0.95 % in single rows after a flaw breaks
    assert statistics.median(abs(e) for e in err) < 1e-3
    assert abs(statistics.fmean(err)) < 1e-3
    assert res["normal_stiffness"] == kcns
    assert res["consolidation_settled"] is True and not res["warnings"]


def test_unsettled_consolidation_warns(tmp_path, capsys, monkeypatch):
    """A consolidation that reaches its step cap before the platen settles still shears
    (the run ends and its history is readable), but says so: one `warning:` line naming
    test.normal_stress on stderr, the text in result.json's warnings and
    consolidation_settled false. The cap is cut to 400 steps, two chunks, where the rule
    cannot be met (it is first tried on the third chunk)."""
    import json

    import dfem.labtests.direct_shear as ds
    from dfem.cli import main

    monkeypatch.setattr(ds, "CONSOLIDATION_MAX_STEPS", 400)
    out = tmp_path / "o"
    rc = main(["run", str(ROOT / "examples" / "direct_shear.toml"), "-o", str(out), "--quiet",
               "--set", "tessellation.edge_length=0.012", "--set", "mesh.zone_size=0.006",
               "--set", "output.vtu_every=0", "--set", "test.max_shear_displacement=1e-4"])
    err = capsys.readouterr().err
    assert rc == 0, err
    warn = [ln for ln in err.splitlines() if ln.startswith("warning:")]
    assert len(warn) == 1 and "test.normal_stress" in warn[0], err
    assert "did not settle within 400 steps" in warn[0]
    res = json.loads((out / "result.json").read_text())
    assert res["consolidation_settled"] is False
    assert res["prepare_steps"] == 400
    assert any("did not settle" in w for w in res["warnings"])


def test_stress_scaled_shear_velocity():
    """test.shear_velocity_reference_stress = s_r: the box moves at v sqrt(s_n / s_r), or
    at v (s_n / s_r) ** p with test.shear_velocity_exponent = p; the stated loading
    velocity is that one, and the shear stage's cycles scale with 1 / v."""
    base = [
        "joints.0.persistence=0.0",
        "test.shear_velocity=0.04",
        "test.max_shear_displacement=1e-4",
        "tessellation.edge_length=0.012",
        "mesh.zone_size=0.006",
        "output.vtu_every=0",
        "output.history_every=100",
    ]
    runs = {}
    for name, extra in (("sqrt", ["test.shear_velocity_reference_stress=1e6"]),
                        ("linear", ["test.shear_velocity_reference_stress=1e6",
                                    "test.shear_velocity_exponent=1.0"]),
                        ("plain", ["test.shear_velocity_reference_stress=null"])):
        scene = load_scene(ROOT / "examples" / "direct_shear.toml",
                           base + ["test.normal_stress=0.25e6"] + extra)
        runs[name] = run_scene(scene, None, progress=False, pictures=False)
    # sqrt(0.25 / 1) = 0.5 and (0.25 / 1) ** 1 = 0.25: exact arithmetic on the scene's numbers
    assert runs["sqrt"]["loading_velocity"] == pytest.approx(0.02, rel=1e-12)
    assert runs["linear"]["loading_velocity"] == pytest.approx(0.01, rel=1e-12)
    assert runs["plain"]["loading_velocity"] == pytest.approx(0.04, rel=1e-12)
    shear_steps = {k: r["cycles"] - r["prepare_steps"] for k, r in runs.items()}
    # half (a quarter of) the velocity, twice (4x) the steps to the same displacement; 2 %:
    # the stop rule acts on whole history rows of 100 steps (about 1 % of the ~10^4 steps)
    assert shear_steps["sqrt"] == pytest.approx(2 * shear_steps["plain"], rel=0.02)
    assert shear_steps["linear"] == pytest.approx(4 * shear_steps["plain"], rel=0.02)


def test_set_null_removes_a_key_so_its_default_applies():
    """``--set KEY=null`` (a dict override None) removes the key the scene file gives: the
    direct shear example scales its velocity with the normal stress, and unsetting the
    reference stress gives the constant velocity at any normal stress."""
    from dfem.errors import DfemInputError
    from dfem.labtests.direct_shear import shear_velocity

    ex = ROOT / "examples" / "direct_shear.toml"
    scaled = load_scene(ex, ["test.normal_stress=0.25e6"])
    assert scaled.test.shear_velocity_reference_stress == 1.0e6
    # 0.04 x sqrt(0.25) = 0.02: exact arithmetic on the example's numbers
    assert shear_velocity(scaled.test) == pytest.approx(0.02, rel=1e-12)
    for over in (["test.normal_stress=0.25e6", "test.shear_velocity_reference_stress=null"],
                 {"test.normal_stress": 0.25e6, "test.shear_velocity_reference_stress": None}):
        plain = load_scene(ex, over)
        assert plain.test.shear_velocity_reference_stress is None
        assert shear_velocity(plain.test) == plain.test.shear_velocity == 0.04
    # a key with a non-None default gets that default back (the scene default 0.02 m/s)
    assert load_scene(ex, ["test.shear_velocity=null"]).test.shear_velocity == 0.02
    with pytest.raises(DfemInputError, match="joints.0"):
        load_scene(ex, ["joints.0=null"])


def test_tilting_platen_carries_no_moment():
    """The jointed example (k = 0.5) on coarse blocks: the platen kept from rotating takes
    up the overturning moment of the shear load, the tilting one turns instead and carries
    none. The moment is the platen's reaction torque per unit width at the end of 0.5 mm of
    shear, in N m/m."""
    from dfem.labtests.run import build_test, run_test

    moments, rotation = {}, {}
    for loading in ("platen", "tilting_platen"):
        scene = load_scene(ROOT / "examples" / "direct_shear.toml", [
            "tessellation.edge_length=0.012", "mesh.zone_size=0.006", "output.vtu_every=0",
            "output.history_every=200", "test.max_shear_displacement=5e-4",
            "solver.threads=1", f'test.normal_loading="{loading}"'])
        lab = build_test(scene)
        run_test(lab, None, progress=False, pictures=False)
        # base, four walls, platen: the platen is the last rigid body the box adds
        assert lab.model.body_count == 6
        p = 5
        moments[loading] = abs(float(lab.state.body_f[p, 2]))
        rotation[loading] = lab.rows[-1].get("platen_rotation")
    assert rotation["platen"] is None  # no rotation column for the fixed platen
    assert rotation["tilting_platen"] != 0.0
    # the fixed platen's reaction moment is a load-path quantity (measured 2,316 N m/m
    # here); the tilting one's is only what its angular inertia and damping leave
    # (measured 4.0 N m/m, 0.17 %), so 1 % separates the two with margin
    assert moments["platen"] > 500.0
    assert moments["tilting_platen"] < 0.01 * moments["platen"]


@pytest.mark.parametrize("sets", [[], ["tessellation.seed=3"]])
def test_every_outline_side_facing_a_box_wall_has_a_wall_contact(sets):
    """A node where flaws meet the specimen's outline has a coincident neighbour block at
    distance 0 that faces only its flaw side; the box wall beyond the outline must still
    take the outline side. When detection tried only the closest block (before the junction fix),
    such nodes (2 on the left face of seed 3, between the upper wall's contacts 1.9 mm
    apart) had no wall contact and could sink into the wall."""
    from dfem.labtests.direct_shear import outline_wall_sides
    from dfem.labtests.run import build_test

    scene = load_scene(ROOT / "examples" / "direct_shear.toml",
                       ["output.vtu_every=0", "solver.threads=1", *sets])
    total, bare = outline_wall_sides(build_test(scene))
    assert bare == []
    # the side faces' outline sides: measured 98 (seed 1) and 96 (seed 3); > 40 makes sure
    # the selection found the faces (a wrong face or gap test would give about 0)
    assert total > 40


def test_a_run_stops_at_the_row_that_confirms_its_peak():
    """No max_shear_displacement: a persistent frictional joint (k = 1, 30 degrees) slides
    on a plateau at sigma_n tan 30, and the run ends at the row at which the plateau rule
    confirmed the peak (dfem.labtests.peak), long before the 10 % of the width default."""
    sn = 0.5e6
    scene = _persistent_joint_scene(sn, [
        *COARSE,
    ])
    assert scene.test.max_shear_displacement is None
    from dfem.labtests.run import build_test, run_test

    lab = build_test(scene)
    res = run_test(lab, None, progress=False, pictures=False)
    assert res["peak_reached"] and res["peak_confirmed_by"] == "plateau"
    assert res["stop_reason"] == "residual_plateau"
    assert res["max_shear_displacement"] == pytest.approx(0.1 * scene.specimen.width)
    last = lab.rows[-1]["shear_displacement"]
    assert res["shear_displacement_at_confirmation"] == last
    # the plateau needs 1 mm of flat curve after the elastic rise (a few tenths of a mm)
    assert 1e-3 < last < 2e-3
    friction = sn * math.tan(math.radians(30.0))
    # 3 %: the tolerance of the persistent-joint tests above, same scene
    assert res["peak_shear_stress"] == pytest.approx(friction, rel=0.03)
    assert res["residual_plateau_shear_stress"] == pytest.approx(friction, rel=0.03)


@pytest.mark.parametrize("loading", ["platen", "traction"])
def test_rising_box_walls_follow_the_top(loading):
    """test.shear_box = "rising": the upper walls rise with the top (the platen, or the
    mean of the traction-loaded top edge) while a weak bridge breaks and the top dilates."""
    sn = 0.5e6
    scene = _persistent_joint_scene(sn, [
        "test.max_shear_displacement=8e-4",
        *COARSE,
        f'test.normal_loading="{loading}"',
        'test.shear_box="rising"',
        "joints.0.persistence=0.5",  # a bridge to break: the top rises by dilation
        "materials.flaw.cohesion=0.3e6",
        "materials.flaw.tensile_strength=0.3e6",
    ])
    from dfem.labtests.run import build_test, run_test

    lab = build_test(scene)
    res = run_test(lab, None, progress=False, pictures=False)
    assert res["shear_box"] == "rising"
    rows = lab.rows
    dil = rows[-1]["normal_displacement"]
    wall = lab.state.body_q[3, 1] - lab.stage["y_w0"]  # upper_left: the fourth body added
    moved = max(abs(r1["normal_displacement"] - r0["normal_displacement"])
                for r0, r1 in zip(rows[:-1], rows[1:], strict=True))
    assert abs(dil) > 5 * moved  # the top did move (a test that can fail)
    # the walls trail the top by at most its movement over one chunk (history row)
    assert abs(wall - dil) <= moved * (1 + 1e-9)


def test_rising_box_persistent_joint_peak_is_friction():
    """k = 1 in the rising box: peak = sigma_n tan 30 within the 3 % of the fixed walls."""
    sn = 0.5e6
    scene = _persistent_joint_scene(sn, [
        "test.max_shear_displacement=8e-4",
        *COARSE,
        'test.shear_box="rising"',
    ])
    res = run_scene(scene, None)
    friction = sn * math.tan(math.radians(30.0))
    # 3 %: the tolerance of test_persistent_joint_peak_is_friction, same scene
    assert res["peak_shear_stress"] == pytest.approx(friction, rel=0.03)


def test_every_strength_and_stiffness_doubled_doubles_the_peak():
    """Scale invariance: with c, T, sigma_n, E, kn and ks doubled (density kept), the
    quasi-static problem is the same with every stress doubled; with the box velocity
    times sqrt(2) (the time step shrinks by sqrt(2)) the explicit run is too, step for
    step, and the peak doubles. The 1 %: the consolidation ends at a 200-step chunk
    boundary picked by a threshold on the platen's settling, which round-off can move by a
    chunk (measured: 1,200 against 1,400 steps, peak ratio 2.0018)."""
    base = ["tessellation.edge_length=0.012", "mesh.zone_size=0.006",
            "output.history_every=200", "test.max_shear_displacement=6e-4",
            "joints.0.persistence=0.5", "output.vtu_every=0"]

    def scaled(f):
        return load_scene(ROOT / "examples" / "direct_shear.toml", base + [
            f"materials.flaw.cohesion={1.2e6 * f}", f"materials.flaw.tensile_strength={1.1e6 * f}",
            f"test.normal_stress={1e6 * f}", f"test.shear_velocity_reference_stress={1e6 * f}",
            f"materials.rock.young_modulus={4.5e9 * f}",
            f"materials.flaw.normal_stiffness={40e9 * f}",
            f"materials.flaw.shear_stiffness={20e9 * f}",
            f"materials.joint.normal_stiffness={40e9 * f}",
            f"materials.joint.shear_stiffness={20e9 * f}",
            f"test.shear_velocity={0.04 * math.sqrt(f)}"])

    a, b = run_scene(scaled(1.0), None), run_scene(scaled(2.0), None)
    assert a["cracks"]["tension"] + a["cracks"]["shear"] > 0  # the bridge did break
    assert b["peak_shear_stress"] / a["peak_shear_stress"] == pytest.approx(2.0, rel=0.01)
    # displacements do not scale: the peak at the same shear, within the shift of the
    # history rows that a chunk more of consolidation makes (5 %: a few rows)
    assert b["shear_displacement_at_peak"] == pytest.approx(a["shear_displacement_at_peak"],
                                                            rel=0.05)


def test_recommended_trigon_example_peaks_without_climbing():
    """examples/direct_shear_trigon.toml (coarsened to 12 mm blocks for the suite): the run
    stops at a confirmed post-peak drop within the 3 mm that docs/setups.md ("Which
    set-up peaks") states for Trigon blocks, with under 0.5 mm of dilation at the
    peak (the full-size runs there: at most 0.44 mm), and the bridge breaks."""
    scene = load_scene(ROOT / "examples" / "direct_shear_trigon.toml", [
        "tessellation.edge_length=0.012", "mesh.zone_size=0.006", "output.vtu_every=0",
        "output.history_every=200"])
    assert scene.tessellation.kind == "trigon"
    res = run_scene(scene, None)
    assert res["stop_reason"] == "post_peak_drop" and res["peak_reached"]
    assert res["shear_displacement_at_peak"] < 3e-3
    assert res["dilation_at_peak"] < 0.5e-3
    assert res["cracks"]["tension"] + res["cracks"]["shear"] > 0


def _trigon_intact(extra, f_strength, f_stiffness):
    """The recommended example, intact, 12 mm triangles, with c, T and sigma_n times
    ``f_strength`` and E, kn and ks times ``f_stiffness`` (the box velocity kept)."""
    c, f, k = 1.44584e6, f_strength, f_stiffness
    return load_scene(ROOT / "examples" / "direct_shear_trigon.toml", [
        "output.vtu_every=0", "joints.0.persistence=0", *COARSE, *extra,
        f"materials.flaw.cohesion={c * f}", f"materials.flaw.tensile_strength={1.1e6 * f}",
        f"test.normal_stress={1e6 * f}", f"test.shear_velocity_reference_stress={1e6 * f}",
        f"materials.rock.young_modulus={4.5e9 * k}",
        f"materials.flaw.normal_stiffness={40e9 * k}",
        f"materials.flaw.shear_stiffness={20e9 * k}",
        f"materials.joint.normal_stiffness={40e9 * k}",
        f"materials.joint.shear_stiffness={20e9 * k}"])


SPECIMENS = {
    "100x50_seed1": (),
    "80x40_seed2": ("tessellation.seed=2", "specimen.width=0.08", "specimen.height=0.04",
                    "joints.0.y=0.02"),
}


@functools.cache
def _trigon_peak(name, f_strength, f_stiffness):
    r = run_scene(_trigon_intact(list(SPECIMENS[name]), f_strength, f_stiffness), None)
    assert r["peak_reached"]
    return r["peak_shear_stress"]


@pytest.mark.parametrize("name", list(SPECIMENS))
def test_trigon_peak_doubles_with_strengths_and_stiffnesses(name):
    """Trigon blocks at Table 1's stiffness, intact: with every strength and stiffness
    doubled (the velocity kept, so only the loading rate differs) the peak doubles within
    2 %, the bound the fidelity acceptance asks for (measured 2.0007 on the 100 x 50 mm
    specimen, 2.0001 on the 80 x 40 mm one, 2.005 and 2.011 on seeds 3 and 4 of it)."""
    ratio = _trigon_peak(name, 2, 2) / _trigon_peak(name, 1, 1)
    assert ratio == pytest.approx(2, rel=0.02)


@pytest.mark.parametrize("name", list(SPECIMENS))
def test_trigon_peak_follows_the_strengths(name):
    """Trigon blocks at Table 1's stiffness, intact: with the strengths doubled and the
    stiffnesses kept the peak doubles within 5 %, the bound the fidelity acceptance asks
    for (measured 1.964 on the 100 x 50 mm specimen, 1.926 on the 80 x 40 mm one, 2.038 and
    1.939 on seeds 3 and 4 of it; 10 mm Voronoi blocks on the 100 x 50 mm specimen give
    1.64, their peak set by interlocking late in the run)."""
    ratio = _trigon_peak(name, 2, 1) / _trigon_peak(name, 1, 1)
    assert ratio == pytest.approx(2, rel=0.05)
