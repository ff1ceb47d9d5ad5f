"""Every Python script in examples/ runs (shrunk with DFEM_EXAMPLE_SMALL=1)."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = sorted((ROOT / "examples").glob("*.py"))


@pytest.mark.parametrize("script", SCRIPTS, ids=[s.name for s in SCRIPTS])
def test_example_runs(script, tmp_path):
    # PYTHONPATH: the scripts import this checkout's dfem, not whichever one is installed
    # (a script's own folder comes first on its path, not the checkout's root)
    env = {**os.environ, "DFEM_EXAMPLE_SMALL": "1", "DFEM_EXAMPLE_OUT": str(tmp_path),
           "PYTHONPATH": os.pathsep.join([str(ROOT), *filter(None, [os.environ.get(
               "PYTHONPATH")])])}
    r = subprocess.run(
        [sys.executable, str(script)],
        capture_output=True,
        text=True,
        env=env,
        cwd=tmp_path,
        timeout=600,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    assert "peak" in r.stdout


def test_persistence_example_strength_falls_with_k(tmp_path, monkeypatch):
    """The example's own result: at each normal stress the peak falls from k = 0 to k = 1."""
    monkeypatch.setenv("DFEM_EXAMPLE_SMALL", "1")
    monkeypatch.setenv("DFEM_EXAMPLE_OUT", str(tmp_path))
    import runpy

    ns = runpy.run_path(str(ROOT / "examples" / "persistence.py"))
    p0, p1 = ns["peaks"][0.0], ns["peaks"][1.0]
    assert all(a > b for a, b in zip(p0, p1, strict=True)), (p0, p1)
