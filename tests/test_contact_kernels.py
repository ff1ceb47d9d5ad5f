"""Contact kernels: compiled = py_func, 1 thread = 2 threads, buffers grow on overflow."""

import numba
import numpy as np
import pytest
from contact_fixtures import ROCK, run, single, stacked

from dfem.mechanics.builder import ModelBuilder
from dfem.mechanics.contact import ContactLaw, Contacts
from dfem.mechanics.kernels import contacts as kc
from dfem.mechanics.solver import Solver

LAW = ContactLaw(name="flaw", normal_stiffness=1e10, shear_stiffness=5e9, cohesion=1e5,
                 friction_angle=30.0, tensile_strength=5e4)


def _moving(seed=0, nx=5, rows=3):
    mesh = stacked(0.1, 0.1, nx, 2, rows=rows)
    b = ModelBuilder()
    r = b.add_blocks(mesh, ROCK)
    model = b.finalize()
    c = Contacts.build(model, [(mesh, r.start)], {"flaw": LAW})
    st = model.state()
    rng = np.random.default_rng(seed)
    st.node_x += rng.normal(0, 1e-5, st.node_x.shape)  # some contacts break, some slip
    st.node_v[:] = rng.normal(0, 1e-2, st.node_v.shape)
    c.set_run(1e-4)
    return model, c, st


def test_compiled_contact_update_equals_py_func():
    model, c, st = _moving()
    a = c.kernel_args()
    ci, cp, cs, cm, cside, cfo = (np.array(x) for x in a[:6])
    edges = a[6:11]
    for k in range(c.count):
        r = kc.contact_one.py_func(k, st.node_x, st.node_v, *edges, ci, cp, cs, cm, cside,
                                   cfo, 1e-4)
        assert r[0] in (0, 1, 2) and r[2] in (0, 1)
    fc = np.zeros_like(st.node_x)
    kc.contact_step(st.node_x, st.node_v, fc, a)
    # same arithmetic in the same order: agreement to round-off (1e-12 relative)
    scale = np.abs(cfo).max()
    assert np.allclose(c.cfo[: c.count], cfo[: c.count], rtol=1e-12, atol=1e-12 * scale)
    assert np.array_equal(c.cm[: c.count], cm[: c.count])
    assert np.array_equal(c.ci[: c.count, 1], ci[: c.count, 1])
    assert (c.fail == 1).any() and (c.fail == 0).any()  # a mix of broken and intact


def test_serial_row_pass_is_bit_identical_to_the_per_contact_update():
    """The serial kernel forms every contact's first projection, gap and shear increment in
    a vectorised pre-pass (contact_rows); the parallel kernel forms them per contact
    (contact_one). Same operations, so the same bits: exact equality, no tolerance."""
    out = []
    for par in (False, True):
        model, c, st = _moving(2, nx=60, rows=10)  # 9 interfaces of 60 cells
        assert c.count > 2 * kc.CONTACT_BLOCK  # several blocks of the pre-pass
        c.set_run(1e-4, parallel=par)
        fc = np.zeros_like(st.node_x)
        for _ in range(3):  # the contacts' history (tau, bonds) carries from step to step
            kc.contact_step(st.node_x, st.node_v, fc, c.kernel_args())
        n = c.count
        out.append((fc, c.cs[:n].copy(), c.cm[:n].copy(), c.ci[:n].copy(),
                    c.params[kc.P_WFRIC], tuple(c.ctr[:6])))
    (f0, s0, m0, i0, w0, t0), (f1, s1, m1, i1, w1, t1) = out
    assert np.array_equal(f0, f1) and np.array_equal(s0, s1, equal_nan=True)
    assert np.array_equal(m0, m1) and np.array_equal(i0, i1)
    assert w0 == w1 and t0 == t1
    assert (m0[:, 2] != 0).any() and (m0[:, 0] != 0).any()  # some bonds broke, some hold


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs 2 threads")
def test_two_threads_give_the_same_forces():
    out = []
    for threads in (1, 2):
        model, c, st = _moving(1)
        numba.set_num_threads(threads)
        fc = np.zeros_like(st.node_x)
        kc.contact_step(st.node_x, st.node_v, fc, c.kernel_args())
        out.append((fc, c.sigma_n.copy(), c.crack_counts()))
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    # race-free: per-contact rows in parallel, serial scatter in contact order -> bitwise
    assert np.array_equal(out[0][0], out[1][0]) and np.array_equal(out[0][1], out[1][1])
    assert out[0][2] == out[1][2]


def test_buffers_grow_on_overflow_outside_the_hot_loop():
    G = 9.81
    lower = single(0.3, 0.05, 12, 2)
    upper = single(0.1, 0.05, 4, 2, x0=0.1, y0=0.08)
    b = ModelBuilder()
    rl = b.add_blocks(lower, ROCK)
    b.add_blocks(upper, ROCK)
    b.fix(np.arange(rl.start, rl.stop), "xy")
    b.set_gravity((0.0, -G))
    model = b.finalize()
    c = Contacts.build(model, [], {"flaw": LAW}, capacity=2)
    assert c.capacity == 2 and c.count == 0
    run(Solver(model), model.state(), c, 60000, chunk=5000)
    assert c.count > 2 and c.capacity >= c.count
    f = sum(c.force[c.contact_block() == 1]) - sum(c.force[c.target_block() == 1])
    assert f[1] == pytest.approx(ROCK.density * 0.05 * G * 0.1, rel=0.01)


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs 2 threads")
def test_parallel_blocked_step_with_contacts_equals_serial(monkeypatch):
    """The 2-thread step runs the zones and the nodes in blocks (here 7,200 zones in four
    blocks, 3,782 nodes in two) through the vectorised passes, and the contacts in
    parallel. With contacts and local damping it takes the flat DOF update within each
    node block on every step but the last of a chunk, which goes node by node: both are
    exercised. It agrees with the serial step to round-off, not to the bit: the zone forces
    are added per node in CSR order and the books summed per block."""
    import dfem.mechanics.solver as solver_mod

    out = []
    for threads in (1, 2):
        mesh = stacked(0.1, 0.1, 60, 30, rows=2)
        b = ModelBuilder()
        r = b.add_blocks(mesh, ROCK)
        b.fix(np.flatnonzero(np.isclose(mesh.node_x[:, 1], 0.0)) + r.start, "xy")
        top = mesh.bnd_nodes[mesh.bnd_edge == 2]
        b.apply_traction(top + r.start, (3e5, -1e6))
        model = b.finalize()
        assert model.zone_count > 3 * 2048 and model.deformable_node_count > 2048
        c = Contacts.build(model, [(mesh, r.start)], {"flaw": LAW})
        monkeypatch.setattr(solver_mod, "PARALLEL_MIN_ZONES", 0 if threads == 2 else 10**9)
        numba.set_num_threads(threads)
        try:
            s = Solver(model)
            assert s.use_parallel() == (threads == 2)
            st = model.state()
            run(s, st, c, 400, chunk=100)
        finally:
            numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
        out.append((st.node_x - model.node_x0, s.energy(), c.sigma_n.copy()))
    (u1, e1, sn1), (u2, e2, sn2) = out
    scale = np.abs(u1).max()
    assert scale > 0
    # the node forces are added in the same order on both paths (measured: equal to the
    # bit); 1e-9 of the largest displacement allows a reordered sum's round-off grown over
    # 400 steps and still leaves six orders of magnitude below any real difference
    assert np.abs(u1 - u2).max() < 1e-9 * scale
    # the books are summed per block on two threads: round-off of a reordered sum of
    # ~3,800 terms is ~1e-12 relative (measured 9e-16); 1e-9 as for the positions
    for k in ("strain", "kinetic", "damping_work", "external_work"):
        assert e1[k] == pytest.approx(e2[k], rel=1e-9, abs=1e-12 * abs(e1["strain"]))
    # sn = -kn un, and a gap is a difference of two nodes' positions projected on a unit
    # normal: its error is at most twice theirs, so sn may differ by 2 kn x the position
    # tolerance (measured: equal to the bit)
    assert np.abs(sn1 - sn2).max() <= 2 * LAW.normal_stiffness * 1e-9 * scale


def test_a_point_past_a_sharp_tip_is_outside_the_block():
    """corner_gap: a triangle (counter-clockwise) whose 51 degree tip rests on a joint; a
    node that the tip has passed, 89 um behind it and 41 um above it, is behind the line of
    the flank it is clamped to (-96 um, the snag that held a persistent joint 2.4 % over its
    friction line) but outside the other flank, so it is outside the triangle; at a reflex
    vertex, or for a point inside both lines, the clamped edge's gap stands."""
    from dfem.mechanics.kernels.contact_track import _gap, corner_gap

    # the tip (0, 0), the right flank up to (0.92, 1.29) mm, the left flank from (-0.49, 1.71)
    node_x = np.array([[0.0, 0.0], [0.92e-3, 1.29e-3], [-0.49e-3, 1.71e-3]])
    edge_nodes = np.array([[0, 1], [1, 2], [2, 0]])  # right flank, top, left flank
    edge_next = np.array([1, 2, 0])
    edge_prev = np.array([2, 0, 1])
    x, y = -89e-6, 41e-6
    t = node_x[1] / np.hypot(*node_x[1])
    flank = _gap(x, y, 0.0, 0.0, t[0], t[1])
    assert flank == pytest.approx(-96e-6, abs=2e-6)  # behind the clamped flank's line
    g = corner_gap(x, y, 0, 0.0, edge_nodes, edge_next, edge_prev, node_x)
    assert g > 50e-6  # outside the left flank: the point is out of the block
    # a point inside the tip (above it, between the flanks): both lines say inside
    assert corner_gap(0.0, 0.3e-3, 0, 0.0, edge_nodes, edge_next, edge_prev, node_x) < 0.0
    # a clockwise outline: its vertices turn right, not convex corners: no correction
    rev = node_x[::-1].copy()
    assert corner_gap(x, y, 0, 1.0, np.array([[0, 1], [1, 2], [2, 0]]), edge_next,
                      edge_prev, rev) == -np.inf
