"""The explicit time-stepping loop: many steps per compiled call.

One step (central difference, velocity-Verlet form), with t the time of ``node_x``:

1. zone forces from ``node_x(t)`` (corotational CST, :mod:`dfem.mechanics.kernels.zones`);
2. interaction forces (springs and contacts) into ``node_fc``
   (:func:`dfem.mechanics.kernels.interactions.interaction_forces`: THE contact slot);
3. follower pressures into ``node_fl``;
4. deformable nodes: F = zone + contact + load + static external forces; damping;
   ``v(t+dt/2) = v(t-dt/2) + dt (F + F_d) / m``; prescribed DOFs take their velocity;
   ``x(t+dt) = x(t) + dt v(t+dt/2)``;
5. rigid bodies: forces and torques of their slaved nodes plus body loads, the same update
   on (x, y, theta), servo DOFs; then slaved nodes are placed from the new pose;
6. guard: stop at once on a non-finite kinetic energy or on kinetic energy larger than
   ``guard_factor`` times the energy put in so far.

Energy increments use the step-centred velocity ``(v(t-dt/2) + v(t+dt/2))/2`` so the
work of all forces equals the change of the half-step kinetic energy exactly.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange, types
from numba.extending import overload

from dfem.mechanics.kernels.bodies import bodies_update, place_slaves  # noqa: F401 (ks.place_slaves)
from dfem.mechanics.kernels.contacts import contact_stored, contacts_pending
from dfem.mechanics.kernels.dofs import (  # noqa: F401 (ks.<name> for the Python side)
    DAMP_LOCAL,
    DAMP_NONE,
    DAMP_VISCOUS,
    E_IN_ABS,
    E_KIN,
    E_KIN_HALF,
    E_SPRING,
    E_STRAIN,
    ENERGY_SIZE,
    F_MEAN,
    F_UNBAL,
    SERVO_COLUMNS,
    STATUS_CONTACTS,
    STATUS_NONFINITE,
    STATUS_OK,
    STATUS_RUNAWAY,
    W_CONTACT,
    W_CONTACT_H2,
    W_DAMP,
    W_DAMP_H2,
    W_EXT,
    W_EXT_H2,
    W_REACT,
    W_REACT_H2,
    _store,
    dof_books,
    dof_update,
)
from dfem.mechanics.kernels.interactions import interaction_forces, pressure_forces
from dfem.mechanics.kernels.zones import zone_forces_soa, zone_rows_range


@njit(cache=True, inline="always", error_model="numpy")
def node_update_one(i, fzx, fzy, dt, node_x, node_v, node_fc, node_fl, node_fe, node_mass,
                    node_mode, node_vpres, dkind, alpha, cvisc, use_fc, use_fl):
    """Update deformable node ``i`` given its zone force (fzx, fzy) [N/m].

    Returns (kinetic energy at t + dt/2, at t, unbalanced force, force magnitude, then the
    8 work increments of :func:`dof_books` summed over x and y). ``use_fc`` / ``use_fl``
    say whether interaction / follower-load forces exist (read, then zeroed, if so).
    """
    m = node_mass[i]
    fcx = 0.0
    fcy = 0.0
    flx = node_fe[i, 0]
    fly = node_fe[i, 1]
    if use_fc:
        fcx = node_fc[i, 0]
        fcy = node_fc[i, 1]
        node_fc[i, 0] = 0.0
        node_fc[i, 1] = 0.0
    if use_fl:
        flx += node_fl[i, 0]
        fly += node_fl[i, 1]
        node_fl[i, 0] = 0.0
        node_fl[i, 1] = 0.0
    fx = fzx + fcx + flx
    fy = fzy + fcy + fly
    vx = node_v[i, 0]
    vy = node_v[i, 1]
    mx = node_mode[i, 0]
    my = node_mode[i, 1]
    vnx, fdx, frx = dof_update(m, vx, fx, mx, node_vpres[i, 0], dt, dkind, alpha, cvisc)
    vny, fdy, fry = dof_update(m, vy, fy, my, node_vpres[i, 1], dt, dkind, alpha, cvisc)
    bx = dof_books(vx, vnx, dt, flx, fcx, fdx, frx)
    by = dof_books(vy, vny, dt, fly, fcy, fdy, fry)
    node_v[i, 0] = vnx
    node_v[i, 1] = vny
    node_x[i, 0] += dt * vnx
    node_x[i, 1] += dt * vny
    fun = 0.0
    if mx == 0:
        fun = abs(fx)
    if my == 0:
        fun = max(fun, abs(fy))
    return (0.5 * m * (vnx * vnx + vny * vny), 0.5 * m * (vx * vnx + vy * vny), fun,
            abs(fzx) + abs(fzy) + abs(flx) + abs(fly) + abs(fcx) + abs(fcy),
            bx[0] + by[0], bx[1] + by[1], bx[2] + by[2], bx[3] + by[3],
            bx[4] + by[4], bx[5] + by[5], bx[6] + by[6], bx[7] + by[7])


#: zones per block of the parallel zone pass (gather and vectorised forces of one block
#: stay in the cache: 13 rows x 2,048 x 8 bytes = 213 kB)
PAR_ZONE_BLOCK = 2048
#: deformable nodes per block of the parallel node pass
PAR_NODE_BLOCK = 2048


# over 80 lines on purpose: one pass whose locals numba keeps in registers; split into
# calls it would pass a dozen arrays per item (tests/test_room_sizes.py, KERNELS)
@njit(cache=True, parallel=True, error_model="numpy")
def zones_and_nodes_par(zones, nodes, dt, dkind, alpha, cvisc, use_fc, use_fl, acc,
                        last=True):
    """Parallel step part: zone forces, then the node update (zone forces gathered per
    node through the node-zone CSR, race-free).

    Zones in blocks of PAR_ZONE_BLOCK across the threads, each block through the serial
    path's vectorised passes (:func:`dfem.mechanics.kernels.zones.zone_rows_range`) into the zone
    rows ``zones[8]``; nodes in blocks of PAR_NODE_BLOCK, each through the vectorised flat
    DOF update and the books of :func:`nodes_vec` when that applies (local damping,
    contacts, no follower loads, not the ``last`` step of a call), else node by node
    (:func:`node_update_one`). Per node the zone forces are added in CSR order and the
    books summed per block: the positions agree with the serial path's (the same forces
    in the same order), the books to round-off (``tests/test_mechanics_inputs.py``,
    ``tests/test_contact_kernels.py``). As there, the strain energy is summed on the
    ``last`` step only."""
    zone_nodes = zones[0]
    nz_ptr = zones[5]
    nz_idx = zones[6]
    zin = zones[7]
    zout = zones[8]
    node_x, node_v, node_f, node_fc, node_fl, node_fe, node_mass, node_mode, node_vpres = nodes[:9]
    m = zone_nodes.shape[0]
    es = 0.0
    for b in prange((m + PAR_ZONE_BLOCK - 1) // PAR_ZONE_BLOCK):
        lo = b * PAR_ZONE_BLOCK
        es += zone_rows_range(zone_nodes, node_x, zin, zout, lo, min(lo + PAR_ZONE_BLOCK, m),
                              last)
    acc[E_STRAIN] = es
    n_def = node_mass.shape[0]
    if _flat_applies(dkind, use_fc, use_fl, last):
        nb = (n_def + PAR_NODE_BLOCK - 1) // PAR_NODE_BLOCK
        keh = 0.0
        ke = 0.0
        w0 = 0.0
        w1 = 0.0
        w2 = 0.0
        w3 = 0.0
        for b in prange(nb):
            lo = b * PAR_NODE_BLOCK
            hi = min(lo + PAR_NODE_BLOCK, n_def)
            for i in range(lo, hi):
                fzx, fzy = _csr_zone_force(i, nz_ptr, nz_idx, zout)
                node_f[i, 0] = fzx
                node_f[i, 1] = fzy
            _nodes_flat(nodes, dt, alpha, 2 * lo, 2 * hi)
            r = _node_books(nodes, lo, hi)
            keh += r[0]
            ke += r[1]
            w0 += r[2]
            w1 += r[3]
            w2 += r[4]
            w3 += r[5]
        _store(acc, keh, ke, 0.0, 0.0, n_def, w0, w1, w2, w3, 0.0, 0.0, 0.0, 0.0)
        return
    keh = 0.0
    ke = 0.0
    fun = 0.0
    fref = 0.0
    w0 = 0.0
    w1 = 0.0
    w2 = 0.0
    w3 = 0.0
    w4 = 0.0
    w5 = 0.0
    w6 = 0.0
    w7 = 0.0
    for i in prange(n_def):
        fzx, fzy = _csr_zone_force(i, nz_ptr, nz_idx, zout)
        node_f[i, 0] = fzx
        node_f[i, 1] = fzy
        r = node_update_one(i, fzx, fzy, dt, node_x, node_v, node_fc, node_fl, node_fe,
                            node_mass, node_mode, node_vpres, dkind, alpha, cvisc, use_fc,
                            use_fl)
        keh += r[0]
        ke += r[1]
        fun = max(fun, r[2])
        fref += r[3]
        w0 += r[4]
        w1 += r[5]
        w2 += r[6]
        w3 += r[7]
        w4 += r[8]
        w5 += r[9]
        w6 += r[10]
        w7 += r[11]
    _store(acc, keh, ke, fun, fref, n_def, w0, w1, w2, w3, w4, w5, w6, w7)


@njit(cache=True, inline="always", error_model="numpy")
def _csr_zone_force(i, nz_ptr, nz_idx, zout):
    """Zone force on node ``i`` [N/m]: its entries ``3 e + k`` (zone e, corner k) of the
    node-zone CSR read from the zone rows ``zout`` (rows 2k, 2k + 1) in CSR order."""
    fzx = 0.0
    fzy = 0.0
    for j in range(nz_ptr[i], nz_ptr[i + 1]):
        k = nz_idx[j]
        e = k // 3
        c = k - 3 * e
        fzx += zout[2 * c, e]
        fzy += zout[2 * c + 1, e]
    return fzx, fzy


# parallel=True although nothing here runs in parallel: numba's parallel pipeline compiles
# this serial node loop 5x faster (27 vs 60 ns per zone-cycle at 1e5 zones, measured with
# benchmarks/bench_zones.py); there is no prange and no array expression, so no thread
# region is opened (numba warns "no transformation for parallel execution": expected).
@njit(cache=True, parallel=True, error_model="numpy")
def nodes_ser(nodes, dt, dkind, alpha, cvisc, use_fc, use_fl, last, acc):
    """Serial node update of all deformable nodes from the zone forces in ``node_f``.

    The second-half work books (``W_*_H2``), the unbalanced and mean forces (``F_UNBAL``,
    ``F_MEAN``) only serve after the LAST step of a call (each step overwrites them): with
    ``last`` False they are not summed (their stored values are then stale until a step
    with ``last``). Works, kinetic energies and the guard's books are summed every step."""
    node_x, node_v, node_f, node_fc, node_fl, node_fe, node_mass, node_mode, node_vpres = nodes[:9]
    n_def = node_mass.shape[0]
    keh = 0.0
    ke = 0.0
    fun = 0.0
    fref = 0.0
    w0 = 0.0
    w1 = 0.0
    w2 = 0.0
    w3 = 0.0
    w4 = 0.0
    w5 = 0.0
    w6 = 0.0
    w7 = 0.0
    for i in range(n_def):
        r = node_update_one(i, node_f[i, 0], node_f[i, 1], dt, node_x, node_v, node_fc,
                            node_fl, node_fe, node_mass, node_mode, node_vpres, dkind, alpha,
                            cvisc, use_fc, use_fl)
        keh += r[0]
        ke += r[1]
        w0 += r[4]
        w1 += r[5]
        w2 += r[6]
        w3 += r[7]
        if last:
            fun = max(fun, r[2])
            fref += r[3]
            w4 += r[8]
            w5 += r[9]
            w6 += r[10]
            w7 += r[11]
    _store(acc, keh, ke, fun, fref, n_def, w0, w1, w2, w3, w4, w5, w6, w7)


@njit(cache=True, error_model="numpy")
def _nodes_flat(nodes, dt, alpha, lo, hi):
    """Pass 1 of :func:`nodes_vec` for the deformable DOFs ``lo`` to ``hi - 1`` (x and y
    of a node side by side, ``2 i`` and ``2 i + 1``): velocity and position updated, the
    DOF's terms of the kinetic energy and work books written to ``rows`` (5, 2 n): v(t-dt/2)
    v(t+dt/2) and the four work increments of :func:`dof_books`. Flat, with a per-DOF mass
    (``node_mass2``), no reduction and unsigned indices, so that LLVM vectorises it (an
    index ``k >> 1`` into a per-node mass, a loop over nodes with an inner one over x and
    y, or a signed start index, which numba guards against wrap-around, keep it scalar).
    The serial step runs it on all DOFs, the parallel one on blocks."""
    node_x = nodes[0].reshape(-1)
    node_v = nodes[1].reshape(-1)
    node_f = nodes[2].reshape(-1)
    node_fc = nodes[3].reshape(-1)
    node_fe = nodes[5].reshape(-1)
    node_mode = nodes[7].reshape(-1)
    node_vpres = nodes[8].reshape(-1)
    rows = nodes[9]
    mass2 = nodes[10]
    for k in range(np.uint64(lo), np.uint64(hi)):
        m = mass2[k]
        fl = node_fe[k]
        fc = node_fc[k]
        node_fc[k] = 0.0
        fa = node_f[k] + fc + fl
        v = node_v[k]
        vn, fd, fr = dof_update(m, v, fa, node_mode[k], node_vpres[k], dt, DAMP_LOCAL, alpha,
                                0.0)
        b = dof_books(v, vn, dt, fl, fc, fd, fr)
        node_v[k] = vn
        node_x[k] += dt * vn
        rows[0, k] = v * vn
        rows[1, k] = b[0]
        rows[2, k] = b[1]
        rows[3, k] = b[2]
        rows[4, k] = b[3]


@njit(cache=True, inline="always")
def _flat_applies(dkind, use_fc, use_fl, last):
    """True when a step's node update may take the flat vectorised form
    (:func:`_nodes_flat` and :func:`_node_books`): local damping, interaction forces, no
    follower loads, and not the ``last`` step of a ``run_steps`` call (which also needs the
    unbalanced force and the second-half books)."""
    return not last and dkind == DAMP_LOCAL and use_fc and not use_fl


@njit(cache=True, error_model="numpy")
def nodes_vec(nodes, dt, dkind, alpha, cvisc, use_fc, use_fl, last, acc):
    """:func:`nodes_ser`, to the bit, in two passes where it can: the vectorised flat DOF
    update (:func:`_nodes_flat`), then the books summed in node order with the same
    operations as :func:`node_update_one` (so the same sums). That form covers the steps
    of a contact run with local damping and no follower loads that are not the last of a
    ``run_steps`` call (which also needs the unbalanced force and the second-half books);
    every other step is :func:`nodes_ser`. ``nodes[9]`` (5, 2 n) and ``nodes[10]`` (2 n,),
    the per-DOF mass, are the arrays of the flat pass (:class:`dfem.mechanics.solver.Solver`)."""
    if not _flat_applies(dkind, use_fc, use_fl, last):
        nodes_ser(nodes, dt, dkind, alpha, cvisc, use_fc, use_fl, last, acc)
        return
    _nodes_flat(nodes, dt, alpha, 0, nodes[10].shape[0])
    n_def = nodes[6].shape[0]
    keh, ke, w0, w1, w2, w3 = _node_books(nodes, 0, n_def)
    _store(acc, keh, ke, 0.0, 0.0, n_def, w0, w1, w2, w3, 0.0, 0.0, 0.0, 0.0)


@njit(cache=True, error_model="numpy")
def _node_books(nodes, lo, hi):
    """Pass 2 of :func:`nodes_vec` for nodes ``lo`` to ``hi - 1``: the kinetic energies
    and the four work books summed in node order from the rows of :func:`_nodes_flat`,
    with the operations of :func:`node_update_one`; returns (keh, ke, w0, w1, w2, w3)."""
    node_v = nodes[1]
    node_mass = nodes[6]
    rows = nodes[9]
    keh = 0.0
    ke = 0.0
    w0 = 0.0
    w1 = 0.0
    w2 = 0.0
    w3 = 0.0
    for i in range(lo, hi):
        m = node_mass[i]
        vnx = node_v[i, 0]
        vny = node_v[i, 1]
        j = 2 * i
        keh += 0.5 * m * (vnx * vnx + vny * vny)
        ke += 0.5 * m * (rows[0, j] + rows[0, j + 1])
        w0 += rows[1, j] + rows[1, j + 1]
        w1 += rows[2, j] + rows[2, j + 1]
        w2 += rows[3, j] + rows[3, j + 1]
        w3 += rows[4, j] + rows[4, j + 1]
    return keh, ke, w0, w1, w2, w3


@njit(cache=True, error_model="numpy")
def zones_and_nodes_ser(zones, nodes, dt, dkind, alpha, cvisc, use_fc, use_fl, acc,
                        last=True):
    """Serial step part: zone forces scattered into ``node_f``, then the node update.

    Two separate compiled loops: the node loop in the same function as the zone call ran
    ~15 % slower on the direct shear specimen (benchmarks/bench_cycle.py)."""
    zone_nodes = zones[0]
    zone_in = zones[7]
    zone_out = zones[8]
    node_x = nodes[0]
    node_f = nodes[2]
    acc[E_STRAIN] = zone_forces_soa(zone_nodes, zone_in, zone_out, node_x, node_f, last)
    nodes_vec(nodes, dt, dkind, alpha, cvisc, use_fc, use_fl, last, acc)



def zone_pass(parallel, zones, nodes, dt, dkind, alpha, cvisc, use_fc, use_fl, acc, last):
    """The zone and node pass of one step: :func:`zones_and_nodes_par` or
    :func:`zones_and_nodes_ser`. ``parallel = None`` (a serial run) is a compile-time
    choice: the parallel pass, the longest compilation of the step, is then not compiled at
    all. A bool is a run-time choice (both compiled)."""
    raise NotImplementedError("only callable from numba-compiled code")


@overload(zone_pass, jit_options={"cache": True})
def _zone_pass_ov(parallel, zones, nodes, dt, dkind, alpha, cvisc, use_fc, use_fl, acc, last):
    if isinstance(parallel, types.NoneType):
        def serial(parallel, zones, nodes, dt, dkind, alpha, cvisc, use_fc, use_fl, acc, last):
            zones_and_nodes_ser(zones, nodes, dt, dkind, alpha, cvisc, use_fc, use_fl, acc,
                                last)
        return serial

    def either(parallel, zones, nodes, dt, dkind, alpha, cvisc, use_fc, use_fl, acc, last):
        if parallel:
            zones_and_nodes_par(zones, nodes, dt, dkind, alpha, cvisc, use_fc, use_fl, acc,
                                last)
        else:
            zones_and_nodes_ser(zones, nodes, dt, dkind, alpha, cvisc, use_fc, use_fl, acc,
                                last)
    return either


# nogil: the chunk runs without Python's lock, so that a VTU frame can be compressed and
# written on another thread meanwhile (dfem.io.vtu.FrameWriter); nothing here touches
# Python objects
@njit(cache=True, nogil=True, error_model="numpy")
def run_steps(nsteps, dt, parallel, zones, nodes, bodies, springs, contacts, loads, damping,
              acc, e_in0, guard_factor):
    """Advance ``nsteps`` steps of size ``dt`` [s]; returns (steps_done, status).

    Parameters
    ----------
    zones : (zone_nodes, zone_dndx, zone_area, zone_lam, zone_mu, node_zone_ptr,
        node_zone_idx, zone_in, zone_out); the last two are the row arrays of
        :func:`dfem.mechanics.kernels.zones.zone_forces_soa` (both paths), ``zone_in`` with the
        fixed rows filled from the four zone arrays before it.
    nodes : (node_x, node_v, node_f, node_fc, node_fl, node_fe, node_mass, node_mode,
        node_vpres, node_rows, node_mass2); ``node_x``/``node_v``/forces cover all nodes
        (deformable then slaved), ``node_mass``/``node_mode``/``node_vpres`` the deformable
        nodes only; ``node_rows`` (5, 2 n) scratch and ``node_mass2`` (2 n,), the mass of
        each deformable DOF, serve the vectorised node pass (:func:`nodes_vec`).
    bodies : see :func:`bodies_update`.
    springs, contacts : see :func:`dfem.mechanics.kernels.interactions.interaction_forces`.
    loads : (seg_nodes, seg_pressure) follower pressures.
    damping : (kind, alpha, viscous coefficient [1/s]).
    acc : (ENERGY_SIZE,) float64, energy accumulators, updated in place.
    e_in0 : float, energy in the model at the start of the run [J/m] (for the guard).
    guard_factor : float, runaway if kinetic energy > guard_factor * energy put in.

    status is STATUS_OK, STATUS_NONFINITE or STATUS_RUNAWAY; on a bad status the loop stops
    after the step that produced it.
    """
    dkind = int(damping[0])
    alpha = damping[1]
    cvisc = damping[2]
    node_x, node_v, node_f, node_fc, node_fl, node_fe, node_mass, node_mode, node_vpres = nodes[:9]
    seg_nodes, seg_pressure = loads
    # nodes read (and zero) the interaction / follower-load arrays only if something writes
    # them; a contact kernel added to the slot must set use_fc when it has contacts
    use_fc = springs[0].shape[0] > 0 or len(contacts) > 0
    use_fl = seg_nodes.shape[0] > 0
    for step in range(nsteps):
        acc[E_SPRING] = interaction_forces(node_x, node_v, node_fc, springs, contacts)
        if seg_nodes.shape[0] > 0:
            pressure_forces(node_x, node_fl, seg_nodes, seg_pressure)
        # strain energy, second-half books, unbalanced force are needed only after the
        # step that ends this call:
        # the last one, or one after which the contact layer asks for Python (its flag
        # is raised in interaction_forces above). A guard stop (below) leaves them stale.
        last = step == nsteps - 1 or contacts_pending(contacts)
        zone_pass(parallel, zones, nodes, dt, dkind, alpha, cvisc, use_fc, use_fl, acc, last)
        bodies_update(bodies, node_x, node_v, node_fc, node_fl, node_fe, dt, dkind, alpha,
                      cvisc, acc)
        ke = acc[E_KIN_HALF]
        status = STATUS_OK
        if not np.isfinite(ke):
            status = STATUS_NONFINITE
        elif ke > guard_factor * (e_in0 + acc[E_IN_ABS]) and ke > 0.0:
            status = STATUS_RUNAWAY
        elif contacts_pending(contacts):
            status = STATUS_CONTACTS
        if status != STATUS_OK or step == nsteps - 1:
            # the contacts' stored energy of this (last) step, from the arrays it wrote:
            # the same sum the contact loop once formed every step
            acc[E_SPRING] += contact_stored(contacts)
            return step + 1, status
    return nsteps, STATUS_OK
