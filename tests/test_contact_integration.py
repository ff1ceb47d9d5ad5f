"""Contact integration along an interface: the relative rotation stiffness of a bond.

Two blocks share a bonded flaw of length L cut into n boundary segments. A rigid rotation
theta of the upper block about the flaw's midpoint opens the gap linearly along it, and
the continuous interface (kn per unit length) resists with the moment kn theta L^3 / 12.
Springs lumped at the n + 1 nodes (the trapezoid rule) give kn theta L^3 / 12 (1 + 2 /
n^2); the consistent integration (``solver.contact_integration = "consistent"``) gives
the continuous value at every n (docs/theory.md 10.2)."""

import numpy as np
import pytest
from contact_fixtures import ROCK, stacked, structured
from contact_fixtures import serial_contact_step as contact_step

from dfem.errors import DfemInputError
from dfem.mechanics.builder import ModelBuilder
from dfem.mechanics.contact import ContactLaw, Contacts
from dfem.mechanics.kernels.contacts import P_CONS
from dfem.meshing.zoning import split_blocks

KN, KS = 2.0e12, 1.0e12  # Pa/m
STRONG = dict(normal_stiffness=KN, shear_stiffness=KS, cohesion=1e9, tensile_strength=1e9,
              friction_angle=30.0)
W = 0.1  # flaw length L = block width [m]
THETA = 1e-7  # rad: small, so the rotated edges' directions change the moment by ~1e-7


def graded(nx: int, power: float = 1.6):
    """Two stacked blocks like ``stacked(W, 0.1, nx, 2)`` with the columns at
    W (i / nx)^power: the flaw's segments grow from left to right."""
    x, t = structured(W, 0.1, nx, 4)
    x[:, 0] = W * (x[:, 0] / W) ** power
    blk = (x[t].mean(axis=1)[:, 1] > 0.05).astype(int)
    region = np.array([[0, 0], [W, 0], [W, 0.1], [0, 0.1]], float)
    return split_blocks(x, t, blk, {}, region=region)


def _moment(nx: int, mode: str, *, min_length: float = 0.0, mesh=None,
            cons_flag: list | None = None) -> tuple[float, float]:
    """Moment [N m/m] and net vertical force [N/m] of the contact forces on the upper
    block rotated by THETA about the flaw's midpoint."""
    mesh = stacked(W, 0.1, nx, 2) if mesh is None else mesh
    b = ModelBuilder()
    r = b.add_blocks(mesh, ROCK)
    model = b.finalize()
    c = Contacts.build(model, [(mesh, r.start)], {"flaw": ContactLaw(name="flaw", **STRONG)})
    c.set_integration(mode, min_length)
    x0 = np.asarray(model.node_x0)
    upper = model.node_block() == 1
    xc, yc = W / 2, 0.05  # the flaw's midpoint
    u = np.zeros_like(x0)
    d = x0[upper] - (xc, yc)
    u[upper] = THETA * np.column_stack([-d[:, 1], d[:, 0]])
    fc = np.zeros((model.node_count, 2))
    c.set_run(1.0)
    contact_step(x0 + u, np.array(u), fc, c.kernel_args())
    if cons_flag is not None:
        cons_flag.append(c.params[P_CONS])
    f, dx = fc[upper], (x0 + u)[upper] - (xc, yc)
    return float(np.sum(dx[:, 0] * f[:, 1] - dx[:, 1] * f[:, 0])), float(f[:, 1].sum())


@pytest.mark.parametrize("nx", [1, 2, 4, 7])
def test_lumped_points_are_the_trapezoid_rule_and_consistent_ones_exact(nx):
    exact = KN * THETA * W**3 / 12  # resisting moment of the continuous interface
    m_lumped, fy_lumped = _moment(nx, "lumped")
    m_cons, fy_cons = _moment(nx, "consistent")
    # 1e-5: the rotation's second-order terms (THETA = 1e-7) and round-off; the two
    # rules differ by 2 / n^2 = 4 % at n = 7
    assert -m_lumped == pytest.approx(exact * (1 + 2 / nx**2), rel=1e-5)
    assert -m_cons == pytest.approx(exact, rel=1e-5)
    # a rotation about the midpoint pushes as much as it pulls (1e-6 of the largest
    # point force kn theta W / 2 x W / (2 n))
    scale = KN * THETA * W * W / (4 * nx)
    assert abs(fy_lumped) < 1e-6 * scale and abs(fy_cons) < 1e-6 * scale


def test_uniform_gap_is_the_same_with_both_integrations():
    """A uniform normal jump: every point has the same traction, so the consistent
    correction adds nothing (to round-off)."""
    mesh = stacked(W, 0.1, 5, 2)
    b = ModelBuilder()
    r = b.add_blocks(mesh, ROCK)
    model = b.finalize()
    x0 = np.asarray(model.node_x0)
    upper = model.node_block() == 1
    u = np.zeros_like(x0)
    u[upper, 1] = -1e-7  # a uniform closure
    forces = []
    for mode in ("lumped", "consistent"):
        c = Contacts.build(model, [(mesh, r.start)],
                           {"flaw": ContactLaw(name="flaw", **STRONG)})
        c.set_integration(mode)
        fc = np.zeros((model.node_count, 2))
        c.set_run(1.0)
        contact_step(x0 + u, np.array(u), fc, c.kernel_args())
        forces.append(fc)
    scale = np.abs(forces[0]).max()
    assert scale > 0
    assert np.abs(forces[1] - forces[0]).max() < 1e-9 * scale  # round-off


def test_unknown_integration_is_an_input_error():
    mesh = stacked(W, 0.1, 2, 2)
    b = ModelBuilder()
    r = b.add_blocks(mesh, ROCK)
    c = Contacts.build(b.finalize(), [(mesh, r.start)],
                       {"flaw": ContactLaw(name="flaw", **STRONG)})
    with pytest.raises(DfemInputError, match="solver.contact_integration"):
        c.set_integration("gauss")
    with pytest.raises(DfemInputError, match="consistent_min_length"):
        c.set_integration("consistent", -1.0)


def test_consistent_only_on_segments_at_least_min_length():
    """``set_integration("consistent", min_length)`` (``solver.contact_integration =
    "coarse"``) integrates each boundary segment by its own rule: the consistent one on
    the segments at least ``min_length`` long, the trapezoid rule on the others. The
    rotation moment is then the sum of the segments' moments under their rules, which for
    the gap theta (x - xc) is kn theta int (x - xc)^2 on a consistent segment [a, b] and
    kn theta (b - a) ((a - xc)^2 + (b - xc)^2) / 2 on a lumped one."""
    nx = 6
    xs = W * (np.arange(nx + 1) / nx) ** 1.6  # the graded mesh's columns
    lengths = np.diff(xs)
    cut = 0.5 * (lengths[2] + lengths[3])  # three lumped segments, three consistent
    xc = W / 2

    def expected(min_length):
        m = 0.0
        for a, b in zip(xs[:-1], xs[1:], strict=True):
            if b - a >= min_length:
                m += ((b - xc) ** 3 - (a - xc) ** 3) / 3
            else:
                m += (b - a) * ((a - xc) ** 2 + (b - xc) ** 2) / 2
        return KN * THETA * m

    flags = []
    for min_length in (0.0, cut, 2 * W):
        m, fy = _moment(nx, "consistent", min_length=min_length, mesh=graded(nx),
                        cons_flag=flags)
        # 1e-5 as above: second-order terms of the rotation and round-off, against the
        # 1.1 % between the mixed and the all-consistent moments and 6.9 % between the
        # all-lumped and the mixed ones here
        assert -m == pytest.approx(expected(min_length), rel=1e-5)
    # the three rules give three different moments (the test can tell them apart)
    assert expected(0.0) < expected(cut) < expected(2 * W)
    assert (expected(cut) - expected(0.0)) / expected(0.0) > 1e-3
    assert (expected(2 * W) - expected(cut)) / expected(cut) > 1e-3
    # no segment long enough: the kernel runs its lumped path (P_CONS 0), so a mesh with
    # no coarser zones repeats "lumped" to the digit
    assert flags == [1.0, 1.0, 0.0]
