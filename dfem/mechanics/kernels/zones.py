"""Corotational constant-strain triangle (CST) zone forces.

Every zone keeps its reference shape-function gradients ``zone_dndx`` (constant over a P1
triangle, from scikit-fem). Per step and per zone the 2x2 deformation gradient
``F = sum_a x_a (dN_a/dX)^T`` is polar-decomposed in closed form, ``F = R U``; the small
strain is taken in the rotated frame, ``eps = sym(R^T F) - I``, Hooke's law gives the
corotated stress ``s``, and the nodal forces are rotated back,
``f_a = -A0 R s dN_a/dX``. A rigid rotation gives ``R^T F = I`` exactly, hence no stress.

Every driver computes a zone with :func:`cst_forces` (inlined);
:func:`zone_forces_scatter` (serial, one loop; the reference of the tests) reads the zone
through :func:`zone_force_one` and adds the forces straight into ``node_f``.

The serial step loop uses :func:`zone_forces_soa`, the same arithmetic in three passes
(gather the node coordinates into zone-major rows, compute every zone from contiguous rows,
scatter in zone order), so that LLVM turns the middle pass into AVX2 code: 1.6x faster on
the direct shear specimen and bit-identical to :func:`zone_forces_scatter` (the same IEEE
operations in the same order per zone, the same summation order per node; see
``tests/test_mechanics_inputs.py``). Two things keep the middle pass vectorisable: every row
is one of two 2D arrays (LLVM checks aliasing between them at run time, not between twenty
separate arrays), and ``error_model="numpy"``, without which numba tests each float
division for zero and raises, a branch that stops vectorisation (r = |p + iq| is zero only
for a zone turned inside out by 180 degrees; the step's guard then stops on the non-finite
energy). The parallel step runs the first two passes on blocks of zones across the threads
(:func:`zone_rows_range`); the node update then gathers the zone rows race-free through the
node-to-zone CSR (``node_zone_ptr``, ``node_zone_idx``), see :mod:`dfem.mechanics.kernels.step`.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def cst_forces(xa, ya, xb, yb, xc, yc, g0x, g0y, g1x, g1y, g2x, g2y, area, lam, mu):
    """THE corotational CST of one zone from its corner coordinates [m], shape-function
    gradients (dN_a/dX, dN_a/dY) [1/m], area [m^2] and plane Lame constants [Pa]: returns
    (f0x, f0y, f1x, f1y, f2x, f2y, strain energy) [N/m, J/m]. Both zone drivers call it
    (inlined), so the scalar and the vectorised path do the same operations."""
    # deformation gradient F_ij = sum_a x_a,i dN_a/dX_j
    f00 = xa * g0x + xb * g1x + xc * g2x
    f01 = xa * g0y + xb * g1y + xc * g2y
    f10 = ya * g0x + yb * g1x + yc * g2x
    f11 = ya * g0y + yb * g1y + yc * g2y
    # closed-form 2D polar decomposition: R = [[cs, -sn], [sn, cs]]
    p = f00 + f11
    q = f10 - f01
    r = np.sqrt(p * p + q * q)
    cs = p / r
    sn = q / r
    # U = R^T F (symmetric by construction of R)
    u00 = cs * f00 + sn * f10
    u11 = -sn * f01 + cs * f11
    u01 = 0.5 * ((cs * f01 + sn * f11) + (-sn * f00 + cs * f10))
    exx = u00 - 1.0
    eyy = u11 - 1.0
    tr = lam * (exx + eyy)
    sxx = tr + 2.0 * mu * exx
    syy = tr + 2.0 * mu * eyy
    sxy = 2.0 * mu * u01
    # P = R s (first Piola-Kirchhoff of the corotated formulation), f_a = -A0 P g_a
    p00 = area * (cs * sxx - sn * sxy)
    p01 = area * (cs * sxy - sn * syy)
    p10 = area * (sn * sxx + cs * sxy)
    p11 = area * (sn * sxy + cs * syy)
    return (-(p00 * g0x + p01 * g0y), -(p10 * g0x + p11 * g0y),
            -(p00 * g1x + p01 * g1y), -(p10 * g1x + p11 * g1y),
            -(p00 * g2x + p01 * g2y), -(p10 * g2x + p11 * g2y),
            0.5 * area * (sxx * exx + syy * eyy + 2.0 * sxy * u01))


@njit(cache=True, inline="always")
def zone_force_one(e, zone_nodes, zone_dndx, zone_area, zone_lam, zone_mu, node_x):
    """Zone ``e``: returns (f0x, f0y, f1x, f1y, f2x, f2y, strain energy) [N/m, J/m]: forces
    on its three nodes and its strain energy (per unit thickness), :func:`cst_forces`.

    ``zone_dndx[e] = (dN0/dX, dN0/dY, dN1/dX, dN1/dY, dN2/dX, dN2/dY)`` [1/m].
    """
    a = zone_nodes[e, 0]
    b = zone_nodes[e, 1]
    c = zone_nodes[e, 2]
    return cst_forces(node_x[a, 0], node_x[a, 1], node_x[b, 0], node_x[b, 1], node_x[c, 0],
                      node_x[c, 1], zone_dndx[e, 0], zone_dndx[e, 1], zone_dndx[e, 2],
                      zone_dndx[e, 3], zone_dndx[e, 4], zone_dndx[e, 5], zone_area[e],
                      zone_lam[e], zone_mu[e])


@njit(cache=True)
def zone_forces_scatter(zone_nodes, zone_dndx, zone_area, zone_lam, zone_mu, node_x, node_f,
                        want_energy=True):
    """Serial: zero ``node_f`` (n, 2) [N/m] and add every zone's forces; returns strain
    energy [J/m] (0.0 with ``want_energy`` False: the step loop needs it only after the
    last step of a call, and skipping the sum saves ~10 % of this loop)."""
    for i in range(node_f.shape[0]):
        node_f[i, 0] = 0.0
        node_f[i, 1] = 0.0
    energy = 0.0
    for e in range(zone_nodes.shape[0]):
        r = zone_force_one(e, zone_nodes, zone_dndx, zone_area, zone_lam, zone_mu, node_x)
        a = zone_nodes[e, 0]
        b = zone_nodes[e, 1]
        c = zone_nodes[e, 2]
        node_f[a, 0] += r[0]
        node_f[a, 1] += r[1]
        node_f[b, 0] += r[2]
        node_f[b, 1] += r[3]
        node_f[c, 0] += r[4]
        node_f[c, 1] += r[5]
        if want_energy:
            energy += r[6]
    return energy


#: rows of the ``zone_in`` array of :func:`zone_forces_soa`: 0-5 node coordinates (xa, ya,
#: xb, yb, xc, yc), written every call; 6-11 ``zone_dndx``, 12 area, 13 lambda, 14 mu,
#: filled by :func:`zone_soa_arrays`
ZONE_IN_ROWS = 15
#: rows of ``zone_out``: the six nodal forces then the strain energy
ZONE_OUT_ROWS = 7


def zone_soa_arrays(zone_dndx, zone_area, zone_lam, zone_mu):
    """``(zone_in, zone_out)`` for :func:`zone_forces_soa` and :func:`zone_rows_range`:
    ``zone_in`` (15, m) with the zones' fixed data in rows 6-14 (rows 0-5 scratch),
    ``zone_out`` (7, m) scratch."""
    m = np.asarray(zone_area).shape[0]
    zone_in = np.zeros((ZONE_IN_ROWS, m))
    zone_in[6:12] = np.asarray(zone_dndx).T
    zone_in[12] = zone_area
    zone_in[13] = zone_lam
    zone_in[14] = zone_mu
    return zone_in, np.zeros((ZONE_OUT_ROWS, m))


@njit(cache=True, error_model="numpy")
def zone_rows_range(zone_nodes, node_x, zin, zout, lo, hi, want_energy=True):
    """The first two passes of :func:`zone_forces_soa` for zones ``lo`` to ``hi - 1``:
    their coordinates gathered into rows 0-5 of ``zin``, then :func:`cst_forces` of each
    from its rows into ``zout`` (the middle pass, vectorised); returns their strain energy
    [J/m] summed in zone order (0.0 with ``want_energy`` False). The serial step runs it on
    all zones, the parallel one (:func:`dfem.mechanics.kernels.step.zones_and_nodes_par`) on blocks.
    The loops run on unsigned indices: with a signed start numba guards every index
    against wrap-around (negative indices), which keeps LLVM from vectorising."""
    for e in range(np.uint64(lo), np.uint64(hi)):
        a = zone_nodes[e, 0]
        b = zone_nodes[e, 1]
        c = zone_nodes[e, 2]
        zin[0, e] = node_x[a, 0]
        zin[1, e] = node_x[a, 1]
        zin[2, e] = node_x[b, 0]
        zin[3, e] = node_x[b, 1]
        zin[4, e] = node_x[c, 0]
        zin[5, e] = node_x[c, 1]
    for e in range(np.uint64(lo), np.uint64(hi)):
        r = cst_forces(zin[0, e], zin[1, e], zin[2, e], zin[3, e], zin[4, e], zin[5, e],
                       zin[6, e], zin[7, e], zin[8, e], zin[9, e], zin[10, e], zin[11, e],
                       zin[12, e], zin[13, e], zin[14, e])
        for k in range(ZONE_OUT_ROWS):
            zout[k, e] = r[k]
    energy = 0.0
    if want_energy:
        for e in range(np.uint64(lo), np.uint64(hi)):
            energy += zout[6, e]
    return energy


@njit(cache=True)
def zone_forces_soa(zone_nodes, zone_in, zone_out, node_x, node_f, want_energy=True):
    """Serial, vectorised: the result of :func:`zone_forces_scatter` to the bit.

    ``zone_in`` (15, m) holds the zones' fixed data in rows 6-14 (:func:`zone_soa_arrays`);
    rows 0-5 and ``zone_out`` (7, m) are scratch. Zeroes ``node_f`` and adds every zone's
    forces in zone order; returns the strain energy [J/m] (0.0 with ``want_energy`` False).
    """
    m = zone_nodes.shape[0]
    energy = zone_rows_range(zone_nodes, node_x, zone_in, zone_out, 0, m, want_energy)
    for i in range(node_f.shape[0]):
        node_f[i, 0] = 0.0
        node_f[i, 1] = 0.0
    for e in range(m):
        a = zone_nodes[e, 0]
        b = zone_nodes[e, 1]
        c = zone_nodes[e, 2]
        node_f[a, 0] += zone_out[0, e]
        node_f[a, 1] += zone_out[1, e]
        node_f[b, 0] += zone_out[2, e]
        node_f[b, 1] += zone_out[3, e]
        node_f[c, 0] += zone_out[4, e]
        node_f[c, 1] += zone_out[5, e]
    return energy
