"""A persistent frictional joint (k = 1, c = T = 0) slides at sigma_n tan(phi) without
overshoot, on specimens of different size, aspect ratio, block size, joint friction and
normal stress (docs/labtests.md, "A persistent joint does not overshoot").

Each row's shear stress is divided by the platen's *measured* normal stress of the same row,
so a servo lag cannot pass for a shear overshoot or hide one. The plateau is the mean of that
ratio over the last third of the shear displacement (every run goes at least twice as far as
the curve takes to reach it); the overshoot is the largest ratio before the plateau over the
plateau.
"""

import math
from pathlib import Path

import numpy as np
import pytest

from dfem.labtests.run import build_test, run_test
from dfem.scene import load_scene

ROOT = Path(__file__).resolve().parents[1]

#: the flaws are unbreakable and 10x Table 1's stiffness, so that the sweep measures the
#: joint and its contacts alone. With Table 1's flaws the 3 MPa, 35 degree specimen broke
#: 106 flaws, and the halves are so compliant (40 GPa/m flaws every 4-10 mm) that the
#: joint's loaded ends indent and the upper half slides down them: 2.1 % (the 80 x 40 mm
#: Table 1 case below) to 5.6 % (60 x 40 mm, 35 degrees, 3 MPa, unbreakable flaws) below
#: sigma_n tan(phi), measured; with 10x the stiffness the six cases are within 0.7 %
STIFF_HALVES = [
    "materials.flaw.cohesion=20e6",
    "materials.flaw.tensile_strength=20e6",
    "materials.flaw.normal_stiffness=400e9",
    "materials.flaw.shear_stiffness=200e9",
    # half the example's 0.04 m/s (still scaled with sqrt(sigma_n / 1 MPa)): stiff halves
    # reach the friction within 14-210 um, and at 0.04 m/s the 120 x 40 mm specimen then
    # overshot by 1.9 % at slip onset (0.15 % at 0.02 m/s), a loading-rate effect that a
    # 2,000-step ramp of the box velocity only halved; the snags this test is about do not
    # depend on the rate (the Table 1 case below: 3.62 % at 0.04 m/s, 3.68 % at 0.02 m/s)
    "test.shear_velocity=0.02",
]

#: (id, width, height, block size, joint friction [deg], normal stress [Pa], zone size,
#: shear displacement [m]); joint kn, ks 10x those of the example (400, 200 GPa/m) but for
#: the first (500, 250 GPa/m: the stiffness ratio of the Table 1 case below)
CASES = [
    ("80x40_b5_phi25_1.9MPa", 0.08, 0.04, 5e-3, 25.0, 1.9e6, 2e-3, 4.5e-4, 500e9, 250e9),
    ("100x50_b7_phi30_0.3MPa", 0.10, 0.05, 7e-3, 30.0, 0.3e6, 2.5e-3, 4.5e-4, 400e9, 200e9),
    ("60x40_b4_phi35_3MPa", 0.06, 0.04, 4e-3, 35.0, 3.0e6, 2e-3, 4.5e-4, 400e9, 200e9),
    ("120x40_b10_phi20_1MPa", 0.12, 0.04, 10e-3, 20.0, 1.0e6, 3e-3, 4.5e-4, 400e9, 200e9),
    ("80x60_b6_phi40_0.7MPa", 0.08, 0.06, 6e-3, 40.0, 0.7e6, 2.5e-3, 4.5e-4, 400e9, 200e9),
    ("100x30_b8_phi28_2.4MPa", 0.10, 0.03, 8e-3, 28.0, 2.4e6, 2.5e-3, 4.5e-4, 400e9, 200e9),
]


def _run(width, height, block, phi, sn, zone, dmax, kn, ks, extra=()):
    scene = load_scene(ROOT / "examples" / "direct_shear.toml", [
        f"specimen.width={width}",
        f"specimen.height={height}",
        f"tessellation.edge_length={block}",
        "joints.0.persistence=1.0",
        f"joints.0.y={height / 2}",
        f"materials.joint.friction_angle={phi}",
        f"materials.joint.normal_stiffness={kn}",
        f"materials.joint.shear_stiffness={ks}",
        f"test.normal_stress={sn}",
        f"test.max_shear_displacement={dmax}",
        f"mesh.zone_size={zone}",
        "output.vtu_every=0",
        "output.history_every=100",
        "solver.threads=1",
        *extra,
    ])
    lab = build_test(scene)
    res = run_test(lab, None, progress=False, pictures=False)
    tanphi = math.tan(math.radians(phi))
    d = np.array([r["shear_displacement"] for r in lab.rows])
    ratio = np.array([r["shear_stress"] / (r["normal_stress"] * tanphi) for r in lab.rows])
    late = d >= d[-1] * 2.0 / 3.0
    plateau = float(ratio[late].mean())
    return {
        "peak": res["peak_shear_stress"] / (sn * tanphi),
        "plateau": plateau,
        "overshoot": float(ratio[~late].max()) / plateau,
        "cracks": sum(res["cracks"].values()),
    }


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_persistent_joint_slides_at_its_friction_without_overshoot(case):
    """Measured (fixed kernel): peak 0.9937-1.0027 sigma_n tan(phi), plateau
    0.9929-0.9996, overshoot at most 1.0035. Before the corner exit kept to the face it
    slides on and joint half-edges kept the joint's material (docs/theory.md 10.4, "Snags
    at a persistent joint's ends"), four of the six failed: peaks 1.031, 1.031, 1.111
    and 1.033 (the first, second, fourth and sixth case)."""
    name, *args = case
    r = _run(*args, extra=STIFF_HALVES)
    print(f"{name}: peak {r['peak']:.4f}, plateau {r['plateau']:.4f}, "
          f"overshoot {r['overshoot']:.4f}")
    assert r["cracks"] == 0  # the joint alone: the halves stay intact
    # 2 %: the tolerance asked of a persistent frictional joint; the fixed kernel is within
    # 0.7 % on all six, the old one 3.1-11 % above on four
    assert r["peak"] == pytest.approx(1.0, abs=0.02)
    assert r["plateau"] == pytest.approx(1.0, abs=0.02)
    # 2 %: no overshoot before the plateau; measured at most 0.36 % (old kernel: up to 5.3 %)
    assert r["overshoot"] <= 1.02


def test_table1_specimen_overshoot_is_gone():
    """The 80 x 40 mm specimen with Table 1's flaws and the example's velocity, 5 mm blocks,
    a 25 degree joint at 50 / 25 GPa/m, 1.9 MPa: the shear stress overshot
    sigma_n tan(phi) by 3.6 % at 0.57 mm and then settled 1.0 % above it (the corners at
    the joint's ends and at the flaws that meet it caught the sliding half until the slip
    exceeded the contacts' elastic overlap, 40-100 um; the flaws' 37 degrees on joint
    half-edges at flaw junctions lifted the plateau). Measured now: peak 0.979, plateau
    0.978, overshoot 1.001."""
    r = _run(0.08, 0.04, 5e-3, 25.0, 1.9e6, 2e-3, 1e-3, 50e9, 25e9)
    print(f"Table 1 specimen: peak {r['peak']:.4f}, plateau {r['plateau']:.4f}, "
          f"overshoot {r['overshoot']:.4f}")
    # 2 %: as above; the old kernel gave 1.036 here, and 1.026 peak over plateau
    assert r["overshoot"] <= 1.02
    assert r["peak"] <= 1.02
    # 3 % below: these soft halves let the upper half slide down the indented ends of the
    # joint, which lowers the sliding stress by 2.1 % (measured; the same specimen with
    # 10x stiffer flaws and joint gives 0.997, the first case of the sweep above 0.999)
    assert r["peak"] >= 0.97


#: the k = 1 mechanism tests below run the recommended scene with mass scaling, which the
#: example no longer uses: the failures they guard (a lost contact's sides unloaded, 1.0505;
#: a node clamped on a sharp tip, 1.0239; the servo at gain 0.2, 1.0208) were read with it,
#: before their fixes. The same runs with solver.mass_scaling=false read 0.9999, 1.0028,
#: 1.0043 and 1.0005 at 3.5x the CPU (in one process); the example as users run it is
#: measured at k = 1 in docs/setups.md
MASS_SCALED = ["solver.mass_scaling=true"]


def _recommended_k1(sn, *extra):
    """The recommended set-up (Trigon, Eq. 7 flaws, softening) with a persistent 30 degree
    joint on a 60 x 30 mm specimen, sheared past the broad phase's rebuild at half the
    skin (about 0.9 mm): the largest row past 0.1 mm over sigma_n tan 30. With mass
    scaling (MASS_SCALED), as the failures these tests guard were measured."""
    scene = load_scene(ROOT / "examples" / "direct_shear_recommended.toml", [
        *MASS_SCALED, "joints.0.persistence=1.0", f"test.normal_stress={sn}",
        "output.vtu_every=0",
        "solver.threads=1", "test.max_shear_displacement=1.1e-3", "specimen.width=0.06",
        "specimen.height=0.03", "joints.0.y=0.015", "output.history_every=50", *extra])
    lab = build_test(scene)
    run_test(lab, None, progress=False, pictures=False)
    f = sn * math.tan(math.radians(30.0))
    return max(r["shear_stress"] for r in lab.rows if r["shear_displacement"] > 1e-4) / f


@pytest.mark.parametrize("sn", [0.3e6, 1.5e6])
def test_sides_of_a_lost_contact_stay_loaded(sn):
    """When a node slides off the corner of the block it rested on, the sides its contact
    carried pass to its contact on the next block at once (the broad phase's hand-over),
    so no part of the joint stands unloaded until a later rebuild returns it: measured
    1.0000 and 1.0040 sigma_n tan 30 at 0.3 and 1.5 MPa, where the contact that kept its
    sides read 1.0505 at 0.91 mm (0.3 MPa). A touching contact that gains a side no
    touching contact carried keeps its force (the default solver.contact_gain = "gradual"):
    about 20 junction nodes gain such sides at once near 0.92 mm. 2 %: the k = 1 bound of
    the fidelity acceptance."""
    r = _recommended_k1(sn)
    print(f"gradual gain, {sn / 1e6:g} MPa: {r:.4f}")
    assert r <= 1.02


def _paper_specimen_k1(sn, dmax, every):
    """The paper's 100 x 50 mm specimen, recommended set-up, sections 6-8 flaws (30 deg,
    T = 1.0 MPa), a persistent 30 degree joint at ``sn``, sheared to ``dmax``, a history
    row every ``every`` steps, with mass scaling (MASS_SCALED): the built test (its rows)
    and its result."""
    scene = load_scene(ROOT / "examples" / "direct_shear_recommended.toml", [
        *MASS_SCALED, "joints.0.persistence=1.0", f"test.normal_stress={sn}", "output.vtu_every=0",
        "solver.threads=1", f"test.max_shear_displacement={dmax}",
        "materials.flaw.friction_angle=30.0", "materials.flaw.tensile_strength=1.0e6",
        f"output.history_every={every}"])
    lab = build_test(scene)
    return lab, run_test(lab, None, progress=False, pictures=False)


def test_a_node_past_a_sharp_tip_does_not_hold_the_joint():
    """The paper's 100 x 50 mm specimen with the recommended set-up and the sections 6-8
    flaws, k = 1 at 1.5 MPa: near 1.6 mm a triangle whose 51 degree tip rests on the joint
    passes a lower node, which stayed clamped on the tip's flank, 57 um behind its line and
    116 um at 1.67 mm, and pushed the upper half back: 1.0239 sigma_n tan 30 there
    (benchmarks/k1_rebuilds.py --normal-stress 1.5e6 --window 1.59e-3,1.70e-3). Past a
    convex corner the point is outside the block once it is outside the other flank's line
    by more than the corner's rounding (kernels.contact_track.corner_gap). Measured
    1.0007. 2 %: the k = 1 bound of the fidelity acceptance."""
    lab, _ = _paper_specimen_k1(1.5e6, 1.75e-3, 50)
    f = 1.5e6 * math.tan(math.radians(30.0))
    r = max(r["shear_stress"] for r in lab.rows if r["shear_displacement"] > 1e-4) / f
    print(f"past the tip, 1.5 MPa: {r:.4f}")
    assert r <= 1.02


def test_keep_force_keeps_a_touching_contacts_force():
    """The offset that kernels.detection.keep_force gives a touching contact whose
    tributary length grows keeps its normal force kn |un| Lw and its shear force tau Lw;
    a contact that loses length, or an open one, is left alone."""
    from dfem.mechanics.kernels import contact_layout as lay
    from dfem.mechanics.kernels.detection import keep_force

    cs = np.zeros((3, lay.CS_SIZE))
    cs[:, lay.CS_TAU] = 2.0e5
    g = -26e-6  # pressed 26 um into the face
    keep_force(0, 0.4e-3, 1.0e-3, g, cs)  # gains 0.6 mm
    un = g + cs[0, lay.CS_OFF]
    # 1e-12 relative: the same force to rounding
    assert un * 1.0e-3 == pytest.approx(g * 0.4e-3, rel=1e-12)
    assert cs[0, lay.CS_TAU] * 1.0e-3 == pytest.approx(2.0e5 * 0.4e-3, rel=1e-12)
    keep_force(1, 1.0e-3, 0.4e-3, g, cs)  # loses length: the force drops with it
    keep_force(2, 0.4e-3, 1.0e-3, 5e-6, cs)  # open: nothing to keep
    assert cs[1, lay.CS_OFF] == cs[2, lay.CS_OFF] == 0.0
    assert cs[1, lay.CS_TAU] == cs[2, lay.CS_TAU] == 2.0e5


def test_the_platen_holds_the_normal_stress_through_slip_onset():
    """The paper's persistence specimen (100 x 50 mm) with the recommended set-up and the
    sections 6-8 flaws, k = 1 at 0.9 MPa. At slip onset the upper half bounces on the
    joint's springs; with the servo gain factor 0.2 the platen's normal stress swung
    -1.8 / +2.8 % about its target and the shear stress followed it to 1.0208 sigma_n tan 30
    at 0.06 mm (the paper run's +2.0 %). With the direct shear's gain factor 0.5
    (labtests.direct_shear.NORMAL_SERVO_GAIN): swing -0.3 / +0.6 %, peak 1.0021. The peak
    is read against the *target* normal stress, as the paper report reads it. Sheared to
    0.15 mm, past slip onset (0.05-0.09 mm): the same figures as to 0.4 mm, at either gain."""
    lab, res = _paper_specimen_k1(0.9e6, 0.15e-3, 20)
    peak = res["peak_shear_stress"] / (0.9e6 * math.tan(math.radians(30.0)))
    sn = np.array([r["normal_stress"] for r in lab.rows if r["shear_displacement"] > 3e-5])
    print(f"k = 1, 0.9 MPa: peak {peak:.4f}, normal stress {sn.min() / 0.9e6:.4f}.."
          f"{sn.max() / 0.9e6:.4f} of the target")
    # 2 %: the k = 1 bound of the fidelity acceptance (gain 0.2: 1.0208)
    assert peak <= 1.02
    # 1.5 %: half way between the swing measured at gain 0.5 (0.6 %) and at 0.2 (2.8 %)
    assert np.abs(sn / 0.9e6 - 1.0).max() <= 0.015
