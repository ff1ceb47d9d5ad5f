"""Every ``dfem`` subcommand checks its input files and output paths before any work: a
bad one ends with exit status 2 and one ``error:`` line naming it, nothing meshed or run."""

from pathlib import Path

import pytest

import dfem.labtests.run as run_mod
import dfem.meshing.scene_mesh as mesh_mod
from dfem.cli import main
from dfem.errors import DfemInputError

EX = Path(__file__).resolve().parents[1] / "examples"


@pytest.fixture
def no_work(monkeypatch):
    """Meshing or building a test fails the test: the check must come first."""
    def boom(*a, **k):
        raise AssertionError("work started before the paths were checked")

    monkeypatch.setattr(run_mod, "build_test", boom)
    monkeypatch.setattr(mesh_mod, "mesh_scene", boom)
    import dfem.studies.calibrate as cal
    import dfem.studies.envelope as env
    import dfem.studies.paper as paper

    monkeypatch.setattr(env, "envelope", boom)
    monkeypatch.setattr(cal, "calibrate", boom)
    monkeypatch.setattr(paper, "run_paper", boom)


def _err(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: "), err
    assert "Traceback" not in err[0]
    return err[0]


@pytest.mark.parametrize("argv", [
    ["run", str(EX / "ucs.toml")],
    ["mesh", str(EX / "ucs.toml")],
    ["envelope", str(EX / "direct_shear.toml")],
    ["biaxial-envelope", str(EX / "biaxial.toml")],
    ["calibrate", str(EX / "ucs.toml"), "--target-ucs", "4e6"],
    ["paper", "--quick"],
    ["demo"],
])
def test_an_output_folder_that_is_a_file(tmp_path, capsys, no_work, argv):
    f = tmp_path / "result.json"
    f.write_text("earlier")
    assert main([*argv, "-o", str(f)]) == 2
    line = _err(capsys)
    assert line.startswith("error: --out") and str(f) in line and "existing file" in line
    assert f.read_text() == "earlier"


def test_an_output_folder_under_a_file(tmp_path, capsys, no_work):
    f = tmp_path / "file"
    f.write_text("x")
    assert main(["run", str(EX / "ucs.toml"), "-o", str(f / "sub" / "out")]) == 2
    line = _err(capsys)
    assert str(f / "sub" / "out") in line and f"{f} is a file" in line


@pytest.mark.parametrize("what", ["missing", "folder"])
def test_a_scene_that_is_no_file(tmp_path, capsys, no_work, what):
    scene = tmp_path / "nothing.toml"
    if what == "folder":
        scene.mkdir()
    assert main(["run", str(scene), "-o", str(tmp_path / "out")]) == 2
    assert _err(capsys).startswith(f"error: scene = '{scene}'")
    assert not (tmp_path / "out").exists()


def test_a_missing_brazilian_scene(tmp_path, capsys, no_work):
    argv = ["biaxial-envelope", str(EX / "biaxial.toml"), "-o", str(tmp_path / "o"),
            "--brazilian", str(tmp_path / "none.toml")]
    assert main(argv) == 2
    assert _err(capsys).startswith("error: --brazilian")


def test_compare_paths(tmp_path, capsys):
    a = tmp_path / "a.csv"
    a.write_text("normal_stress,seed,peak_shear_stress\n1e6,1,2e6\n")
    assert main(["compare", str(a), str(tmp_path / "none")]) == 2
    assert _err(capsys).startswith("error: B = ")
    assert main(["compare", str(a), str(a), "--json", str(tmp_path)]) == 2
    assert _err(capsys).startswith("error: --json")


def test_run_scene_checks_its_folder_first(tmp_path, no_work):
    from dfem.scene import load_scene

    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(DfemInputError) as e:
        run_mod.run_scene(load_scene(EX / "ucs.toml"), f)
    assert e.value.key == "outdir"


def test_good_paths_pass(tmp_path, no_work):
    """The checks let a good command through (to the work, here stopped by ``no_work``)."""
    with pytest.raises(AssertionError, match="work started"):
        main(["run", str(EX / "ucs.toml"), "-o", str(tmp_path / "new" / "out")])
    assert not (tmp_path / "new").exists()  # checking made nothing
