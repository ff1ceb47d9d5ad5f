"""Bad input everywhere a user reaches it: one clear error, exit 2, no traceback; guards.

Kinds of bad input tried in the suite: tests/test_cli_mesh.py (12 in BAD + bad TOML + missing
file = 14), tests/test_run_cli.py (11 in BAD_RUN), this file (BAD_CLI: 24, API: 4, gmsh
files: 4, data-only scenes: 3) and the fuzz tests (random bytes, random values).
"""

import math
import pickle
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from dfem.errors import DfemInputError

ROOT = Path(__file__).resolve().parents[1]
EX = ROOT / "examples"
DS = EX / "direct_shear.toml"

SHORT = ["--set", "test.max_shear_displacement=5e-5", "--set", "tessellation.edge_length=0.012",
         "--set", "mesh.zone_size=0.006", "--set", "output.history_every=200",
         "--set", "output.vtu_every=0", "--set", "solver.threads=1"]


def dfem(*args, **kw):
    return subprocess.run([sys.executable, "-m", "dfem.cli", *map(str, args)],
                          capture_output=True, text=True, cwd=ROOT, **kw)


# (command arguments after the scene, text the one error line must contain)
BAD_CLI = [
    (["--set", "test.normal_stres=1"], "did you mean 'normal_stress'"),
    (["--set", "tesselation.seed=1"], "did you mean 'tessellation'"),
    (["--set", "solver.thread=2"], "did you mean 'threads'"),
    (["--set", "foo.bar=1"], "foo"),
    (["--set", "joints.5.y=0.1"], "joints.5"),
    (["--set", "materials.flaw.cohesion=nan"], "materials.flaw.cohesion"),
    (["--set", "materials.flaw.cohesion=inf"], "materials.flaw.cohesion"),
    (["--set", 'materials.flaw.normal_stiffness="autox"'], "materials.flaw.normal_stiffness"),
    (["--set", "solver.threads=-1"], "solver.threads"),
    (["--set", "tessellation.seed=1.5"], "tessellation.seed"),
    (["--set", 'tessellation.kind="hex"'], "tessellation.kind"),
    (["--set", "specimen.width=[1,2]"], "specimen.width"),
    (["--set", "materials.rock.poisson_ratio=0.5"], "materials.rock.poisson_ratio"),
    (["--set", "test.stop_post_peak=1"], "test.stop_post_peak"),
    (["--set", 'joints.0.material="nosuch"'], "joints.0.material"),
    (["--set", 'joints.0.bridge_material="rock"'], "joints.0.bridge_material"),
    (["--set", "output.vtu_every=-1"], "output.vtu_every"),
    (["--set", "specimen.thickness=0"], "specimen.thickness"),
    (["--set", 'joints.0.kind="curve"'], "joints.0.kind"),
    (["--set", "joints.0.aperture=-1"], "joints.0.aperture"),
    (["--set", "mesh.zone_size=1e-6"], "mesh.zone_size"),  # was a hang (10^10 zones)
    (["--set", "mesh=3"], "mesh"),
    (["--set", 'test.normal_loading="weights"'], "test.normal_loading"),
    (["--set", 'test.normal_loading="traction"', "--set", "test.normal_stiffness=1e10"],
     "test.normal_loading"),
    # a traction needs deformable blocks along the top; rigid outer blocks leave none
    (["--set", 'test.normal_loading="traction"', "--set", "tessellation.band_width=0.01",
      "--set", 'tessellation.outer="rigid"'], "test.normal_loading"),
    (["--set", "test.shear_velocity_reference_stress=-1e6"],
     "test.shear_velocity_reference_stress"),
    # the stress-scaled velocity needs a normal stress to scale with
    (["--set", "test.shear_velocity_reference_stress=1e6", "--set", "test.normal_stress=0"],
     "test.normal_stress"),
    (["--set", "test.shear_velocity_reference_stress=1e6", "--set",
      "test.shear_velocity_exponent=0"], "test.shear_velocity_exponent"),
    (["--set", "test.shear_velocity_reference_stress=1e6", "--set",
      "test.shear_velocity_exponent=3"], "test.shear_velocity_exponent"),
    (["--checkpoint-every", "-5"], "--checkpoint-every"),
    (["--checkpoint-every", "x"], "--checkpoint-every"),
    (["--resume"], "--resume"),  # no checkpoint in the folder
]


@pytest.mark.parametrize("extra,text", BAD_CLI)
def test_cli_bad_input_one_error_line(tmp_path, capsys, extra, text):
    """In process (the same main() as the `dfem` script; subprocess cases elsewhere): an
    uncaught exception would fail the test just as a traceback would."""
    from dfem.cli import main

    out = tmp_path / "o"
    out.mkdir()
    (out / "result.json").write_text("{}")
    try:
        rc = main(["run", str(DS), "-o", str(out), *extra])
    except SystemExit as exc:  # argparse
        rc = exc.code
    err = capsys.readouterr().err
    assert rc == 2, (rc, err[-800:])
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:"), err
    assert text in lines[0] and "Traceback" not in err
    assert sorted(p.name for p in out.iterdir()) == ["result.json"]  # nothing overwritten


def test_cli_usage_errors_one_line(tmp_path):
    for args in (["bogus"], ["run", DS], ["run", DS, "-o", tmp_path, "--no-such-flag"]):
        r = dfem(*args)
        lines = r.stderr.strip().splitlines()
        assert r.returncode == 2 and len(lines) == 1 and lines[0].startswith("error:"), r.stderr


def test_resume_with_other_scene_names_the_key(tmp_path):
    out = tmp_path / "o"
    r = dfem("run", DS, "-o", out, "--quiet", *SHORT, "--set", "test.max_shear_displacement=2e-4",
             "--checkpoint-every", "1000")
    assert r.returncode == 0, r.stderr
    r = dfem("run", DS, "-o", out, *SHORT, "--set", "test.max_shear_displacement=2e-4",
             "--set", "test.normal_stress=2e6", "--resume")
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and "test.normal_stress" in lines[0], r.stderr


def test_api_errors_are_value_errors():
    from dfem.mechanics.builder import ModelBuilder
    from dfem.mechanics.solver import Solver
    from dfem.scene import load_scene, scene_from_dict

    with pytest.raises(ValueError, match="scene"):
        scene_from_dict([1, 2])
    with pytest.raises(ValueError, match="tessellation.iterations"):
        load_scene(DS, {"tessellation.iterations": -3})
    with pytest.raises(ValueError, match="solver.damping"):
        b = ModelBuilder()
        from dfem.labtests.base import rect

        b.add_rigid(rect(0, 0, 1, 1), density=1.0)
        Solver(b.finalize(), damping="heavy", dt=1e-3)
    from dfem.labtests.run import run_test

    with pytest.raises(ValueError, match="--checkpoint-every"):
        run_test(None, None, checkpoint_every=-1)


# ------------------------------------------------------------------ user gmsh files
def _write_msh(path, points, tris, tags, names=None):
    import meshio

    tags = np.asarray(tags)
    m = meshio.Mesh(np.column_stack([points, np.zeros(len(points))]),
                    [("triangle", np.asarray(tris))],
                    cell_data={"gmsh:physical": [tags], "gmsh:geometrical": [tags]},
                    field_data=names or {f"block{t}": np.array([t, 2]) for t in np.unique(tags)})
    meshio.write(str(path), m, file_format="gmsh22", binary=False)


SQ = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)


@pytest.mark.parametrize("case,text", [
    ("inverted", "inverted triangles"),
    ("overlap", "overlap"),
    ("degenerate", "degenerate"),
    ("no_physical", "physical"),
])
def test_user_gmsh_file_errors(tmp_path, case, text):
    from dfem.io.meshfiles import read_gmsh_blocks

    p = tmp_path / "u.msh"
    if case == "inverted":  # one triangle of the block folded over (clockwise among CCW)
        pts = np.vstack([SQ, [[0.5, 0.5]]])
        _write_msh(p, pts, [[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 4, 0]], [1, 1, 1, 1])
    elif case == "overlap":  # two blocks covering the same square
        pts = np.vstack([SQ, SQ + [0.5, 0.0]])
        _write_msh(p, pts, [[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]], [1, 1, 2, 2])
    elif case == "degenerate":
        pts = np.array([[0, 0], [1, 0], [2, 0], [0, 1]], float)
        _write_msh(p, pts, [[0, 1, 2], [0, 1, 3]], [1, 1])
    else:
        import meshio

        meshio.write(str(p), meshio.Mesh(np.column_stack([SQ, np.zeros(4)]),
                                         [("triangle", np.array([[0, 1, 2], [0, 2, 3]]))]),
                     file_format="gmsh22", binary=False)
    with pytest.raises(DfemInputError, match=text) as e:
        read_gmsh_blocks(p)
    assert "mesh file" in str(e.value)


def test_user_gmsh_clockwise_block_is_reoriented(tmp_path):
    from dfem.io.meshfiles import read_gmsh_blocks

    p = tmp_path / "cw.msh"
    _write_msh(p, SQ, [[0, 2, 1], [0, 3, 2]], [1, 1])  # the whole block clockwise: fine
    assert read_gmsh_blocks(p).block_count == 1


# ------------------------------------------------------------------ data only
def test_scene_is_data_only(tmp_path):
    """Code-looking strings stay strings or are rejected; nothing runs, nothing unpickles."""
    from dfem.scene import load_scene

    flag = tmp_path / "pwned"
    text = DS.read_text().replace(
        'title = "Direct shear, k = 0.5, closed joints, 1 MPa"',
        f'title = "__import__(\'os\').system(\'touch {flag}\')"')
    s = tmp_path / "s.toml"
    s.write_text(text)
    sc = load_scene(s)
    assert sc.title.startswith("__import__") and not flag.exists()  # a title, nothing more
    with pytest.raises(DfemInputError, match="test.normal_stress"):
        load_scene(s, [f"test.normal_stress=\"__import__('os').system('touch {flag}')\""])
    assert not flag.exists()

    class Boom:
        def __reduce__(self):
            return (Path(flag).touch, ())

    pk = tmp_path / "p.toml"
    pk.write_bytes(pickle.dumps(Boom()))
    r = dfem("mesh", pk, "-o", tmp_path / "o")
    assert r.returncode == 2 and r.stderr.startswith("error: scene"), r.stderr
    assert not flag.exists()
    # a pickle payload hidden in a string value is just an (invalid) string
    with pytest.raises(DfemInputError, match="materials.flaw.cohesion"):
        load_scene(DS, {"materials.flaw.cohesion": pickle.dumps(Boom()).hex()})
    assert not flag.exists()


# ------------------------------------------------------------------ guards
def test_instability_through_dfem_run_exit_1(tmp_path):
    """A time step 3x too large (patched in, no scene key allows it) goes unstable: exit 1,
    a message naming step, block and what to change, the history so far readable."""
    out = tmp_path / "o"
    code = (
        "import sys, dfem.mechanics.solver as s\n"
        "orig = s.Solver._update_time_step\n"
        "def bad(self):\n"
        "    orig(self); self.dt *= 3.0\n"
        "s.Solver._update_time_step = bad\n"
        "from dfem.cli import main\n"
        f"sys.exit(main(['run', {str(DS)!r}, '-o', {str(out)!r}, '--quiet', *{SHORT!r}]))\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT,
                       timeout=300)
    assert r.returncode == 1, r.stderr[-2000:]
    assert "Traceback" not in r.stderr
    for word in ("unstable run at step", "block", "time_step_safety", str(out)):
        assert word in r.stderr, r.stderr
    # the example runs with mass scaling: the message compares dt with the step of the
    # scaled masses, not with the (much smaller) unscaled one
    assert "critical step with the scaled masses" in r.stderr, r.stderr
    from dfem.io.history import read_history_csv

    h = read_history_csv(out / "history.csv")
    assert "step" in h  # the file is there and parses (rows up to the failure, maybe none)
    step = int(r.stderr.split("unstable run at step ")[1].split()[0])
    assert step < 2000  # caught within a few steps of going unstable, not at the end


def test_parameter_warnings(tmp_path):
    """Each known slow/inaccurate choice gives a warning; the plain example gives none."""
    from dfem.labtests.run import build_test
    from dfem.mechanics.guards import DfemWarning, scene_warnings
    from dfem.scene import load_scene

    base = ["tessellation.edge_length=0.012", "mesh.zone_size=0.006", "solver.threads=1"]
    with warnings.catch_warnings():
        warnings.simplefilter("error", DfemWarning)
        lab = build_test(load_scene(DS, base))  # no warning may fire on the example
    assert lab.info["warnings"] == []
    from dfem.meshing.scene_mesh import mesh_scene

    sc = load_scene(DS, [*base, "materials.flaw.normal_stiffness=1e14",
                         "test.shear_velocity=1.0"])
    w = scene_warnings(sc, mesh_scene(sc))
    assert any("materials.flaw.normal_stiffness" in m and "Eq. (7)" in m for m in w), w
    assert any("test.shear_velocity" in m and "P-wave" in m for m in w), w
    sc = load_scene(DS, ["tessellation.edge_length=0.012", "mesh.zone_size=0.0004"])
    w = scene_warnings(sc, mesh_scene(sc))  # 0.4 mm zones in 12 mm blocks: < 1/20
    assert any("zone altitude" in m for m in w), w
    sc = load_scene(DS, [*base, "tessellation.iterations=100"])
    w = scene_warnings(sc, mesh_scene(sc))  # Lloyd-converged honeycomb
    assert any("tessellation.iterations = 100" in m for m in w), w
    # local damping with mass scaling: the limit is 1.15 / sqrt(1 + alpha), 0.857 for 0.8
    # and 0.909 for the example's 0.6, so 0.9 warns with 0.8 and not with 0.6, 0.95 with
    # both; the example's 0.8 (checked above: no warning) is below either
    def damping_warned(safety, alpha):
        sc = load_scene(DS, [*base, f"solver.time_step_safety={safety}",
                             f"solver.damping_coefficient={alpha}"])
        return any(f"solver.time_step_safety = {safety:g}" in m and "local damping" in m
                   for m in scene_warnings(sc, mesh_scene(sc)))

    assert damping_warned(0.9, 0.8) and damping_warned(0.95, 0.6)
    assert not damping_warned(0.9, 0.6)
    r = dfem("run", DS, "-o", tmp_path / "w", "--quiet", *SHORT, "--set",
             "test.shear_velocity=1.0", "--set", "test.max_shear_displacement=1e-4")
    assert r.returncode == 0, r.stderr
    assert r.stderr.count("warning: test.shear_velocity") == 1, r.stderr


def test_p_wave_speed_table1():
    from dfem.mechanics.guards import p_wave_speed

    # Table 1 rock: M = E (1-nu)/((1+nu)(1-2nu)) = 5 GPa, rho 1200: c_p = sqrt(5e9/1200)
    assert p_wave_speed(4.5e9, 0.2, 1200.0) == pytest.approx(math.sqrt(5e9 / 1200), rel=1e-12)
