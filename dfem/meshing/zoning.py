"""Zoning the blocks with gmsh: Tessellation -> BlockMesh.

Every block polygon becomes a gmsh plane surface; neighbouring blocks share the gmsh curve of
their common edge, so the zoning conforms across every interface (the two sides have
coincident nodes). :func:`split_blocks` then gives each block its own copy of the nodes on
its boundary and records, for every interface segment, the pair of node pairs, its kind and
``dZ_min`` (the smallest width of the adjoining zones normal to the interface, the paper's
Fig. 6) used by the Eq. (7) stiffness.

gmsh is imported inside the functions that need it, so ``import dfem`` stays light.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dfem.errors import DfemInputError
from dfem.geometry._gmsh import gmsh_session
from dfem.geometry.tessellation import BOUNDARY, FLAW, JOINT, Tessellation
from dfem.meshing.blockmesh import BlockMesh, boundary_loop


@dataclass(frozen=True)
class MeshQuality:
    """Zone quality figures of a BlockMesh."""

    min_angle_deg: float  #: smallest interior angle of any zone [degrees]
    min_altitude: float  #: smallest altitude of any zone [m] (sets the time step)
    min_dzmin: float  #: smallest dZ_min over the interfaces [m] (sets the Eq. 7 stiffness)
    zone_count: int

    def as_dict(self) -> dict:
        return {
            "min_angle_deg": self.min_angle_deg,
            "min_altitude": self.min_altitude,
            "min_dzmin": self.min_dzmin,
            "zones": self.zone_count,
        }


#: zones above which meshing is refused (hours of meshing, tens of GB; a typo like 1e-6)
MAX_ZONES = 2_000_000


def eq7_normal_stiffness(young_modulus, poisson_ratio, dzmin, factor: float = 1.0):
    """Eq. (7) of the paper: kn = factor * (K + 4G/3) / dZ_min  [Pa/m].

    K and G are the bulk and shear moduli of the block material; K + 4G/3 is the P-wave
    (constrained) modulus E (1 - nu) / ((1 + nu) (1 - 2 nu)). ``factor`` is the stiffness
    multiplier (Itasca allows up to 10). Works element-wise on arrays of ``dzmin``.
    """
    E = float(young_modulus)
    nu = float(poisson_ratio)
    K = E / (3.0 * (1.0 - 2.0 * nu))
    G = E / (2.0 * (1.0 + nu))
    return factor * (K + 4.0 * G / 3.0) / np.asarray(dzmin, dtype=np.float64)


def _corner_sizes(tess, zone_size, span, block_zone_size, block_key, vertex_zone_floor):
    """gmsh's target size at every tessellation corner and the largest size [m] (see
    :func:`mesh_tessellation`)."""
    point_size = np.full(len(tess.vertices), zone_size)
    size_max = zone_size
    if block_zone_size is not None:
        bs = np.asarray(block_zone_size, dtype=np.float64)
        if bs.shape != (len(tess.blocks),):
            raise DfemInputError(
                block_key, bs.shape, f"needs one size per block ({len(tess.blocks)})"
            )
        bad = ~np.isfinite(bs) | (bs <= 0.0) | (bs > span)
        if bad.any():
            raise DfemInputError(
                block_key, float(bs[bad][0]), f"must be a length in (0, {span:g}] m"
            )
        point_size = np.full(len(tess.vertices), np.inf)
        for bi, poly in enumerate(tess.blocks):
            idx = np.asarray(poly, dtype=np.int64)
            point_size[idx] = np.minimum(point_size[idx], bs[bi])
        size_max = float(bs.max())
    if vertex_zone_floor is not None:
        floor = np.asarray(vertex_zone_floor, dtype=np.float64)
        if floor.shape != point_size.shape or not np.all(floor <= size_max * (1 + 1e-12)):
            raise ValueError("vertex_zone_floor needs one size per vertex, at most the largest")
        point_size = np.maximum(point_size, floor)
    return point_size, size_max


def _check_zone_count(tess, zone_size: float, key: str) -> None:
    """DfemInputError when equilateral zones of ``zone_size`` would number more than
    MAX_ZONES."""
    r = np.asarray(tess.region, dtype=np.float64)
    area = 0.5 * abs(
        float(np.dot(r[:, 0], np.roll(r[:, 1], -1)) - np.dot(r[:, 1], np.roll(r[:, 0], -1)))
    )
    est = area / (0.25 * np.sqrt(3.0) * zone_size**2)  # equilateral triangles of that size
    if est > MAX_ZONES:
        raise DfemInputError(
            key,
            zone_size,
            f"too small: about {est:.3g} zones, more than "
            f"{MAX_ZONES:g} (use >= {np.sqrt(area / (0.433 * MAX_ZONES)):.3g} m)",
        )


def _read_mesh(gmsh, tess):
    """gmsh's 2D mesh of the blocks: (points, per-block triangles, their block, the
    (kind, joint) of every mesh edge on a tessellation edge)."""
    tags, coords, _ = gmsh.model.mesh.getNodes()
    order = np.argsort(tags)
    tags = tags[order]
    pts = coords.reshape(-1, 3)[order, :2]
    tag_to_idx = np.full(int(tags.max()) + 1, -1, dtype=np.int64)
    tag_to_idx[tags.astype(np.int64)] = np.arange(len(tags))
    tris, tri_block = [], []
    for bi in range(len(tess.blocks)):
        et, _, en = gmsh.model.mesh.getElements(2, bi + 1)
        if len(et) != 1 or et[0] != 2:
            raise RuntimeError(f"gmsh did not mesh block {bi} into triangles")
        t = tag_to_idx[np.asarray(en[0], dtype=np.int64)].reshape(-1, 3)
        tris.append(t)
        tri_block.append(np.full(len(t), bi, dtype=np.int64))
    edge_kind = {}
    for e in range(len(tess.edges)):
        _, _, en = gmsh.model.mesh.getElements(1, e + 1)
        seg = tag_to_idx[np.asarray(en[0], dtype=np.int64)].reshape(-1, 2)
        info = (int(tess.edge_kind[e]), int(tess.edge_joint[e]))
        for p, q in seg:
            edge_kind[(min(p, q), max(p, q))] = info
    return pts, tris, tri_block, edge_kind


def mesh_tessellation(
    tess: Tessellation,
    zone_size: float,
    *,
    algorithm: int = 6,
    key: str = "mesh.zone_size",
    block_zone_size=None,
    block_key: str = "mesh.outer_zone_size",
    vertex_zone_floor=None,
) -> BlockMesh:
    """Mesh every block of ``tess`` into triangles of about ``zone_size`` [m] with gmsh.

    ``algorithm`` is the gmsh 2D algorithm (6 = Frontal-Delaunay: good angles; 5 = Delaunay).
    ``block_zone_size``: optional per-block target sizes [m] (one per block). Every block
    corner then gets the smallest size of the blocks it belongs to and gmsh grades each
    block from its corners inwards, so a coarse block next to a fine one is fine along their
    shared edge (one 1D mesh per shared edge: the two sides keep coincident node pairs) and
    coarsens away from it.
    ``vertex_zone_floor``: optional per-vertex lower bounds [m] of those corner sizes (one
    per tessellation vertex, at most the largest block size), e.g. the band model's sizes
    graded away from the shear plane (:func:`dfem.meshing.scene_mesh.vertex_zone_floor`).
    The result is deterministic: the same tessellation gives the same mesh, node for node.
    """
    zone_size = float(zone_size)
    span = float(np.max(np.ptp(tess.region, axis=0)))
    if not np.isfinite(zone_size) or zone_size <= 0.0:
        raise DfemInputError(key, zone_size, "must be a positive length [m]")
    if zone_size > span:
        raise DfemInputError(key, zone_size, f"must not exceed the specimen size {span:g} m")
    point_size, size_max = _corner_sizes(tess, zone_size, span, block_zone_size, block_key,
                                         vertex_zone_floor)
    _check_zone_count(tess, zone_size, key)
    gmsh = gmsh_session()
    try:
        gmsh.model.add("dfem")
        geo = gmsh.model.geo
        for i, (x, y) in enumerate(tess.vertices):
            geo.addPoint(float(x), float(y), 0.0, float(point_size[i]), i + 1)
        edge_id = {}
        for e, (a, b) in enumerate(tess.edges):
            geo.addLine(int(a) + 1, int(b) + 1, e + 1)
            edge_id[(int(a), int(b))] = e + 1
            edge_id[(int(b), int(a))] = -(e + 1)
        for bi, poly in enumerate(tess.blocks):
            p = [int(v) for v in poly]
            curves = [edge_id[(p[k], p[(k + 1) % len(p)])] for k in range(len(p))]
            geo.addCurveLoop(curves, bi + 1, reorient=False)
            geo.addPlaneSurface([bi + 1], bi + 1)
        geo.synchronize()
        gmsh.option.setNumber("Mesh.Algorithm", algorithm)
        gmsh.option.setNumber("Mesh.MeshSizeMax", size_max)
        gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
        gmsh.model.mesh.generate(2)
        pts, tris, tri_block, edge_kind = _read_mesh(gmsh, tess)
    finally:
        gmsh.finalize()
    pts = _snap_to_tessellation(pts, tess)
    return split_blocks(
        pts,
        np.vstack(tris),
        np.concatenate(tri_block),
        edge_kind,
        region=tess.region,
    )


def _snap_to_tessellation(pts: np.ndarray, tess: Tessellation) -> np.ndarray:
    """Put gmsh's copies of the tessellation corners exactly on the input coordinates."""
    from scipy.spatial import cKDTree

    d, i = cKDTree(pts).query(tess.vertices)
    scale = float(np.max(np.ptp(tess.region, axis=0)))
    close = d < 1e-9 * scale  # gmsh copies corner coordinates; anything farther is not a copy
    out = pts.copy()
    out[i[close]] = tess.vertices[close]
    return out


def _oriented_by_block(points, tris, tri_block):
    """The triangles counter-clockwise and sorted by block (stable), with the blocks
    renumbered 0..nb-1: (tris, tri_block, twice the areas, the original labels)."""
    tris = np.asarray(tris, dtype=np.int64).copy()
    p = points[tris]
    cross = (p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1]) - (p[:, 1, 1] - p[:, 0, 1]) * (
        p[:, 2, 0] - p[:, 0, 0]
    )
    flip = cross < 0
    tris[flip] = tris[flip][:, [0, 2, 1]]
    labels, tri_block = np.unique(np.asarray(tri_block), return_inverse=True)
    order = np.argsort(tri_block, kind="stable")
    return tris[order], tri_block[order], np.abs(cross[order]), labels


def _half_edges(tris, tri_block, n: int):
    """Half-edges i->j of each triangle (CCW inside its block), grouped by mesh edge:
    (he_i, he_j, he_tri, he_blk, lo, hi, the order that groups them, group starts, group
    sizes). ValueError if an edge is shared by more than two triangles."""
    he_i = tris[:, [0, 1, 2]].ravel()
    he_j = tris[:, [1, 2, 0]].ravel()
    he_tri = np.repeat(np.arange(len(tris)), 3)
    he_blk = tri_block[he_tri]
    lo, hi = np.minimum(he_i, he_j), np.maximum(he_i, he_j)
    ekey = lo * n + hi
    srt = np.lexsort((he_blk, ekey))
    ekey_s = ekey[srt]
    starts = np.flatnonzero(np.r_[True, ekey_s[1:] != ekey_s[:-1]])
    counts = np.diff(np.r_[starts, len(ekey_s)])
    if np.any(counts > 2):
        raise ValueError("mesh is not a manifold: an edge is shared by more than two triangles")
    return he_i, he_j, he_tri, he_blk, lo, hi, srt, starts, counts


def _interface_kinds(edge_info: dict, lo, hi):
    """(kind, joint index) of each interface segment (lo, hi): FLAW unless ``edge_info``
    marks it JOINT."""
    kinds = np.full(len(lo), FLAW, dtype=np.int8)
    joints = np.full(len(lo), -1, dtype=np.int64)
    for k, (a, b) in enumerate(zip(lo, hi, strict=True)):
        info = edge_info.get((int(a), int(b)))
        if info is not None and info[0] == JOINT:
            kinds[k], joints[k] = JOINT, info[1]
    return kinds, joints


def _boundary_tags(bnd_edge_of, region, points, lo, hi, he_i, he_j) -> np.ndarray:
    """The tag of each specimen-boundary segment: from ``bnd_edge_of``, else the nearest
    edge of the outline ``region``, else -1."""
    if bnd_edge_of is not None:
        return np.array([bnd_edge_of.get((int(a), int(b)), -1)
                         for a, b in zip(lo, hi, strict=True)], dtype=np.int64)
    if region is not None:
        return _outline_edge(0.5 * (points[he_i] + points[he_j]), region)
    return np.full(len(lo), -1, dtype=np.int64)


def split_blocks(
    points: np.ndarray,
    tris: np.ndarray,
    tri_block: np.ndarray,
    edge_info: dict | None = None,
    *,
    region: np.ndarray | None = None,
    bnd_edge_of: dict | None = None,
) -> BlockMesh:
    """Turn a conforming triangulation with a block label per triangle into a BlockMesh.

    Parameters
    ----------
    points : (n, 2) shared node coordinates [m].
    tris : (m, 3) triangles; re-oriented counter-clockwise here.
    tri_block : (m,) block label of each triangle (any integers; renumbered 0..nb-1 in order).
    edge_info : {(i, j) with i < j: (kind, joint)} for mesh edges that lie on tessellation
        edges. Interfaces between blocks not listed are flaws.
    region : specimen outline; when given, each specimen-boundary segment records which
        outline edge it lies on (``bnd_edge``).
    bnd_edge_of : alternatively {(i, j) with i < j: tag} for boundary segments.
    """
    edge_info = edge_info or {}
    points = np.asarray(points, dtype=np.float64)
    tris, tri_block, area2, labels = _oriented_by_block(points, tris, tri_block)
    nb = len(labels)

    # Per-block node copies: key = block * n + global node.
    n = len(points)
    keys = (tri_block[:, None] * n + tris).ravel()
    ukeys, inv = np.unique(keys, return_inverse=True)
    local_tris = inv.reshape(-1, 3)
    node_x = points[ukeys % n]  # copy k: block ukeys[k] // n, global node ukeys[k] % n
    block_node_start = np.searchsorted(ukeys // n, np.arange(nb + 1))
    block_zone_start = np.searchsorted(tri_block, np.arange(nb + 1))

    he_i, he_j, he_tri, he_blk, lo, hi, srt, starts, counts = _half_edges(tris, tri_block, n)

    def copy_index(blk, g):
        return np.searchsorted(ukeys, blk * n + g)

    one = starts[counts == 1]
    two = starts[counts == 2]
    # Interfaces: the two half-edges of an edge in different blocks.
    ha, hb = srt[two], srt[two + 1]
    cross_blk = he_blk[ha] != he_blk[hb]
    ha, hb = ha[cross_blk], hb[cross_blk]
    seg_len = np.hypot(*(points[he_j[ha]] - points[he_i[ha]]).T)
    iface_nodes = np.stack([copy_index(he_blk[ha], he_i[ha]), copy_index(he_blk[ha], he_j[ha]),
                            copy_index(he_blk[hb], he_i[ha]), copy_index(he_blk[hb], he_j[ha])],
                           axis=1)
    iface_blocks = np.stack([he_blk[ha], he_blk[hb]], axis=1)
    dz_a = area2[he_tri[ha]] / seg_len
    dz_b = area2[he_tri[hb]] / seg_len
    iface_dzmin = np.minimum(dz_a, dz_b)
    kinds, joints = _interface_kinds(edge_info, lo[ha], hi[ha])
    # Specimen boundary segments.
    hs = srt[one]
    bnd_nodes = np.stack([copy_index(he_blk[hs], he_i[hs]), copy_index(he_blk[hs], he_j[hs])], 1)
    bnd_edge = _boundary_tags(bnd_edge_of, region, points, lo[hs], hi[hs], he_i[hs], he_j[hs])
    bsort = np.lexsort((bnd_nodes[:, 0], bnd_edge))

    loops = [boundary_loop(local_tris[block_zone_start[b] : block_zone_start[b + 1]], node_x)
             for b in range(nb)]
    isort = np.lexsort((iface_nodes[:, 0], iface_blocks[:, 0]))
    return BlockMesh(
        node_x=node_x,
        zone_nodes=local_tris,
        block_node_start=block_node_start.astype(np.int64),
        block_zone_start=block_zone_start.astype(np.int64),
        block_loops=loops,
        iface_nodes=iface_nodes[isort],
        iface_blocks=iface_blocks[isort],
        iface_kind=kinds[isort],
        iface_joint=joints[isort],
        iface_dzmin=iface_dzmin[isort],
        bnd_nodes=bnd_nodes[bsort],
        bnd_edge=bnd_edge[bsort],
        block_tag=labels.astype(np.int64),
    )


def _outline_edge(mid: np.ndarray, region: np.ndarray) -> np.ndarray:
    """Index of the outline edge nearest to each point."""
    a = region
    b = np.roll(region, -1, axis=0)
    d = b - a
    t = np.clip(((mid[:, None, :] - a[None]) * d[None]).sum(-1) / (d * d).sum(-1)[None], 0.0, 1.0)
    proj = a[None] + t[..., None] * d[None]
    dist = np.hypot(*(mid[:, None, :] - proj).transpose(2, 0, 1))
    return np.argmin(dist, axis=1).astype(np.int64)


def segment_dzmin(x: np.ndarray, tris: np.ndarray, iface_nodes: np.ndarray) -> np.ndarray:
    """dZ_min of interface segments (a0, a1, b0, b1) from the triangles holding each side."""
    p = x[tris]
    area2 = np.abs(
        (p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
        - (p[:, 1, 1] - p[:, 0, 1]) * (p[:, 2, 0] - p[:, 0, 0])
    )
    owner = {}
    for t, (i, j, k) in enumerate(tris.tolist()):
        owner[(i, j)] = owner[(j, k)] = owner[(k, i)] = t
        owner[(j, i)] = owner.setdefault((j, i), t)
        owner[(k, j)] = owner.setdefault((k, j), t)
        owner[(i, k)] = owner.setdefault((i, k), t)
    ta = np.array([owner[(a, b)] for a, b in iface_nodes[:, :2].tolist()], dtype=np.int64)
    tb = np.array([owner[(a, b)] for a, b in iface_nodes[:, 2:].tolist()], dtype=np.int64)
    seg = np.hypot(*(x[iface_nodes[:, 1]] - x[iface_nodes[:, 0]]).T)
    return np.minimum(area2[ta] / seg, area2[tb] / seg)


def quality(mesh: BlockMesh) -> MeshQuality:
    """Smallest zone angle and altitude, smallest interface dZ_min."""
    p = mesh.node_x[mesh.zone_nodes]
    e = np.stack([p[:, 2] - p[:, 1], p[:, 0] - p[:, 2], p[:, 1] - p[:, 0]], axis=1)  # opposite
    L = np.linalg.norm(e, axis=2)
    area2 = np.abs(e[:, 2, 0] * (-e[:, 1, 1]) - e[:, 2, 1] * (-e[:, 1, 0]))
    alt = area2[:, None] / L
    # angle at vertex k between the two edges meeting there
    cosang = []
    for k in range(3):
        u = -e[:, (k + 1) % 3]
        v = e[:, (k + 2) % 3]
        cosang.append((u * v).sum(1) / (np.linalg.norm(u, axis=1) * np.linalg.norm(v, axis=1)))
    ang = np.degrees(np.arccos(np.clip(np.stack(cosang, 1), -1.0, 1.0)))
    return MeshQuality(
        min_angle_deg=float(ang.min()),
        min_altitude=float(alt.min()),
        min_dzmin=float(mesh.iface_dzmin.min()) if len(mesh.iface_dzmin) else float("nan"),
        zone_count=mesh.zone_count,
    )


def interface_counts(mesh: BlockMesh) -> dict:
    """Number of interface segments per kind name, e.g. ``{"flaw": 812, "joint": 14}``."""
    return {
        "flaw": int(np.count_nonzero(mesh.iface_kind == FLAW)),
        "joint": int(np.count_nonzero(mesh.iface_kind == JOINT)),
    }


def node_tributary_lengths(mesh: BlockMesh) -> np.ndarray:
    """Tributary length [m] of every node along interfaces: half of each adjoining segment.

    Indexed by node; nodes that are on no interface get 0. Each side of an interface has its
    own copies, so both sides carry the full interface length.
    """
    out = np.zeros(mesh.node_count)
    a = mesh.iface_nodes
    L = np.linalg.norm(mesh.node_x[a[:, 1]] - mesh.node_x[a[:, 0]], axis=1)
    for c in range(4):
        np.add.at(out, a[:, c], 0.5 * L)
    return out


__all__ = [
    "BOUNDARY",
    "MeshQuality",
    "eq7_normal_stiffness",
    "interface_counts",
    "mesh_tessellation",
    "node_tributary_lengths",
    "quality",
    "split_blocks",
]
