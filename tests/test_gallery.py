"""Every gallery script (examples/gallery/plot_*.py) runs, using nothing but ``import dfem``.

Each runs in its own process, as sphinx-gallery runs it for ``make docs`` (one thread,
matplotlib off screen); the timeout only stops a hung run, it is not a speed check.
"""

from __future__ import annotations

import ast
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
GALLERY = ROOT / "examples" / "gallery"
SCRIPTS = sorted(GALLERY.glob("plot_*.py"))


def test_the_gallery_has_the_four_models():
    names = [p.stem for p in SCRIPTS]
    assert len(names) >= 4, names


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.stem)
def test_gallery_script_imports_only_the_front_door(script):
    tree = ast.parse(script.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                assert not a.name.startswith("dfem."), f"{script.name}: import {a.name}"
        elif isinstance(node, ast.ImportFrom):
            assert not (node.module or "").startswith("dfem"), \
                f"{script.name}: from {node.module} import ..."


def _run(script: Path) -> str:
    env = {**os.environ, "NUMBA_NUM_THREADS": "1", "MPLBACKEND": "Agg",
           "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    # 600 s: a hung run fails here; a warm run takes seconds, a cold numba cache a few minutes
    r = subprocess.run([sys.executable, str(script)], cwd=script.parent, env=env,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, f"{script.name} failed:\n{r.stdout[-2000:]}\n{r.stderr[-4000:]}"
    return r.stdout


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.stem)
def test_gallery_script_runs(script):
    out = _run(script)
    if script.stem == "plot_02_block_on_incline":
        err = float(re.search(r"error ([-+0-9.]+)%", out).group(1))
        # 1 %: the acceptance of the incline case (tests/test_contact_sliding.py); the
        # block's elastic vibration, undamped, averages out over the fitted span
        assert abs(err) < 1.0, out
    elif script.stem == "plot_01_lab_test_from_scene":
        strength = float(re.search(r"tensile strength ([0-9.]+) MPa", out).group(1))
        # the coarse disc splits: a positive strength of the order of the flaws' 1.1 MPa
        # tension (0.3-3x: the Brazilian formula on 9 blocks is not the flaw strength)
        assert 0.3 < strength < 3.3, out
    elif script.stem == "plot_03_envelope":
        peaks = [float(v) for v in re.findall(r"peak shear stress ([0-9.]+) MPa", out)]
        # one run per normal stress, each with a positive peak
        assert len(peaks) == 2 and min(peaks) > 0, out
    elif script.stem == "plot_04_run_folder_pyvista":
        n = int(re.search(r"(\d+) frames", out).group(1))
        assert n >= 2, out
