"""Every Python script in examples/ runs (shrunk with DFEM_EXAMPLE_SMALL=1)."""

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = sorted((ROOT / "examples").glob("*.py"))


def _run(script: Path, out: Path) -> subprocess.CompletedProcess:
    # PYTHONPATH: the scripts import this checkout's dfem, not whichever one is installed
    # (a script's own folder comes first on its path, not the checkout's root)
    env = {**os.environ, "DFEM_EXAMPLE_SMALL": "1", "DFEM_EXAMPLE_OUT": str(out),
           "PYTHONPATH": os.pathsep.join([str(ROOT), *filter(None, [os.environ.get(
               "PYTHONPATH")])])}
    return subprocess.run(
        [sys.executable, str(script)],
        capture_output=True,
        text=True,
        env=env,
        cwd=out,
        timeout=600,
    )


@pytest.fixture(scope="module")
def persistence_run(tmp_path_factory):
    """examples/persistence.py, run once for both tests that read it."""
    return _run(ROOT / "examples" / "persistence.py", tmp_path_factory.mktemp("persistence"))


@pytest.mark.parametrize("script", SCRIPTS, ids=[s.name for s in SCRIPTS])
def test_example_runs(script, tmp_path, request):
    if script.name == "persistence.py":
        r = request.getfixturevalue("persistence_run")
    else:
        r = _run(script, tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "peak" in r.stdout


def test_persistence_example_strength_falls_with_k(persistence_run):
    """The example's own result: at each normal stress the peak falls from k = 0 to k = 1
    (the peaks as the script prints them, in MPa to three decimals: rounding can only
    make two peaks equal, never reverse their order)."""
    assert persistence_run.returncode == 0, persistence_run.stderr[-2000:]
    peaks = {float(k): [float(v) for v in p.split()] for k, p in
             re.findall(r"^k = ([\d.]+)\s+peak \[MPa\]:(.*)$", persistence_run.stdout, re.M)}
    p0, p1 = peaks[0.0], peaks[1.0]
    assert len(p0) == len(p1) == 2, persistence_run.stdout  # the small run's two stresses
    assert all(a > b for a, b in zip(p0, p1, strict=True)), (p0, p1)
