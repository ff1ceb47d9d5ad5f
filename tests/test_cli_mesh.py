"""`dfem mesh`, `dfem demo`, `dfem meshes`: outputs, clear errors, regenerated standard meshes."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "examples" / "direct_shear.toml"


def dfem(*args, cwd=ROOT):
    return subprocess.run(
        [sys.executable, "-m", "dfem.cli", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
    )


def test_mesh_writes_contract_files(tmp_path):
    r = dfem("mesh", SCENE, "-o", tmp_path)
    assert r.returncode == 0, r.stderr
    for f in ("mesh.msh", "mesh.vtu", "summary.json", "tessellation.png"):
        assert (tmp_path / f).stat().st_size > 0, f
    s = json.loads((tmp_path / "summary.json").read_text())
    for k in (
        "blocks",
        "zones",
        "nodes",
        "area",
        "mean_edge_length",
        "min_zone_altitude",
        "interfaces",
        "joint_length",
    ):
        assert k in s, k
    assert s["area"] == pytest.approx(0.10 * 0.05, rel=1e-12)  # exact tiling, round-off only
    # k = 0.5 of a 100 mm wide specimen; joints are exact segments
    assert s["joint_length"] == pytest.approx(0.05, rel=1e-9)
    assert s["interfaces"]["joint"] > 0 and s["interfaces"]["flaw"] > 0


def test_same_scene_same_msh_bytes(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    assert dfem("mesh", SCENE, "-o", a).returncode == 0
    assert dfem("mesh", SCENE, "-o", b).returncode == 0
    assert (a / "mesh.msh").read_bytes() == (b / "mesh.msh").read_bytes()


BAD = [
    ("tessellation.edge_length=0.0", "tessellation.edge_length"),
    ("tessellation.edge_length=-1e-3", "tessellation.edge_length"),
    ("tessellation.edge_length=0.5", "tessellation.edge_length"),
    ("tessellation.iterations=-1", "tessellation.iterations"),
    ("joints.0.persistence=1.2", "joints.0.persistence"),
    ("joints.0.persistence=-0.1", "joints.0.persistence"),
    ("joints.0.y=0.2", "joints.0"),
    ("tessellation.edge_lenght=7e-3", "tessellation.edge_lenght"),
    ("mesh.zone_size=0", "mesh.zone_size"),
    ('specimen.shape="polygon"', "specimen.vertices"),
    ("specimen.vertices=[[0,0],[0.1,0.05],[0.1,0],[0,0.05]]", "specimen.vertices"),
    ("materials.flaw.cohesion=-1", "materials.flaw.cohesion"),
]


@pytest.mark.parametrize("override,key", BAD)
def test_bad_input_exit_2_one_error_line(tmp_path, override, key):
    keep = tmp_path / "summary.json"
    keep.write_text("earlier result")
    sets = ["--set", override]
    if override.startswith("specimen.vertices"):
        sets = ["--set", 'specimen.shape="polygon"', *sets]
    r = dfem("mesh", SCENE, "-o", tmp_path, *sets)
    assert r.returncode == 2, (r.returncode, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:"), r.stderr
    assert key in lines[0]
    assert "Traceback" not in r.stderr
    assert keep.read_text() == "earlier result"  # nothing already written is lost
    assert sorted(p.name for p in tmp_path.iterdir()) == ["summary.json"]


def test_bad_toml_and_missing_file(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_bytes(b"\x00\xff[[[ not toml")
    for scene in (bad, tmp_path / "missing.toml"):
        r = dfem("mesh", scene, "-o", tmp_path / "o")
        assert r.returncode == 2 and r.stderr.startswith("error: scene"), r.stderr
        assert not (tmp_path / "o").exists()


def test_api_raises_same_message():
    from dfem.errors import DfemInputError
    from dfem.scene import load_scene

    with pytest.raises(DfemInputError, match="tessellation.iterations"):
        load_scene(SCENE, ["tessellation.iterations=-1"])


def test_standard_meshes_regenerate_unchanged():
    from dfem.io.standard_meshes import regenerate

    assert regenerate(check=True) == []


def test_demo_writes_default_specimen_and_run(tmp_path):
    # a very short shear stage keeps the suite quick; `make demo` runs the full default
    r = dfem(
        "demo",
        "-o",
        tmp_path / "demo",
        "--set",
        "test.max_shear_displacement=2e-5",
        "--set",
        "output.vtu_every=0",
    )
    assert r.returncode == 0, r.stderr
    for f in (
        "tessellation.png",
        "mesh.msh",
        "summary.json",
        "result.json",
        "history.csv",
        "crack_map.png",
        "shear.png",
    ):
        assert (tmp_path / "demo" / f).exists(), f
