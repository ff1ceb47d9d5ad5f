"""Checkpoint and restart: a SIGKILLed `dfem run` resumed with --resume gives the same run."""

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
EX = ROOT / "examples"

# coarse blocks, 0.3 mm of shear (~22k steps after consolidation): a few seconds of loop,
# long enough to kill it between its first checkpoint and its end; one thread for bit-for-bit
FAST = [
    "--set", "test.max_shear_displacement=3e-4",
    "--set", "tessellation.edge_length=0.012",
    "--set", "mesh.zone_size=0.006",
    "--set", "output.history_every=200",
    "--set", "output.vtu_every=4000",
    "--set", "solver.threads=1",
]


def cmd(*args):
    return [sys.executable, "-m", "dfem.cli", *map(str, args)]


def _result(folder):
    r = json.loads((folder / "result.json").read_text())
    for k in ("wall_time_s", "setup_time_s", "warm_up_time_s"):  # wall clock: may differ
        r.pop(k)
    return r


# the tilting platen keeps its rotation at the end of consolidation in the stage, which the
# checkpoint must carry for the platen_rotation column to continue; the consistent contact
# integration keeps a neighbour table and scratch rows that must fit the restored buffers
@pytest.mark.parametrize("loading, integration", [("platen", "lumped"),
                                                  ("tilting_platen", "lumped"),
                                                  ("platen", "consistent")])
def test_sigkill_then_resume_gives_the_uninterrupted_run(tmp_path, loading, integration):
    full, cut = tmp_path / "full", tmp_path / "cut"
    fast = [*FAST, "--set", f'test.normal_loading="{loading}"',
            "--set", f'solver.contact_integration="{integration}"']
    r = subprocess.run(cmd("run", EX / "direct_shear.toml", "-o", full, "--quiet", *fast),
                       capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    p = subprocess.Popen(cmd("run", EX / "direct_shear.toml", "-o", cut, "--quiet", *fast,
                             "--checkpoint-every", "2000"),
                         cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    ck = cut / "checkpoints"
    t0 = time.monotonic()
    while time.monotonic() - t0 < 300 and p.poll() is None:
        if ck.is_dir() and any(f.suffix == ".npz" for f in ck.iterdir()):
            break
        time.sleep(0.005)
    os.kill(p.pid, signal.SIGKILL)
    p.wait()
    # killed, not finished: otherwise the test would not test a restart
    assert p.returncode == -signal.SIGKILL, p.stderr.read()
    assert not (cut / "result.json").exists()
    assert not any(f.name.endswith(".tmp") and f.suffix == ".npz" for f in ck.iterdir())
    r = subprocess.run(cmd("run", EX / "direct_shear.toml", "-o", cut, "--quiet", *fast,
                           "--resume", "--checkpoint-every", "2000"),
                       capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    # bit for bit on one thread: the history file (floats written with repr) and every
    # number of result.json except the wall-clock times
    assert (cut / "history.csv").read_bytes() == (full / "history.csv").read_bytes()
    a, b = _result(full), _result(cut)
    assert a["peak_shear_stress"] == b["peak_shear_stress"]
    assert a == b
    assert (cut / "run.pvd").read_text() == (full / "run.pvd").read_text()
    assert len(list(ck.glob("ckpt_*.npz"))) <= 2  # the last two kept


@pytest.mark.parametrize("approach,soft", [(None, False), (0.4, False), (0.4, True)])
def test_ucs_resume_api_and_checkpoint_is_plain_data(tmp_path, approach, soft):
    """In process: a UCS run resumed from a kept checkpoint (the second-to-last; with
    softening flaws the first kept one holding a softening bond) repeats the rows;
    with an approach stage (0.4 m/s, then 0.2) too, whose state is in the checkpoint; and
    with softening flaws, whose damage history is in the contact buffers."""
    from dfem.io.checkpoint import list_checkpoints, load_checkpoint
    from dfem.labtests.run import build_test, run_test
    from dfem.scene import load_scene

    sets = ["tessellation.edge_length=0.012", "mesh.zone_size=0.006", "solver.threads=1",
            "output.history_every=200", "output.vtu_every=0", "test.platen_velocity=0.2",
            f"test.approach_velocity={approach or 0.2}"]
    if soft:
        sets += ["materials.flaw.softening=linear", "materials.flaw.fracture_energy_tension=30",
                 "materials.flaw.fracture_energy_shear=75"]
    scene = load_scene(EX / "ucs.toml", sets)
    a = tmp_path / "a"
    # softening flaws: a checkpoint every 500 steps, so that the two kept ones lie in the
    # last 1,000 steps, where bonds are still softening (at 1,000 the earlier of the two fell
    # on a moment with every bond intact or broken on one CPU and not on another)
    ra = run_test(build_test(scene), a, pictures=False, checkpoint_every=500 if soft else 1000)
    cks = list_checkpoints(a)
    assert 1 <= len(cks) <= 2
    ck = cks[0]
    if soft:  # bonds softening at the checkpoint resumed: the resume must carry D on
        from dfem.mechanics.kernels.contacts import CS_D

        def softening(path):
            arrays = load_checkpoint(path)[1]
            d = arrays["contacts_cs"][: int(arrays["contacts_ctr"][0]), CS_D]
            return ((d > 0) & (d < 1)).any()

        ck = next((c for c in cks if softening(c)), None)
        assert ck is not None, "no kept checkpoint holds a softening bond"
    b = tmp_path / "b"
    b.mkdir()
    shutil.copy(a / "history.csv", b / "history.csv")
    (b / "checkpoints").mkdir()
    shutil.copy(ck, b / "checkpoints" / ck.name)
    # no pickle anywhere: every member loads with allow_pickle=False and is numeric
    with np.load(ck, allow_pickle=False) as z:
        assert all(z[k].dtype != object for k in z.files)
        head = json.loads(bytes(z["header"]).decode())
    assert head["format"] == "dfem-checkpoint" and head["step"] > 0
    rb = run_test(build_test(scene), b, pictures=False, resume=True)
    for k in ("ucs", "young_modulus", "cycles", "energy_balance_error", "approach_end_strain"):
        assert ra[k] == rb[k] or (np.isnan(ra[k]) and np.isnan(rb[k])), k
    if approach:  # the checkpoint resumed is past the approach's end, or the test is weaker
        assert ra["approach_end_strain"] is not None
        assert head["stage"]["approach_end_step"] is not None
    assert (a / "history.csv").read_bytes() == (b / "history.csv").read_bytes()


@pytest.mark.parametrize("bad", ["-5", "abc"])
def test_checkpoint_every_bad(tmp_path, bad):
    r = subprocess.run(cmd("run", EX / "direct_shear.toml", "-o", tmp_path / "o",
                           "--checkpoint-every", bad), capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 2
    assert "--checkpoint-every" in r.stderr.strip().splitlines()[-1]
    assert "Traceback" not in r.stderr
