"""`dfem calibrate` against an analytic answer, and its report when the target is out of reach.

The scene is the single plane of weakness of tests/test_ucs_single_plane.py (beta = 60
deg, phi = 30 deg), whose UCS is linear in the joint cohesion c:
UCS = 2 c / ((1 - tan(phi) cot(beta)) sin(2 beta)), so the cohesion that gives a target UCS
is known exactly.
"""

import json
import math
from pathlib import Path

import pytest

from dfem.cli import main
from dfem.scene import load_scene
from dfem.studies.calibrate import calibrate

ROOT = Path(__file__).resolve().parents[1]
BETA, PHI = 60.0, 30.0
SETS = [
    'tessellation.kind="none"',
    f'joints=[{{kind="nonpersistent", y=0.05, angle={BETA}, persistence=1.0, material="joint"}}]',
    "materials.joint.cohesion=0.5e6",
    f"materials.joint.friction_angle={PHI}",
    "materials.joint.tensile_strength=0.5e6",  # compressed at failure; see that test module
    "materials.joint.normal_stiffness=40e9",
    "materials.joint.shear_stiffness=20e9",
    "mesh.zone_size=0.01",
    "test.platen_velocity=0.005",
    "output.vtu_every=0",
    "output.history_every=20",
]
PARAM = "materials.joint.cohesion"


def cohesion_for(ucs: float) -> float:
    b, p = math.radians(BETA), math.radians(PHI)
    return ucs * (1.0 - math.tan(p) / math.tan(b)) * math.sin(2.0 * b) / 2.0


def test_calibrated_cohesion_matches_the_analytic_one(tmp_path):
    target = 2.0e6
    scene = load_scene(ROOT / "examples" / "ucs.toml", SETS)
    r = calibrate(scene, target, tmp_path, param=PARAM, workers=2, progress=False)
    assert r["converged"]
    # 1 %: the calibration tolerance (calibrate aims at 0.5 %)
    assert r["ucs"] == pytest.approx(target, rel=0.01)
    # 1.5 %: the template's UCS of this case is within 0.5 % of the formula at 0.005 m/s
    # (test_ucs_single_plane.py), plus the 0.5 % calibration tolerance, plus margin
    assert r["value"] == pytest.approx(cohesion_for(target), rel=0.015)
    saved = json.loads((tmp_path / "calibration.json").read_text())
    assert saved["value"] == r["value"] and len(saved["evaluations"]) >= 3
    assert (tmp_path / "calibration.png").stat().st_size > 0


def test_unreachable_target_is_reported_not_raised(tmp_path, capsys):
    """A target below every UCS the parameter reaches: calibration.json says so, exit 1."""
    args = ["calibrate", str(ROOT / "examples" / "ucs.toml"), "--target-ucs", "0.05e6",
            "--param", "materials.joint.friction_angle", "-o", str(tmp_path)]
    for s in SETS:
        args += ["--set", s]
    # the friction angle cannot take the UCS below the cohesion's share: with c = 0.5 MPa
    # the UCS stays above 1 MPa for any friction angle the bracket tries
    assert main(args) == 1
    saved = json.loads((tmp_path / "calibration.json").read_text())
    assert saved["converged"] is False and "not reached" in saved["error"]
    assert "not calibrated" in capsys.readouterr().err
