"""``dfem compile``: compile the numba kernels once, ahead of the first run.

A run's first use of the kernels compiles them (numba, ``cache=True``) into the folder of
:mod:`dfem.jit_cache`; every later run of the same dfem source loads them from there. This
builds a coarse specimen of each laboratory test (the example scenes with large blocks) and
takes the two warm-up steps every run takes before its loop (``dfem.labtests.base``), so the
kernels a run needs are compiled and cached, with one progress line per test on stderr.
Nothing is written but numba's cache.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"  # the checkout's examples/
COARSE = ["output.vtu_every=0", "solver.threads=1"]
#: the scenes whose kernels are compiled: (example file, coarse-specimen overrides)
SCENES = (
    ("direct_shear.toml", ["tessellation.edge_length=0.012", "mesh.zone_size=0.006"]),
    ("ucs.toml", ["tessellation.edge_length=0.012", "mesh.zone_size=0.006"]),
    ("biaxial.toml", ["tessellation.edge_length=0.012", "mesh.zone_size=0.006"]),
    ("brazilian.toml", ["tessellation.edge_length=0.012", "mesh.zone_size=0.006"]),
)


def compile_kernels(*, out=sys.stderr) -> dict:
    """Compile (or load from the cache) the kernels of every test kind; returns the seconds
    each took. A scene file missing (an installed package without examples/) is skipped."""
    from dfem import jit_cache
    from dfem.labtests.base import _warm_up
    from dfem.labtests.run import build_test
    from dfem.scene import load_scene

    cached = jit_cache.kernels_cached()
    print(f"dfem: {'loading' if cached else 'compiling'} the numba kernels"
          f"{'' if cached else ' (once per dfem source: about a minute)'}, cache"
          f" {jit_cache.numba_cache_dir()}", file=out, flush=True)
    times = {}
    t_all = time.perf_counter()
    for i, (name, sets) in enumerate(SCENES, 1):
        path = EXAMPLES / name
        if not path.exists():  # pragma: no cover - installed without the examples
            continue
        t0 = time.perf_counter()
        print(f"  [{i}/{len(SCENES)}] {path.stem} ...", end="", file=out, flush=True)
        lab = build_test(load_scene(path, COARSE + sets))
        _warm_up(lab)
        times[path.stem] = time.perf_counter() - t0
        print(f" {times[path.stem]:.1f} s", file=out, flush=True)
    print(f"dfem: kernels ready in {time.perf_counter() - t_all:.1f} s", file=out, flush=True)
    return times
