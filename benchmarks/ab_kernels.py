"""The same direct shear run on two versions of dfem in ONE process, interleaved.

Run: ``.venv/bin/python benchmarks/ab_kernels.py --old REV [--rounds N] [--json FILE]
[--threads N] [--set KEY=VALUE ...]``.

This machine's speed drifts by up to 1.5x within minutes, so
two versions timed in separate processes, even alternately, are compared at different
host speeds. Here ``dfem`` at git revision ``REV`` is extracted into a temporary folder as
a package ``dfem_old`` (its imports rewritten), both versions build
``examples/direct_shear.toml`` (the working tree's example, with the ``--set`` overrides,
e.g. a larger specimen) with one thread (``--threads``: more), consolidate
and shear for 3,000 cycles, then run segments of ``--steps`` cycles through
``run_with_contacts`` (the loop of ``dfem run``, without output) in turn, ``--rounds``
times each. Printed: each version's best and median us per cycle, the median of the
per-round ratios old / new, and whether the two states are still bit-identical at the
end (they must be for a change that claims to leave the numbers alone).
"""

from __future__ import annotations

import argparse
import importlib
import io
import json
import re
import subprocess
import sys
import tarfile
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "examples" / "direct_shear.toml"


def extract_old(rev: str, dest: Path) -> None:
    """``dfem/`` at ``rev`` into ``dest/dfem_old`` with its absolute imports rewritten."""
    data = subprocess.run(["git", "archive", rev, "dfem"], cwd=ROOT, check=True,
                          capture_output=True).stdout
    with tarfile.open(fileobj=io.BytesIO(data)) as tar:
        tar.extractall(dest, filter="data")
    (dest / "dfem").rename(dest / "dfem_old")
    pat = re.compile(r"\b(from|import) dfem(?=[. \n])")
    for f in (dest / "dfem_old").rglob("*.py"):
        f.write_text(pat.sub(lambda m: f"{m.group(1)} dfem_old", f.read_text()))


def build(pkg: str, threads: int = 1, sets=()):
    run = importlib.import_module(pkg + ".run")
    scene = importlib.import_module(pkg + ".scene")
    drv = importlib.import_module(pkg + ".contact.driver")
    lab = run.build_test(scene.load_scene(SCENE, [f"solver.threads={threads}", *sets]))
    lab.prepare(lab.state)
    drv.run_with_contacts(lab.solver, lab.state, lab.contacts, 3000, chunk=100)
    return lab, drv


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--old", required=True, help="git revision of the old version")
    ap.add_argument("--rounds", type=int, default=15)
    ap.add_argument("--steps", type=int, default=2000, help="cycles per segment")
    ap.add_argument("--json", help="write the result here")
    ap.add_argument("--threads", type=int, default=1,
                    help="numba threads (2: models from PARALLEL_MIN_ZONES zones up take the "
                         "parallel kernels)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="scene override for both versions, as dfem run --set (repeatable)")
    a = ap.parse_args(argv)
    warnings.simplefilter("ignore")  # numba's "no parallel transformation" notes
    import numba

    numba.set_num_threads(a.threads)
    with tempfile.TemporaryDirectory() as tmp:
        extract_old(a.old, Path(tmp))
        sys.path.insert(0, tmp)
        labs = {"old": build("dfem_old", a.threads, a.set),
                "new": build("dfem", a.threads, a.set)}
        times = {k: [] for k in labs}
        for _ in range(a.rounds):
            for k, (lab, drv) in labs.items():
                t0 = time.perf_counter()
                drv.run_with_contacts(lab.solver, lab.state, lab.contacts, a.steps, chunk=100)
                times[k].append(1e6 * (time.perf_counter() - t0) / a.steps)
    old, new = np.array(times["old"]), np.array(times["new"])
    so, sn = labs["old"][0].state, labs["new"][0].state
    res = {
        "command": "benchmarks/ab_kernels.py " + " ".join(argv or sys.argv[1:]),
        "date": time.strftime("%Y-%m-%d %H:%M"),
        "old": a.old, "rounds": a.rounds, "steps": a.steps, "threads": a.threads,
        "sets": a.set, "zones": int(labs["new"][0].model.zone_count),
        "us_per_cycle_old": times["old"], "us_per_cycle_new": times["new"],
        "best_old": float(old.min()), "best_new": float(new.min()),
        "median_old": float(np.median(old)), "median_new": float(np.median(new)),
        "ratio_round_median": float(np.median(old / new)),
        "identical_state": bool(np.array_equal(so.node_x, sn.node_x)
                                and np.array_equal(so.node_v, sn.node_v)),
    }
    print(f"{res['zones']:,} zones, {a.threads} thread(s). "
          f"old {a.old}: best {res['best_old']:.1f} us per cycle, median "
          f"{res['median_old']:.1f}; new: best {res['best_new']:.1f}, median "
          f"{res['median_new']:.1f}; old / new by round (median) "
          f"{res['ratio_round_median']:.3f}; states bit-identical: {res['identical_state']}")
    if a.json:
        Path(a.json).write_text(json.dumps(res, indent=1))
    return res


if __name__ == "__main__":
    main()
