"""Plate with a circular hole under far-field tension (Kirsch): hoop stress 3 sigma at the
hole, with mesh convergence; scikit-fem static solves on three meshes and the explicit
solver on the moderate one.

Quarter plate [0, L]^2 minus the disc of radius a (symmetry: u_x = 0 on x = 0, u_y = 0 on
y = 0), traction sigma along x on x = L. L = 20 a, so the finite-width bias of the
reference 3 sigma is about +0.3% (Heywood: K_t = (2 + (1 - d/W)^3) / (1 - d/W), d/W = 0.05).
"""

from __future__ import annotations

import numpy as np
import pytest
from mechanics_fixtures import gmsh_quarter_hole, report, rock

from dfem.mechanics.builder import ModelBuilder
from dfem.mechanics.solver import Solver
from dfem.meshing.blockmesh import BlockMesh
from dfem.meshing.fem import static_solve, zone_stress

A, L, SIGMA = 1.0, 20.0, 1e6
H_HOLE = (A / 4, A / 8, A / 16)


def _model(h_hole):
    x, t = gmsh_quarter_hole(A, L, h_hole, 2.0)
    mesh = BlockMesh.from_blocks([(x, t)])
    b = ModelBuilder()
    b.add_blocks(mesh, material=rock())
    b.fix(lambda x, y: x < 1e-9, "x")
    b.fix(lambda x, y: y < 1e-9, "y")
    loop = mesh.block_loops[0]
    segs = np.column_stack([loop, np.roll(loop, -1)])
    right = segs[np.all(np.abs(mesh.node_x[segs, 0] - L) < 1e-9, axis=1)]
    b.apply_traction(right, (SIGMA, 0.0))
    return b.finalize()


def hoop_at_hole_top(model, node_x, h_hole):
    """sigma_xx at (0, a) (the hoop stress there): linear least-squares fit of the zone
    stresses whose centroids lie within 3 h of the point, evaluated at the point (zone
    values are constant per triangle, so a fit removes the O(h) offset of the centroid)."""
    s = zone_stress(node_x, model.zone_nodes, model.zone_dndx, model.zone_lam, model.zone_mu)
    c = model.node_x0[model.zone_nodes].mean(axis=1) - np.array([0.0, A])
    near = np.hypot(c[:, 0], c[:, 1]) < 3 * h_hole
    g = np.column_stack([np.ones(near.sum()), c[near]])
    coef, *_ = np.linalg.lstsq(g, s[near, 0], rcond=None)
    return coef[0]


@pytest.fixture(scope="module")
def models():
    return [_model(h) for h in H_HOLE]


def _static(model):
    fixed = np.asarray(model.node_mode) == 1
    u = static_solve(model.node_x0, model.zone_nodes, model.zone_lam, model.zone_mu,
                     np.asarray(model.node_fe), fixed)
    return model.node_x0 + u


def test_kirsch_static_convergence(models):
    errs = []
    for h, m in zip(H_HOLE, models, strict=True):
        hoop = hoop_at_hole_top(m, _static(m), h)
        errs.append(abs(hoop / (3 * SIGMA) - 1))
    rate = np.polyfit(np.log(H_HOLE), np.log(errs), 1)[0]
    report("kirsch_static", errors=[float(e) for e in errs], rate=float(rate),
           zones=[int(m.zone_count) for m in models])
    assert errs[-1] < 0.05  # brief: within 5% of 3 sigma on the fine mesh
    assert errs[0] > errs[1] > errs[2]  # the error falls as the mesh is refined
    assert rate > 0.5  # and at a real rate (CST stresses converge at O(h) or better)


def test_kirsch_explicit_moderate_mesh(models):
    """The explicit solver (local damping, mass scaling) on the moderate mesh reaches the
    scikit-fem static answer of the same mesh."""
    m, h = models[1], H_HOLE[1]
    state = m.state()
    solver = Solver(m, mass_scaling=True)
    steps = solver.run_to_equilibrium(state, ratio=1e-7, max_steps=200_000, check_every=500)
    hoop = hoop_at_hole_top(m, state.node_x, h)
    hoop_static = hoop_at_hole_top(m, _static(m), h)
    err_static = abs(hoop / hoop_static - 1)
    err_exact = abs(hoop / (3 * SIGMA) - 1)
    report("kirsch_explicit", error_vs_skfem=err_static, error_vs_3sigma=err_exact,
           steps=steps, zones=m.zone_count)
    assert err_static < 1e-3  # equilibrium reached: the ratio 1e-7 leaves ~1e-5 here
    assert err_exact < 0.08  # moderate mesh (h = a/8): the static solve's own error
