"""Smallest angle and shortest edge of Voronoi and Trigon tessellations with random joints
(docs/tessellation.md, "Trigon"): 150 random rectangles and discs, each with a tilted
non-persistent joint line and, every other case, a joint set with traces; edge length 0.1-0.4
of the specimen's smaller side; the same configurations for both kinds.

    .venv/bin/python benchmarks/trigon_joint_quality.py
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import shapely

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from dfem.errors import DfemInputError  # noqa: E402
from dfem.geometry import (  # noqa: E402
    JOINT,
    disc,
    joint_set,
    nonpersistent,
    rectangle,
    tessellate,
    tessellation_quality,
)

CASES = 150


def configurations(rng):
    for it in range(CASES):
        w, h = rng.uniform(0.02, 0.12, 2)
        L = rng.uniform(0.1, 0.4) * min(w, h)
        region = rectangle(w, h) if it % 3 else disc(min(w, h), L)
        try:
            js = nonpersistent(region, y=rng.uniform(0.1, 0.9) * min(w, h),
                               persistence=rng.uniform(0, 1), bridges=int(rng.integers(1, 4)),
                               angle=rng.uniform(-40, 40))
            if it % 2:
                js += joint_set(region, dip=rng.uniform(-90, 90),
                                spacing=rng.uniform(0.3, 2) * min(w, h), trace_length=0.5 * w,
                                bridge_length=0.2 * w)
        except DfemInputError:
            continue
        yield region, L, js, int(rng.integers(0, 1000))


def main() -> None:
    res = {"voronoi": [], "trigon": []}
    exact = {"voronoi": 0, "trigon": 0}
    for region, L, js, seed in configurations(np.random.default_rng(123)):
        area = shapely.Polygon(region).area
        req = sum(math.dist(j.start, j.end) for j in js)
        for kind in res:
            t = tessellate(region, L, kind=kind, seed=seed, joints=js, iterations=5)
            q = tessellation_quality(t)
            res[kind].append((q["min_angle_deg"], q["min_edge_ratio"]))
            jl = float(t.edge_lengths()[t.edge_kind == JOINT].sum())
            # the tiling test's tolerances (tests/test_geometry.py): round-off only
            exact[kind] += (abs(t.block_areas().sum() - area) <= 1e-12 * area
                            and abs(jl - req) <= 1e-9 * max(req, 1e-12))
    print("blocks' areas sum to the outline and the joint lengths are exact in",
          ", ".join(f"{exact[k]} {k}" for k in res), "cases")
    print("| kind | cases | min angle < 20 deg | min angle 10 / 25 / 50 % quantiles [deg] | "
          "min edge < 0.1 L | median min edge / L |")
    print("|---|---|---|---|---|---|")
    for kind, rows in res.items():
        a = np.array(rows)
        q = np.percentile(a[:, 0], [10, 25, 50])
        print(f"| {kind} | {len(a)} | {np.count_nonzero(a[:, 0] < 20)} | "
              f"{q[0]:.1f} / {q[1]:.1f} / {q[2]:.1f} | {np.count_nonzero(a[:, 1] < 0.1)} | "
              f"{np.median(a[:, 1]):.3f} |")


if __name__ == "__main__":
    main()
