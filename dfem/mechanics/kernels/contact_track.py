"""Where a contact point lies on its target edge, and how it passes from edge to edge
(numba, inlined into the contact pass of :mod:`dfem.mechanics.kernels.contacts`).

A contact point is a node of one block projected onto a boundary edge of another: the
projection, the gap and the shear slip of a step, following the point along the target's
boundary (rounded corners, :func:`track_edge`), and the hand-over to a neighbouring edge
(:func:`vertex_switch`, :func:`exit_switch`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

#: corner rounding, as a fraction of the edge length: a contact point that leaves its edge
#: past a vertex stays on it (clamped at the vertex, as on a rounded corner) until it is
#: this far beyond; then it passes to the neighbouring edge if it projects onto it, or it
#: opens. Continuing (nearly collinear) edges take the point over at once. Bonded points
#: only do the last: they are never handed round a corner or opened (track_edge).
ROUND_FRAC = 0.02
#: the reach of :func:`vertex_switch`, as a fraction of the edge length: an unbonded point
#: this close to a vertex of its target may pass to the edge on the other side of it. It
#: must exceed the steps between neighbouring blocks of a sliding face and the contact
#: overlaps (tens of um on the 1.6-2 mm boundary edges of the direct shear specimen); at
#: ROUND_FRAC (2 %, 32-40 um, its former value) a node that met the front face of a block
#: 50-70 um above the block's bottom stayed on the face while the block slid over it, a
#: snag that held a persistent joint up to 16 % above its friction line (theory.md 10.4)
VERTEX_FRAC = 0.1
#: :func:`exit_switch` margin, as a fraction of the edge length (8-10 um on the direct
#: shear specimen's boundary edges): a penetrating point passes to the neighbouring edge
#: only when it is less deep behind that one by more than this
EXIT_MARGIN = 0.005
#: :func:`exit_switch` never hands a point to an edge whose face-to-face alignment with
#: the node's own carried sides, -(d . t), is below that of its current edge by more than
#: this (the margin of :func:`vertex_switch`'s preference, the other way round)
EXIT_FACE_MARGIN = 0.1
#: a point at distance t from the nearer vertex and depth h behind its edge is less deep
#: behind the neighbouring edge (interior angle theta) only if t < h cot(theta / 2); the
#: corner exit is tried within t <= EXIT_REACH h, i.e. for every corner blunter than
#: 2 atan(1 / EXIT_REACH) = 14 degrees
EXIT_REACH = 8.0
#: |sin| of the angle between two edges below which they count as collinear
COLLINEAR_SIN = 0.02


@njit(cache=True, inline="always", error_model="numpy")
def _proj_pts(x, y, px, py, qx, qy):
    """(xi, tx, ty, length) of the projection of (x, y) on the segment from (px, py) to
    (qx, qy): THE projection of the contact kernels (:func:`_proj`, :func:`contact_rows`)."""
    dx = qx - px
    dy = qy - py
    ln = np.sqrt(dx * dx + dy * dy)
    s = ((x - px) * dx + (y - py) * dy) / (ln * ln)
    return s, dx / ln, dy / ln, ln


@njit(cache=True, inline="always", error_model="numpy")
def _proj(x, y, e, edge_nodes, node_x):
    """(xi, tx, ty, length) of the projection of (x, y) on edge e."""
    p = edge_nodes[e, 0]
    q = edge_nodes[e, 1]
    return _proj_pts(x, y, node_x[p, 0], node_x[p, 1], node_x[q, 0], node_x[q, 1])


@njit(cache=True, inline="always", error_model="numpy")
def _gap(x, y, px, py, tx, ty):
    """Signed distance [m] of (x, y) from the line through (px, py) with unit tangent
    (tx, ty), positive on the outward side of a counter-clockwise block: normal (ty, -tx)."""
    return (x - px) * ty - (y - py) * tx


@njit(cache=True, inline="always", error_model="numpy")
def _slip(vix, viy, vpx, vpy, vqx, vqy, s, tx, ty, dt):
    """Shear displacement increment [m] of a step: the node's velocity relative to the
    edge point at xi ``s`` (edge end velocities interpolated), along the tangent, times dt."""
    r = 1.0 - s
    vrx = vix - r * vpx - s * vqx
    vry = viy - r * vpy - s * vqy
    return (vrx * tx + vry * ty) * dt


@njit(cache=True, inline="always", error_model="numpy")
def track_edge(x, y, e, edge_nodes, edge_next, edge_prev, node_x, bonded):
    """Follow a contact point along its target block: returns (edge, xi, beyond [m]).

    ``xi`` is clamped to [0, 1]; ``beyond`` is how far the point lies past the clamped end
    along the edge (0 on the edge). See ROUND_FRAC for the hand-over rule. A ``bonded``
    point is glued to its flaw: it passes only to a continuing (collinear) edge of the same
    flaw, never round a corner, and a point past the flaw's end stays on its last edge
    (contact_one does not open it there).
    """
    s, tx, ty, ln = _proj(x, y, e, edge_nodes, node_x)
    return track_edge_from(x, y, e, s, tx, ty, ln, edge_nodes, edge_next, edge_prev, node_x,
                           bonded)


@njit(cache=True, inline="always", error_model="numpy")
def track_edge_from(x, y, e, s, tx, ty, ln, edge_nodes, edge_next, edge_prev, node_x, bonded):
    """:func:`track_edge` from the projection (s, tx, ty, ln) of (x, y) on ``e``, already
    formed (by :func:`_proj`, or for every contact at once by :func:`contact_rows`)."""
    for _ in range(8):
        if s > 1.0:
            en = edge_next[e]
            s2, tx2, ty2, ln2 = _proj(x, y, en, edge_nodes, node_x)
            if s2 > 0.0 and ((bonded == 0 and (s - 1.0) * ln > ROUND_FRAC * ln)
                             or abs(tx * ty2 - ty * tx2) < COLLINEAR_SIN):
                e, s, tx, ty, ln = en, s2, tx2, ty2, ln2
                continue
        elif s < 0.0:
            ep = edge_prev[e]
            s2, tx2, ty2, ln2 = _proj(x, y, ep, edge_nodes, node_x)
            if s2 < 1.0 and ((bonded == 0 and -s * ln > ROUND_FRAC * ln)
                             or abs(tx * ty2 - ty * tx2) < COLLINEAR_SIN):
                e, s, tx, ty, ln = ep, s2, tx2, ty2, ln2
                continue
        break
    beyond = 0.0
    if s > 1.0:
        beyond = (s - 1.0) * ln
        s = 1.0
    elif s < 0.0:
        beyond = -s * ln
        s = 0.0
    return e, s, beyond, tx, ty, ln


@njit(cache=True, inline="always", error_model="numpy")
def corner_gap(x, y, e, s, edge_nodes, edge_next, edge_prev, node_x):
    """Signed distance [m] of (x, y) from the line of the edge that meets ``e`` at the
    vertex where the point is clamped (``s`` 0: its start, 1: its end), if that vertex is a
    convex corner of the (counter-clockwise) block; -inf otherwise. Past a convex corner
    the block is the intersection of the two edges' half-planes, so a point behind the
    clamped edge's line but outside the other's is outside the block: clamped at the tip
    of a triangle whose tip rests on a joint, a node that the tip had passed read the
    flank's line gap, 96 um and growing, and pushed the sliding half back (a persistent
    joint 2.4 % over its friction line at 1.5 MPa, benchmarks/k1_rebuilds.py)."""
    # the corner's incoming and outgoing edges (counter-clockwise), one of them e
    if s <= 0.0:
        v, o = edge_nodes[e, 0], edge_prev[e]
        ein, eout = o, e
    else:
        v, o = edge_nodes[e, 1], edge_next[e]
        ein, eout = e, o
    if o < 0:
        return -np.inf
    ix = node_x[v, 0] - node_x[edge_nodes[ein, 0], 0]
    iy = node_x[v, 1] - node_x[edge_nodes[ein, 0], 1]
    ox = node_x[edge_nodes[eout, 1], 0] - node_x[v, 0]
    oy = node_x[edge_nodes[eout, 1], 1] - node_x[v, 1]
    turn = ix * oy - iy * ox  # > 0: a left turn at v, a convex corner
    ux, uy = (ix, iy) if o == ein else (ox, oy)  # the other edge's direction
    lu = np.sqrt(ux * ux + uy * uy)
    if turn <= 0.0 or lu == 0.0:
        return -np.inf
    return _gap(x, y, node_x[v, 0], node_x[v, 1], ux / lu, uy / lu)


@njit(cache=True, inline="always", error_model="numpy")
def _side_direction(i, sides, node_x, edge_nodes, node_bwd, node_fwd):
    """(dx, dy, ok): the unit mean tangent of node ``i``'s own boundary sides that its
    contact carries (``sides`` bits; 0: both), ok False when they cancel. An edge of another
    block faces those sides squarely when its tangent is antiparallel: -(d . t) = 1."""
    dx = 0.0
    dy = 0.0
    for b in range(2):
        if sides != 0 and not (sides >> b) & 1:
            continue
        se = node_bwd[i] if b == 0 else node_fwd[i]
        if se < 0:
            continue
        p = edge_nodes[se, 0]
        q = edge_nodes[se, 1]
        ux = node_x[q, 0] - node_x[p, 0]
        uy = node_x[q, 1] - node_x[p, 1]
        inv = 1.0 / np.sqrt(ux * ux + uy * uy)
        dx += ux * inv
        dy += uy * inv
    dn = np.sqrt(dx * dx + dy * dy)
    if dn == 0.0:
        return 0.0, 0.0, False
    return dx / dn, dy / dn, True


@njit(cache=True, inline="always", error_model="numpy")
def vertex_switch(i, x, y, e, s, tx, ty, sides, node_x, edge_nodes, edge_next, edge_prev,
                  node_bwd, node_fwd):
    """At a vertex of the target, pick the edge that faces the node's own boundary.

    An unbonded contact point within VERTEX_FRAC of a vertex may belong to either edge
    there (a block entering under a corner, or passing round it). It takes the neighbour
    edge if that one is clearly more antiparallel to the node's carried sides (face to
    face) and the node is not deep behind it. Returns the edge to use.
    """
    # the neighbour's geometry first (cheap), the node's side directions only if needed
    en = edge_next[e] if s > 0.5 else edge_prev[e]
    s2, tx2, ty2, ln2 = _proj(x, y, en, edge_nodes, node_x)
    if s2 < -ROUND_FRAC or s2 > 1.0 + ROUND_FRAC:
        return e
    p = edge_nodes[en, 0]
    gap2 = _gap(x, y, node_x[p, 0], node_x[p, 1], tx2, ty2)
    if gap2 < -VERTEX_FRAC * ln2:
        return e
    dx, dy, ok = _side_direction(i, sides, node_x, edge_nodes, node_bwd, node_fwd)
    if not ok:
        return e
    a1 = -(dx * tx + dy * ty)
    a2 = -(dx * tx2 + dy * ty2)
    if a2 < a1 + 0.1:
        return e
    return en


@njit(cache=True, inline="always", error_model="numpy")
def exit_switch(i, x, y, e, s, tx, ty, gap, ln, sides, node_x, edge_nodes, edge_next,
                edge_prev, node_bwd, node_fwd):
    """Inside a corner of the target, take the edge the node is nearest to leaving by.

    A node behind its edge (penetrating) that is also behind the neighbouring edge at the
    nearer vertex, and less deep there by more than ``EXIT_MARGIN`` x the edge length,
    belongs to that neighbour: the block pushes it out the shorter way.
    This lets a node pass over the tip of a block that sticks up out of a sliding surface
    (a Voronoi vertex on a joint) instead of catching on its flank. The margin keeps a node
    at a loaded corner (deeper behind the face it rests on than behind the side face only
    by the elastic overlap of a few um) on its face, and a node on the bisector from
    switching back and forth. Nor does a node pass to a neighbour that faces its own
    carried sides less squarely than its edge does (``EXIT_FACE_MARGIN``): a node that sank
    into the face it slides on by its contact's elastic overlap (sigma_n / k_n, 40-100 um
    on a joint at 2-5 MPa and 50 GPa/m), within that distance of the face's corner, is less
    deep behind the side face there, and handed to it would push the two blocks apart
    sideways: the corners at a persistent joint's ends, and each flaw that meets the joint,
    then held the sliding half back by up to 3.6 % of its friction until the slip exceeded
    the overlap (docs/theory.md 10.4, "Snags at a persistent joint's ends"). Returns the edge
    to use.

    Called by :func:`contact_one` only for an unbonded point that penetrates (``gap`` < 0)
    and lies within ``EXIT_REACH`` x its depth of the nearer vertex.
    """
    en = edge_next[e] if s > 0.5 else edge_prev[e]
    s2, tx2, ty2, ln2 = _proj(x, y, en, edge_nodes, node_x)
    if s2 < 0.0 or s2 > 1.0:
        return e
    p2 = edge_nodes[en, 0]
    gap2 = _gap(x, y, node_x[p2, 0], node_x[p2, 1], tx2, ty2)
    if not (gap2 < 0.0 and -gap2 < -gap - EXIT_MARGIN * ln):
        return e
    # never to an edge that faces the node's own boundary less squarely than its own edge
    # (EXIT_FACE_MARGIN): a node that sank into a face it slides on, near the face's
    # corner, is less deep behind the side face there only by the elastic overlap of its
    # contact; handed to it, it would push the blocks apart sideways (a snag at the ends
    # of a persistent joint and at every flaw that meets it, docs/theory.md 10.4)
    dx, dy, ok = _side_direction(i, sides, node_x, edge_nodes, node_bwd, node_fwd)
    if ok and -(dx * tx2 + dy * ty2) < -(dx * tx + dy * ty) - EXIT_FACE_MARGIN:
        return e
    return en
