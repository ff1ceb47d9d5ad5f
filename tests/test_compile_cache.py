"""numba's on-disk cache hits for every kernel: a new process running a different scene
compiles nothing (numba fires its ``numba:compile`` event only for a real compilation)."""

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EX = ROOT / "examples"
SHORT = ["output.vtu_every=0", "solver.threads=1", "tessellation.edge_length=0.012",
         "mesh.zone_size=0.006"]

# runs the scenes given as JSON [[file, sets], ...] (after dfem compile if asked) and prints
# the functions numba compiled while running them
SCRIPT = textwrap.dedent("""
    import json, sys, tempfile
    from numba.core import event as ev
    compiled = []
    class L(ev.Listener):
        def on_start(self, event):
            pass
        def on_end(self, event):
            f = event.data["dispatcher"].py_func
            compiled.append(f.__module__ + "." + f.__qualname__)
    scenes, warm = json.loads(sys.argv[1]), sys.argv[2] == "1"
    from dfem.labtests.run import run_scene
    from dfem.scene import load_scene
    if warm:
        from dfem.labtests.warmup import compile_kernels
        compile_kernels()
    ev.register("numba:compile", L())
    for path, sets in scenes:
        with tempfile.TemporaryDirectory() as out:
            run_scene(load_scene(path, sets), out, progress=False, pictures=False)
    print(json.dumps(compiled))
""")


def _compiled(scenes, warm=False):
    env = {**os.environ, "PYTHONPATH": str(ROOT), "NUMBA_NUM_THREADS": "1"}
    r = subprocess.run([sys.executable, "-c", SCRIPT, json.dumps(scenes), "1" if warm else "0"],
                       capture_output=True, text=True, cwd=ROOT, env=env, timeout=1200)
    assert r.returncode == 0, r.stderr[-3000:]
    return json.loads(r.stdout.strip().splitlines()[-1])


def test_a_second_process_with_another_scene_compiles_nothing():
    ds = str(EX / "direct_shear.toml")
    # the first process compiles what the cache lacks (or nothing, when it is warm)
    _compiled([[ds, SHORT + ["test.max_shear_displacement=5e-5"]]])
    # another specimen, stress, persistence and length of run: every kernel from the cache
    other = SHORT + ["test.max_shear_displacement=8e-5", "tessellation.seed=7",
                     "test.normal_stress=2.2e6", "joints.0.persistence=0.7",
                     "mesh.zone_size=0.005"]
    assert _compiled([[ds, other]]) == []


def test_after_dfem_compile_every_test_kind_compiles_nothing():
    scenes = [[str(EX / f), SHORT + extra] for f, extra in (
        # fast platens: short runs to the post-peak stop (the kernels, not the strength)
        ("ucs.toml", ["test.platen_velocity=0.2"]),
        ("biaxial.toml", ["test.platen_velocity=0.2", "test.max_axial_strain=2e-3",
                          "test.confining_stress=1e6"]),
        ("brazilian.toml", ["test.platen_velocity=0.2"]),
        ("direct_shear.toml", ["test.max_shear_displacement=5e-5", "tessellation.seed=3"]),
    )]
    # a fresh process: dfem compile's work (compiled or loaded), then four runs of other
    # scenes than its own in another process
    _compiled([], warm=True)
    assert _compiled(scenes) == []


def test_a_serial_run_does_not_compile_the_parallel_passes():
    """The serial/parallel choice of the zone and contact passes is made from the argument
    types (compile time) for a serial run: its step loop refers to the serial passes only,
    so the parallel ones (most of the compile time) are not compiled for it."""
    import importlib

    from numba import types

    # the step module first: it imports the contact kernels (the other order is circular)
    ks = importlib.import_module("dfem.mechanics.kernels.step")
    kc = importlib.import_module("dfem.mechanics.kernels.contacts")

    rest = [types.float64] * 10
    assert ks._zone_pass_ov(types.none, *rest).__name__ == "serial"
    assert ks._zone_pass_ov(types.boolean, *rest).__name__ == "either"
    rest = [types.float64] * 18
    assert kc._contact_loop_ov(types.none, *rest).__name__ == "serial"
    assert kc._contact_loop_ov(types.boolean, *rest).__name__ == "either"
    # the contact tuple says which: 20 arrays for a serial run, the mark added for a
    # parallel one
    from dfem.labtests.ucs import build
    from dfem.scene import load_scene

    lab = build(load_scene(EX / "ucs.toml", SHORT))
    c = lab.contacts
    c.set_run(lab.solver.dt, parallel=False)
    assert len(c.kernel_args()) == 20
    c.set_run(lab.solver.dt, parallel=True)
    args = c.kernel_args()
    assert len(args) == 21 and args[-1] is kc.PARALLEL_MARK


def test_dfem_compile_builds_every_test_kind():
    """dfem compile finds the example scenes and warms each test kind (a moved module
    that lost the path to examples/ would warm none and report 'ready' at once)."""
    import io

    from dfem.labtests.warmup import compile_kernels

    times = compile_kernels(out=io.StringIO())
    assert set(times) == {"direct_shear", "ucs", "biaxial", "brazilian"}
