"""The BlockMesh: every block zoned into triangles, each block owning its own nodes.

This dataclass is the contract between the mesh stage (``dfem.meshing.zoning``, gmsh) and the model
builder (``dfem.mechanics.model``). Nodes are numbered block by block: block ``b`` owns the
contiguous
node range ``block_node_start[b]:block_node_start[b+1]`` and the zone range
``block_zone_start[b]:block_zone_start[b+1]``. Interface nodes are duplicated, one copy per
block, at coincident positions.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class BlockMesh:
    """Zoned blocks plus their interfaces: the output of the meshing stage.

    Made by :func:`dfem.mesh_scene` (``.mesh``), :func:`dfem.read_gmsh_blocks` or
    :meth:`BlockMesh.from_blocks`; added to a model with :meth:`dfem.ModelBuilder.add_blocks`.
    Sizes: n nodes, m zones, nb blocks, ni interface segments.

    Attributes
    ----------
    node_x : ndarray, shape (n, 2)
        [m] node positions, grouped by block.
    zone_nodes : ndarray of int, shape (m, 3)
        Triangle node indices, counter-clockwise.
    block_node_start : ndarray of int, shape (nb + 1,)
        Node range of each block.
    block_zone_start : ndarray of int, shape (nb + 1,)
        Zone range of each block.
    block_loops : list of ndarray of int
        Outer boundary nodes of each block in counter-clockwise order (first not repeated).
        A block with holes (e.g. a plate with a hole) lists only its outer loop here.
    iface_nodes : ndarray of int, shape (ni, 4)
        Interface segments: (a0, a1, b0, b1); a0-a1 is a boundary segment of block
        ``iface_blocks[i, 0]`` and b0-b1 the coincident one of block ``iface_blocks[i, 1]``,
        with a0 at b0 and a1 at b1.
    iface_blocks : ndarray of int, shape (ni, 2)
        The two blocks of each interface segment.
    iface_kind : ndarray of int8, shape (ni,)
        FLAW or JOINT (codes of ``dfem.geometry.tessellation``).
    iface_joint : ndarray of int, shape (ni,)
        Joint segment index, or -1.
    iface_dzmin : ndarray, shape (ni,)
        [m] smallest width, normal to the interface, of the two zones adjoining the segment
        (the paper's Fig. 6, used by Eq. 7).
    bnd_nodes : ndarray of int, shape (nbnd, 2)
        Specimen-boundary segments (node pairs, counter-clockwise along the block).
    bnd_edge : ndarray of int, shape (nbnd,)
        Which edge of the specimen outline each segment lies on.
    block_tag : ndarray of int, shape (nb,) or None
        The tessellation block each mesh block came from.
    """

    node_x: np.ndarray
    zone_nodes: np.ndarray
    block_node_start: np.ndarray
    block_zone_start: np.ndarray
    block_loops: list
    iface_nodes: np.ndarray = field(default_factory=lambda: np.zeros((0, 4), dtype=np.int64))
    iface_blocks: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), dtype=np.int64))
    iface_kind: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int8))
    iface_joint: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    iface_dzmin: np.ndarray = field(default_factory=lambda: np.zeros(0))
    bnd_nodes: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), dtype=np.int64))
    bnd_edge: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    block_tag: np.ndarray | None = None

    @property
    def block_count(self) -> int:
        return len(self.block_node_start) - 1

    @property
    def node_count(self) -> int:
        return len(self.node_x)

    @property
    def zone_count(self) -> int:
        return len(self.zone_nodes)

    def zone_area(self) -> np.ndarray:
        p = self.node_x[self.zone_nodes]
        d1 = p[:, 1] - p[:, 0]
        d2 = p[:, 2] - p[:, 0]
        return 0.5 * (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0])

    def zone_block(self) -> np.ndarray:
        return np.repeat(np.arange(self.block_count), np.diff(self.block_zone_start))

    def node_block(self) -> np.ndarray:
        return np.repeat(np.arange(self.block_count), np.diff(self.block_node_start))

    def subset(self, keep) -> tuple[BlockMesh, np.ndarray]:
        """The blocks where ``keep`` (bool, one per block) is true, renumbered, with the
        interfaces and specimen-boundary segments among them; and the (n,) map from this
        mesh's nodes to the subset's (-1 for nodes of dropped blocks)."""
        keep = np.asarray(keep, bool)
        if keep.shape != (self.block_count,):
            raise ValueError(f"keep needs one flag per block ({self.block_count})")
        nb_node = self.node_block()
        nmask = keep[nb_node]
        node_map = np.full(self.node_count, -1, np.int64)
        node_map[nmask] = np.arange(int(nmask.sum()))
        zmask = keep[self.zone_block()]
        kept = np.flatnonzero(keep)
        nstart = np.concatenate([[0], np.cumsum(np.diff(self.block_node_start)[kept])])
        zstart = np.concatenate([[0], np.cumsum(np.diff(self.block_zone_start)[kept])])
        ik = keep[self.iface_blocks].all(axis=1) if len(self.iface_blocks) else \
            np.zeros(0, bool)
        block_map = np.full(self.block_count, -1, np.int64)
        block_map[kept] = np.arange(len(kept))
        bk = nmask[self.bnd_nodes].all(axis=1) if len(self.bnd_nodes) else np.zeros(0, bool)
        sub = BlockMesh(
            node_x=self.node_x[nmask],
            zone_nodes=node_map[self.zone_nodes[zmask]],
            block_node_start=nstart.astype(np.int64),
            block_zone_start=zstart.astype(np.int64),
            block_loops=[node_map[np.asarray(self.block_loops[b])] for b in kept],
            iface_nodes=node_map[self.iface_nodes[ik]].reshape(-1, 4),
            iface_blocks=block_map[self.iface_blocks[ik]].reshape(-1, 2),
            iface_kind=self.iface_kind[ik],
            iface_joint=self.iface_joint[ik],
            iface_dzmin=self.iface_dzmin[ik],
            bnd_nodes=node_map[self.bnd_nodes[bk]].reshape(-1, 2),
            bnd_edge=self.bnd_edge[bk],
            block_tag=None if self.block_tag is None else self.block_tag[kept],
        )
        return sub, node_map

    @staticmethod
    def from_blocks(blocks: list[tuple[np.ndarray, np.ndarray]]) -> BlockMesh:
        """Build a BlockMesh (without interfaces) from each block's nodes and triangles.

        Useful for scripts and tests that build geometry by hand (the gallery's block on an
        incline). The blocks share no nodes, so touching blocks meet only through contacts
        found by detection.

        Parameters
        ----------
        blocks : list of (ndarray, ndarray)
            Per block: ``node_x``, shape (k, 2), [m] node positions, and ``triangles``,
            shape (t, 3), int, indexing the block's own nodes (re-oriented counter-clockwise).

        Returns
        -------
        BlockMesh
            The blocks, in the order given.
        """
        xs, tris, loops = [], [], []
        nstart, zstart = [0], [0]
        for x, t in blocks:
            x = np.asarray(x, dtype=np.float64)
            t = np.asarray(t, dtype=np.int64).copy()
            p = x[t]
            cross = (p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1]) - (
                p[:, 1, 1] - p[:, 0, 1]
            ) * (p[:, 2, 0] - p[:, 0, 0])
            flip = cross < 0
            t[flip] = t[flip][:, [0, 2, 1]]
            loops.append(boundary_loop(t, x) + nstart[-1])
            xs.append(x)
            tris.append(t + nstart[-1])
            nstart.append(nstart[-1] + len(x))
            zstart.append(zstart[-1] + len(t))
        return BlockMesh(
            node_x=np.vstack(xs),
            zone_nodes=np.vstack(tris),
            block_node_start=np.array(nstart, dtype=np.int64),
            block_zone_start=np.array(zstart, dtype=np.int64),
            block_loops=loops,
        )


def boundary_loops(tri: np.ndarray, x: np.ndarray | None = None) -> list[np.ndarray]:
    """All boundary loops (node index arrays) of a CCW triangulation.

    The outer loop comes first (largest signed area when ``x`` is given); holes follow.
    Raises ValueError for a pinched boundary (a node where two loops touch).
    """
    e = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    key = {(int(a), int(b)) for a, b in e}
    nxt = {}
    for a, b in sorted(key):
        if (b, a) not in key:
            if a in nxt:
                raise ValueError("block triangulation is not a simple polygon (pinched boundary)")
            nxt[a] = b
    if not nxt:
        raise ValueError("block triangulation has no boundary")
    loops, seen = [], set()
    for start in sorted(nxt):
        if start in seen:
            continue
        loop = [start]
        seen.add(start)
        while True:
            n = nxt[loop[-1]]
            if n == start:
                break
            loop.append(n)
            seen.add(n)
        loops.append(np.array(loop, dtype=np.int64))
    if x is not None and len(loops) > 1:

        def area(lp):
            p = x[lp]
            return 0.5 * np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1])

        loops.sort(key=lambda lp: -area(lp))
    return loops


def boundary_loop(tri: np.ndarray, x: np.ndarray | None = None) -> np.ndarray:
    """The outer boundary loop (CCW node indices) of a CCW triangulation."""
    return boundary_loops(tri, x)[0]
