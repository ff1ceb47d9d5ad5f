"""`dfem run`: the run folder, result.json / history.csv contract, errors and exit codes."""

import csv
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EX = ROOT / "examples"

# a short direct shear run: consolidation plus 0.05 mm of shear, coarse blocks, keeps the
# test to a few seconds while exercising every stage of the template
SHORT = [
    "--set",
    "test.max_shear_displacement=5e-5",
    "--set",
    "tessellation.edge_length=0.012",
    "--set",
    "mesh.zone_size=0.006",
    "--set",
    "output.history_every=200",
    "--set",
    "output.vtu_every=0",
]


def dfem(*args):
    return subprocess.run(
        [sys.executable, "-m", "dfem.cli", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )


def test_direct_shear_run_folder(tmp_path):
    r = dfem("run", EX / "direct_shear.toml", "-o", tmp_path, "--quiet", *SHORT)
    assert r.returncode == 0, r.stderr
    res = json.loads((tmp_path / "result.json").read_text())
    for k in (
        "dfem_version",
        "title",
        "test",
        "blocks",
        "zones",
        "nodes",
        "contacts",
        "cycles",
        "time_step",
        "setup_time_s",
        "wall_time_s",
        "cracks",
        "energy_balance_error",
        "normal_stress",
        "peak_shear_stress",
        "shear_displacement_at_peak",
        "residual_shear_stress",
        "dilation_at_peak",
    ):
        assert k in res, k
    assert set(res["cracks"]) >= {"tension", "shear"}
    env = res["environment"]  # what the run ran on: libraries and machine
    assert set(env) == {"python", "platform", "cpu", "packages"}
    import numpy

    assert env["packages"]["numpy"] == numpy.__version__ and env["packages"]["gmsh"]
    with open(tmp_path / "history.csv") as fh:
        rows = list(csv.DictReader(fh))
    for k in (
        "step",
        "time",
        "shear_displacement",
        "shear_stress",
        "normal_stress",
        "normal_displacement",
        "platen_shear_stress",
        "cracks_tension",
        "cracks_shear",
        "kinetic_energy",
    ):
        assert k in rows[0], k
    # the servo held the normal stress through the shear stage (1 MPa target): 2 % covers
    # the servo's transient as shearing starts
    sn = [float(r["normal_stress"]) for r in rows[1:]]
    assert all(abs(s - 1e6) < 0.02e6 for s in sn), sn
    assert float(rows[-1]["shear_displacement"]) >= 5e-5


def test_brazilian_strength_from_peak_load(tmp_path):
    # 7 mm blocks (a coarser disc of ~9 blocks jams instead of splitting); a fast platen
    # keeps it short: this checks the template's bookkeeping, not quasi-static strength
    r = dfem(
        "run",
        EX / "brazilian.toml",
        "-o",
        tmp_path,
        "--quiet",
        "--set",
        "test.platen_velocity=0.1",
        "--set",
        "output.vtu_every=0",
        "--set",
        "output.history_every=500",
    )
    assert r.returncode == 0, r.stderr
    res = json.loads((tmp_path / "result.json").read_text())
    d, t = 0.05, 1.0
    assert res["tensile_strength"] == pytest.approx(
        2 * res["peak_load"] / (math.pi * d * t), rel=1e-12
    )  # the formula, to round-off
    assert res["peak_reached"] and res["tensile_strength"] > 0
    # the curve: tensile stress against diametral strain (platen displacement / D), whose
    # peak is the result's strength
    import csv

    rows = list(csv.DictReader(open(tmp_path / "history.csv")))
    strain = [float(r["diametral_strain"]) for r in rows]
    disp = [float(r["platen_displacement"]) for r in rows]
    assert strain == pytest.approx([x / d for x in disp], rel=1e-12, abs=1e-300)
    assert max(float(r["tensile_stress"]) for r in rows) == pytest.approx(
        res["tensile_strength"], rel=1e-12)
    assert (tmp_path / "stress_strain.png").stat().st_size > 0


BAD_RUN = [
    (["--set", 'test.kind="triaxial"'], "test.kind"),
    (["--set", "test.normal_stress=-1"], "test.normal_stress"),
    (["--set", "test.shear_velocity=0"], "test.shear_velocity"),
    (["--set", "solver.time_step_safety=1.5"], "solver.time_step_safety"),
    (["--set", 'solver.damping="heavy"'], "solver.damping"),
    (["--set", "materials.rock.young_modulus=0"], "materials.rock.young_modulus"),
    (["--set", "materials.joint.friction_angle=95"], "materials.joint.friction_angle"),
    (["--set", 'test.kind="none"'], "test.kind"),
    (["--set", 'specimen.shape="disc"', "--set", "specimen.diameter=0.05"], "specimen.shape"),
    (["--set", "output.history_every=0"], "output.history_every"),
    (["--set", "nonsense"], "--set"),
]


@pytest.mark.parametrize("extra,key", BAD_RUN)
def test_run_bad_input(tmp_path, extra, key):
    keep = tmp_path / "result.json"
    keep.write_text("{}")
    r = dfem("run", EX / "direct_shear.toml", "-o", tmp_path, *extra)
    assert r.returncode == 2, (r.returncode, r.stderr[-500:])
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and key in lines[0], r.stderr
    assert keep.read_text() == "{}"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["result.json"]


def test_picture_title_states_what_ran():
    """The pictures' title carries the normal stress, k and seed actually run: the example's
    title names 1 MPa and k = 0.5, which --set and envelopes change."""
    from dfem.labtests.run import picture_title
    from dfem.scene import load_scene

    ds = Path(__file__).resolve().parents[1] / "examples" / "direct_shear.toml"
    sc = load_scene(ds, ["test.normal_stress=3e5", "joints.0.persistence=0.7",
                         "tessellation.seed=4"])
    t = picture_title(sc)
    assert t.startswith(sc.title)
    assert "normal stress 0.3 MPa" in t and "k = 0.7" in t and "seed 4" in t


def test_brazilian_jam_warning_reads_the_split():
    """jam_warning: None for one peak with small dips; for a split (a fall below 0.9 of
    the running maximum) followed by a higher jammed peak, a text naming
    test.stop_post_peak with the split's stress and the fall."""
    import numpy as np

    from dfem.labtests.brazilian import jam_warning

    D, t = 0.05, 1.0
    strain = np.linspace(0, 0.06, 7)
    cracked = [False, False, True, True, True, True, True]
    clean = np.array([0.0, 10.0, 20.0, 19.5, 30.0, 20.0, 10.0]) * 1e3  # a 2.5 % dip
    assert jam_warning(clean, strain, cracked, 4, D, t) is None
    # a 50 % dip before any flaw failed is elastic ripple (the platen seating), not a split
    seating = np.array([0.0, 10.0, 5.0, 19.5, 30.0, 20.0, 10.0]) * 1e3
    assert jam_warning(seating, strain, [False, False, False] + cracked[3:], 4, D, t) is None
    jam = np.array([0.0, 20.0, 30.0, 22.5, 40.0, 60.0, 30.0]) * 1e3  # falls 25 %, rises
    text = jam_warning(jam, strain, cracked, 5, D, t)
    split = 2 * 30e3 / (math.pi * D * t) / 1e6
    assert text.startswith("test.stop_post_peak") and f"{split:.4g} MPa" in text
    assert "fell by 25 %" in text and "stop_post_peak = 0.9" in text


def test_brazilian_jam_warns_in_a_real_run(tmp_path, capsys):
    """Seed 6 of the example with the scene default stop_post_peak = 0.7 splits at
    0.717 MPa, falls by 24 % and jams to 1.593 MPa (docs/labtests.md, "Brazilian"): dfem run
    says so in one warning line and in result.json; with the example's 0.9 it stops at
    the split and does not warn."""
    from dfem.cli import main

    common = ["--quiet", "--set", "tessellation.seed=6", "--set", "output.vtu_every=0"]
    rc = main(["run", str(EX / "brazilian.toml"), "-o", str(tmp_path / "a"), *common,
               "--set", "test.stop_post_peak=0.7"])
    err = capsys.readouterr().err
    assert rc == 0, err
    lines = [ln for ln in err.splitlines() if ln.startswith("warning:")]
    assert len(lines) == 1 and "test.stop_post_peak" in lines[0] and "jammed" in lines[0]
    res = json.loads((tmp_path / "a" / "result.json").read_text())
    assert any("jammed" in w for w in res["warnings"])
    rc = main(["run", str(EX / "brazilian.toml"), "-o", str(tmp_path / "b"), *common])
    err = capsys.readouterr().err
    assert rc == 0 and "warning:" not in err, err
    res_b = json.loads((tmp_path / "b" / "result.json").read_text())
    # the split, read from the jammed run's warning, is the 0.9 run's strength
    assert f"{res_b['tensile_strength'] / 1e6:.4g} MPa" in lines[0]
    assert res["tensile_strength"] > 1.5 * res_b["tensile_strength"]
