"""The run cache of the studies (dfem.studies.runcache): finished runs are read back, not
run again; a changed scene, version or source misses; a killed study loses no finished run."""

import csv
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import dfem
from dfem.scene import load_scene
from dfem.studies import runcache
from dfem.studies.envelope import envelope
from dfem.studies.runcache import RunCache, run_key, source_key

ROOT = Path(__file__).resolve().parents[1]
EX = ROOT / "examples" / "direct_shear.toml"
# coarse blocks and 0.05 mm of shear (as tests/test_envelope.py): each run takes seconds;
# the cache is about which runs are made, not about strength
SETS = [
    "tessellation.edge_length=0.012",
    "mesh.zone_size=0.006",
    "test.max_shear_displacement=5e-5",
    "output.vtu_every=0",
    "output.history_every=200",
]


def _peaks(res):
    return [(r["normal_stress"], r["seed"], r["peak_shear_stress"]) for r in res["rows"]]


def test_second_sweep_reruns_nothing_and_a_changed_key_only_its_runs(tmp_path):
    cache = RunCache(tmp_path / "cache")
    scene = load_scene(EX, SETS)
    first = envelope(scene, [0.5e6], tmp_path / "a", seeds=2, workers=2, progress=False,
                     cache=cache)
    assert [r["cached"] for r in first["rows"]] == [False, False]
    assert cache.entries() == 2
    # the same sweep into another folder: both runs read back, the same numbers, and the
    # run folders filled as a run would have filled them
    again = envelope(scene, [0.5e6], tmp_path / "b", seeds=2, workers=2, progress=False,
                     cache=cache)
    assert [r["cached"] for r in again["rows"]] == [True, True]
    assert _peaks(again) == _peaks(first)  # read back: bitwise the same
    for d in (tmp_path / "a").glob("sn_*"):
        assert (tmp_path / "b" / d.name / "history.csv").read_bytes() == \
            (d / "history.csv").read_bytes()
    # one scene key changed: the tessellation seed 1 -> 2 makes seeds 2, 3; seed 2 ran
    # above, seed 3 is new, so exactly one run is made
    shifted = envelope(load_scene(EX, SETS + ["tessellation.seed=2"]), [0.5e6],
                       tmp_path / "c", seeds=2, workers=2, progress=False, cache=cache)
    assert {r["seed"]: r["cached"] for r in shifted["rows"]} == {2: True, 3: False}
    assert shifted["rows"][0]["peak_shear_stress"] == first["rows"][1]["peak_shear_stress"]
    assert cache.entries() == 3
    # without a cache nothing is read back
    none = envelope(scene, [0.5e6], tmp_path / "d", seeds=1, workers=1, progress=False)
    assert not none["rows"][0]["cached"]


def test_version_or_source_change_misses(tmp_path, monkeypatch):
    scene = load_scene(EX, SETS)
    key = run_key(scene, pictures=False)
    assert run_key(load_scene(EX, SETS), pictures=False) == key  # deterministic
    assert run_key(scene, pictures=True) != key  # a folder with pictures is another entry
    assert run_key(load_scene(EX, SETS + ["test.normal_stress=2e6"]), pictures=False) != key
    # an edited kernel: the same package with one byte more in a kernel file
    pkg = tmp_path / "dfem"
    shutil.copytree(Path(dfem.__file__).parent, pkg,
                    ignore=shutil.ignore_patterns("__pycache__"))
    assert source_key(pkg) == source_key()
    kernel = sorted((pkg / "mechanics" / "kernels").glob("*.py"))[0]
    kernel.write_text(kernel.read_text() + "\n")
    assert source_key(pkg) != source_key()
    # a report module is not part of the key: editing it keeps the cache
    paper = pkg / "studies" / "paper.py"
    before = source_key(pkg)
    paper.write_text(paper.read_text() + "\n")
    assert source_key(pkg) == before
    # end to end: a run filed by "another version" or "another source" is not read back
    cache = RunCache(tmp_path / "cache")
    envelope(scene, [0.5e6], tmp_path / "a", workers=1, progress=False, cache=cache)
    monkeypatch.setattr(dfem, "__version__", dfem.__version__ + ".dev1")
    r = envelope(scene, [0.5e6], tmp_path / "b", workers=1, progress=False, cache=cache)
    assert not r["rows"][0]["cached"]
    monkeypatch.undo()
    monkeypatch.setattr(runcache, "source_key", lambda root=None: "0" * 16)
    r = envelope(scene, [0.5e6], tmp_path / "c", workers=1, progress=False, cache=cache)
    assert not r["rows"][0]["cached"]
    monkeypatch.undo()
    r = envelope(scene, [0.5e6], tmp_path / "d", workers=1, progress=False, cache=cache)
    assert r["rows"][0]["cached"]


def _cli(out, cache, *extra):
    env = {**os.environ, "DFEM_RUN_CACHE": str(cache), "PYTHONPATH": str(ROOT)}
    return subprocess.Popen(
        [sys.executable, "-m", "dfem.cli", "envelope", str(EX), "-o", str(out),
         "--normal-stress", "0.4e6,0.8e6,1.2e6", "--workers", "1",
         *[a for s in SETS for a in ("--set", s)], *extra],
        cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def _table(out):
    with open(out / "envelope.csv") as fh:
        return [(r["normal_stress"], r["seed"], r["peak_shear_stress"],
                 r["residual_shear_stress"]) for r in csv.DictReader(fh)]


def test_kill_9_mid_study_then_rerun_gives_the_uninterrupted_numbers(tmp_path):
    cache = RunCache(tmp_path / "cache")
    p = _cli(tmp_path / "killed", cache.root)
    deadline = time.monotonic() + 600  # the first run compiles nothing new; 600 s is slack
    while cache.entries() == 0 and p.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    assert p.poll() is None, "the sweep ended before it could be killed"
    p.send_signal(signal.SIGKILL)
    p.wait()
    filed = cache.entries()
    assert 1 <= filed < 3
    # only whole entries: every entry has its result and history, no half-written one
    for e in cache.root.glob("??/*"):
        assert (e / "result.json").stat().st_size > 0 and (e / "history.csv").exists()
    rerun = _cli(tmp_path / "killed", cache.root)
    text = rerun.communicate(timeout=900)[0]
    assert rerun.returncode == 0, text
    assert f"{filed} of 3 runs read from the run cache" in text
    ref = _cli(tmp_path / "reference", cache.root, "--no-cache")
    text = ref.communicate(timeout=900)[0]
    assert ref.returncode == 0, text
    assert "0 of 3 runs read from the run cache" in text
    assert _table(tmp_path / "killed") == _table(tmp_path / "reference")


def test_paper_reads_back_and_only_reruns_one_study(tmp_path):
    """``dfem paper --quick``: a second call makes no run; ``--only closed_joints`` makes
    that study's runs again, reads every other study from the cache, and reports all."""
    from dfem.studies.paper import run_paper

    cache = RunCache(tmp_path / "cache")
    # workers=1: the runs in this process (the same run_task and cache as in a process
    # pool, without starting the pool's two processes three times: 15.6 CPU-s against
    # 21.3); a pool's workers filing runs is
    # test_second_sweep_reruns_nothing_and_a_changed_key_only_its_runs
    first = run_paper(tmp_path / "a", quick=True, workers=1, progress=False, cache=cache)
    assert first["runs_cached"] == 0 and first["ucs_runs_cached"] == 0
    again = run_paper(tmp_path / "b", quick=True, workers=1, progress=False, cache=cache)
    assert again["runs_cached"] == again["runs"] == first["runs"]
    assert again["ucs_runs_cached"] == again["ucs_runs"] == first["ucs_runs"]
    assert again["checks"] == first["checks"]  # read back: the same numbers
    text = (tmp_path / "b" / "report.md").read_text()
    assert (f"{first['runs']} of the {first['runs']} direct shear runs and"
            f" {first['ucs_runs']} of the {first['ucs_runs']} UCS runs of the calibration"
            " were read from the run cache") in text
    one = run_paper(tmp_path / "c", quick=True, workers=1, progress=False, cache=cache,
                    only=["closed_joints"])
    assert set(one["studies"]) == set(first["studies"])  # the report is complete
    made = [r for s in one["studies"]["closed_joints"] for r in s["rows"]]
    assert made and not any(r["cached"] for r in made)
    assert one["runs_cached"] == one["runs"] - len(made)
    assert one["ucs_runs_cached"] == one["ucs_runs"]
    # single-threaded deterministic runs: made again, bitwise the same
    assert one["checks"] == first["checks"]
    assert "`--only closed_joints` made its runs again" in (tmp_path / "c" / "report.md"
                                                            ).read_text()


def test_only_names_a_study(tmp_path):
    import pytest

    from dfem.errors import DfemInputError
    from dfem.studies.paper import run_paper

    with pytest.raises(DfemInputError, match="--only"):
        run_paper(tmp_path, quick=True, only=["persistance"], cache=RunCache(tmp_path / "c"))
    assert not (tmp_path / "report.md").exists()
