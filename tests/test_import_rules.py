"""The data flow is checked: import-linter's contracts in pyproject.toml (a stage imports only
from the stages below it; no two sibling modules or packages import each other) hold for
dfem, and fail on a copy of dfem with a planted back-edge or circle."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
pytest.importorskip("importlinter")


def _lint(root: Path) -> subprocess.CompletedProcess:
    """``lint-imports`` on the ``dfem`` package under ``root`` with root's pyproject.toml."""
    code = ("import sys; from importlinter.cli import lint_imports; "
            "sys.exit(lint_imports(config_filename='pyproject.toml', no_cache=True))")
    env = {**os.environ, "PYTHONPATH": str(root)}
    return subprocess.run([sys.executable, "-c", code], cwd=root, env=env,
                          capture_output=True, text=True, timeout=300)


def _copy(tmp_path: Path) -> Path:
    shutil.copytree(ROOT / "dfem", tmp_path / "dfem",
                    ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(ROOT / "pyproject.toml", tmp_path / "pyproject.toml")
    return tmp_path


def test_the_contracts_hold():
    r = _lint(ROOT)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "2 kept, 0 broken" in r.stdout


def _plant(root: Path, module: str, line: str) -> None:
    p = root / "dfem" / module
    p.write_text(p.read_text() + f"\n\ndef _planted():\n    {line}\n")


def test_a_planted_back_edge_breaks_the_layers(tmp_path):
    """A lower stage importing a constant from a lab test (even inside a function, as the
    mesh stage once took the shear box gap from the direct shear template) is caught."""
    root = _copy(tmp_path)
    _plant(root, "meshing/zoning.py", "from dfem.labtests.direct_shear import WALL_FRACTION")
    r = _lint(root)
    assert r.returncode != 0
    assert "dfem.meshing is not allowed to import dfem.labtests" in r.stdout, r.stdout
    assert "dfem.meshing.zoning -> dfem.labtests.direct_shear" in r.stdout


def test_a_planted_circle_breaks_the_acyclic_contract(tmp_path):
    """model -> builder -> assemble -> model: the circle a re-export once made."""
    root = _copy(tmp_path)
    _plant(root, "mechanics/model.py", "from dfem.mechanics.builder import ModelBuilder")
    r = _lint(root)
    assert r.returncode != 0
    assert "No cycles are allowed in dfem.mechanics" in r.stdout, r.stdout
    assert "stages" in r.stdout and "KEPT" in r.stdout  # the layers still hold
