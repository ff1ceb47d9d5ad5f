"""Facet-direction statistics against the number of Lloyd steps (docs/tessellation.md,
"How many iterations").

For the direct shear specimen of examples/direct_shear.toml (no joints), seeds 1-4: the
length-weighted hexatic order |<exp(6 i theta)>| of the interior facets (1 for a perfect
honeycomb, near 0 for isotropic directions), the share of facet length steeper than 53
degrees (the facets that can slide at a friction angle of 37 degrees under vertical load)
and the coefficient of variation of the block areas; means over the seeds.

    .venv/bin/python benchmarks/tessellation_order.py
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from dfem.meshing.scene_mesh import tessellate_scene  # noqa: E402
from dfem.scene import load_scene  # noqa: E402

STEPS = (0, 2, 3, 5, 10, 20, 100)
SEEDS = (1, 2, 3, 4)


def stats(iterations: int, seed: int) -> tuple[float, float, float]:
    scene = load_scene(ROOT / "examples" / "direct_shear.toml",
                       [f"tessellation.iterations={iterations}", f"tessellation.seed={seed}",
                        "joints=[]"])
    t = tessellate_scene(scene)
    edges, verts, eb = np.asarray(t.edges), np.asarray(t.vertices), np.asarray(t.edge_blocks)
    interior = (eb[:, 0] >= 0) & (eb[:, 1] >= 0)
    d = verts[edges[interior, 1]] - verts[edges[interior, 0]]
    length = np.hypot(d[:, 0], d[:, 1])
    theta = np.arctan2(d[:, 1], d[:, 0])
    psi6 = abs((length * np.exp(6j * theta)).sum() / length.sum())
    steep = np.degrees(np.arctan2(np.abs(d[:, 1]), np.abs(d[:, 0])))
    steep_share = length[(steep > 53) & (steep < 85)].sum() / length.sum()
    a = np.asarray(t.block_areas())
    return psi6, steep_share, a.std() / a.mean()


def main() -> int:
    print("| Lloyd steps | hexatic order | steep facet share | block area CV |")
    print("|---|---|---|---|")
    for it in STEPS:
        m = np.mean([stats(it, s) for s in SEEDS], axis=0)
        print(f"| {it} | {m[0]:.2f} | {m[1]:.2f} | {m[2]:.2f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
