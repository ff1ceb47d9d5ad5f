"""Tessellation + gmsh meshing cost: the paper's direct shear specimen and growing specimens.

Run: ``.venv/bin/python benchmarks/bench_mesh.py`` (or ``make bench``). Writes
``benchmarks/results/mesh.json``. Timings exclude ``import`` (measured after a warm-up).
"""

from __future__ import annotations

import json
import platform
import sys
import time
from pathlib import Path

import numpy as np

from dfem.meshing.scene_mesh import mesh_scene
from dfem.scene import load_scene

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "examples" / "direct_shear.toml"
OUT = ROOT / "benchmarks" / "results" / "mesh.json"


def run(width: float, height: float, zone_size: float, repeat: int = 1) -> dict:
    sets = [
        f"specimen.width={width}",
        f"specimen.height={height}",
        f"mesh.zone_size={zone_size}",
        f"joints.0.y={height / 2}",
    ]
    scene = load_scene(SCENE, sets)
    best = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        m = mesh_scene(scene)
        t = time.perf_counter() - t0
        if best is None or t < best[0]:
            best = (t, m)
    t, m = best
    return {
        "width": width,
        "height": height,
        "zone_size": zone_size,
        "blocks": m.mesh.block_count,
        "zones": m.mesh.zone_count,
        "tessellation_s": m.timings["tessellation"],
        "mesh_s": m.timings["mesh"],
        "total_s": t,
        "us_per_block": 1e6 * t / m.mesh.block_count,
    }


def main(quick: bool = False) -> dict:
    mesh_scene(load_scene(SCENE))  # warm-up: imports, gmsh initialisation
    rows = [run(0.10, 0.05, 2.5e-3, repeat=3)]
    scales = [2, 4] if quick else [2, 4, 8, 16]
    for s in scales:
        rows.append(run(0.10 * s, 0.05 * s, 2.5e-3))
    # ~10,000 blocks of 7 mm (a 1.6 m x 0.8 m panel), zones at the edge length
    if not quick:
        rows.append(run(1.6, 0.8, 7e-3))
        rows.append(run(1.6, 0.8, 2.5e-3))
    res = {
        "machine": platform.processor() or platform.machine(),
        "python": sys.version.split()[0],
        "date": time.strftime("%Y-%m-%d"),
        "rows": rows,
    }
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(res, indent=2) + "\n")
    print(
        f"{'specimen':>14} {'zone':>6} {'blocks':>7} {'zones':>8} {'tess s':>7} {'mesh s':>7}"
        f" {'total s':>8} {'us/block':>9}"
    )
    for r in rows:
        print(
            f"{r['width']:.2f}x{r['height']:.2f} m {r['zone_size'] * 1e3:5.1f}mm {r['blocks']:7d}"
            f" {r['zones']:8d} {r['tessellation_s']:7.2f} {r['mesh_s']:7.2f} {r['total_s']:8.2f}"
            f" {r['us_per_block']:9.0f}"
        )
    b = np.array([r["blocks"] for r in rows[: len(scales) + 1]], dtype=float)
    t = np.array([r["total_s"] for r in rows[: len(scales) + 1]])
    slope = np.polyfit(np.log(b), np.log(t), 1)[0]
    print(f"cost ~ blocks^{slope:.2f} (1 = linear)")
    res["exponent"] = float(slope)
    OUT.write_text(json.dumps(res, indent=2) + "\n")
    return res


if __name__ == "__main__":
    main(quick="--quick" in sys.argv)
