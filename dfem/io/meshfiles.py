"""BlockMesh files: gmsh ``.msh`` (format 4.1, through the gmsh API) and VTU (meshio).

Both read back (through meshio) into an identical BlockMesh. The VTU holds:

- ``triangle`` cells (the zones) with cell data ``block`` (block id) and ``kind`` = -1;
- ``line`` cells for every interface segment (nodes a0, a1 of side A) with ``kind``
  (1 flaw, 2 joint), ``block`` (block of side A), ``partner_block``, ``partner0`` and
  ``partner1`` (the coincident nodes b0, b1 of side B), ``joint`` (joint index or -1) and
  ``dzmin`` [m];
- ``line`` cells for every specimen-boundary segment with ``kind`` = 0 and ``outline_edge``.

Nodes are the BlockMesh's own (each block its own copy of interface nodes), z = 0.
:func:`read_gmsh_blocks` instead reads a user's own gmsh mesh, whose physical surfaces mark
blocks and whose physical curves named ``joint*`` mark joints.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from dfem.errors import DfemInputError
from dfem.geometry.tessellation import BOUNDARY, JOINT
from dfem.io.results import atomic_target, write_json
from dfem.meshing.blockmesh import BlockMesh, boundary_loop


def to_meshio(mesh: BlockMesh):
    """The BlockMesh as a ``meshio.Mesh`` (zones + interface and boundary line cells)."""
    import meshio

    ni, nbnd, nz = len(mesh.iface_nodes), len(mesh.bnd_nodes), mesh.zone_count
    lines = np.vstack([mesh.iface_nodes[:, :2], mesh.bnd_nodes]).astype(np.int64)
    zone_block = mesh.zone_block()

    def cat(zone_val, iface_val, bnd_val, dtype):
        return [
            np.asarray(zone_val, dtype=dtype),
            np.concatenate([np.asarray(iface_val, dtype=dtype), np.asarray(bnd_val, dtype=dtype)]),
        ]

    m1 = np.full(nz, -1)
    cell_data = {
        "block": cat(zone_block, mesh.iface_blocks[:, 0], _bnd_block(mesh), np.int64),
        "kind": cat(m1, mesh.iface_kind, np.full(nbnd, BOUNDARY), np.int64),
        "partner_block": cat(m1, mesh.iface_blocks[:, 1], np.full(nbnd, -1), np.int64),
        "partner0": cat(m1, mesh.iface_nodes[:, 2], np.full(nbnd, -1), np.int64),
        "partner1": cat(m1, mesh.iface_nodes[:, 3], np.full(nbnd, -1), np.int64),
        "joint": cat(m1, mesh.iface_joint, np.full(nbnd, -1), np.int64),
        "outline_edge": cat(m1, np.full(ni, -1), mesh.bnd_edge, np.int64),
        "dzmin": cat(np.zeros(nz), mesh.iface_dzmin, np.zeros(nbnd), np.float64),
        # gmsh needs these two to keep the cells apart on reading
        "gmsh:physical": cat(zone_block + 1, np.full(ni, 1), np.full(nbnd, 2), np.int64),
        "gmsh:geometrical": cat(zone_block + 1, np.full(ni, 1), np.full(nbnd, 2), np.int64),
    }
    pts = np.column_stack([mesh.node_x, np.zeros(mesh.node_count)])
    return meshio.Mesh(
        pts, [("triangle", mesh.zone_nodes.astype(np.int64)), ("line", lines)], cell_data=cell_data
    )


def _bnd_block(mesh: BlockMesh) -> np.ndarray:
    return np.searchsorted(mesh.block_node_start, mesh.bnd_nodes[:, 0], side="right") - 1


def _atomic_write(path: Path, write) -> None:
    with atomic_target(path) as tmp:
        write(tmp)


def write_msh(mesh: BlockMesh, path: str | Path) -> None:
    """Write gmsh ``.msh`` with the gmsh API (binary 4.1: exact doubles, deterministic bytes).

    Each block is a discrete surface with its own nodes and a physical surface
    ``block N``; interface segments (side A) are line elements in physical curves ``flaw``
    and ``joint J``; specimen-boundary segments in physical curves ``outline E``. Partner
    nodes and dZ_min are not stored: :func:`read_blockmesh` recovers them from the
    coincident node copies, exactly.
    """
    from dfem.meshing.zoning import gmsh_session

    gmsh = gmsh_session()
    try:
        gmsh.model.add("dfem")
        xyz = np.column_stack([mesh.node_x, np.zeros(mesh.node_count)])
        etag = 1
        for b in range(mesh.block_count):
            n0, n1 = mesh.block_node_start[b], mesh.block_node_start[b + 1]
            z0, z1 = mesh.block_zone_start[b], mesh.block_zone_start[b + 1]
            gmsh.model.addDiscreteEntity(2, b + 1)
            gmsh.model.mesh.addNodes(2, b + 1, np.arange(n0 + 1, n1 + 1), xyz[n0:n1].ravel())
            nz = z1 - z0
            gmsh.model.mesh.addElementsByType(
                b + 1, 2, np.arange(etag, etag + nz), (mesh.zone_nodes[z0:z1] + 1).ravel()
            )
            etag += nz
            gmsh.model.addPhysicalGroup(2, [b + 1], b + 1, name=f"block {b}")
        groups = []  # (name, segments)
        flaw = mesh.iface_kind != JOINT
        groups.append(("flaw", mesh.iface_nodes[flaw, :2]))
        for j in np.unique(mesh.iface_joint[~flaw]):
            sel = (~flaw) & (mesh.iface_joint == j)
            groups.append((f"joint {int(j)}", mesh.iface_nodes[sel, :2]))
        for e in np.unique(mesh.bnd_edge):
            groups.append((f"outline {int(e)}", mesh.bnd_nodes[mesh.bnd_edge == e]))
        for c, (name, seg) in enumerate(groups, start=1):
            gmsh.model.addDiscreteEntity(1, c)
            if len(seg):
                gmsh.model.mesh.addElementsByType(
                    c, 1, np.arange(etag, etag + len(seg)), (seg + 1).ravel()
                )
                etag += len(seg)
            gmsh.model.addPhysicalGroup(1, [c], c, name=name)
        gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
        gmsh.option.setNumber("Mesh.Binary", 1)  # exact doubles
        gmsh.option.setNumber("Mesh.SaveAll", 1)
        _atomic_write(Path(path), gmsh.write)
    finally:
        gmsh.finalize()


def write_mesh_outputs(meshed, outdir: str | Path, *, picture: bool = True) -> dict:
    """``mesh.msh``, ``mesh.vtu``, ``summary.json`` and ``tessellation.png`` into ``outdir``."""
    from dfem.io.plot import plot_tessellation

    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    write_msh(meshed.mesh, out / "mesh.msh")
    write_vtu(meshed.mesh, out / "mesh.vtu")
    summary = meshed.summary()
    write_json(out / "summary.json", summary)
    if picture:
        with atomic_target(out / "tessellation.png") as tmp:
            plot_tessellation(meshed.tessellation, meshed.mesh, tmp, title=meshed.scene.title)
    return summary


def write_vtu(mesh: BlockMesh, path: str | Path) -> None:
    """Write VTU (for ParaView / pyvista)."""
    import meshio

    m = to_meshio(mesh)
    del m.cell_data["gmsh:physical"], m.cell_data["gmsh:geometrical"]
    _atomic_write(Path(path), lambda p: meshio.write(p, m, file_format="vtu"))


def read_blockmesh(path: str | Path) -> BlockMesh:
    """Read a ``.msh`` or ``.vtu`` file written by :func:`write_msh` / :func:`write_vtu`."""
    import meshio

    try:
        m = meshio.read(str(path))
    except (Exception, SystemExit) as exc:  # meshio raises many kinds (even SystemExit)
        raise DfemInputError("mesh file", str(path), f"cannot be read ({exc})") from None
    if "partner0" in m.cell_data:
        return _from_vtu_data(m)
    if "gmsh:physical" in m.cell_data and any(k.startswith("block ") for k in (m.field_data or {})):
        return _from_msh_groups(m)
    raise DfemInputError(
        "mesh file",
        str(path),
        "is not a dfem block mesh; read a gmsh mesh of your own with read_gmsh_blocks()",
    )


def _blocks_from_triangles(x, tri, zb):
    nb = int(zb.max()) + 1
    node_block = np.zeros(len(x), dtype=np.int64)
    node_block[tri.ravel()] = np.repeat(zb, 3)
    block_node_start = np.searchsorted(node_block, np.arange(nb + 1)).astype(np.int64)
    block_zone_start = np.searchsorted(zb, np.arange(nb + 1)).astype(np.int64)
    loops = [
        boundary_loop(tri[block_zone_start[b] : block_zone_start[b + 1]], x) for b in range(nb)
    ]
    return node_block, block_node_start, block_zone_start, loops


def _partner(tree, x, node_block, nodes, blk):
    """Coincident copy of each node in another block that also holds the next node."""
    out = np.full(len(nodes), -1, dtype=np.int64)
    for k, (a0, a1) in enumerate(nodes):
        c0 = [i for i in tree.query_ball_point(x[a0], 0.0) if node_block[i] != blk[k]]
        c1 = {node_block[i]: i for i in tree.query_ball_point(x[a1], 0.0)}
        for i in c0:
            if node_block[i] in c1:
                out[k] = i
                break
    return out


def _from_msh_groups(m) -> BlockMesh:
    from scipy.spatial import cKDTree

    from dfem.meshing.zoning import segment_dzmin

    names = {(int(v[0]), int(v[1])): k for k, v in m.field_data.items()}
    phys = m.cell_data["gmsh:physical"]
    tris, zb, segs = [], [], {}
    for c, p in zip(m.cells, phys, strict=True):
        p = np.asarray(p, dtype=np.int64)
        if c.type == "triangle":
            tris.append(c.data)
            zb.append(np.array([int(names[(int(t), 2)].split()[1]) for t in p], dtype=np.int64))
        elif c.type == "line":
            for t in np.unique(p):
                segs.setdefault(names[(int(t), 1)], []).append(c.data[p == t])
    tri = np.vstack(tris).astype(np.int64)
    zb = np.concatenate(zb)
    x = np.asarray(m.points[:, :2], dtype=np.float64)
    node_block, bns, bzs, loops = _blocks_from_triangles(x, tri, zb)
    tree = cKDTree(x)

    a_nodes, kinds, joints = [], [], []
    for name in sorted(segs, key=lambda s: (s != "flaw", s)):
        if name == "flaw" or name.startswith("joint "):
            s = np.vstack(segs[name]).astype(np.int64)
            a_nodes.append(s)
            kinds.append(np.full(len(s), JOINT if name != "flaw" else 1, dtype=np.int8))
            joints.append(np.full(len(s), int(name.split()[1]) if name != "flaw" else -1))
    a = np.vstack(a_nodes) if a_nodes else np.zeros((0, 2), dtype=np.int64)
    blk_a = node_block[a[:, 0]]
    b0 = _partner(tree, x, node_block, a, blk_a)
    b1 = np.array(
        [
            next(i for i in tree.query_ball_point(x[a1], 0.0) if node_block[i] == node_block[p])
            for a1, p in zip(a[:, 1], b0, strict=True)
        ],
        dtype=np.int64,
    )
    iface_nodes = np.column_stack([a, b0, b1])
    iface_blocks = np.column_stack([blk_a, node_block[b0]])
    kind = np.concatenate(kinds) if kinds else np.zeros(0, dtype=np.int8)
    joint = np.concatenate(joints).astype(np.int64) if joints else np.zeros(0, dtype=np.int64)
    dz = segment_dzmin(x, tri, iface_nodes)
    isort = np.lexsort((iface_nodes[:, 0], iface_blocks[:, 0]))
    bnd, bedge = [], []
    for name, s in segs.items():
        if name.startswith("outline "):
            s = np.vstack(s).astype(np.int64)
            bnd.append(s)
            bedge.append(np.full(len(s), int(name.split()[1]), dtype=np.int64))
    bnd = np.vstack(bnd) if bnd else np.zeros((0, 2), dtype=np.int64)
    bedge = np.concatenate(bedge) if bedge else np.zeros(0, dtype=np.int64)
    bsort = np.lexsort((bnd[:, 0], bedge))
    return BlockMesh(
        node_x=x,
        zone_nodes=tri,
        block_node_start=bns,
        block_zone_start=bzs,
        block_loops=loops,
        iface_nodes=iface_nodes[isort],
        iface_blocks=iface_blocks[isort],
        iface_kind=kind[isort],
        iface_joint=joint[isort],
        iface_dzmin=dz[isort],
        bnd_nodes=bnd[bsort],
        bnd_edge=bedge[bsort],
        block_tag=np.arange(len(bns) - 1, dtype=np.int64),
    )


def _from_vtu_data(m) -> BlockMesh:
    tri = np.vstack([c.data for c in m.cells if c.type == "triangle"]).astype(np.int64)
    lin = np.vstack([c.data for c in m.cells if c.type == "line"]).astype(np.int64)

    def field(name, kind):
        vals = [
            np.asarray(d).reshape(-1)
            for c, d in zip(m.cells, m.cell_data[name], strict=True)
            if c.type == kind
        ]
        return np.concatenate(vals)

    zb = field("block", "triangle").astype(np.int64)
    kind = field("kind", "line").astype(np.int64)
    x = np.asarray(m.points[:, :2], dtype=np.float64)
    _, block_node_start, block_zone_start, loops = _blocks_from_triangles(x, tri, zb)
    nb = len(block_node_start) - 1
    isf = kind != BOUNDARY
    ib = ~isf
    iface_nodes = np.column_stack(
        [lin[isf], field("partner0", "line")[isf], field("partner1", "line")[isf]]
    ).astype(np.int64)
    return BlockMesh(
        node_x=x,
        zone_nodes=tri,
        block_node_start=block_node_start,
        block_zone_start=block_zone_start,
        block_loops=loops,
        iface_nodes=iface_nodes,
        iface_blocks=np.column_stack(
            [field("block", "line")[isf], field("partner_block", "line")[isf]]
        ).astype(np.int64),
        iface_kind=kind[isf].astype(np.int8),
        iface_joint=field("joint", "line")[isf].astype(np.int64),
        iface_dzmin=field("dzmin", "line")[isf].astype(np.float64),
        bnd_nodes=lin[ib],
        bnd_edge=field("outline_edge", "line")[ib].astype(np.int64),
        block_tag=np.arange(nb, dtype=np.int64),
    )


def _check_orientation_and_overlap(path, x, tri, tag, area2) -> None:
    """Inverted triangles inside a block and blocks that overlap are errors."""
    import shapely

    polys = {}
    for t in np.unique(tag):
        sel = tag == t
        pos = int(np.count_nonzero(area2[sel] > 0))
        neg = int(np.count_nonzero(sel)) - pos
        if min(pos, neg) > 0:
            minority = area2 < 0 if neg < pos else area2 > 0
            k = int(np.flatnonzero(sel & minority)[0])
            raise DfemInputError(
                "mesh file", path,
                f"has {min(pos, neg)} inverted triangles in physical surface {int(t)} (their "
                f"orientation is opposite to the rest of the block: a folded mesh), e.g. "
                f"triangle {k}; remesh the surface")
        polys[int(t)] = shapely.union_all(shapely.polygons(x[tri[sel]]))
    total = sum(p.area for p in polys.values())
    keys = sorted(polys)
    tree = shapely.STRtree([polys[k] for k in keys])
    for i, k in enumerate(keys):
        for j in tree.query(polys[k]):
            if j <= i:
                continue
            ov = polys[k].intersection(polys[keys[j]]).area
            if ov > 1e-9 * total:  # touching blocks share edges only: zero area to round-off
                raise DfemInputError(
                    "mesh file", path,
                    f"physical surfaces {k} and {keys[j]} overlap (area {ov:.3g} m^2); blocks "
                    "must only share edges")


def read_gmsh_blocks(path: str | Path) -> BlockMesh:
    """Read one's own gmsh mesh as blocks: each physical surface group is one block.

    Physical curves whose name starts with ``joint`` mark joint interfaces; the other
    interfaces between blocks are flaws. The joint index of a joint interface
    (``iface_joint``) is the physical tag of its curve: give its material and aperture to
    :meth:`dfem.Contacts.build` as ``joints={tag: JointSpec(material, aperture)}``.
    Specimen-boundary segments take the tag of the physical curve they lie on
    (``bnd_edge``), -1 when none. A block meshed clockwise throughout (a surface with its
    normal along -z) is re-oriented.

    Parameters
    ----------
    path : str or Path
        A gmsh ``.msh`` file of triangles, coordinates in [m].

    Returns
    -------
    BlockMesh
        The blocks, their zones and interfaces, for :meth:`dfem.ModelBuilder.add_blocks`.

    Raises
    ------
    DfemInputError
        For a file that cannot be read, has no triangles, no physical surfaces, degenerate
        triangles, inverted triangles (orientation opposite to the rest of their block: a
        folded mesh), or blocks that overlap.
    """
    import meshio

    from dfem.meshing.zoning import split_blocks

    try:
        m = meshio.read(str(path))
    except (Exception, SystemExit) as exc:  # meshio raises many kinds (even SystemExit)
        raise DfemInputError(
            "mesh file", str(path), f"cannot be read as a gmsh mesh ({exc})"
        ) from None
    tris = [i for i, c in enumerate(m.cells) if c.type == "triangle"]
    if not tris:
        raise DfemInputError("mesh file", str(path), "must contain triangles (a 2D gmsh mesh)")
    phys = m.cell_data.get("gmsh:physical")
    if phys is None:
        raise DfemInputError(
            "mesh file", str(path), "must mark blocks with physical surface groups"
        )
    tri = np.vstack([m.cells[i].data for i in tris]).astype(np.int64)
    tag = np.concatenate([np.asarray(phys[i]) for i in tris]).astype(np.int64)
    if np.any(tag <= 0):
        raise DfemInputError(
            "mesh file", str(path), "has triangles outside any physical surface group"
        )
    x = np.asarray(m.points[:, :2], dtype=np.float64)
    p = x[tri]
    area2 = (p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1]) - (p[:, 1, 1] - p[:, 0, 1]) * (
        p[:, 2, 0] - p[:, 0, 0]
    )
    scale = float(np.max(np.ptp(x[np.unique(tri)], axis=0))) ** 2
    bad = np.flatnonzero(np.abs(area2) <= 1e-14 * scale)  # zero area to round-off
    if len(bad):
        raise DfemInputError(
            "mesh file",
            str(path),
            f"has {len(bad)} degenerate (zero-area) triangles, e.g. triangle {int(bad[0])}",
        )
    _check_orientation_and_overlap(str(path), x, tri, tag, area2)
    joint_tags = {
        int(v[0])
        for k, v in (m.field_data or {}).items()
        if k.lower().startswith("joint") and int(v[1]) == 1
    }
    edge_info, bnd_of = {}, {}
    for i, c in enumerate(m.cells):
        if c.type != "line":
            continue
        for (a, b), t in zip(c.data, np.asarray(phys[i]), strict=True):
            k = (int(min(a, b)), int(max(a, b)))
            bnd_of[k] = int(t)
            if int(t) in joint_tags:
                edge_info[k] = (JOINT, int(t))
    return split_blocks(x, tri, tag, edge_info, bnd_edge_of=bnd_of)
