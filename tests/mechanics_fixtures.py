"""Meshes for the mechanics tests: structured triangulations and gmsh zonings."""

from __future__ import annotations

import numpy as np

from dfem.meshing.blockmesh import BlockMesh

# edge codes of rectangle outlines made here
BOTTOM, RIGHT, TOP, LEFT = 0, 1, 2, 3


def structured_rect(width, height, nx, ny, *, x0=0.0, y0=0.0):
    """(node_x (n, 2), tris (m, 3)) of a rectangle cut into nx*ny cells, 2 triangles each
    (alternating diagonals)."""
    xs, ys = np.meshgrid(np.linspace(x0, x0 + width, nx + 1), np.linspace(y0, y0 + height, ny + 1))
    x = np.column_stack([xs.ravel(), ys.ravel()])
    idx = np.arange((nx + 1) * (ny + 1)).reshape(ny + 1, nx + 1)
    tris = []
    for j in range(ny):
        for i in range(nx):
            a, b, c, d = idx[j, i], idx[j, i + 1], idx[j + 1, i + 1], idx[j + 1, i]
            if (i + j) % 2 == 0:
                tris += [(a, b, c), (a, c, d)]
            else:
                tris += [(a, b, d), (b, c, d)]
    return x, np.array(tris, dtype=np.int64)


def gmsh_rect(width, height, size, *, seed_jitter=True):
    """Unstructured gmsh triangulation of [0, width] x [0, height]."""
    import gmsh

    gmsh.initialize()
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setNumber("General.NumThreads", 1)
        gmsh.model.add("rect")
        gmsh.model.occ.addRectangle(0, 0, 0, width, height)
        gmsh.model.occ.synchronize()
        gmsh.option.setNumber("Mesh.MeshSizeMax", size)
        gmsh.option.setNumber("Mesh.MeshSizeMin", size * (0.5 if seed_jitter else 1.0))
        gmsh.model.mesh.generate(2)
        return _gmsh_tris()
    finally:
        gmsh.finalize()


def gmsh_quarter_hole(a, side, h_hole, h_far):
    """Quarter plate [0, side]^2 minus the disc of radius a at the origin, refined at the
    hole (size h_hole growing to h_far)."""
    import gmsh

    gmsh.initialize()
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setNumber("General.NumThreads", 1)
        gmsh.model.add("kirsch")
        occ = gmsh.model.occ
        r = occ.addRectangle(0, 0, 0, side, side)
        d = occ.addDisk(0, 0, 0, a, a)
        occ.cut([(2, r)], [(2, d)])
        occ.synchronize()
        curves = [c for _, c in gmsh.model.getEntities(1)]
        hole = [c for c in curves
                if max(gmsh.model.getBoundingBox(1, c)[3:5]) < a * (1 + 1e-6)
                and gmsh.model.getBoundingBox(1, c)[3] > 1e-3 * a
                and gmsh.model.getBoundingBox(1, c)[4] > 1e-3 * a]
        f = gmsh.model.mesh.field
        fd = f.add("Distance")
        f.setNumbers(fd, "CurvesList", hole)
        f.setNumber(fd, "Sampling", 200)
        ft = f.add("Threshold")
        f.setNumber(ft, "InField", fd)
        f.setNumber(ft, "SizeMin", h_hole)
        f.setNumber(ft, "SizeMax", h_far)
        f.setNumber(ft, "DistMin", 0.0)
        f.setNumber(ft, "DistMax", 0.6 * side)
        f.setAsBackgroundMesh(ft)
        gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
        gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
        gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
        gmsh.model.mesh.generate(2)
        return _gmsh_tris()
    finally:
        gmsh.finalize()


def _gmsh_tris():
    import gmsh

    tags, coords, _ = gmsh.model.mesh.getNodes()
    x = coords.reshape(-1, 3)[:, :2]
    _, _, enodes = gmsh.model.mesh.getElements(2)
    tris = np.asarray(enodes[0], dtype=np.int64).reshape(-1, 3)
    index = {int(t): i for i, t in enumerate(tags)}
    tris = np.vectorize(index.__getitem__)(tris)
    used = np.unique(tris)
    remap = -np.ones(len(x), np.int64)
    remap[used] = np.arange(len(used))
    return x[used], remap[tris]


def rect_blockmesh(x, tris, width, height, *, tol=1e-9):
    """One-block BlockMesh of a rectangle with bnd_nodes / bnd_edge (BOTTOM..LEFT) filled."""
    bm = BlockMesh.from_blocks([(x, tris)])
    loop = bm.block_loops[0]
    segs = np.column_stack([loop, np.roll(loop, -1)])
    p = bm.node_x[segs]
    mid = p.mean(axis=1)
    edge = np.full(len(segs), -1)
    edge[np.abs(mid[:, 1]) < tol * height + 1e-12] = BOTTOM
    edge[np.abs(mid[:, 0] - width) < tol * width + 1e-12] = RIGHT
    edge[np.abs(mid[:, 1] - height) < tol * height + 1e-12] = TOP
    edge[np.abs(mid[:, 0]) < tol * width + 1e-12] = LEFT
    return BlockMesh(bm.node_x, bm.zone_nodes, bm.block_node_start, bm.block_zone_start,
                     bm.block_loops, bnd_nodes=segs, bnd_edge=edge)


def report(case: str, **values) -> None:
    """Print measured errors and store them in out/verification/mechanics.json (the numbers
    quoted in docs/verification.md come from there)."""
    import json
    from pathlib import Path

    print(f"[verification] {case}: " + ", ".join(f"{k}={v:.3e}" if isinstance(v, float)
                                               else f"{k}={v}" for k, v in values.items()))
    import fcntl
    import os

    path = Path(__file__).resolve().parents[1] / "out" / "verification" / "mechanics.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    # the suite's processes (pytest -n) add their cases to the same file: one at a time
    # (a lock), and each write whole (a temporary file renamed), so no case is lost and no
    # reader sees a file cut short
    with open(path.with_suffix(".lock"), "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        data = json.loads(path.read_text()) if path.exists() else {}
        data[case] = {k: (float(v) if isinstance(v, float | np.floating) else v)
                      for k, v in values.items()}
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(json.dumps(data, indent=1, sort_keys=True))
        os.replace(tmp, path)


def rock(plane: str = "strain"):
    """The rock of the paper-sized tests: E = 10 GPa, nu = 0.25, rho = 2600 kg/m^3."""
    from dfem.mechanics.materials import ElasticMaterial

    return ElasticMaterial(10e9, 0.25, 2600.0, plane=plane)
