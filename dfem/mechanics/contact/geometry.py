"""Contact geometry: boundary edge tables of the blocks and contacts from mesh interfaces.

Formulation (see docs/theory.md, "Contacts"): node-to-edge contact points. Every boundary
node of every block is a potential contact node; its tributary length is half of each of
its two boundary edges (its "sides"), in the reference configuration. Across a bonded
interface between two deformable blocks both passes exist -- nodes of A against edges of B
and nodes of B against edges of A -- each with weight 1/2, so the interface carries
``kn`` per unit length and no corner of either side can enter the other. Against a rigid
block only the deformable side's nodes carry the interface (weight 1).
"""

from __future__ import annotations

import numpy as np

from dfem.errors import DfemInputError, require
from dfem.geometry.tessellation import FLAW, JOINT


def edge_tables(block_loops, node_count: int, node_x0):
    """Counter-clockwise boundary edges of all blocks.

    Returns a dict of arrays: ``edge_nodes`` (E, 2), ``edge_next``, ``edge_prev``,
    ``edge_block`` (E,), ``edge_len0`` (E,) [m]; ``node_bwd`` / ``node_fwd`` (n,) the edge
    ending / starting at each node (-1 off the boundary); ``bnodes`` the boundary nodes.
    """
    en, nxt, prv, blk = [], [], [], []
    e0 = 0
    for b, lp in enumerate(block_loops):
        lp = np.asarray(lp, np.int64)
        k = len(lp)
        en.append(np.column_stack([lp, np.roll(lp, -1)]))
        idx = np.arange(k)
        nxt.append(e0 + (idx + 1) % k)
        prv.append(e0 + (idx - 1) % k)
        blk.append(np.full(k, b, np.int64))
        e0 += k
    edge_nodes = np.concatenate(en) if en else np.zeros((0, 2), np.int64)
    edge_next = np.concatenate(nxt) if nxt else np.zeros(0, np.int64)
    edge_prev = np.concatenate(prv) if prv else np.zeros(0, np.int64)
    edge_block = np.concatenate(blk) if blk else np.zeros(0, np.int64)
    x = np.asarray(node_x0)
    edge_len0 = np.linalg.norm(x[edge_nodes[:, 1]] - x[edge_nodes[:, 0]], axis=1)
    node_fwd = np.full(node_count, -1, np.int64)
    node_bwd = np.full(node_count, -1, np.int64)
    node_fwd[edge_nodes[:, 0]] = np.arange(len(edge_nodes))
    node_bwd[edge_nodes[:, 1]] = np.arange(len(edge_nodes))
    bnodes = np.flatnonzero(node_fwd >= 0).astype(np.int64)
    return dict(edge_nodes=edge_nodes, edge_next=edge_next, edge_prev=edge_prev,
                edge_block=edge_block, edge_len0=edge_len0, node_fwd=node_fwd,
                node_bwd=node_bwd, bnodes=bnodes)


def edge_between(et, u: int, v: int) -> int:
    """The boundary edge joining nodes u and v (either direction), or -1."""
    e = et["node_fwd"][u]
    if e >= 0 and et["edge_nodes"][e, 1] == v:
        return int(e)
    e = et["node_fwd"][v]
    if e >= 0 and et["edge_nodes"][e, 1] == u:
        return int(e)
    return -1


def _segment_material(mesh, s: int, joints) -> tuple[str, float]:
    """(material name, aperture [m]) of interface segment ``s``: a flaw's, or its joint's
    entry in ``joints`` (material "joint", aperture 0 without one)."""
    kind = int(mesh.iface_kind[s])
    if kind == JOINT:
        j = int(mesh.iface_joint[s])
        jt = joints[j] if 0 <= j < len(joints) else None
        name = getattr(jt, "material", "joint") if jt is not None else "joint"
        ap = float(getattr(jt, "aperture", 0.0)) if jt is not None else 0.0
        require(np.isfinite(ap) and ap >= 0.0, f"joints.{j}.aperture", ap,
                "must be a number >= 0 [m]")
    elif kind == FLAW:
        name, ap = "flaw", 0.0
    else:
        raise DfemInputError("blockmesh.iface_kind", kind, "FLAW (1) or JOINT (2)")
    return name, ap


def interface_sides(mesh, offset, et, joints=(), block_rigid=None, rigid_segments=None):
    """Half-edge contact records of the interfaces of one BlockMesh (both passes).

    Parameters
    ----------
    mesh : BlockMesh
    offset : int, index of the mesh's first node in the model; or an (n,) int array, the
        model node of each mesh node (a mesh whose blocks became rigid bodies in part).
    et : dict from :func:`edge_tables`.
    block_rigid : (model blocks,) flags, optional. Across a deformable-rigid interface only
        the deformable side's nodes carry it, with weight 1; otherwise both passes exist
        with weight 1/2 each (module docstring).
    rigid_segments : dict, optional. For blocks made rigid bodies whose polygon keeps only
        their corners: ``(min, max)`` of a boundary segment's two mesh nodes -> the model
        node (a corner) that starts the rigid edge the segment lies on. Such a block's own
        pass puts its contacts at the two corners of that edge.
    joints : sequence of JointSegment-like objects (``.material``, ``.aperture``) indexed
        by ``mesh.iface_joint``; joints without an entry use material "joint", aperture 0.

    Returns
    -------
    dict of arrays, one row per (node, side): ``node``, ``side`` (1 = the node's backward
    edge, 2 = its forward edge), ``edge`` (target edge of the other block), ``mat_name``
    (list of str), ``aperture`` [m], ``dzmin`` [m], ``half_len`` [m], ``weight``,
    ``segment``.
    """
    rows = {k: [] for k in ("node", "side", "edge", "aperture", "dzmin", "half_len",
                            "weight", "segment")}
    names = []
    x = np.asarray(mesh.node_x)
    if np.ndim(offset) == 0:
        node_map = np.arange(mesh.node_count, dtype=np.int64) + int(offset)
    else:
        node_map = np.asarray(offset, np.int64)
        require(node_map.shape == (mesh.node_count,), "contacts.meshes", node_map.shape,
                "one model node per mesh node")
    rseg = rigid_segments or {}

    def side_edge(u, v):
        c = rseg.get((min(u, v), max(u, v)))
        if c is not None:
            return int(et["node_fwd"][c])
        if node_map[u] < 0 or node_map[v] < 0:
            return -1
        return edge_between(et, int(node_map[u]), int(node_map[v]))

    rigid = np.zeros(len(et["edge_nodes"]), bool) if block_rigid is None else \
        np.asarray(block_rigid)[et["edge_block"]] != 0
    for s in range(len(mesh.iface_nodes)):
        m0, m1, n0, n1 = (int(v) for v in mesh.iface_nodes[s])
        name, ap = _segment_material(mesh, s, joints)
        ea = side_edge(m0, m1)
        eb = side_edge(n0, n1)
        require(ea >= 0 and eb >= 0, "blockmesh.iface_nodes", s,
                "interface segments must be boundary edges of their blocks")
        half = 0.5 * float(np.linalg.norm(x[m1] - x[m0]))
        for e_own, e_tgt in ((ea, eb), (eb, ea)):
            if rigid[e_own] and not rigid[e_tgt]:
                continue  # the deformable side carries a deformable-rigid interface alone
            w = 1.0 if rigid[e_tgt] and not rigid[e_own] else 0.5
            p, q = et["edge_nodes"][e_own]
            for node, side in ((p, 2), (q, 1)):  # p starts the edge, q ends it
                rows["node"].append(int(node))
                rows["side"].append(side)
                rows["edge"].append(e_tgt)
                rows["aperture"].append(ap)
                rows["dzmin"].append(float(mesh.iface_dzmin[s]))
                rows["half_len"].append(half)
                rows["weight"].append(w)
                rows["segment"].append(s)
                names.append(name)
    out = {k: np.array(v, dtype=np.int64 if k in ("node", "side", "edge", "segment")
                       else np.float64) for k, v in rows.items()}
    out["mat_name"] = names
    return out


def boundary_dzmin(zone_nodes, node_x0, et) -> np.ndarray:
    """Per boundary edge [m]: the altitude of its zone over it (the Eq. 7 dZ_min); inf for
    edges without a zone (rigid blocks)."""
    ne = len(et["edge_nodes"])
    out = np.full(ne, np.inf)
    if len(zone_nodes) == 0 or ne == 0:
        return out
    n = len(node_x0)
    key = et["edge_nodes"][:, 0] * n + et["edge_nodes"][:, 1]
    order = np.argsort(key)
    ks = key[order]
    p = node_x0[zone_nodes]
    area2 = np.abs((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
                   - (p[:, 1, 1] - p[:, 0, 1]) * (p[:, 2, 0] - p[:, 0, 0]))
    for k in range(3):
        a = zone_nodes[:, k]
        b = zone_nodes[:, (k + 1) % 3]
        zk = a * n + b
        pos = np.searchsorted(ks, zk)
        pos = np.minimum(pos, len(ks) - 1)
        hit = ks[pos] == zk
        e = order[pos[hit]]
        length = np.linalg.norm(node_x0[b[hit]] - node_x0[a[hit]], axis=1)
        out[e] = np.minimum(out[e], area2[hit] / length)
    return out
