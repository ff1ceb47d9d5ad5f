"""Contact kernels (numba): per-step contact update and force scatter, broad phase, compaction.

Data layout (fixed-capacity buffers, ``cap`` rows, ``ctr[C_COUNT]`` of them in use), see
:class:`dfem.mechanics.contact.state.Contacts`:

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

from dfem.mechanics.kernels.contact_layout import (  # noqa: F401 (kc.<name> for the Python side)
    C_COUNT,
    C_EVENTS,
    C_FLAG,
    C_NSHEAR,
    C_NTEN,
    C_SIZE,
    C_STEP,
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
    CP_SIZE,
    CP_T,
    CP_TAN,
    CP_TANR,
    CS_D,
    CS_DN,
    CS_FTIME,
    CS_FX,
    CS_FY,
    CS_OFF,
    CS_SIZE,
    CS_SN,
    CS_TAU,
    CS_UN,
    CS_UPN,
    CS_US,
    CS_XI,
    FLAG_REBUILD,
    P_CONS,
    P_DT,
    P_EREL,
    P_PAR,
    P_REMOVE,
    P_SIZE,
    P_SKIN,
    P_TIME,
    P_WFRIC,
)
from dfem.mechanics.kernels.contact_track import (
    EXIT_REACH,
    ROUND_FRAC,
    VERTEX_FRAC,
    _gap,
    _proj,
    _proj_pts,
    _slip,
    corner_gap,
    exit_switch,
    track_edge,
    track_edge_from,
    vertex_switch,
)
from dfem.mechanics.kernels.coulomb import FAIL_NONE, coulomb_update
from dfem.mechanics.kernels.detection import (  # noqa: F401 (kc.<name> for the Python side)
    OFFSET_STEPS,
    compact,
    detect,
    node_stiffness_rows,
)
from dfem.mechanics.kernels.softening import softening_update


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


# over 80 lines on purpose: one pass whose locals numba keeps in registers; split into
# calls it would pass a dozen arrays per item (tests/test_room_sizes.py, KERNELS)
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
    # clamped on a convex corner, rounded by ROUND_FRAC: outside the block when also
    # farther than that outside the other edge's line (corner_gap), as past a sharp tip;
    # a touching point that leaves so asks for a rebuild, as one that runs off the corner
    # does below
    if bonded0 == 0 and beyond > 0.0:
        g2 = corner_gap(x, y, e, s, edge_nodes, edge_next, edge_prev, node_x)
        if g2 > ROUND_FRAC * ln and g2 > gap:
            gap = g2
            if gap + cp[c, CP_GAP0] > 0.0 and cs[c, CS_UN] <= 0.0:
                lost = 1
    # past a corner and off every edge: open. Not a bonded point: its elastic shear
    # displacement (tau / ks, up to c / ks = 60 um on Table 1's flaws, twice that with
    # doubled strengths) carries a node at a flaw's end past the vertex it is glued to;
    # opening it there (as the kernel once did) broke bonds at a fixed length, not by the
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
    off = cs[c, CS_OFF]
    if off != 0.0:  # a gained tributary length taking its load gradually (keep_force)
        off *= 1.0 - 1.0 / OFFSET_STEPS
        if off < 1e-12:  # a picometre: done (the decay would run on into denormals)
            off = 0.0
        cs[c, CS_OFF] = off
        un += off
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
# dfem.mechanics.kernels.step): a plain @njit build of this loop measured several times slower. No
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
    holds until the contacts change (:meth:`dfem.mechanics.contact.state.Contacts.kernel_args` makes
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
    """THE per-step contact call (slot of
    :func:`dfem.mechanics.kernels.interactions.interaction_forces`).

    ``contacts = (ci, cp, cs, cm, cside, cfo, edge_nodes, edge_next, edge_prev, node_bwd,
    node_fwd, x_ref, bnodes, params, ctr, rin, rout, cnb, cnw, cdf)`` (``rin``, ``rout``:
    scratch rows (12, CONTACT_BLOCK) and (6, CONTACT_BLOCK) of :func:`contact_rows`;
    ``cnb``, ``cnw`` (cap, 2) the points' neighbours and weights of
    :func:`neighbour_table`, ``cdf`` (cap, 2) scratch of :func:`consistent_forces`). Updates all
    contacts, adds their forces into ``node_fc``, books
    failures and dissipated energy, and raises ``ctr[C_FLAG]`` when a boundary node has
    moved more than half the skin since the last broad-phase rebuild (the caller then ends
    the chunk and :meth:`dfem.mechanics.contact.state.Contacts.refresh` rebuilds). Returns nothing:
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



@njit(cache=True, error_model="numpy")
def repeat_contact_step(nsteps, node_x, node_v, node_fc, contacts):
    """Call :func:`contact_step` ``nsteps`` times (benchmarks); returns the stored energy
    after the last (as the step loop books it)."""
    for _ in range(nsteps):
        contact_step(node_x, node_v, node_fc, contacts)
    return contact_stored(contacts)
