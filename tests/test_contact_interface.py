"""Bonded interfaces from the BlockMesh: exact transmission of uniform stress (patch test)."""

import numpy as np
import pytest
from contact_fixtures import ROCK, stacked
from contact_fixtures import serial_contact_step as contact_step

from dfem.mechanics.builder import ModelBuilder
from dfem.mechanics.contact import ContactLaw, Contacts
from dfem.mechanics.kernels.zones import zone_forces_scatter
from dfem.mechanics.loading import segment_forces

KN, KS = 2.0e12, 1.0e12  # Pa/m
STRONG = dict(normal_stiffness=KN, shear_stiffness=KS, cohesion=1e9, tensile_strength=1e9,
              friction_angle=30.0)
NORMALS = {0: (0.0, -1.0), 1: (1.0, 0.0), 2: (0.0, 1.0), 3: (-1.0, 0.0)}


def _setup(joint=False, nx=5):
    mesh = stacked(0.1, 0.1, nx, 3, joint=joint)
    b = ModelBuilder()
    r = b.add_blocks(mesh, ROCK)
    model = b.finalize()
    name = "joint" if joint else "flaw"
    c = Contacts.build(model, [(mesh, r.start)], {name: ContactLaw(name=name, **STRONG)})
    return mesh, model, c


def _residual(model, c, sig, x_contact, x_zone, u):
    """Max |zone + contact + boundary traction force| / max |traction force|."""
    n = model.node_count
    fc = np.zeros((n, 2))
    c.set_run(1.0)
    node_v = np.array(u)  # dt = 1: the step's displacement increment is u
    contact_step(np.array(x_contact), node_v, fc, c.kernel_args())
    fz = np.zeros((n, 2))
    zone_forces_scatter(model.zone_nodes, model.zone_dndx, model.zone_area, model.zone_lam,
                        model.zone_mu, np.array(x_zone), fz)
    s = np.array([[sig[0], sig[2]], [sig[2], sig[1]]])
    fe = np.zeros((n, 2))
    for k, nrm in NORMALS.items():
        fe += segment_forces(model.node_x0, model.boundary_segments(k), s @ np.array(nrm))
    res = fz + fc + fe
    return np.abs(res).max() / np.abs(fe).max()


def _exact(model, c, sig):
    """Uniform strain in both blocks plus the contact jump [m] of the upper block."""
    lam, mu = ROCK.lame_2d
    C = np.array([[lam + 2 * mu, lam, 0], [lam, lam + 2 * mu, 0], [0, 0, 2 * mu]])
    exx, eyy, exy = np.linalg.solve(C, np.array(sig))  # exy: tensor shear strain
    x0 = np.asarray(model.node_x0)
    u = np.column_stack([exx * x0[:, 0] + exy * x0[:, 1], exy * x0[:, 0] + eyy * x0[:, 1]])
    upper = model.node_block() == 1
    # contact stresses sn = -sig_yy (compression positive), tau = sig_xy; jump of the upper
    # block: (tau / ks, sig_yy / kn)
    u[upper] += (sig[2] / KS, sig[1] / KN)
    return x0, u


@pytest.mark.parametrize("joint", [False, True])
def test_uniform_normal_stress_is_transmitted_exactly(joint):
    mesh, model, c = _setup(joint)
    sig = (0.0, -2.0e6, 0.0)  # uniaxial compression 2 MPa across the interface
    x0, u = _exact(model, c, sig)
    # geometrically exact: deformed positions everywhere. Tolerance 1e-8: the residual is
    # round-off of positions ~0.1 m (1e-17 m) against a contact jump of 1e-6 m (1e-11),
    # amplified by kn L / f; a wrong tributary length or weight gives >= 1e-2.
    assert _residual(model, c, sig, x0 + u, x0 + u, u) < 1e-8
    assert np.allclose(c.sigma_n, 2.0e6, rtol=1e-8)
    assert np.allclose(c.tau, 0.0, atol=1e-8 * 2e6)


def test_uniform_shear_stress_is_transmitted_exactly():
    mesh, model, c = _setup()
    sig = (0.0, 0.0, 1.0e6)
    x0, u = _exact(model, c, sig)
    # small-displacement check: the contact frame on the reference edges (a uniform shear
    # strain turns the edges by exy ~ 1e-4 rad, which the corotational zones and the
    # edge-following contact frame treat differently at that order -- geometric, not a law
    # error). 1e-8: round-off only.
    assert _residual(model, c, sig, x0, x0 + u, u) < 1e-8
    assert np.allclose(c.tau, 1.0e6, rtol=1e-8)


def test_uniform_shear_with_deformed_frame_errs_at_strain_order():
    mesh, model, c = _setup()
    sig = (0.0, 0.0, 1.0e6)
    x0, u = _exact(model, c, sig)
    exy = sig[2] / (2 * ROCK.shear_modulus)
    # fully deformed: the mismatch is the edge rotation exy (2.7e-4) times the force, and
    # no more (factor 2 margin for the two passes)
    assert _residual(model, c, sig, x0 + u, x0 + u, u) < 2 * exy


def test_interface_contacts_both_passes_half_weight():
    mesh, model, c = _setup(nx=5)
    # 6 interface nodes per side, both sides: 12 contacts; carried length = 2 x 0.1 x 1/2
    assert c.count == 12
    assert c.length.sum() == pytest.approx(0.1, rel=1e-12)
    assert set(c.contact_block()) == {0, 1}
    assert np.all(c.contact_block() != c.target_block())


def test_negative_aperture_and_missing_material_are_input_errors():
    from dfem.errors import DfemInputError

    mesh = stacked(0.1, 0.1, 4, 2, joint=True)
    b = ModelBuilder()
    r = b.add_blocks(mesh, ROCK)
    model = b.finalize()
    bad = [type("J", (), {"material": "joint", "aperture": -1e-4})()]
    with pytest.raises(DfemInputError) as e:
        Contacts.build(model, [(mesh, r.start)], {"joint": ContactLaw(name="joint")},
                       joints=bad)
    assert e.value.key == "joints.0.aperture"
    with pytest.raises(DfemInputError) as e:
        Contacts.build(model, [(mesh, r.start)], {"flaw": ContactLaw(name="flaw")})
    assert e.value.key == "joints.0.material"


def test_auto_stiffness_is_eq7_from_the_interface_dzmin():
    from dfem.meshing.zoning import eq7_normal_stiffness

    mesh = stacked(0.1, 0.1, 4, 2)
    b = ModelBuilder()
    r = b.add_blocks(mesh, ROCK)
    model = b.finalize()
    c = Contacts.build(model, [(mesh, r.start)],
                       {"flaw": ContactLaw(name="flaw", stiffness_factor=2.0)})
    kn = eq7_normal_stiffness(ROCK.young_modulus, ROCK.poisson_ratio, mesh.iface_dzmin[0], 2.0)
    assert np.allclose(c.cp[: c.count, 0], kn, rtol=1e-12)
    assert np.allclose(c.cp[: c.count, 1], kn, rtol=1e-12)  # shear "auto" = normal


def test_bond_holds_past_the_end_of_its_flaw():
    """A bonded point carried past its partner's vertex by elastic shear stays bonded.

    The upper block slides 0.6 mm along the 20 mm flaw edges as one rigid step, so the end
    node of each block ends up 0.6 mm (3 % of the edge, past the 2 % corner rounding) beyond
    the vertex of the edge it is glued to. The bond is elastic there (tau = ks u = 0.6 GPa <
    c = 1 GPa): every contact must stay bonded with the same shear stress. Without the
    bond fix the two end points opened at the fixed rounding length instead, which broke the bonds
    at a flaw's free end by geometry, not by the law (the doubled-strength UCS then fell 11 %
    short of twice the UCS, docs/theory.md 10.4)."""
    mesh, model, c = _setup(nx=5)
    x0 = np.asarray(model.node_x0)
    u = np.zeros_like(x0)
    upper = model.node_block() == 1
    du = 0.6e-3
    u[upper, 0] = du
    n = model.node_count
    c.set_run(1.0)  # dt = 1: the step's displacement increment is u
    contact_step(x0 + u, np.array(u), np.zeros((n, 2)), c.kernel_args())
    assert np.all(c.bonded == 1)
    # round-off only: the same rigid slip at every point, sn from no normal motion
    assert np.allclose(np.abs(c.tau), KS * du, rtol=1e-9)
    assert np.allclose(c.sigma_n, 0.0, atol=1e-9 * KS * du)
