"""The slope scene (test.kind = "slope"): input errors, the scene contract, the example
from the command line, the planar limit-equilibrium case through the scene."""

import csv
import json
from pathlib import Path

import pytest

from dfem.errors import DfemInputError
from dfem.labtests.limit_equilibrium import planar_factor_of_safety
from dfem.scene import load_scene, scene_fingerprint, scene_from_dict

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "slope.toml"


def _slope(**slope):
    return {"test": {"kind": "slope"}, "slope": slope,
            "tessellation": {"edge_length": 1.0}, "mesh": {"zone_size": 0.5}}


@pytest.mark.parametrize("angle", [0.0, -10.0, 90.0, 95.0])
def test_face_angle_outside_0_90_is_an_input_error(angle):
    with pytest.raises(DfemInputError) as e:
        scene_from_dict(_slope(face_angle=angle))
    assert e.value.key == "slope.face_angle"
    assert "between 0 and 90" in str(e.value)


def test_joint_set_that_leaves_no_rock_is_an_input_error():
    from dfem.labtests.slope import build

    d = _slope()
    d["joints"] = [{"kind": "set", "dip": 35.0, "spacing": 0.1}]  # < zone_size 0.5 m
    with pytest.raises(DfemInputError) as e:
        build(scene_from_dict(d))
    assert e.value.key == "joints.0.spacing"
    assert "no rock" in str(e.value)
    d["joints"] = [{"kind": "set", "dip": 35.0, "spacing": 1.0, "aperture": 1.0}]
    with pytest.raises(DfemInputError) as e:
        build(scene_from_dict(d))
    assert e.value.key == "joints.0.aperture"


def test_block_size_larger_than_the_slope_is_an_input_error():
    from dfem.labtests.slope import build

    d = _slope(height=10.0)
    d["tessellation"] = {"edge_length": 12.0}
    with pytest.raises(DfemInputError) as e:
        build(scene_from_dict(d))
    assert e.value.key == "tessellation.edge_length"
    assert "slope.height" in str(e.value)
    d = _slope(height=10.0, detail_width=2.0)
    d["tessellation"] = {"edge_length": 3.0}
    with pytest.raises(DfemInputError) as e:
        build(scene_from_dict(d))
    assert e.value.key == "tessellation.edge_length"
    assert "slope.detail_width" in str(e.value)


def test_lab_scale_zone_size_in_a_slope_is_an_input_error():
    from dfem.labtests.slope import build

    d = _slope()
    d["mesh"] = {"zone_size": 2.5e-3}
    with pytest.raises(DfemInputError) as e:
        build(scene_from_dict(d))
    assert e.value.key == "mesh.zone_size"


def test_checkpoints_are_an_input_error_for_a_slope(tmp_path, capsys):
    from dfem.cli import main

    out = tmp_path / "ck"
    assert main(["run", str(EXAMPLE), "-o", str(out), "--checkpoint-every", "100"]) == 2
    assert "--checkpoint-every" in capsys.readouterr().err
    assert not out.exists()  # nothing written


def test_slope_section_keys_are_checked():
    with pytest.raises(DfemInputError) as e:
        scene_from_dict(_slope(heigth=10.0))
    assert e.value.key == "slope.heigth" and "height" in str(e.value)
    with pytest.raises(DfemInputError) as e:
        scene_from_dict({"slope": {"height": 10.0}})  # a direct shear scene
    assert e.value.key == "slope"
    with pytest.raises(DfemInputError) as e:
        scene_from_dict(_slope(tension_factors=[1.0, 0.5, 0.7]))
    assert e.value.key == "slope.tension_factors"


def test_lab_scene_fingerprint_has_no_slope_entry():
    """A scene without [slope] hashes as before the section existed: its canonical JSON
    has no "slope" key (sweeps' --reuse keeps finding the finished runs)."""
    import hashlib

    s = load_scene(ROOT / "examples" / "direct_shear.toml")
    data = s.model_dump(mode="json")
    assert data.pop("slope") is None
    text = json.dumps(data, sort_keys=True, separators=(",", ":"))
    assert scene_fingerprint(s) == hashlib.sha256(text.encode()).hexdigest()


def test_planar_sliding_through_the_slope_scene(tmp_path):
    """The Hoek & Bray case as a slope scene (no flaws, one segment joint daylighting at
    2 m on the face): the scene's SRM within 3 % of limit equilibrium (the acceptance; the
    bisection's 1 % bracket contributes at most 0.5 %)."""
    from slope_fixtures import BETA, KEYS, PSI, YD, H, planar_slope

    from dfem.labtests.run import run_scene

    d = planar_slope(KEYS, 0.01)
    res = run_scene(scene_from_dict(d), tmp_path, progress=False, pictures=False)
    le = planar_factor_of_safety(height=H - YD, face_angle=BETA, dip=PSI, cohesion=0.0,
                                 friction_angle=38.0, unit_weight=2500 * 9.81)["F"]
    F = res["factor_of_safety"]
    print(f"slope scene planar: F_SRM {F:.4f} +- {res['factor_of_safety_tolerance']:.4f}, "
          f"LE {le:.4f}, error {F / le - 1:+.2%}")
    assert res["srm_converged"] and res["stop_reason"] == "srm_converged"
    assert F == pytest.approx(le, rel=0.03)
    assert res["mass_scaling"] is None  # off by default


def test_mass_scaled_planar_sliding_keeps_limit_equilibrium(tmp_path):
    """The same case mass-scaled (solver.mass_scaling, gravity on the real mass): the SRM
    still within 3 % of Hoek & Bray (the acceptance), and the result names the step and
    the mass ratios it ran with. With c = 0 F does not depend on the weight: this checks
    the trials' verdicts under the heavier nodes (measured: -0.22 %, as unscaled, with
    60 % mass added), not where gravity acts."""
    from slope_fixtures import BETA, KEYS, PSI, YD, H, planar_slope

    from dfem.labtests.run import run_scene

    d = planar_slope(KEYS, 0.01)
    d["solver"]["mass_scaling"] = True
    res = run_scene(scene_from_dict(d), tmp_path, progress=False, pictures=False)
    le = planar_factor_of_safety(height=H - YD, face_angle=BETA, dip=PSI, cohesion=0.0,
                                 friction_angle=38.0, unit_weight=2500 * 9.81)["F"]
    F = res["factor_of_safety"]
    ms = res["mass_scaling"]
    print(f"mass-scaled planar: F_SRM {F:.4f}, LE {le:.4f}, error {F / le - 1:+.2%}, "
          f"{ms}")
    assert res["srm_converged"]
    assert F == pytest.approx(le, rel=0.03)
    assert ms["dt"] == res["time_step"] and ms["mass_ratio_min"] >= 1.0


def test_example_runs_from_the_command_line(tmp_path):
    from dfem.cli import main

    out = tmp_path / "slope"
    # a 30 % bracket: trials at F = 1 (stable), 2, 1.5 and 1.25 (failed), 144,000 cycles;
    # the example's 4 % takes seven trials, 320,500 cycles. This checks the command, the
    # SRM's bookkeeping and the output files, which those four trials (a stable one, failed
    # ones by displacement and by max_trial_steps, two bisection steps) exercise; the SRM
    # against limit equilibrium is test_planar_sliding_through_the_slope_scene and
    # tests/test_slope_limit_equilibrium.py
    assert main(["run", str(EXAMPLE), "-o", str(out), "--quiet",
                 "--set", "slope.srm_tolerance=0.3"]) == 0
    res = json.loads((out / "result.json").read_text())
    assert res["test"] == "slope" and res["procedure"] == "srm"
    assert res["elastic_settled"]
    assert res["factor_of_safety"] is not None
    # the stated tolerance is met: half the bracket <= srm_tolerance / 2 x the stable F
    assert res["factor_of_safety_tolerance"] <= 0.5 * res["srm_tolerance"] * res["stable_factor"]
    assert res["stable_factor"] < res["factor_of_safety"] < res["failed_factor"]
    for k in ("trials", "failure_criterion", "monitored_points", "stop_reason"):
        assert k in res
    with open(out / "history.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert {"crest_ux", "face_uy", "toe_ux", "trial", "factor"} <= set(rows[0])
    steps = [int(r["step"]) for r in rows]
    assert steps == sorted(steps)  # the trials' clock goes on
    assert (out / "slope.png").stat().st_size > 0
    assert (out / "run.pvd").exists()
    assert len(list((out / "vtu").glob("zones_*.vtu"))) >= len(res["trials"])


def test_tension_degradation_reports_the_strength_at_failure(tmp_path):
    """The example slope, its flaws' tensile strength lowered from 1.0 to 0.1 of 50 kPa:
    stable at the first steps, failed at a later one (a wedge slides out of the lower
    face), the strength at failure that step's."""
    from dfem.labtests.run import run_scene

    s = load_scene(EXAMPLE, ["slope.procedure=tension_degradation",
                             "slope.max_trial_steps=60000"])
    factors = list(s.slope.tension_factors)
    res = run_scene(s, tmp_path, progress=False, pictures=False)
    steps = res["steps"]
    print("degradation:", [(r["tension_factor"], r["reason"], r["steps"]) for r in steps])
    assert [r["tension_factor"] for r in steps] == factors[:len(steps)]
    assert len(steps) >= 2 and steps[0]["stable"]
    assert all(r["stable"] for r in steps[:-1])
    assert res["tension_factor_at_failure"] is not None, "the slope did not fail by 0.1 T"
    assert not steps[-1]["stable"] and res["stop_reason"].startswith("failed_")
    assert res["last_stable_tension_factor"] > res["tension_factor_at_failure"]
    assert res["tensile_strength_at_failure"] == pytest.approx(
        res["tension_factor_at_failure"] * s.flaw.tensile_strength, rel=1e-12)
