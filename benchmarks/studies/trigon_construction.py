"""The numbers behind the choice of the Trigon construction (docs/tessellation.md, "Trigon"):

* option (a), each Voronoi block split into a fan of triangles about its vertex centroid:
  smallest fan angle and shortest edge / L on the 100 x 50 mm specimen, 5 Lloyd steps,
  seeds 1-5, L = 4, 7, 10 mm;
* option (c) before its perturbation: gmsh's own triangles (with the seeded size field) on
  the five outlines of tests/test_trigon.py, L = 4, 7, 10 mm, seeds 1-3.

    .venv/bin/python benchmarks/studies/trigon_construction.py
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import shapely

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from dfem.geometry import disc, polygon, rectangle, tessellate  # noqa: E402
from dfem.geometry import trigon as tg  # noqa: E402


def tri_quality(P: np.ndarray, T: np.ndarray) -> tuple[float, float]:
    """(smallest angle [deg], shortest edge) of the triangles T over the points P."""
    A, B, C = P[T[:, 0]], P[T[:, 1]], P[T[:, 2]]
    u, w = B - A, C - A
    cr = np.abs(u[:, 0] * w[:, 1] - u[:, 1] * w[:, 0])
    e = np.sort(np.stack([np.hypot(*(B - C).T), np.hypot(*(C - A).T), np.hypot(*(A - B).T)],
                         axis=1), axis=1)
    ang = np.degrees(np.arcsin(np.clip(cr / (e[:, 1] * e[:, 2]), 0.0, 1.0)))
    return float(ang.min()), float(e[:, 0].min())


def fan() -> None:
    print("(a) Voronoi fans: L [mm], smallest angle [deg] over seeds 1-5, shortest edge / L")
    for L in (0.004, 0.007, 0.010):
        amin, emin = [], []
        for seed in range(1, 6):
            t = tessellate(rectangle(0.1, 0.05), L, iterations=5, seed=seed)
            rows = []
            for b in range(t.block_count):
                p = t.block_polygon(b)
                P = np.vstack([p, p.mean(axis=0)])
                k = len(p)
                T = np.column_stack([np.full(k, k), np.arange(k), (np.arange(k) + 1) % k])
                rows.append(tri_quality(P, T))
            a = np.array(rows)
            amin.append(a[:, 0].min())
            emin.append(a[:, 1].min() / L)
        print(f"  {L * 1e3:g}: {min(amin):.1f}-{max(amin):.1f} deg, {min(emin):.3f}")


def gmsh_only() -> None:
    outlines = {
        "shear": lambda L: rectangle(0.1, 0.05), "ucs": lambda L: rectangle(0.05, 0.1),
        "disc": lambda L: disc(0.05, L),
        "L-shape": lambda L: polygon([[0, 0], [0.1, 0], [0.1, 0.04], [0.04, 0.04],
                                      [0.04, 0.1], [0, 0.1]]),
        "pentagon": lambda L: polygon([[0, 0], [0.08, 0.01], [0.1, 0.06], [0.04, 0.09],
                                       [-0.01, 0.05]]),
    }
    amin, emin = 180.0, np.inf
    for L in (0.004, 0.007, 0.010):
        for make in outlines.values():
            for seed in (1, 2, 3):
                rng = np.random.default_rng(seed)
                P, T, _, _ = tg._gmsh_triangles(shapely.Polygon(make(L)), [],
                                                tg.size_field(L, rng))
                a, e = tri_quality(P, T)
                amin, emin = min(amin, a), min(emin, e / L)
    print(f"(c) gmsh before the perturbation: smallest angle {amin:.1f} deg, "
          f"shortest edge / L {emin:.3f}")


if __name__ == "__main__":
    fan()
    gmsh_only()
