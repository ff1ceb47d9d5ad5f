"""The broad phase of the contacts (numba): find the node-edge pairs that touch, create
their contacts, and compact the buffers (:func:`detect`, :func:`compact`); the contacts'
stiffness per node (:func:`node_stiffness_rows`). Called between chunks of steps when the
per-step kernel raises its rebuild flag (:meth:`dfem.mechanics.contact.Contacts.refresh`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from dfem.mechanics.kernels.contact_layout import (
    CI_EDGE,
    CI_FSTEP,
    CI_MAT,
    CI_NODE,
    CM_BONDED,
    CM_FAIL,
    CM_MODE,
    CP_C,
    CP_GAP0,
    CP_GI,
    CP_GII,
    CP_KN,
    CP_KS,
    CP_LW,
    CP_T,
    CP_TAN,
    CP_TANR,
    CS_FTIME,
    CS_OFF,
    CS_TAU,
    CS_UN,
    CS_XI,
)
from dfem.mechanics.kernels.contact_track import (
    ROUND_FRAC,
    VERTEX_FRAC,
    _side_direction,
    track_edge,
)
from dfem.mechanics.kernels.coulomb import FAIL_NONE, MODE_OPEN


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
#: length): with the whole edge length (ALIGN_FRAC = 1, its former value) it outweighed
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
def _over_face(x, y, e, edge_nodes, node_x):
    """(over, behind) of point (x, y) and edge e of a rigid body: over, its projection lies
    on the edge farther than VERTEX_FRAC of the length from either end; behind, over and
    inside the body (negative gap).

    A node over a rigid face that none of its free sides faces (:func:`_sides_facing`)
    takes them once it is behind the face, and keeps them while it is over it: the tip of
    a slender block whose sides both run obliquely to a platen (a triangle's tip at a
    specimen's corner) otherwise had no contact and sank into the platen unresisted, 0.26
    mm on the biaxial example at sigma_3 = 2 MPa, until a rebuild found it deep inside and
    threw it out at 100 m/s. Near the face's ends a node where blocks meet lies on the
    vertex, behind the edge by round-off or an overlap, and is not taken. Only rigid
    targets: between deformable blocks the facing rule hands a sliding joint's sides on,
    and a node that kept them near the end of the edge it slid off held a persistent
    joint at 1.18 sigma_n tan 30.
    """
    s = _seg_dist(x, y, e, edge_nodes, node_x)
    over = VERTEX_FRAC < s[2] < 1.0 - VERTEX_FRAC
    return over, over and s[1] < 0.0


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


#: a lost contact's sides pass only to a touching contact whose edge faces them within
#: acos(0.9) = 26 degrees (face to face, -(d . t) >= 0.9): the next block of the same
#: sliding surface. Handed to a contact on a side face (the flank of the next block at a
#: junction, across the sliding direction) they doubled that contact's push against the
#: shear, and a persistent joint read 5.7 % over its friction line for 0.02 mm
HANDOVER_ALIGN = 0.9
#: and only to a contact whose edge continues the surface the lost one ran off: within
#: asin(0.1) = 6 degrees of its direction, and touching by at most 5 % of its length (100 um
#: on 2 mm zone edges; a joint at 3 MPa on Table 1's 40 GPa/m overlaps by 75 um). In a
#: crushed specimen a node also has contacts deep in the corner of another fragment (150 um
#: at Eq. 7's stiffness): handed the sides at one rebuild and losing them at the next, such
#: a contact jumped by 1 MN/m each time and the run burst
HANDOVER_SIN = 0.1
HANDOVER_DEPTH = 0.05


@njit(cache=True)
def _lost_sides(i, t0, t1, nidx, ci, cs, cm, cside, node_x, edge_nodes, edge_next, edge_prev,
                node_bwd, node_fwd):
    """(freed sides, receiving contact, lost bits) of node ``i`` (its contacts
    ``nidx[t0:t1]``): the hand-over of the sides of a contact that has run off its target.

    An unbonded contact whose node has passed the end of its target's edge chain (beyond
    the rounded corner, :data:`ROUND_FRAC`) is lost: its node now rests on the next block.
    The sides it carried go to the touching contact of the same node on the same surface
    going on (:data:`HANDOVER_SIN`, :data:`HANDOVER_DEPTH`) whose edge faces them most
    squarely (:data:`HANDOVER_ALIGN`), at the rebuild the loss raised (the step it
    happened), so that the node's tributary length stays loaded across the hand-over.
    Without it the lost contact kept them, open and carrying nothing, until its gap passed
    the skin: on a persistent joint at 0.3 MPa a fifth of the joint's length stood
    unloaded, and its return at once, 0.9 mm later, put a one-row spike of 5 % over the
    friction line. The freed sides are those the lost contacts carry or would claim by
    :func:`_sides_facing`, so that the hand-over holds at every later rebuild while the
    contact stays lost. ``lost`` has bit ``t - t0`` set for each lost contact (at most 62
    contacts per node are looked at); the receiver is -1 when there is none (no touching
    contact: the lost one keeps its sides).
    """
    lost = 0
    freed = 0
    ltx = 0.0
    lty = 0.0
    for t in range(t0, min(t1, t0 + 62)):
        c = nidx[t]
        if cm[c, CM_BONDED] != 0 or cs[c, CS_UN] <= 0.0:
            continue
        e, s, beyond, tx, ty, ln = track_edge(node_x[i, 0], node_x[i, 1], ci[c, CI_EDGE],
                                              edge_nodes, edge_next, edge_prev, node_x, 0)
        if beyond > ROUND_FRAC * ln:
            lost |= 1 << (t - t0)
            ltx, lty = tx, ty  # the surface it ran off (the last lost contact's)
            # what it carries and what it would claim again (at a later rebuild its sides
            # are 0, and the receiver must keep them: no flipping between the two)
            d = _seg_dist(node_x[i, 0], node_x[i, 1], ci[c, CI_EDGE], edge_nodes, node_x)[0]
            freed |= cside[c] | _sides_facing(i, ci[c, CI_EDGE], d, node_x, node_bwd, node_fwd,
                                              edge_nodes, edge_next, edge_prev)
    if freed == 0:
        return 0, -1, lost
    dx, dy, ok = _side_direction(i, freed, node_x, edge_nodes, node_bwd, node_fwd)
    best = -1
    abest = -np.inf
    for t in range(t0, min(t1, t0 + 62)):
        c = nidx[t]
        if cm[c, CM_BONDED] != 0 or cs[c, CS_UN] > 0.0 or (lost >> (t - t0)) & 1:
            continue
        p = edge_nodes[ci[c, CI_EDGE], 0]
        q = edge_nodes[ci[c, CI_EDGE], 1]
        tx = node_x[q, 0] - node_x[p, 0]
        ty = node_x[q, 1] - node_x[p, 1]
        ln = np.sqrt(tx * tx + ty * ty)
        a = -(dx * tx + dy * ty) / ln if ok else 0.0
        # the same surface going on (the next block of a joint), not a corner the node sank
        # into: nearly collinear with the edge it ran off, and touching by an elastic overlap
        on = (abs(ltx * ty - lty * tx) < HANDOVER_SIN * ln and ltx * tx + lty * ty > 0.0
              and -cs[c, CS_UN] <= HANDOVER_DEPTH * ln)
        if on and a > abest and a >= HANDOVER_ALIGN:
            abest = a
            best = c
    return freed, best, lost


#: steps over which the load of a gained tributary length builds up (:func:`keep_force`):
#: an e-fold every OFFSET_STEPS steps
OFFSET_STEPS = 2000.0


@njit(cache=True)
def keep_force(c, lw0, lw1, g, cs):
    """A touching unbonded contact ``c`` whose tributary length grows from ``lw0`` to
    ``lw1`` at a rebuild keeps its force: its gap offset (``CS_OFF``) takes up the overlap
    of the gained length, ``g`` its gap now, with the offset (< 0: touching), and its
    shear traction scales by lw0 / lw1; the offset then relaxes to zero, an e-fold every
    :data:`OFFSET_STEPS` steps, so that the load of the gained length builds up while the
    rest of the model follows. The force is a traction times a tributary length: a side
    handed to a contact already pressed 26 um into a joint face carried its share at once,
    and 17 such sides at one rebuild put 8.5 % more than the box's normal load on a
    persistent joint (3.7 % over its friction line at 0.9 MPa, benchmarks/k1_rebuilds.py).
    UDEC's incremental contact forces keep the force across such a change the same way."""
    if lw1 <= lw0 or g >= 0.0:
        return
    r = lw0 / lw1
    cs[c, CS_OFF] += g * (r - 1.0)
    cs[c, CS_TAU] *= r


# over 80 lines on purpose: one pass whose locals numba keeps in registers; split into
# calls it would pass a dozen arrays per item (tests/test_room_sizes.py, KERNELS)
@njit(cache=True)
def detect(node_x, bnodes, node_block, node_bwd, node_fwd, edge_nodes, edge_block, edge_len0,
           block_rigid, node_home, ci, cp, cs, cm, cside, cfo, n, skin, pen_max,
           mat_params, default_mat, edge_next, edge_prev, block_mat, gradual=False):
    """Broad + narrow phase: create contacts for boundary nodes near other blocks' edges.

    A cell grid (cell = the median edge length, at least the skin) holds every edge in all
    cells its box (grown by the skin) overlaps. For each boundary node, the closest edge of
    each other block within ``skin`` (and not penetrated deeper than ``pen_max``) is a
    candidate. A candidate becomes a new unbonded contact for the node sides (half-edges)
    not yet carried by an existing contact of that node; an existing unbonded contact whose
    edge is farther than the candidate of another block passes to that block.

    New contacts take, from ``node_home`` (n, 9) = (material, kn, ks [Pa/m]) of their node
    and of its backward and forward sides (:meth:`dfem.mechanics.contact.Contacts.build`; a contact
    that carries one side takes that side's where it lies on an interface), the material
    (``default_mat`` if < 0) and stiffness, and the residual friction
    ``mat_params[mat, 5]`` (``mat_params`` (nm, 6) = kn, ks, c, tan phi, T, tan phi_r).
    With ``gradual`` a touching contact that gains tributary length keeps its force
    (:func:`keep_force`; ``solver.contact_gain = "gradual"``).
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
        want = 3  # the node's sides: bit 1 backward, bit 2 forward
        if node_bwd[i] < 0:
            want &= 2
        if node_fwd[i] < 0:
            want &= 1
        # unbonded contacts: re-derive the sides they carry from the current geometry; a
        # lost contact's sides pass to the node's touching contact (_lost_sides)
        freed, recv, lost = 0, -1, 0
        # the sides held before this rebuild by a touching contact of this node: a side
        # that passes from one touching contact to another takes its load with it, so the
        # gaining contact takes it at once (keep_force only for sides that were unloaded)
        held = 0
        if gradual:
            for t in range(nptr[i], nptr[i + 1]):
                c = nidx[t]
                if cm[c, CM_BONDED] != 0 or cs[c, CS_UN] < 0.0:
                    held |= cside[c]
        if block_rigid[bi] == 0:
            freed, recv, lost = _lost_sides(i, nptr[i], nptr[i + 1], nidx, ci, cs, cm, cside,
                                            node_x, edge_nodes, edge_next, edge_prev,
                                            node_bwd, node_fwd)
            if recv >= 0:
                for t in range(nptr[i], min(nptr[i + 1], nptr[i] + 62)):
                    if (lost >> (t - nptr[i])) & 1:
                        cside[nidx[t]] = 0
                        cp[nidx[t], CP_LW] = 0.0
        for t in range(nptr[i], nptr[i + 1]):
            c = nidx[t]
            if cm[c, CM_BONDED] != 0 or block_rigid[bi] != 0:
                continue
            if recv >= 0 and t - nptr[i] < 62 and (lost >> (t - nptr[i])) & 1:
                continue
            ec = ci[c, CI_EDGE]
            dcur = _seg_dist(x, y, ec, edge_nodes, node_x)[0]
            sd = _sides_facing(i, ec, dcur, node_x, node_bwd, node_fwd, edge_nodes,
                               edge_next, edge_prev)
            if sd == 0 and block_rigid[edge_block[ec]] != 0:
                # facing nothing, but over a rigid face (_over_face): behind it, the sides
                # no other contact holds; in front, those it holds (a tip that sprang back
                # keeps them for its return, which may come between rebuilds)
                over, behind = _over_face(x, y, ec, edge_nodes, node_x)
                if behind:
                    sd = want
                elif over:
                    sd = cside[c]
            if c == recv:
                sd |= freed
            others = 0
            for t2 in range(nptr[i], nptr[i + 1]):
                if nidx[t2] != c:
                    others |= cside[nidx[t2]]
            sd &= ~others
            unloaded = sd & ~cside[c] & ~held  # gained sides no touching contact carried
            cside[c] = sd
            lw = _side_lw(i, sd, ec, node_block, edge_block, block_rigid, node_bwd, node_fwd,
                          edge_len0)
            if gradual and unloaded != 0:
                g = _seg_dist(x, y, ec, edge_nodes, node_x)[1] + cp[c, CP_GAP0] + cs[c, CS_OFF]
                lg = _side_lw(i, unloaded, ec, node_block, edge_block, block_rigid, node_bwd,
                              node_fwd, edge_len0)
                keep_force(c, lw - lg, lw, g, cs)
            cp[c, CP_LW] = lw
        covered = 0
        for t in range(nptr[i], nptr[i + 1]):
            covered |= cside[nidx[t]]
        free = want & ~covered
        if free == 0:
            continue
        # the candidate blocks not yet in contact with this node, closest first, each
        # taking the free sides that face it: a node where flaws meet the specimen's outline
        # has a coincident neighbour block at distance 0 that faces only its flaw side, and
        # the block beyond the outline (a shear box wall, a platen) must still get the
        # outline side (when only the closest block was tried, so such nodes had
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
                fac = _sides_facing(i, e, cand_d[u], node_x, node_bwd, node_fwd,
                                    edge_nodes, edge_next, edge_prev)
                if fac == 0 and block_rigid[cand_b[u]] != 0 and \
                        _over_face(x, y, e, edge_nodes, node_x)[1]:
                    fac = 3  # no side faces the rigid face, but the node is behind it
                take &= fac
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
