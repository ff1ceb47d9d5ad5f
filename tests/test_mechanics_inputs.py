"""Input validation, builder/model contracts, operators and kernel equivalences."""

from __future__ import annotations

import numba
import numpy as np
import pytest
from mechanics_fixtures import TOP, gmsh_rect, rect_blockmesh, rock, structured_rect

from dfem.errors import DfemInputError
from dfem.mechanics.builder import ModelBuilder
from dfem.mechanics.loading import polygon_properties
from dfem.mechanics.materials import ElasticMaterial
from dfem.mechanics.solver import Solver
from dfem.meshing.blockmesh import BlockMesh
from dfem.meshing.fem import p1_operators, zone_stress


def _block_model(**solver_kw):
    x, t = structured_rect(1.0, 1.0, 3, 3)
    b = ModelBuilder()
    b.add_blocks(BlockMesh.from_blocks([(x, t)]), material=rock())
    b.fix(lambda x, y: y < 1e-9)
    return b.finalize()


@pytest.mark.parametrize("kw, key", [
    ({"young_modulus": 0.0}, "materials.rock.young_modulus"),
    ({"young_modulus": -1.0}, "materials.rock.young_modulus"),
    ({"poisson_ratio": 0.5}, "materials.rock.poisson_ratio"),
    ({"poisson_ratio": -1.0}, "materials.rock.poisson_ratio"),
    ({"density": 0.0}, "materials.rock.density"),
    ({"plane": "axisymmetric"}, "materials.rock.plane"),
])
def test_invalid_material(kw, key):
    args = {"young_modulus": 1e9, "poisson_ratio": 0.2, "density": 2000.0, **kw}
    with pytest.raises(DfemInputError) as e:
        ElasticMaterial(**args)
    assert e.value.key == key and key in str(e.value)


@pytest.mark.parametrize("kw, key", [
    ({"time_step_safety": 0.0}, "solver.time_step_safety"),
    ({"time_step_safety": 1.5}, "solver.time_step_safety"),
    ({"damping": "rayleigh"}, "solver.damping"),
    ({"damping_coefficient": 1.0}, "solver.damping_coefficient"),
    ({"damping_coefficient": -0.1}, "solver.damping_coefficient"),
    ({"damping": "viscous"}, "solver.damping_frequency"),
])
def test_invalid_solver_options(kw, key):
    with pytest.raises(DfemInputError) as e:
        Solver(_block_model(), **kw)
    assert e.value.key == key


def test_invalid_loads():
    x, t = structured_rect(1.0, 1.0, 2, 2)
    b = ModelBuilder()
    b.add_blocks(BlockMesh.from_blocks([(x, t)]), material=rock())
    with pytest.raises(DfemInputError, match="velocity.nodes"):
        b.set_velocity(lambda x, y: y > 5.0, y=-0.1)
    with pytest.raises(DfemInputError, match="fix.nodes"):
        b.fix([])
    with pytest.raises(DfemInputError, match="rigid.density"):
        b.add_rigid([(0, 0), (1, 0), (0, 1)], density=-1.0)
    with pytest.raises(DfemInputError, match="servo.area"):
        b.servo_body(b.add_rigid([(0, 0), (1, 0), (0, 1)], density=1.0), "y", 1e6, 0.0)
    with pytest.raises(DfemInputError, match="traction"):
        b.apply_traction(np.array([[0, 1]]), (np.nan, 0.0))


def test_segments_where_selects_boundary_segments():
    """ModelBuilder.segments_where: the boundary segments whose two nodes satisfy the
    predicate, the same as the bnd_edge selection of the top; none is an input error."""
    x, t = structured_rect(2.0, 1.0, 4, 2)
    b = ModelBuilder()
    b.add_blocks(rect_blockmesh(x, t, 2.0, 1.0), material=rock())
    segs = b.segments_where(lambda x, y: y > 1.0 - 1e-9)
    top = b.boundary_segments(TOP)
    assert sorted(map(tuple, segs)) == sorted(map(tuple, top)) and len(segs) == 4
    with pytest.raises(DfemInputError, match="segments"):
        b.segments_where(lambda x, y: y > 5.0)


def test_lumped_mass_matches_area_over_three():
    x, t = gmsh_rect(1.0, 2.0, 0.3)
    area = BlockMesh.from_blocks([(x, t)]).zone_area()
    bm = BlockMesh.from_blocks([(x, t)])
    dndx, zone_area, mass = p1_operators(bm.node_x, bm.zone_nodes, np.full(len(t), 2600.0))
    expect = np.zeros(len(x))
    for k in range(3):
        np.add.at(expect, bm.zone_nodes[:, k], 2600.0 * area / 3)
    assert np.allclose(zone_area, area, rtol=1e-12)
    assert np.allclose(mass, expect, rtol=1e-12)  # consistent-mass row sums == rho A / 3
    assert np.allclose(dndx[:, 0::2].sum(axis=1), 0, atol=1e-9)  # partition of unity


def test_polygon_properties_square():
    area, c, j = polygon_properties([(0, 0), (2, 0), (2, 1), (0, 1)])
    assert area == pytest.approx(2.0)
    assert c == pytest.approx([1.0, 0.5])
    assert j == pytest.approx(2.0 * (4 + 1) / 12)  # b h (b^2 + h^2) / 12


def test_model_is_frozen_and_loops_cover_rigid_bodies():
    x, t = structured_rect(1.0, 1.0, 2, 2)
    b = ModelBuilder()
    b.add_blocks(BlockMesh.from_blocks([(x, t)]), material=rock())
    body = b.add_rigid([(0, 1), (1, 1), (1, 1.5), (0, 1.5)], density=1000.0)
    p = b.rigid_point(body, (0.5, 1.25))
    b.add_spring(0, p, stiffness=1e6)
    m = b.finalize()
    with pytest.raises(ValueError):
        m.node_x0[0, 0] = 1.0
    assert m.block_count == 2 and m.block_body.tolist() == [-1, 0]
    loop = m.block_loops[1]
    assert len(loop) == 4 and loop[0] == m.deformable_node_count  # slaved polygon nodes
    assert np.allclose(m.node_x0[loop], [(0, 1), (1, 1), (1, 1.5), (0, 1.5)])
    assert m.spring_b[0] == m.deformable_node_count + 4  # the extra rigid point
    assert m.body_mass[0] == pytest.approx(500.0)


def test_parallel_kernel_equals_serial():
    """The prange path (zones -> gather) and the serial scatter path agree."""
    from dfem.mechanics import solver as solver_mod

    x, t = gmsh_rect(1.0, 1.0, 0.05)
    b = ModelBuilder()
    b.add_blocks(rect_blockmesh(x, t, 1.0, 1.0), material=rock())
    b.fix(lambda x, y: y < 1e-9)
    b.apply_traction(TOP, (1e5, -1e6))
    m = b.finalize()
    out = []
    old = solver_mod.PARALLEL_MIN_ZONES
    try:
        for threshold in (10**9, 1):
            solver_mod.PARALLEL_MIN_ZONES = threshold
            s = m.state()
            sv = Solver(m)
            assert sv.use_parallel() == (threshold == 1 and numba.get_num_threads() > 1)
            sv.run(s, 300)
            out.append((s.node_x.copy(), sv.energy()))
    finally:
        solver_mod.PARALLEL_MIN_ZONES = old
    scale = np.abs(out[0][0] - m.node_x0).max()
    assert np.abs(out[0][0] - out[1][0]).max() < 1e-9 * scale  # summation order only
    assert out[0][1]["strain"] == pytest.approx(out[1][1]["strain"], rel=1e-9)


def test_zone_kernel_matches_python_function():
    from dfem.mechanics.kernels.zones import zone_forces_scatter

    m = _block_model()
    rng = np.random.default_rng(0)
    x = np.array(m.node_x0) + 1e-3 * rng.standard_normal(m.node_x0.shape)
    f1, f2 = np.zeros_like(x), np.zeros_like(x)
    args = (m.zone_nodes, m.zone_dndx, m.zone_area, m.zone_lam, m.zone_mu, x)
    e1 = zone_forces_scatter(*args, f1)
    e2 = zone_forces_scatter.py_func(*args, f2)
    assert np.allclose(f1, f2, rtol=1e-12, atol=1e-6) and e1 == pytest.approx(e2, rel=1e-12)


def test_vectorised_zone_kernel_is_bit_identical():
    """The serial step's zone kernel (row arrays, AVX2) gives zone_forces_scatter's forces
    and energy to the bit: the same operations per zone, the same order of additions per
    node. Exact equality, no tolerance: anything else would change every run's numbers."""
    from dfem.mechanics.kernels import zones as kz

    m = _block_model()
    rng = np.random.default_rng(1)
    x = np.array(m.node_x0) + 1e-3 * rng.standard_normal(m.node_x0.shape)
    # a large rotation as well, where the polar decomposition matters
    c, s = np.cos(0.7), np.sin(0.7)
    x = x @ np.array([[c, s], [-s, c]])
    f1, f2 = np.zeros_like(x), np.zeros_like(x)
    e1 = kz.zone_forces_scatter(m.zone_nodes, m.zone_dndx, m.zone_area, m.zone_lam, m.zone_mu,
                                x, f1)
    zin, zout = kz.zone_soa_arrays(m.zone_dndx, m.zone_area, m.zone_lam, m.zone_mu)
    e2 = kz.zone_forces_soa(m.zone_nodes, zin, zout, x, f2)
    assert np.array_equal(f1, f2) and e1 == e2
    assert np.abs(f1).max() > 0.0


def test_vectorised_node_pass_is_bit_identical():
    """The node update of a contact step with local damping (flat vectorised pass, then the
    books summed in node order) gives nodes_ser's positions, velocities and energy books to
    the bit, free and prescribed DOFs alike. Exact equality, no tolerance."""
    from dfem.mechanics.kernels import step as ks
    from dfem.mechanics.solver import Solver

    m = _block_model()
    sv = Solver(m, damping="local", damping_coefficient=0.8)
    v0 = np.random.default_rng(2).standard_normal(m.state().node_v.shape)
    out = []
    for fn in (ks.nodes_ser, ks.nodes_vec):
        st = m.state()
        st.node_v[:] = v0
        nodes = list(sv._kernel_args(st)[1])
        nodes[2][:] = 1e3 * np.random.default_rng(3).standard_normal(nodes[2].shape)
        nodes[3][:] = 1e3 * np.random.default_rng(4).standard_normal(nodes[3].shape)
        acc = np.zeros(ks.ENERGY_SIZE)
        fn(tuple(nodes), sv.dt, ks.DAMP_LOCAL, 0.8, 0.0, True, False, False, acc)
        out.append((np.array(st.node_x), np.array(st.node_v), acc, np.array(nodes[3])))
    (x1, v1, a1, fc1), (x2, v2, a2, fc2) = out
    assert (m.node_mode != 0).any() and (m.node_mode == 0).any()  # both kinds of DOF
    assert np.array_equal(x1, x2) and np.array_equal(v1, v2) and np.array_equal(fc1, fc2)
    assert np.array_equal(a1, a2) and a1[ks.W_DAMP] != 0.0


def test_follower_pressure_and_gravity():
    """Pressure on the top of a column on rollers equals the same dead traction; gravity
    gives the weight at the base."""
    mat = rock()
    x, t = structured_rect(1.0, 2.0, 3, 6)
    mesh = rect_blockmesh(x, t, 1.0, 2.0)
    res = []
    for kind in ("pressure", "traction", "gravity"):
        b = ModelBuilder()
        b.add_blocks(mesh, material=mat)
        bottom = b.nodes_where(lambda x, y: y < 1e-9)
        b.fix(bottom, "y")
        b.fix(bottom[:1], "x")
        if kind == "pressure":
            b.apply_pressure(TOP, 1e6)
        elif kind == "traction":
            b.apply_traction(TOP, (0.0, -1e6))
        else:
            b.set_gravity((0.0, -9.81))
        m = b.finalize()
        s = m.state()
        Solver(m, mass_scaling=True).run_to_equilibrium(s, ratio=1e-9, max_steps=100_000)
        res.append((m, s))
    u_p = res[0][1].node_u(res[0][0])
    u_t = res[1][1].node_u(res[1][0])
    assert np.abs(u_p - u_t).max() < 1e-3 * np.abs(u_t).max()  # geometric change ~1e-4
    m, s = res[2]
    sig = zone_stress(s.node_x, m.zone_nodes, m.zone_dndx, m.zone_lam, m.zone_mu)
    # syy(y) = -rho g (H - y): its integral over the column is -rho g W H^2 / 2
    integral = -(m.zone_area * sig[:, 1]).sum()
    assert integral == pytest.approx(mat.density * 9.81 * 1.0 * 2.0**2 / 2, rel=1e-3)


def test_viscous_damping_decays_and_books_close():
    m = _block_model()
    s = m.state()
    s.node_v[:, 0] = 0.1 * m.node_x0[:, 1]
    sv = Solver(m, damping="viscous", damping_coefficient=0.05, damping_frequency=500.0)
    sv.run(s, 20_000)
    e = sv.energy()
    assert e["kinetic"] + e["strain"] < 0.2 * sv.energy0
    assert e["balance_error"] < 1e-3
