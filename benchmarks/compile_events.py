"""What numba compiles in one run: every compiled function, its signatures, its compile time.

    python benchmarks/compile_events.py [SCENE] [--set KEY=VALUE ...] [--cold] [--json PATH]

Runs SCENE (default: the paper's direct shear scene, examples/direct_shear.toml, shortened
to 0.05 mm of shear: the compile does not depend on the run's length) in this process with a
listener on numba's ``numba:compile`` event, which numba fires only for a real compilation
(a function loaded from the on-disk cache fires none). Prints one line per compiled function
(its own time, without the functions compiled inside it, and its signature count), the
total, the run's ``warm_up_time_s`` / ``setup_time_s``, and every dfem function with more
than one signature. ``--cold``: a fresh, empty numba cache folder (the first run on a new
machine).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # this checkout's dfem, not another one installed
SHORT = ["test.max_shear_displacement=5e-5", "output.vtu_every=0", "solver.threads=1"]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("scene", nargs="?", default=str(ROOT / "examples" / "direct_shear.toml"))
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--cold", action="store_true")
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)
    if a.cold:
        os.environ["NUMBA_CACHE_DIR"] = tempfile.mkdtemp(prefix="dfem-numba-cold-")
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")
    t_import = time.perf_counter()
    from numba.core import event as ev

    records, stack = [], []

    class Listener(ev.Listener):
        def on_start(self, event):
            stack.append([time.perf_counter(), event.data, 0.0])

        def on_end(self, event):
            t0, data, children = stack.pop()
            dt = time.perf_counter() - t0
            if stack:
                stack[-1][2] += dt
            d = data["dispatcher"]
            f = getattr(d, "py_func", None)
            name = f"{f.__module__}.{f.__qualname__}" if f is not None else str(d)
            records.append({"function": name, "args": str(data.get("args")),
                            "seconds": dt, "own_seconds": dt - children})

    ev.register("numba:compile", Listener())
    from dfem.labtests.run import run_scene
    from dfem.scene import load_scene

    scene = load_scene(a.scene, SHORT + a.set)
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as out:
        res = run_scene(scene, out, progress=False, pictures=False)
    total = time.perf_counter() - t0
    by: dict = {}
    for r in records:
        e = by.setdefault(r["function"], {"own_seconds": 0.0, "signatures": []})
        e["own_seconds"] += r["own_seconds"]
        e["signatures"].append(r["args"])
    rows = sorted(by.items(), key=lambda kv: -kv[1]["own_seconds"])
    for name, e in rows:
        print(f"{e['own_seconds']:8.2f} s  {len(e['signatures'])} sig  {name}")
    several = {n: e["signatures"] for n, e in rows if len(e["signatures"]) > 1}
    compile_s = sum(r["own_seconds"] for r in records)
    summary = {
        "scene": a.scene, "sets": SHORT + a.set, "cold": a.cold,
        "numba_cache_dir": os.environ.get("NUMBA_CACHE_DIR"),
        "compiled_functions": len(by), "compilations": len(records),
        "compile_seconds": compile_s,
        "warm_up_time_s": res.get("warm_up_time_s"), "setup_time_s": res.get("setup_time_s"),
        "run_seconds": total, "process_seconds": time.perf_counter() - t_import,
        "several_signatures": several,
        "functions": {n: e for n, e in rows},
    }
    print(f"{len(records)} compilations of {len(by)} functions, {compile_s:.1f} s compiling;"
          f" warm_up_time_s {summary['warm_up_time_s']:.1f}, setup_time_s"
          f" {summary['setup_time_s']:.1f}, run {total:.1f} s")
    for n, sigs in several.items():
        print(f"several signatures: {n}: {sigs}")
    if a.json:
        Path(a.json).write_text(json.dumps(summary, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
