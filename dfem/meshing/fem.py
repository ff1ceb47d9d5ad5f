"""scikit-fem operators: P1 gradients and lumped masses, static reference solve, stresses.

scikit-fem is imported lazily (``import dfem`` stays light). Blocks own disjoint nodes, so
one ``MeshTri`` over all deformable zones gives every block's operators at once.
"""

from __future__ import annotations

import numpy as np


def _mesh(node_x, zone_nodes):
    from skfem import MeshTri

    # sort_t=False keeps our local node order (zone_nodes[e, k] is local dof k)
    return MeshTri(
        np.ascontiguousarray(node_x.T, dtype=float),
        np.ascontiguousarray(zone_nodes.T),
        sort_t=False,
    )


def p1_operators(node_x, zone_nodes, zone_density):
    """Shape-function gradients, zone areas and lumped node masses from scikit-fem.

    Parameters
    ----------
    node_x : (n, 2) float [m]
    zone_nodes : (m, 3) int, counter-clockwise
    zone_density : (m,) float [kg/m^3]

    Returns
    -------
    zone_dndx : (m, 6) float [1/m]
        ``(dN0/dX, dN0/dY, dN1/dX, dN1/dY, dN2/dX, dN2/dY)`` per zone (constant for P1).
    zone_area : (m,) float [m^2]
    node_mass : (n,) float [kg/m]
        Row sums of the consistent P1 mass matrix (equals rho A / 3 per zone corner).
    """
    from skfem import Basis, BilinearForm, ElementTriP1, asm

    mesh = _mesh(node_x, zone_nodes)
    basis = Basis(mesh, ElementTriP1(), intorder=2)
    m = len(zone_nodes)
    zone_dndx = np.empty((m, 6))
    for k in range(3):
        g = basis.basis[k][0].grad[:, :, 0]  # (2, m), constant over each P1 zone
        zone_dndx[:, 2 * k] = g[0]
        zone_dndx[:, 2 * k + 1] = g[1]
    zone_area = basis.dx.sum(axis=1)

    @BilinearForm
    def mass(u, v, w):
        return w["rho"] * u * v

    rho = np.repeat(zone_density[:, None], basis.dx.shape[1], axis=1)
    node_mass = np.asarray(asm(mass, basis, rho=rho).sum(axis=1)).ravel()
    return zone_dndx, zone_area, node_mass


def element_stiffness(zone_dndx, zone_area, zone_lam, zone_mu):
    """Constant-strain triangle stiffness matrices (m, 6, 6) [N/m/m], dofs (x0, y0, x1, ...)."""
    m = len(zone_area)
    b = np.zeros((m, 3, 6))
    b[:, 0, 0::2] = zone_dndx[:, 0::2]
    b[:, 1, 1::2] = zone_dndx[:, 1::2]
    b[:, 2, 0::2] = zone_dndx[:, 1::2]
    b[:, 2, 1::2] = zone_dndx[:, 0::2]
    d = np.zeros((m, 3, 3))
    d[:, 0, 0] = d[:, 1, 1] = zone_lam + 2 * zone_mu
    d[:, 0, 1] = d[:, 1, 0] = zone_lam
    d[:, 2, 2] = zone_mu
    return zone_area[:, None, None] * np.einsum("mki,mkl,mlj->mij", b, d, b)


def node_stiffness_bound(node_count, zone_nodes, zone_dndx, zone_area, zone_lam, zone_mu):
    """Gershgorin row bound per node [N/m/m]: max over the node's x and y rows of
    ``sum_j |K_ij|`` of the assembled zone stiffness. ``omega_max^2 <= max_i k_i / m_i``."""
    m = len(zone_area)
    rows = np.empty((m, 6))
    for a in range(0, m, 65536):  # in chunks: (m, 6, 6) at once is 288 MB per 1e6 zones
        sl = slice(a, a + 65536)
        ke = element_stiffness(zone_dndx[sl], zone_area[sl], zone_lam[sl], zone_mu[sl])
        rows[sl] = np.abs(ke).sum(axis=2)
    k = np.zeros((node_count, 2))
    for c in range(3):
        np.add.at(k[:, 0], zone_nodes[:, c], rows[:, 2 * c])
        np.add.at(k[:, 1], zone_nodes[:, c], rows[:, 2 * c + 1])
    return k.max(axis=1)


def static_solve(node_x, zone_nodes, zone_lam, zone_mu, node_force, fixed, fixed_value=None):
    """Linear static solution with scikit-fem (``linear_elasticity``, ``condense``, ``solve``).

    Parameters
    ----------
    node_x : (n, 2) [m]; zone_nodes : (m, 3)
    zone_lam, zone_mu : (m,) [Pa] plane Lame constants (see ``ElasticMaterial.lame_2d``)
    node_force : (n, 2) [N/m] nodal loads
    fixed : (n, 2) bool, prescribed displacement DOFs
    fixed_value : (n, 2) [m] or None (zero)

    Returns
    -------
    (n, 2) displacement [m]
    """
    from skfem import Basis, ElementTriP1, ElementVector, condense, solve
    from skfem.models.elasticity import linear_elasticity

    mesh = _mesh(node_x, zone_nodes)
    basis = Basis(mesh, ElementVector(ElementTriP1()), intorder=1)
    nqp = basis.dx.shape[1]
    lam = np.repeat(np.asarray(zone_lam, float)[:, None], nqp, axis=1)
    mu = np.repeat(np.asarray(zone_mu, float)[:, None], nqp, axis=1)
    k = linear_elasticity(Lambda=lam, Mu=mu).assemble(basis)
    dofs = basis.nodal_dofs  # (2, n)
    f = np.zeros(basis.N)
    f[dofs[0]] = node_force[:, 0]
    f[dofs[1]] = node_force[:, 1]
    x = np.zeros(basis.N)
    if fixed_value is not None:
        x[dofs[0]] = fixed_value[:, 0]
        x[dofs[1]] = fixed_value[:, 1]
    d = np.concatenate([dofs[0][fixed[:, 0]], dofs[1][fixed[:, 1]]])
    u = solve(*condense(k, f, x=x, D=d))
    return np.column_stack([u[dofs[0]], u[dofs[1]]])


def zone_stress(node_x, zone_nodes, zone_dndx, zone_lam, zone_mu, *, corotated=False):
    """Zone stresses in the global frame, (m, 3) = (sxx, syy, sxy) [Pa], tension positive.

    Corotational: strain in the zone's rotated frame, stress rotated back, ``R s R^T``.
    With ``corotated=True`` returns ``(s, e)``: stress and strain (m, 3) in the zone frame
    (``e = (exx, eyy, exy)``, tensor shear), e.g. for the strain energy ``0.5 A s:e``.
    """
    p = node_x[zone_nodes]  # (m, 3, 2)
    gx = zone_dndx[:, 0::2]
    gy = zone_dndx[:, 1::2]
    f00 = (p[:, :, 0] * gx).sum(1)
    f01 = (p[:, :, 0] * gy).sum(1)
    f10 = (p[:, :, 1] * gx).sum(1)
    f11 = (p[:, :, 1] * gy).sum(1)
    r = np.hypot(f00 + f11, f10 - f01)
    cs = (f00 + f11) / r
    sn = (f10 - f01) / r
    exx = cs * f00 + sn * f10 - 1.0
    eyy = -sn * f01 + cs * f11 - 1.0
    exy = 0.5 * ((cs * f01 + sn * f11) + (-sn * f00 + cs * f10))
    tr = zone_lam * (exx + eyy)
    sxx = tr + 2 * zone_mu * exx
    syy = tr + 2 * zone_mu * eyy
    sxy = 2 * zone_mu * exy
    if corotated:
        return np.column_stack([sxx, syy, sxy]), np.column_stack([exx, eyy, exy])
    gxx = cs * cs * sxx - 2 * cs * sn * sxy + sn * sn * syy
    gyy = sn * sn * sxx + 2 * cs * sn * sxy + cs * cs * syy
    gxy = cs * sn * (sxx - syy) + (cs * cs - sn * sn) * sxy
    return np.column_stack([gxx, gyy, gxy])
