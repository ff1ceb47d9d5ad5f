"""Quasi-static verification: patch test, uniaxial stress, rigid rotation."""

from __future__ import annotations

import numpy as np
import pytest
from mechanics_fixtures import TOP, gmsh_rect, rect_blockmesh, report, rock

from dfem.mechanics.builder import ModelBuilder
from dfem.mechanics.solver import Solver
from dfem.meshing.fem import static_solve, zone_stress

W, H = 1.0, 2.0


@pytest.fixture(scope="module")
def rect_mesh():
    x, t = gmsh_rect(W, H, 0.2)
    return rect_blockmesh(x, t, W, H)


def _expected_stress(grad_u, lam, mu):
    """Corotated stress of a homogeneous F = I + grad_u, via numpy's SVD (independent of
    the closed-form polar decomposition in the kernel)."""
    f = np.eye(2) + grad_u
    w, _, vt = np.linalg.svd(f)
    r = w @ vt
    e = r.T @ f - np.eye(2)
    s = lam * np.trace(e) * np.eye(2) + 2 * mu * e
    return r @ s @ r.T


@pytest.mark.parametrize("grad_u", [
    np.array([[2e-4, -1e-4], [0.5e-4, -3e-4]]),  # small strain + small rotation
    np.array([[0.05, -0.6], [0.7, 0.02]]),  # large rotation and stretch
])
def test_patch_uniform_strain(rect_mesh, grad_u):
    """Boundary nodes on a linear displacement field, interior relaxed: the interior
    reproduces the field and every zone carries the same stress, to 1e-8 relative."""
    mat = rock()
    b = ModelBuilder()
    b.add_blocks(rect_mesh, material=mat)
    loop = rect_mesh.block_loops[0]
    b.fix(loop)
    model = b.finalize()
    state = model.state()
    x0 = model.node_x0
    target = x0 + x0 @ grad_u.T
    state.node_x[loop] = target[loop]
    solver = Solver(model, mass_scaling=True)
    solver.run_to_equilibrium(state, ratio=1e-13, max_steps=400_000, check_every=2000)
    interior = np.setdiff1d(np.arange(model.node_count), loop)
    u_err = np.abs(state.node_x[interior] - target[interior]).max() / np.abs(
        target - x0).max()
    sig = zone_stress(state.node_x, model.zone_nodes, model.zone_dndx, model.zone_lam,
                      model.zone_mu)
    s_ref = _expected_stress(grad_u, *mat.lame_2d)
    s_ref = np.array([s_ref[0, 0], s_ref[1, 1], s_ref[0, 1]])
    s_err = np.abs(sig - s_ref).max() / np.abs(s_ref).max()
    report(f"patch_test[{np.abs(grad_u).max():g}]", displacement_error=u_err,
           stress_error=s_err, interior_nodes=len(interior))
    # 1e-8: the brief's bound; round-off and the 1e-13 equilibrium ratio give ~1e-10
    assert u_err < 1e-8
    assert s_err < 1e-8


def test_patch_internal_forces_direct(rect_mesh):
    """All nodes on a linear field: interior nodal forces vanish (to round-off)."""
    from dfem.mechanics.kernels.zones import zone_forces_scatter

    b = ModelBuilder()
    b.add_blocks(rect_mesh, material=rock())
    m = b.finalize()
    g = np.array([[3e-4, 1e-4], [-2e-4, 1e-4]])
    x = m.node_x0 + m.node_x0 @ g.T
    f = np.zeros_like(x)
    zone_forces_scatter(m.zone_nodes, m.zone_dndx, m.zone_area, m.zone_lam, m.zone_mu, x, f)
    interior = np.setdiff1d(np.arange(m.node_count), rect_mesh.block_loops[0])
    scale = np.abs(f).max()
    err = np.abs(f[interior]).max() / scale
    report("patch_test_internal_forces", relative_residual=err)
    assert err < 1e-10  # exact in exact arithmetic; round-off is ~1e-14


def test_uniaxial_stress_matches_analytic_and_skfem(rect_mesh):
    """Bottom on rollers (one node pinned in x), top traction -sigma, plane strain, lateral
    sides free: u_top = -sigma H (1 - nu^2) / E; explicit run damped to equilibrium."""
    mat = rock()
    sigma = 2e6
    b = ModelBuilder()
    b.add_blocks(rect_mesh, material=mat)
    bottom = b.nodes_where(lambda x, y: y < 1e-9)
    b.fix(bottom, "y")
    b.fix(bottom[np.argmin(rect_mesh.node_x[bottom, 0])], "x")
    b.apply_traction(TOP, (0.0, -sigma))
    model = b.finalize()
    state = model.state()
    solver = Solver(model)  # local damping 0.8, physical masses
    steps = solver.run_to_equilibrium(state, ratio=1e-10, max_steps=300_000, check_every=1000)
    u = state.node_u(model)
    top = model.nodes_where(lambda x, y: y > H - 1e-9)
    u_analytic = -sigma * H * (1 - mat.poisson_ratio**2) / mat.young_modulus
    err_analytic = abs(u[top, 1].mean() / u_analytic - 1)
    fixed = model.node_mode == 1
    u_static = static_solve(model.node_x0, model.zone_nodes, model.zone_lam, model.zone_mu,
                            np.asarray(model.node_fe), fixed)
    err_static = np.abs(u - u_static).max() / np.abs(u_static).max()
    report("uniaxial_stress", error_vs_analytic=err_analytic, error_vs_skfem=err_static,
           steps=steps, zones=model.zone_count)
    assert err_analytic < 5e-3  # brief: 0.5% (CST is exact for uniform stress: ~1e-9 here)
    assert err_static < 1e-6  # brief: 1e-6; reached once the unbalanced-force ratio is < 1e-10
    assert solver.energy()["balance_error"] < 1e-3  # damping bookkeeping closes the books


def test_plane_stress_option(rect_mesh):
    """Plane stress: u_top = -sigma H / E (skfem static solve of the same model)."""
    mat = rock("stress")
    b = ModelBuilder()
    b.add_blocks(rect_mesh, material=mat)
    bottom = b.nodes_where(lambda x, y: y < 1e-9)
    b.fix(bottom, "y")
    b.fix(bottom[:1], "x")
    b.apply_traction(TOP, (0.0, -1e6))
    m = b.finalize()
    u = static_solve(m.node_x0, m.zone_nodes, m.zone_lam, m.zone_mu, np.asarray(m.node_fe),
                     m.node_mode == 1)
    top = m.nodes_where(lambda x, y: y > H - 1e-9)
    assert u[top, 1].mean() == pytest.approx(-1e6 * H / mat.young_modulus, rel=1e-9)


def test_rigid_rotation_90_degrees_no_stress(rect_mesh):
    """A block spun freely (undamped) through 90 degrees: stresses stay below 1e-6 E.

    omega = 0.2 rad/s keeps the physical centrifugal stress rho omega^2 r^2 ~ 1e-8 E."""
    mat = rock()
    b = ModelBuilder()
    b.add_blocks(rect_mesh, material=mat)
    model = b.finalize()
    state = model.state()
    c = model.node_x0.mean(axis=0)
    omega = 0.2
    r = model.node_x0 - c
    state.node_v[:] = omega * np.column_stack([-r[:, 1], r[:, 0]])
    solver = Solver(model, damping="none")
    steps = int(np.ceil(0.5 * np.pi / omega / solver.dt))
    solver.run(state, steps)
    d = state.node_x - state.node_x.mean(axis=0)
    angle = np.arctan2(r[:, 0] * d[:, 1] - r[:, 1] * d[:, 0], (r * d).sum(axis=1)).mean()
    sig = zone_stress(state.node_x, model.zone_nodes, model.zone_dndx, model.zone_lam,
                      model.zone_mu)
    smax = np.abs(sig).max() / mat.young_modulus
    # the kinematic check too: nodes placed exactly on a 90 degree rotation
    rot = np.array([[0.0, -1.0], [1.0, 0.0]])
    sig2 = zone_stress(c + r @ rot.T, model.zone_nodes, model.zone_dndx, model.zone_lam,
                       model.zone_mu)
    report("rigid_rotation_90", max_stress_over_E=smax, angle_deg=float(np.degrees(angle)),
           exact_rotation_stress_over_E=float(np.abs(sig2).max() / mat.young_modulus),
           steps=steps)
    assert np.degrees(angle) > 89.0  # it really turned a quarter turn
    assert smax < 1e-6  # brief's bound (the physical centrifugal stress is ~1e-8 E)
    assert np.abs(sig2).max() < 1e-6 * mat.young_modulus


def test_mass_scaling_by_quantile_only_adds_mass(rect_mesh):
    """mass_scaling_quantile = q: dt = safety x the q-quantile of the unscaled node steps;
    nodes with a shorter step get heavier, every other node keeps its physical mass."""
    b = ModelBuilder()
    b.add_blocks(rect_mesh, material=rock())
    b.fix(rect_mesh.block_loops[0][:3])
    model = b.finalize()
    plain = Solver(model)
    scaled = Solver(model, mass_scaling=True, mass_scaling_quantile=0.5)
    k = plain.node_stiffness()
    free = np.any(model.node_mode == 0, axis=1)
    steps = 2.0 * np.sqrt(model.node_mass / k)
    # 1e-12: the same float expressions evaluated in the solver
    assert scaled.dt == pytest.approx(0.8 * np.quantile(steps[free], 0.5), rel=1e-12)
    assert scaled.dt > plain.dt
    assert np.all(scaled.node_mass >= model.node_mass)
    slow = steps * 0.8 >= scaled.dt  # nodes already stable at the new step
    assert slow.any() and np.array_equal(scaled.node_mass[slow], model.node_mass[slow])
    # and stable: the scaled nodes' own steps now reach dt (1e-9: round-off of the sqrt)
    assert np.all(0.8 * 2.0 * np.sqrt(scaled.node_mass / k) >= scaled.dt * (1 - 1e-9))
