"""The biaxial envelope (dfem biaxial-envelope): the Mohr-Coulomb fit, the files, the CLI.

On the single plane of weakness at beta = 45 + phi/2 = 60 deg (phi = 30 deg), Jaeger's
formula is the plane's own Mohr-Coulomb criterion in principal stresses,
sigma_1 = 2 c sqrt(q) + q sigma_3 with q = 3: the envelope must give back the joint's
c = 0.5 MPa and phi = 30 deg.
"""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dfem.errors import DfemInputError
from dfem.scene import load_scene
from dfem.studies.biaxial_envelope import (
    biaxial_envelope,
    mohr_coulomb_fit,
    parse_confining,
    shear_strength,
)

ROOT = Path(__file__).resolve().parents[1]
EX = ROOT / "examples"
C, PHI = 0.5e6, 30.0
PLANE = [
    'tessellation.kind="none"',
    'joints=[{kind="nonpersistent", y=0.05, angle=60, persistence=1.0, material="joint"}]',
    f"materials.joint.cohesion={C}",
    f"materials.joint.friction_angle={PHI}",
    f"materials.joint.tensile_strength={C}",  # as tests/test_biaxial.py: T does not enter
    "mesh.zone_size=0.01",
    "test.approach_velocity=0.005",
    "output.vtu_every=0",
    "output.history_every=20",
]


def test_fit_recovers_a_known_line():
    q = (1 + math.sin(math.radians(35.0))) / (1 - math.sin(math.radians(35.0)))
    s3 = np.array([0.0, 1e6, 2e6, 3e6])
    fit = mohr_coulomb_fit(s3, 2e6 * 2 * math.sqrt(q) + q * s3)  # c = 2 MPa, phi = 35
    assert fit["friction_angle"] == pytest.approx(35.0, rel=1e-12)
    assert fit["cohesion"] == pytest.approx(2e6, rel=1e-12)
    assert fit["valid"] and fit["r_squared"] == pytest.approx(1.0)
    assert shear_strength(fit, 1e6) == pytest.approx(2e6 + math.tan(math.radians(35)) * 1e6)
    assert np.allclose(shear_strength(fit, [0.0, 1e6]),
                       [2e6, 2e6 + math.tan(math.radians(35)) * 1e6])
    # a peak that does not grow with the confinement has no friction angle
    flat = mohr_coulomb_fit([0.0, 1e6], [3e6, 3e6])
    assert not flat["valid"] and math.isnan(flat["friction_angle"])
    with pytest.raises(DfemInputError):
        shear_strength(flat, 1e6)


def test_envelope_of_a_single_plane_gives_its_coulomb_parameters(tmp_path):
    scene = load_scene(EX / "biaxial.toml", PLANE)
    res = biaxial_envelope(scene, [0.0, 0.5e6, 1e6, 2e6], tmp_path, workers=1,
                           progress=False)
    f = res["fit"]
    # each peak is within 0.4 % of Jaeger's (tests/test_biaxial.py); a line through four
    # such points: 1 % on c and 0.3 deg on phi (measured: see docs/verification.md)
    assert f["cohesion"] == pytest.approx(C, rel=0.01)
    assert f["friction_angle"] == pytest.approx(PHI, abs=0.3)
    assert f["q"] == pytest.approx(3.0, rel=0.01)
    assert f["points"] == 4 and res["mean"]["runs"] == [1, 1, 1, 1]
    assert (tmp_path / "biaxial_envelope.png").stat().st_size > 0
    js = json.loads((tmp_path / "biaxial_envelope.json").read_text())
    assert js["fit"]["cohesion"] == f["cohesion"]
    lines = (tmp_path / "biaxial_envelope.csv").read_text().splitlines()
    assert len(lines) == 5 and lines[0].startswith("confining_stress,seed,peak_axial_stress")
    # sigma_3 = 0 is the UCS
    assert res["rows"][0]["confining_stress"] == 0.0


@pytest.mark.parametrize("text", ["", "a,b", "-1e6,0", "1e6", "1e6,1e6", "nan,0"])
def test_confining_stress_errors(text):
    with pytest.raises(DfemInputError) as exc:
        parse_confining(text)
    assert exc.value.key == "--confining-stress"


def dfem(*args):
    return subprocess.run([sys.executable, "-m", "dfem.cli", *map(str, args)],
                          capture_output=True, text=True, cwd=ROOT)


@pytest.mark.parametrize("extra, field", [
    (["--confining-stress", "0,-1"], "--confining-stress"),
    (["--seeds", "0"], "--seeds"),
    (["--brazilian", str(EX / "ucs.toml")], "--brazilian"),
    (["--brazilian", "no_such_scene.toml"], "--brazilian"),
    (["--set", 'test.kind="direct_shear"'], "test.kind"),
])
def test_cli_input_errors(tmp_path, extra, field):
    r = dfem("biaxial-envelope", EX / "biaxial.toml", "-o", tmp_path / "o", *extra)
    assert r.returncode == 2, r.stderr
    assert r.stderr.startswith("error:") and field in r.stderr
    assert "Traceback" not in r.stderr
    assert not (tmp_path / "o").exists()


def test_cli_with_brazilian(tmp_path):
    sets = sum((["--set", s] for s in PLANE), [])
    r = dfem("biaxial-envelope", EX / "biaxial.toml", "-o", tmp_path, "--workers", "1",
             "--confining-stress", "0,1e6", "--brazilian", EX / "brazilian.toml", *sets)
    assert r.returncode == 0, r.stderr
    assert "Mohr-Coulomb: c =" in r.stdout and "Brazilian tensile strength" in r.stdout
    js = json.loads((tmp_path / "biaxial_envelope.json").read_text())
    assert js["brazilian"]["tensile_strength_mean"] > 0
    # the disc ran with the envelope scene's materials: its fingerprint is that scene's
    from dfem.scene import scene_fingerprint

    b = json.loads((tmp_path / "brazilian_seed_1" / "result.json").read_text())
    rock = load_scene(EX / "biaxial.toml", PLANE).model_dump(mode="python")["materials"]
    own = load_scene(EX / "brazilian.toml", {"materials": rock, "solver.threads": 1})
    assert b["test"] == "brazilian" and b["scene_sha256"] == scene_fingerprint(own)
