"""Contact kernels (numba): per-step contact update and force scatter, broad phase, compaction.

Data layout (fixed-capacity buffers, ``cap`` rows, ``ctr[C_COUNT]`` of them in use), see
:class:`dfem.contact.state.Contacts`:

* ``ci`` (cap, 4) int64: node, current target edge, material, step of failure (-1);
* ``cp`` (cap, 10) float64: kn, ks [Pa/m], c [Pa], tan phi, T [Pa], tan phi_r, gap0 [m]
  (initial aperture added to the geometric gap), Lw [m] (tributary length times weight),
  G_I, G_II [J/m^2] (fracture energies of the linear softening law; 0 = the brittle law);
* ``cs`` (cap, 11) float64: sn [Pa], tau [Pa], xi (edge parameter), accumulated shear
  displacement [m], failure time [s], failure x, y [m], un [m], damage D, inelastic
  opening [m], the part of D made by the opening (the three last: softening law only);
* ``cm`` (cap, 3) int8: bonded, mode, fail code; ``cside`` (cap,) int8: node sides
  (bit 0: the edge ending at the node, bit 1: the edge starting at it) whose half-length
  this contact carries;
* ``cfo`` (cap, 2) float64: force on the contact node [N/m] of the last step.

Edges are the block boundary segments, counter-clockwise: ``edge_nodes`` (E, 2),
``edge_next``, ``edge_prev``, ``edge_block``, ``edge_len0`` (reference lengths [m]).

Race freedom: :func:`contact_forces_par` computes every contact's force into its own row of
``cfo`` (``prange``); :func:`scatter_contact_forces` then adds them to the nodes serially.
Serial runs use :func:`contact_forces_ser` (the same loop without a thread region, scatter
fused).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange, types
from numba.extending import overload

from dfem.contact.laws import FAIL_NONE, MODE_OPEN, coulomb_update
from dfem.contact.softening import softening_update

# ci columns
CI_NODE, CI_EDGE, CI_MAT, CI_FSTEP = 0, 1, 2, 3
# cp columns
CP_KN, CP_KS, CP_C, CP_TAN, CP_T, CP_TANR, CP_GAP0, CP_LW = 0, 1, 2, 3, 4, 5, 6, 7
CP_GI, CP_GII = 8, 9
CP_SIZE = 10
# cs columns
CS_SN, CS_TAU, CS_XI, CS_US, CS_FTIME, CS_FX, CS_FY, CS_UN = 0, 1, 2, 3, 4, 5, 6, 7
CS_D, CS_UPN, CS_DN = 8, 9, 10
CS_SIZE = 11
# cm columns
CM_BONDED, CM_MODE, CM_FAIL = 0, 1, 2
# params (float64) entries
P_DT, P_TIME, P_SKIN, P_WFRIC, P_EREL, P_PAR, P_REMOVE = 0, 1, 2, 3, 4, 5, 6
#: 0: each contact point's force is its own traction times its tributary length (springs
#: lumped at the nodes, the trapezoid rule along an interface); 1: the consistent
#: integration of the traction interpolated linearly between neighbouring points
#: (:func:`consistent_forces`)
P_CONS = 7
P_SIZE = 8
# ctr (int64) entries
C_COUNT, C_FLAG, C_STEP, C_NTEN, C_NSHEAR, C_EVENTS = 0, 1, 2, 3, 4, 5
C_SIZE = 8
FLAG_REBUILD = 1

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
#: ROUND_FRAC (2 %, 32-40 um, until 2026-12-13) a node that met the front face of a block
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
    the overlap (docs/theory.md 10.4, "Snags at the joint's ends"). Returns the edge to use.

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


@njit(cache=True, inline="always", error_model="numpy")
def contact_one(c, node_x, node_v, edge_nodes, edge_next, edge_prev, node_bwd, node_fwd, ci,
                cp, cs, cm, cside, cfo, dt):
    """Update contact ``c``: geometry, law, force into ``cfo[c]``; see
    :func:`contact_one_from` (this forms the first projection itself)."""
    i = ci[c, CI_NODE]
    s0, tx0, ty0, ln0 = _proj(node_x[i, 0], node_x[i, 1], ci[c, CI_EDGE], edge_nodes, node_x)
    return contact_one_from(c, s0, tx0, ty0, ln0, 0.0, 0.0, False, node_x, node_v, edge_nodes,
                            edge_next, edge_prev, node_bwd, node_fwd, ci, cp, cs, cm, cside,
                            cfo, dt)


#: contacts per block of the serial contact pass: the pre-pass rows of one block (18 rows
#: of CONTACT_BLOCK doubles, 72 kB) stay in the cache between the pre-pass and the contact
#: loop. Not a power of two: rows 4,096 bytes apart would share the same L1 cache sets.
CONTACT_BLOCK = 500


@njit(cache=True, error_model="numpy")
def contact_rows(lo, hi, node_x, node_v, edge_nodes, ci, dt, rin, rout):
    """The first projection of contact points ``lo`` to ``hi - 1`` on their stored edges,
    at once: rows ``rout`` (6, CONTACT_BLOCK), column ``c - lo`` = xi, tx, ty, length of
    :func:`_proj`, the gap and the shear increment dus that :func:`contact_one_from` forms
    when the point stays on that edge (the same operations, so the same values), through
    the gathered coordinates and velocities ``rin`` (12, CONTACT_BLOCK). Gather and compute
    are separate loops so that the compute vectorises (AVX2); in the contact loop the
    projection's square root and three divisions sat on each contact's critical path."""
    for k in range(hi - lo):
        c = lo + k
        i = ci[c, CI_NODE]
        e = ci[c, CI_EDGE]
        p = edge_nodes[e, 0]
        q = edge_nodes[e, 1]
        rin[0, k] = node_x[i, 0]
        rin[1, k] = node_x[i, 1]
        rin[2, k] = node_x[p, 0]
        rin[3, k] = node_x[p, 1]
        rin[4, k] = node_x[q, 0]
        rin[5, k] = node_x[q, 1]
        rin[6, k] = node_v[i, 0]
        rin[7, k] = node_v[i, 1]
        rin[8, k] = node_v[p, 0]
        rin[9, k] = node_v[p, 1]
        rin[10, k] = node_v[q, 0]
        rin[11, k] = node_v[q, 1]
    for k in range(hi - lo):
        x = rin[0, k]
        y = rin[1, k]
        s, tx, ty, ln = _proj_pts(x, y, rin[2, k], rin[3, k], rin[4, k], rin[5, k])
        rout[0, k] = s
        rout[1, k] = tx
        rout[2, k] = ty
        rout[3, k] = ln
        rout[4, k] = _gap(x, y, rin[2, k], rin[3, k], tx, ty)
        rout[5, k] = _slip(rin[6, k], rin[7, k], rin[8, k], rin[9, k], rin[10, k], rin[11, k],
                           s, tx, ty, dt)


@njit(cache=True, inline="always", error_model="numpy")
def contact_one_from(c, s0, tx0, ty0, ln0, gap0, dus0, pre, node_x, node_v, edge_nodes,
                     edge_next, edge_prev, node_bwd, node_fwd, ci, cp, cs, cm, cside, cfo, dt):
    """Update contact ``c``: geometry, law, force into ``cfo[c]``, given the projection
    (s0, tx0, ty0, ln0) of its node on its stored edge (:func:`_proj`) and, if ``pre``,
    the gap and shear increment on that edge (:func:`contact_rows`), used when the point
    stays on it.

    Returns (event, dissipated energy [J/m], lost, node, edge start node, edge end node,
    xi, fx, fy): ``lost`` = 1 when a touching point has just run off the corner of its
    block (the broad phase must then look for the block it passes onto); the rest are the
    values the force scatter needs (as stored in ``ci``, ``cs`` and ``cfo``). The stored
    elastic energy is not computed here: only the last step of a ``run_steps`` call reads
    it, and :func:`contact_energy` gives it from ``cs`` and ``cp`` then."""
    i = ci[c, CI_NODE]
    x = node_x[i, 0]
    y = node_x[i, 1]
    bonded0 = cm[c, CM_BONDED]
    e0 = ci[c, CI_EDGE]
    e, s, beyond, tx, ty, ln = track_edge_from(x, y, e0, s0, tx0, ty0, ln0,
                                               edge_nodes, edge_next, edge_prev, node_x,
                                               bonded0)
    if bonded0 == 0 and (s < VERTEX_FRAC or s > 1.0 - VERTEX_FRAC):
        e2 = vertex_switch(i, x, y, e, s, tx, ty, cside[c], node_x, edge_nodes, edge_next,
                           edge_prev, node_bwd, node_fwd)
        if e2 != e:
            e, s, beyond, tx, ty, ln = track_edge(x, y, e2, edge_nodes, edge_next, edge_prev,
                                                  node_x, 0)
    p = edge_nodes[e, 0]
    # outward normal of the (counter-clockwise) target block: (ty, -tx)
    if pre and e == e0:
        gap = gap0
    else:
        gap = _gap(x, y, node_x[p, 0], node_x[p, 1], tx, ty)
    # inside a corner (exit_switch), tried only where it can apply: most points are far
    # from a vertex compared with their depth
    if bonded0 == 0 and gap < 0.0 and min(s, 1.0 - s) * ln <= EXIT_REACH * -gap:
        e2 = exit_switch(i, x, y, e, s, tx, ty, gap, ln, cside[c], node_x, edge_nodes,
                         edge_next, edge_prev, node_bwd, node_fwd)
        if e2 != e:
            e, s, beyond, tx, ty, ln = track_edge(x, y, e2, edge_nodes, edge_next, edge_prev,
                                                  node_x, 0)
            p = edge_nodes[e, 0]
            gap = _gap(x, y, node_x[p, 0], node_x[p, 1], tx, ty)
    ci[c, CI_EDGE] = e
    q = edge_nodes[e, 1]
    lost = 0
    # past a corner and off every edge: open. Not a bonded point: its elastic shear
    # displacement (tau / ks, up to c / ks = 60 um on Table 1's flaws, twice that with
    # doubled strengths) carries a node at a flaw's end past the vertex it is glued to;
    # opening it there (as until 2026-12-13) broke bonds at a fixed length, not by the
    # law, and the doubled-strength UCS came out 11 % short of twice the UCS
    if bonded0 == 0 and beyond > ROUND_FRAC * ln:
        gap = max(gap, beyond)
        if cs[c, CS_UN] <= 0.0:  # it was touching: another block may take over, rebuild
            lost = 1
    if pre and e == e0 and s == s0:
        dus = dus0
    else:
        dus = _slip(node_v[i, 0], node_v[i, 1], node_v[p, 0], node_v[p, 1], node_v[q, 0],
                    node_v[q, 1], s, tx, ty, dt)
    un = gap + cp[c, CP_GAP0]
    # a bonded contact of the linear softening law (G_I > 0); every other one (brittle, and
    # softening ones once failed) follows the Coulomb law with tension cutoff
    if bonded0 != 0 and cp[c, CP_GI] > 0.0:
        sn, tau, bonded, mode, event, diss, dmg, upn, dmg_n = softening_update(
            un, dus, cs[c, CS_TAU], cs[c, CS_D], cs[c, CS_UPN], cs[c, CS_DN], cp[c, CP_KN],
            cp[c, CP_KS], cp[c, CP_C], cp[c, CP_TAN], cp[c, CP_T], cp[c, CP_TANR],
            cp[c, CP_GI], cp[c, CP_GII])
        cs[c, CS_D] = dmg
        cs[c, CS_UPN] = upn
        cs[c, CS_DN] = dmg_n
    else:
        sn, tau, bonded, mode, event, diss = coulomb_update(
            un, dus, cs[c, CS_TAU], cm[c, CM_BONDED], cp[c, CP_KN], cp[c, CP_KS], cp[c, CP_C],
            cp[c, CP_TAN], cp[c, CP_T], cp[c, CP_TANR])
    lw = cp[c, CP_LW]
    cs[c, CS_SN] = sn
    cs[c, CS_TAU] = tau
    cs[c, CS_XI] = s
    cs[c, CS_US] += dus
    cs[c, CS_UN] = un
    cm[c, CM_BONDED] = bonded
    cm[c, CM_MODE] = mode
    if event != FAIL_NONE:
        cm[c, CM_FAIL] = event
        cs[c, CS_FX] = x
        cs[c, CS_FY] = y
    fx = lw * (sn * ty + tau * tx)
    fy = lw * (-sn * tx + tau * ty)
    cfo[c, 0] = fx
    cfo[c, 1] = fy
    return event, diss * lw, lost, i, p, q, s, fx, fy


@njit(cache=True, parallel=True, error_model="numpy")
def contact_forces_par(n, node_x, node_v, edges, ci, cp, cs, cm, cside, cfo, dt, step,
                       time):
    """All contacts in parallel (each writes only its own rows); returns
    (tension events, shear events, dissipated energy [J/m], points that ran off a
    corner)."""
    nt = 0
    nsh = 0
    w = 0.0
    nl = 0
    edge_nodes, edge_next, edge_prev, node_bwd, node_fwd = edges
    for c in prange(n):
        ev, d, lost, _i, _p, _q, _s, _fx, _fy = contact_one(
            c, node_x, node_v, edge_nodes, edge_next, edge_prev, node_bwd, node_fwd, ci, cp,
            cs, cm, cside, cfo, dt)
        w += d
        nl += lost
        if ev != FAIL_NONE:
            ci[c, CI_FSTEP] = step
            cs[c, CS_FTIME] = time
            if ev == 1:
                nt += 1
            else:
                nsh += 1
    return nt, nsh, w, nl


# parallel=True although nothing here runs in parallel (as zones_and_nodes_ser in
# dfem.kernels.step): a plain @njit build of this loop measured several times slower. No
# prange, so no thread region is opened: a serial run does not pay for an OpenMP launch
# every step (on this busy 2-core machine a one-thread prange region of the direct shear
# specimen's 1,300 contacts cost as much as the contacts themselves).
@njit(cache=True, parallel=True, error_model="numpy")
def contact_forces_ser(n, node_x, node_v, node_fc, edges, ci, cp, cs, cm, cside, cfo, dt, step,
                       time, rin, rout, scatter):
    """Serial :func:`contact_forces_par` with the scatter of
    :func:`scatter_contact_forces` fused into the same loop (same order of additions into
    ``node_fc``, so the same numbers); returns the same tuple. The scatter takes the
    node, edge nodes, xi and force from :func:`contact_one` (the values it stores).
    The first projection of every contact is formed beforehand, vectorised, a block of
    CONTACT_BLOCK contacts at a time (:func:`contact_rows` into the scratch rows ``rin``,
    ``rout``). ``scatter`` False: the forces only go into ``cfo`` (the consistent
    integration adds to them before :func:`scatter_contact_forces`)."""
    nt = 0
    nsh = 0
    w = 0.0
    nl = 0
    edge_nodes, edge_next, edge_prev, node_bwd, node_fwd = edges
    for c in range(n):
        k = c % CONTACT_BLOCK
        if k == 0:
            contact_rows(c, min(c + CONTACT_BLOCK, n), node_x, node_v, edge_nodes, ci, dt, rin,
                         rout)
        ev, d, lost, i, p, q, s, fx, fy = contact_one_from(
            c, rout[0, k], rout[1, k], rout[2, k], rout[3, k], rout[4, k], rout[5, k], True,
            node_x, node_v, edge_nodes, edge_next, edge_prev, node_bwd, node_fwd, ci, cp, cs,
            cm, cside, cfo, dt)
        w += d
        nl += lost
        if ev != FAIL_NONE:
            ci[c, CI_FSTEP] = step
            cs[c, CS_FTIME] = time
            if ev == 1:
                nt += 1
            else:
                nsh += 1
        if scatter:
            node_fc[i, 0] += fx
            node_fc[i, 1] += fy
            node_fc[p, 0] -= (1.0 - s) * fx
            node_fc[p, 1] -= (1.0 - s) * fy
            node_fc[q, 0] -= s * fx
            node_fc[q, 1] -= s * fy
    return nt, nsh, w, nl


@njit(cache=True, error_model="numpy")
def neighbour_table(n, n_def, ci, cp, cside, edge_nodes, edge_block, edge_len0, node_bwd,
                    node_fwd, head, nxt, cnb, cnw, min_len):
    """The consistent integration's table of the current points (:func:`consistent_forces`).

    For each point c and each of its sides, the point at the far end of that side:
    ``cnb[c, 0]`` the point of the node that ends c's forward edge (against the same block,
    carrying that edge), ``cnb[c, 1]`` that of the node that starts its backward edge, and
    ``cnw[c, :]`` their weights h w / 3 (h the side's half-length, w = Lw / the point's
    half-lengths); -1 and 0 where the side is not the point's, has no point or a point
    without length, for the points of rigid (slaved) nodes (``>= n_def``), and where the
    side's boundary segment is shorter than ``min_len`` [m] (0: every segment consistent;
    a segment is one point's side and its neighbour's, so both keep the same rule). Between
    broad-phase rebuilds no point changes its node, sides, target block or Lw, so the table
    holds until the contacts change (:meth:`dfem.contact.state.Contacts.kernel_args` makes
    it). ``head`` (nodes) is -1 on entry and again on exit; ``nxt`` is scratch. Returns the
    number of sides that got a neighbour (0: the consistent pass has nothing to do)."""
    for c in range(n):
        head[ci[c, CI_NODE]] = -1
    for c in range(n):
        i = ci[c, CI_NODE]
        nxt[c] = head[i]
        head[i] = c
    third = 1.0 / 3.0
    found = 0
    for c in range(n):
        cnb[c, 0] = -1
        cnb[c, 1] = -1
        cnw[c, 0] = 0.0
        cnw[c, 1] = 0.0
        i = ci[c, CI_NODE]
        lw = cp[c, CP_LW]
        if i >= n_def or lw <= 0.0:
            continue
        sides = cside[c]
        hb = 0.5 * edge_len0[node_bwd[i]] if (sides & 1) != 0 else 0.0
        hf = 0.5 * edge_len0[node_fwd[i]] if (sides & 2) != 0 else 0.0
        if hb + hf <= 0.0:
            continue
        w = lw / (hb + hf)
        tb = edge_block[ci[c, CI_EDGE]]
        for side, bit, h, j, other in ((0, 2, hf, edge_nodes[node_fwd[i], 1], 1),
                                       (1, 1, hb, edge_nodes[node_bwd[i], 0], 2)):
            if (sides & bit) == 0 or 2.0 * h < min_len:
                continue
            k = head[j]
            while k >= 0 and not (edge_block[ci[k, CI_EDGE]] == tb
                                  and (cside[k] & other) != 0):
                k = nxt[k]
            if k >= 0 and cp[k, CP_LW] > 0.0:
                cnb[c, side] = k
                cnw[c, side] = third * h * w
                found += 1
    for c in range(n):
        head[ci[c, CI_NODE]] = -1
    return found


@njit(cache=True, error_model="numpy")
def consistent_forces(n, cp, cfo, cnb, cnw, cdf):
    """Consistent integration of the contact tractions along the block boundaries.

    ``cfo`` holds each point's lumped force, its traction t times its tributary length
    (the trapezoid rule). Over a boundary segment of half-length h between points a and b
    against the same block, with t interpolated linearly between them, the consistent
    nodal force of a is ``h w (4 t_a + 2 t_b) / 3 / 2`` = the lumped ``h w t_a`` plus
    ``h w (t_b - t_a) / 3``: this adds that term for each side of each point whose
    neighbour exists (``cnb`` and its weight h w / 3 ``cnw``, :func:`neighbour_table`;
    otherwise that side stays lumped). Exact for a gap linear along the segment, so a
    relative rotation of two blocks meets ``kn L^3 / 12`` at any sampling, where the lumped
    points give ``kn L^3 / 12 (1 + 2 / n^2)`` for n segments. The force on each segment's
    two points sums to the lumped one, and the row sums of the implied stiffness are the
    lumped ones (the step bound holds). ``cdf`` is scratch."""
    for c in range(n):
        cdf[c, 0] = 0.0
        cdf[c, 1] = 0.0
        if cnb[c, 0] < 0 and cnb[c, 1] < 0:
            continue
        lw = cp[c, CP_LW]
        tx = cfo[c, 0] / lw
        ty = cfo[c, 1] / lw
        for side in range(2):
            k = cnb[c, side]
            if k >= 0:
                f = cnw[c, side]
                cdf[c, 0] += f * (cfo[k, 0] / cp[k, CP_LW] - tx)
                cdf[c, 1] += f * (cfo[k, 1] / cp[k, CP_LW] - ty)
    for c in range(n):
        cfo[c, 0] += cdf[c, 0]
        cfo[c, 1] += cdf[c, 1]


@njit(cache=True, error_model="numpy")
def scatter_contact_forces(n, node_fc, edge_nodes, ci, cs, cfo):
    """Serial pass: add ``cfo`` to the contact nodes and minus it, split by xi, to the edge
    end nodes; returns nothing (adds into ``node_fc`` (n, 2) [N/m])."""
    for c in range(n):
        i = ci[c, CI_NODE]
        e = ci[c, CI_EDGE]
        p = edge_nodes[e, 0]
        q = edge_nodes[e, 1]
        s = cs[c, CS_XI]
        fx = cfo[c, 0]
        fy = cfo[c, 1]
        node_fc[i, 0] += fx
        node_fc[i, 1] += fy
        node_fc[p, 0] -= (1.0 - s) * fx
        node_fc[p, 1] -= (1.0 - s) * fy
        node_fc[q, 0] -= s * fx
        node_fc[q, 1] -= s * fy


@njit(cache=True, error_model="numpy")
def contact_energy(n, cp, cs):
    """Elastic energy stored in the contacts [J/m]: sum of (sn^2/kn + tau^2/ks) Lw / 2."""
    e = 0.0
    for c in range(n):
        sn = cs[c, CS_SN]
        tau = cs[c, CS_TAU]
        e += 0.5 * cp[c, CP_LW] * (sn * sn / cp[c, CP_KN] + tau * tau / cp[c, CP_KS])
    return e


@njit(cache=True, error_model="numpy")
def max_disp2(node_x, x_ref, bnodes):
    """Largest squared displacement [m^2] of the boundary nodes since the last rebuild."""
    m = 0.0
    for k in range(bnodes.shape[0]):
        i = bnodes[k]
        dx = node_x[i, 0] - x_ref[i, 0]
        dy = node_x[i, 1] - x_ref[i, 1]
        d = dx * dx + dy * dy
        if d > m:
            m = d
    return m


@njit(cache=True, error_model="numpy")
def contact_step(node_x, node_v, node_fc, contacts):
    """:func:`contact_step_in` with the choice between the parallel and the serial contact
    loop made at run time (``params[P_PAR]``): both are compiled."""
    contact_step_in(node_x, node_v, node_fc, contacts, True)


#: the last element of a parallel run's contact tuple (:meth:`Contacts.kernel_args`): a
#: 21-tuple makes the step loop compile the parallel contact loop, a serial run's 20-tuple
#: the serial one alone (the parallel loop is the longest compilation of the contacts)
PARALLEL_MARK = np.zeros(0, np.int8)


def contact_loop(parallel, use_par, n, node_x, node_v, node_fc, edges, ci, cp, cs, cm, cside,
                 cfo, dt, step, time, rin, rout, scatter):
    """:func:`contact_forces_par` if ``use_par`` else :func:`contact_forces_ser`; with
    ``parallel = None`` (a serial run) the serial loop, chosen at compile time."""
    raise NotImplementedError("only callable from numba-compiled code")


@overload(contact_loop, jit_options={"cache": True})
def _contact_loop_ov(parallel, use_par, n, node_x, node_v, node_fc, edges, ci, cp, cs, cm,
                     cside, cfo, dt, step, time, rin, rout, scatter):
    if isinstance(parallel, types.NoneType):
        def serial(parallel, use_par, n, node_x, node_v, node_fc, edges, ci, cp, cs, cm, cside,
                   cfo, dt, step, time, rin, rout, scatter):
            return contact_forces_ser(n, node_x, node_v, node_fc, edges, ci, cp, cs, cm, cside,
                                      cfo, dt, step, time, rin, rout, scatter)
        return serial

    def either(parallel, use_par, n, node_x, node_v, node_fc, edges, ci, cp, cs, cm, cside,
               cfo, dt, step, time, rin, rout, scatter):
        if use_par:
            return contact_forces_par(n, node_x, node_v, edges, ci, cp, cs, cm, cside, cfo,
                                      dt, step, time)
        return contact_forces_ser(n, node_x, node_v, node_fc, edges, ci, cp, cs, cm, cside,
                                  cfo, dt, step, time, rin, rout, scatter)
    return either


@njit(cache=True, error_model="numpy")
def contact_step_in(node_x, node_v, node_fc, contacts, parallel):
    """THE per-step contact call (slot of :func:`dfem.kernels.interactions.interaction_forces`).

    ``contacts = (ci, cp, cs, cm, cside, cfo, edge_nodes, edge_next, edge_prev, node_bwd,
    node_fwd, x_ref, bnodes, params, ctr, rin, rout, cnb, cnw, cdf)`` (``rin``, ``rout``:
    scratch rows (12, CONTACT_BLOCK) and (6, CONTACT_BLOCK) of :func:`contact_rows`;
    ``cnb``, ``cnw`` (cap, 2) the points' neighbours and weights of
    :func:`neighbour_table`, ``cdf`` (cap, 2) scratch of :func:`consistent_forces`). Updates all
    contacts, adds their forces into ``node_fc``, books
    failures and dissipated energy, and raises ``ctr[C_FLAG]`` when a boundary node has
    moved more than half the skin since the last broad-phase rebuild (the caller then ends
    the chunk and :meth:`dfem.contact.state.Contacts.refresh` rebuilds). Returns nothing:
    the elastic energy stored in the contacts is :func:`contact_stored` of the same arrays
    (the step loop books it after its last step).

    ``parallel``: None compiles the serial contact loop alone (a serial run), a bool both
    (the loop then chosen by ``params[P_PAR]``).
    """
    (ci, cp, cs, cm, cside, cfo, edge_nodes, edge_next, edge_prev, node_bwd, node_fwd, x_ref,
     bnodes, params, ctr, rin, rout, cnb, cnw, cdf) = contacts[:20]
    n = ctr[C_COUNT]
    dt = params[P_DT]
    step = ctr[C_STEP]
    time = params[P_TIME]
    edges = (edge_nodes, edge_next, edge_prev, node_bwd, node_fwd)
    # parallel runs (Contacts.set_run(parallel=True)): prange over contacts into their own
    # rows, then the serial scatter; serial runs: one loop without a thread region
    # consistent integration (P_CONS): every force first, then the correction, then the
    # scatter
    cons = params[P_CONS] > 0.0
    nt, nsh, w, nl = contact_loop(parallel, params[P_PAR] != 0.0, n, node_x, node_v, node_fc,
                                  edges, ci, cp, cs, cm, cside, cfo, dt, step, time, rin, rout,
                                  not cons)
    if cons:
        consistent_forces(n, cp, cfo, cnb, cnw, cdf)
    if params[P_PAR] != 0.0 or cons:
        scatter_contact_forces(n, node_fc, edge_nodes, ci, cs, cfo)
    ctr[C_NTEN] += nt
    ctr[C_NSHEAR] += nsh
    ctr[C_EVENTS] += nt + nsh
    params[P_WFRIC] += w
    half = 0.5 * params[P_SKIN]
    if nl > 0 or max_disp2(node_x, x_ref, bnodes) > half * half:
        ctr[C_FLAG] |= FLAG_REBUILD
    ctr[C_STEP] = step + 1
    params[P_TIME] = time + dt


@njit(cache=True)
def contacts_pending_(contacts) -> bool:
    """True if the contact layer needs Python (broad-phase rebuild or buffer growth)."""
    return contacts[14][C_FLAG] != 0


# Dispatch on the contact tuple's type at compile time, so that the solver loop can pass
# either the empty tuple (no contacts) or the 15 contact arrays through the same code.
def contact_forces(node_x, node_v, node_fc, contacts):
    """:func:`contact_step` for a contact tuple, 0.0 for ``()`` (compile-time choice)."""
    raise NotImplementedError("only callable from numba-compiled code")


@overload(contact_forces, jit_options={"cache": True})
def _contact_forces_ov(node_x, node_v, node_fc, contacts):
    if len(contacts) == 0:
        return lambda node_x, node_v, node_fc, contacts: None
    if len(contacts) == 20:  # a serial run (no PARALLEL_MARK): the serial loop alone
        return lambda node_x, node_v, node_fc, contacts: contact_step_in(
            node_x, node_v, node_fc, contacts, None)
    return lambda node_x, node_v, node_fc, contacts: contact_step(node_x, node_v, node_fc,
                                                                  contacts)


def contact_stored(contacts):
    """Elastic energy stored in the contacts [J/m] (:func:`contact_energy` of the contact
    tuple's arrays), 0.0 for ``()`` (compile-time choice)."""
    raise NotImplementedError("only callable from numba-compiled code")


@overload(contact_stored, jit_options={"cache": True})
def _contact_stored_ov(contacts):
    if len(contacts) == 0:
        return lambda contacts: 0.0
    return lambda contacts: contact_energy(contacts[14][C_COUNT], contacts[1], contacts[2])


def contacts_pending(contacts):
    """True if the contact layer needs Python (broad-phase rebuild or buffer growth);
    always False for ``()``."""
    raise NotImplementedError("only callable from numba-compiled code")


@overload(contacts_pending, jit_options={"cache": True})
def _contacts_pending_ov(contacts):
    if len(contacts) == 0:
        return lambda contacts: False
    return lambda contacts: contacts_pending_(contacts)


# --------------------------------------------------------------------------- maintenance
@njit(cache=True)
def compact(n, ci, cp, cs, cm, cside, cfo, remove_gap):
    """Drop unbonded contacts whose gap ``un`` exceeds ``remove_gap`` [m]; keeps order.
    Returns the new count."""
    k = 0
    for c in range(n):
        if cm[c, CM_BONDED] == 0 and cs[c, CS_UN] > remove_gap:
            continue
        if k != c:
            ci[k] = ci[c]
            cp[k] = cp[c]
            cs[k] = cs[c]
            cm[k] = cm[c]
            cside[k] = cside[c]
            cfo[k] = cfo[c]
        k += 1
    return k


@njit(cache=True)
def _seg_dist(x, y, e, edge_nodes, node_x):
    """(clamped distance to edge e, signed gap to its line, xi) for point (x, y)."""
    p = edge_nodes[e, 0]
    q = edge_nodes[e, 1]
    px = node_x[p, 0]
    py = node_x[p, 1]
    dx = node_x[q, 0] - px
    dy = node_x[q, 1] - py
    l2 = dx * dx + dy * dy
    s = ((x - px) * dx + (y - py) * dy) / l2
    sc = min(max(s, 0.0), 1.0)
    cx = px + sc * dx - x
    cy = py + sc * dy - y
    inv = 1.0 / np.sqrt(l2)
    gap = ((x - px) * dy - (y - py) * dx) * inv
    return np.sqrt(cx * cx + cy * cy), gap, sc


#: weight of misalignment in the broad phase's edge choice: score = distance
#: + ALIGN_WEIGHT (1 - a) ALIGN_FRAC L_edge, a = -(node's own boundary direction . edge
#: direction) (1 face to face, 0 perpendicular). A node in the notch where two blocks meet
#: takes the face it slides on, not the side face of the next block that is as close. The
#: term only breaks near-ties (at most 2 ALIGN_WEIGHT ALIGN_FRAC = 5 % of the edge
#: length): with the whole edge length (ALIGN_FRAC = 1, until 2026-12-13) it outweighed
#: real distances, and a node 15 um below a sliding block's bottom edge took that block's
#: side face 200 um away, a snag that held a persistent joint 14 % above its friction
#: line (docs/theory.md 10.4)
ALIGN_WEIGHT = 0.5
ALIGN_FRAC = 0.05


@njit(cache=True)
def _node_dir(i, node_x, node_bwd, node_fwd, edge_nodes):
    """Unit mean direction of node i's own boundary edges (counter-clockwise)."""
    dx = 0.0
    dy = 0.0
    for b in range(2):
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
        return 0.0, 0.0
    return dx / dn, dy / dn


@njit(cache=True)
def _score(d, e, dirx, diry, edge_nodes, node_x):
    p = edge_nodes[e, 0]
    q = edge_nodes[e, 1]
    tx = node_x[q, 0] - node_x[p, 0]
    ty = node_x[q, 1] - node_x[p, 1]
    ln = np.sqrt(tx * tx + ty * ty)
    a = -(dirx * tx + diry * ty) / ln
    return d + ALIGN_WEIGHT * (1.0 - a) * ALIGN_FRAC * ln


@njit(cache=True)
def _sides_facing(i, e, d_node, node_x, node_bwd, node_fwd, edge_nodes, edge_next,
                  edge_prev):
    """Bits of the sides of node ``i`` that face the target edge chain around ``e``.

    A side (half of a boundary edge of the node's block) faces the target when its quarter
    point lies within ``d_node + 0.1 x side length`` of edge e or its neighbours, with
    ``d_node`` the node's own distance: this keeps a node at the corner of the target from
    claiming the half-edge that sticks out beyond it.
    """
    bits = 0
    x = node_x[i, 0]
    y = node_x[i, 1]
    for b in range(2):
        se = node_bwd[i] if b == 0 else node_fwd[i]
        if se < 0:
            continue
        o = edge_nodes[se, 0] if b == 0 else edge_nodes[se, 1]
        qx = x + 0.25 * (node_x[o, 0] - x)
        qy = y + 0.25 * (node_x[o, 1] - y)
        ls = np.hypot(node_x[o, 0] - x, node_x[o, 1] - y)
        d = _seg_dist(qx, qy, e, edge_nodes, node_x)[0]
        d = min(d, _seg_dist(qx, qy, edge_next[e], edge_nodes, node_x)[0])
        d = min(d, _seg_dist(qx, qy, edge_prev[e], edge_nodes, node_x)[0])
        if d <= d_node + 0.1 * ls:
            bits |= 1 << b
    return bits


@njit(cache=True)
def _side_lw(i, sides, e, node_block, edge_block, block_rigid, node_bwd, node_fwd,
             edge_len0):
    """Tributary length times weight [m] of a contact of node i on the given sides."""
    if block_rigid[node_block[i]] != 0:
        return edge_len0[e]  # a rigid corner: one target-edge length
    lw = 0.0
    if sides & 1:
        lw += 0.5 * edge_len0[node_bwd[i]]
    if sides & 2:
        lw += 0.5 * edge_len0[node_fwd[i]]
    if block_rigid[edge_block[e]] == 0:
        lw *= 0.5  # deformable pair: both passes exist, weight 1/2 each
    return lw


@njit(cache=True)
def detect(node_x, bnodes, node_block, node_bwd, node_fwd, edge_nodes, edge_block, edge_len0,
           block_rigid, node_home, ci, cp, cs, cm, cside, cfo, n, skin, pen_max,
           mat_params, default_mat, edge_next, edge_prev, block_mat):
    """Broad + narrow phase: create contacts for boundary nodes near other blocks' edges.

    A cell grid (cell = the median edge length, at least the skin) holds every edge in all
    cells its box (grown by the skin) overlaps. For each boundary node, the closest edge of
    each other block within ``skin`` (and not penetrated deeper than ``pen_max``) is a
    candidate. A candidate becomes a new unbonded contact for the node sides (half-edges)
    not yet carried by an existing contact of that node; an existing unbonded contact whose
    edge is farther than the candidate of another block passes to that block.

    New contacts take, from ``node_home`` (n, 9) = (material, kn, ks [Pa/m]) of their node
    and of its backward and forward sides (:meth:`dfem.contact.Contacts.build`; a contact
    that carries one side takes that side's where it lies on an interface), the material
    (``default_mat`` if < 0) and stiffness, and the residual friction
    ``mat_params[mat, 5]`` (``mat_params`` (nm, 6) = kn, ks, c, tan phi, T, tan phi_r).
    Returns the new count, or -1 if the capacity is too small (rows past ``n`` are scratch).
    """
    cap = ci.shape[0]
    nn = node_x.shape[0]
    ne = edge_nodes.shape[0]
    if ne == 0 or bnodes.shape[0] == 0:
        return n
    # grid
    lens = np.empty(ne)
    for e in range(ne):
        p = edge_nodes[e, 0]
        q = edge_nodes[e, 1]
        lens[e] = np.hypot(node_x[q, 0] - node_x[p, 0], node_x[q, 1] - node_x[p, 1])
    h = max(np.median(lens), skin)
    xmin = np.inf
    ymin = np.inf
    xmax = -np.inf
    ymax = -np.inf
    for k in range(bnodes.shape[0]):
        i = bnodes[k]
        xmin = min(xmin, node_x[i, 0])
        xmax = max(xmax, node_x[i, 0])
        ymin = min(ymin, node_x[i, 1])
        ymax = max(ymax, node_x[i, 1])
    xmin -= skin
    ymin -= skin
    nx = int((xmax + skin - xmin) / h) + 1
    ny = int((ymax + skin - ymin) / h) + 1
    nx = min(nx, 4096)
    ny = min(ny, 4096)
    hx = (xmax + skin - xmin) / nx + 1e-300
    hy = (ymax + skin - ymin) / ny + 1e-300
    cnt = np.zeros(nx * ny + 1, np.int64)
    for sweep in range(2):
        if sweep == 1:
            for k in range(nx * ny):
                cnt[k + 1] += cnt[k]
            items = np.empty(cnt[nx * ny], np.int64)
            fill = cnt[:-1].copy()
        for e in range(ne):
            p = edge_nodes[e, 0]
            q = edge_nodes[e, 1]
            ax = min(node_x[p, 0], node_x[q, 0]) - skin
            bx = max(node_x[p, 0], node_x[q, 0]) + skin
            ay = min(node_x[p, 1], node_x[q, 1]) - skin
            by = max(node_x[p, 1], node_x[q, 1]) + skin
            i0 = max(int((ax - xmin) / hx), 0)
            i1 = min(int((bx - xmin) / hx), nx - 1)
            j0 = max(int((ay - ymin) / hy), 0)
            j1 = min(int((by - ymin) / hy), ny - 1)
            for j in range(j0, j1 + 1):
                for i in range(i0, i1 + 1):
                    if sweep == 0:
                        cnt[j * nx + i + 1] += 1
                    else:
                        items[fill[j * nx + i]] = e
                        fill[j * nx + i] += 1
    # contacts per node (CSR over existing contacts)
    nptr = np.zeros(nn + 1, np.int64)
    for c in range(n):
        nptr[ci[c, CI_NODE] + 1] += 1
    for i in range(nn):
        nptr[i + 1] += nptr[i]
    nidx = np.empty(n, np.int64)
    nfill = nptr[:-1].copy()
    for c in range(n):
        i = ci[c, CI_NODE]
        nidx[nfill[i]] = c
        nfill[i] += 1
    cand_b = np.empty(16, np.int64)
    cand_e = np.empty(16, np.int64)
    cand_d = np.empty(16)
    cand_g = np.empty(16)
    cand_s = np.empty(16)
    cand_k = np.empty(16)
    m = n
    for k in range(bnodes.shape[0]):
        i = bnodes[k]
        x = node_x[i, 0]
        y = node_x[i, 1]
        ic = min(max(int((x - xmin) / hx), 0), nx - 1)
        jc = min(max(int((y - ymin) / hy), 0), ny - 1)
        cell = jc * nx + ic
        bi = node_block[i]
        dirx, diry = _node_dir(i, node_x, node_bwd, node_fwd, edge_nodes)
        nc = 0
        for t in range(cnt[cell], cnt[cell + 1]):
            e = items[t]
            b = edge_block[e]
            if b == bi:
                continue
            if edge_nodes[e, 0] == i or edge_nodes[e, 1] == i:
                continue
            d, g, s = _seg_dist(x, y, e, edge_nodes, node_x)
            if d > skin or g < -pen_max:
                continue
            slot = -1
            for u in range(nc):
                if cand_b[u] == b:
                    slot = u
                    break
            if slot < 0:
                if nc == 16:
                    continue
                slot = nc
                nc += 1
                cand_b[slot] = b
                cand_k[slot] = np.inf
            k = _score(d, e, dirx, diry, edge_nodes, node_x)
            if k < cand_k[slot]:
                cand_k[slot] = k
                cand_d[slot] = d
                cand_e[slot] = e
                cand_g[slot] = g
                cand_s[slot] = s
        if nc == 0:
            continue
        covered = 0
        for t in range(nptr[i], nptr[i + 1]):
            covered |= cside[nidx[t]]
        # existing unbonded contacts pass to the best-scoring edge (same block or another
        # block this node has no contact with): sliding from block to block, or off a
        # side face it was wrongly following
        for t in range(nptr[i], nptr[i + 1]):
            c = nidx[t]
            if cm[c, CM_BONDED] != 0:
                continue
            ec = ci[c, CI_EDGE]
            bc = edge_block[ec]
            kcur = _score(_seg_dist(x, y, ec, edge_nodes, node_x)[0], ec, dirx, diry,
                          edge_nodes, node_x)
            best = -1
            for u in range(nc):
                if cand_k[u] >= kcur - 1e-12 or (best >= 0 and cand_k[u] >= cand_k[best]):
                    continue
                taken = False
                if cand_b[u] != bc:
                    for t2 in range(nptr[i], nptr[i + 1]):
                        if edge_block[ci[nidx[t2], CI_EDGE]] == cand_b[u]:
                            taken = True
                if not taken:
                    best = u
            if best >= 0:
                ci[c, CI_EDGE] = cand_e[best]
                cs[c, CS_XI] = cand_s[best]
        # unbonded contacts: re-derive the sides they carry from the current geometry
        for t in range(nptr[i], nptr[i + 1]):
            c = nidx[t]
            if cm[c, CM_BONDED] != 0 or block_rigid[bi] != 0:
                continue
            ec = ci[c, CI_EDGE]
            dcur = _seg_dist(x, y, ec, edge_nodes, node_x)[0]
            sd = _sides_facing(i, ec, dcur, node_x, node_bwd, node_fwd, edge_nodes,
                               edge_next, edge_prev)
            others = 0
            for t2 in range(nptr[i], nptr[i + 1]):
                if nidx[t2] != c:
                    others |= cside[nidx[t2]]
            sd &= ~others
            cside[c] = sd
            cp[c, CP_LW] = _side_lw(i, sd, ec, node_block, edge_block, block_rigid, node_bwd,
                                    node_fwd, edge_len0)
        covered = 0
        for t in range(nptr[i], nptr[i + 1]):
            covered |= cside[nidx[t]]
        want = 3
        if node_bwd[i] < 0:
            want &= 2
        if node_fwd[i] < 0:
            want &= 1
        free = want & ~covered
        if free == 0:
            continue
        # the candidate blocks not yet in contact with this node, closest first, each
        # taking the free sides that face it: a node where flaws meet the specimen's outline
        # has a coincident neighbour block at distance 0 that faces only its flaw side, and
        # the block beyond the outline (a shear box wall, a platen) must still get the
        # outline side (until 2026-12-21 only the closest block was tried, so such nodes had
        # no wall contact and could sink into the wall)
        # (a stable sort: equally close blocks in the order they were found)
        for u in np.argsort(cand_k[:nc], kind="mergesort"):
            if free == 0:
                break
            taken = False
            for t in range(nptr[i], nptr[i + 1]):
                if edge_block[ci[nidx[t], CI_EDGE]] == cand_b[u]:
                    taken = True
            if taken:
                continue
            e = cand_e[u]
            take = free
            if block_rigid[bi] == 0:
                take &= _sides_facing(i, e, cand_d[u], node_x, node_bwd, node_fwd,
                                      edge_nodes, edge_next, edge_prev)
            if take == 0:
                continue
            if m >= cap:
                return -1
            m = _new_contact(m, i, e, take, cand_s[u], cand_g[u], bi, node_home,
                             default_mat, block_mat, edge_block, mat_params, node_block,
                             block_rigid, node_bwd, node_fwd, edge_len0, ci, cp, cs, cm, cside,
                             cfo)
            free &= ~take
            if block_rigid[bi] != 0:
                break  # a rigid block's node: one contact, as before
    return m


@njit(cache=True)
def _new_contact(m, i, e, free, s, g, bi, node_home, default_mat, block_mat, edge_block,
                 mat_params, node_block, block_rigid, node_bwd, node_fwd, edge_len0, ci, cp,
                 cs, cm, cside, cfo):
    """Write a new unbonded contact of node ``i`` on edge ``e`` carrying sides ``free`` into
    row ``m`` (xi ``s``, gap ``g``); returns m + 1."""
    # the material and stiffness of the one side it carries, if that side lies on an
    # interface; else the node's (Contacts.build, node_home)
    h = 0
    if (free == 1 or free == 2) and node_home[i, 3 * free] >= 0:
        h = 3 * free
    mat = int(node_home[i, h])
    if mat < 0:
        mat = default_mat
    # a block with its own contact material (e.g. frictionless shear-box walls) gives it
    # to every new contact it takes part in
    if block_mat[edge_block[e]] >= 0:
        mat = block_mat[edge_block[e]]
    elif block_mat[bi] >= 0:
        mat = block_mat[bi]
    kn = node_home[i, h + 1]
    ksh = node_home[i, h + 2]
    lw = _side_lw(i, free, e, node_block, edge_block, block_rigid, node_bwd, node_fwd,
                  edge_len0)
    ci[m, CI_NODE] = i
    ci[m, CI_EDGE] = e
    ci[m, CI_MAT] = mat
    ci[m, CI_FSTEP] = -1
    cp[m, CP_KN] = kn
    cp[m, CP_KS] = ksh
    cp[m, CP_C] = 0.0
    cp[m, CP_TAN] = mat_params[mat, 5]
    cp[m, CP_T] = 0.0
    cp[m, CP_TANR] = mat_params[mat, 5]
    cp[m, CP_GAP0] = 0.0
    cp[m, CP_LW] = lw
    cp[m, CP_GI] = 0.0
    cp[m, CP_GII] = 0.0
    cs[m, :] = 0.0
    cs[m, CS_XI] = s
    cs[m, CS_UN] = g
    cs[m, CS_FTIME] = np.nan
    cm[m, CM_BONDED] = 0
    cm[m, CM_MODE] = MODE_OPEN
    cm[m, CM_FAIL] = FAIL_NONE
    cside[m] = free
    cfo[m, :] = 0.0
    return m + 1


@njit(cache=True)
def node_stiffness_rows(n, nn, ci, cp, cs, edge_nodes):
    """Gershgorin row sums [N/m/m] of the contact stiffness per node, shape (nn,).

    A contact of stiffness k = max(kn, ks) Lw between node i and edge (p, q) at xi gives
    ``2k`` to i, ``2k (1 - xi)`` to p and ``2k xi`` to q.
    """
    out = np.zeros(nn)
    for c in range(n):
        k = 2.0 * max(cp[c, CP_KN], cp[c, CP_KS]) * cp[c, CP_LW]
        s = cs[c, CS_XI]
        e = ci[c, CI_EDGE]
        out[ci[c, CI_NODE]] += k
        out[edge_nodes[e, 0]] += k * (1.0 - s)
        out[edge_nodes[e, 1]] += k * s
    return out


@njit(cache=True, error_model="numpy")
def repeat_contact_step(nsteps, node_x, node_v, node_fc, contacts):
    """Call :func:`contact_step` ``nsteps`` times (benchmarks); returns the stored energy
    after the last (as the step loop books it)."""
    for _ in range(nsteps):
        contact_step(node_x, node_v, node_fc, contacts)
    return contact_stored(contacts)
