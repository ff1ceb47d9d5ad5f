"""Contacts found by the broad phase: block on an incline, large sliding, a dropped block.

The upper block is a separate BlockMesh (no interface): all its contacts with the lower
block come from detection, unbonded, with the friction of the default material.
"""

import math

import numpy as np
import pytest
from contact_fixtures import ROCK, block_force, run, single

from dfem.mechanics.builder import ModelBuilder
from dfem.mechanics.contact import MODE_SLIP, ContactLaw, Contacts
from dfem.mechanics.solver import Solver

G = 9.81
KN, KS = 1.0e10, 0.5e10  # Pa/m
PHI = 30.0
H = 0.05  # zone size 0.025 m everywhere
FRICTION = ContactLaw(name="flaw", normal_stiffness=KN, shear_stiffness=KS,
                      friction_angle=PHI)


def _model(lower_len, upper_x0, *, gap=0.0, gravity=(0.0, 0.0), vx_top=None, sn_top=0.0):
    lower = single(lower_len, H, int(round(lower_len / 0.025)), 2)
    upper = single(0.1, H, 4, 2, x0=upper_x0, y0=H + gap)
    b = ModelBuilder()
    rl = b.add_blocks(lower, ROCK)
    ru = b.add_blocks(upper, ROCK)
    b.fix(np.arange(rl.start, rl.stop), "xy")
    up = np.arange(ru.start, ru.stop)
    if vx_top is not None:
        # every node of the upper block moves at vx (a shear-box half: no overturning
        # moment from a top drive), y free under the dead normal traction on its top
        b.set_velocity(up, x=vx_top)
        seg = upper.bnd_nodes[upper.bnd_edge == 2] if len(upper.bnd_edge) else None
        if seg is None or len(seg) == 0:
            lp = upper.block_loops[0]
            seg = np.column_stack([lp, np.roll(lp, -1)])
            y = upper.node_x[seg].mean(axis=1)[:, 1]
            seg = seg[np.isclose(y, 2 * H + gap)]
        b.apply_traction(seg + ru.start, (0.0, -sn_top))
    b.set_gravity(gravity)
    model = b.finalize()
    return model, up


def _gravity(theta):
    t = math.radians(theta)
    return (G * math.sin(t), -G * math.cos(t))


def test_block_on_incline_sticks_below_friction_angle():
    # 15 deg: the overturning moment of the tangential weight lowers sigma_n at the trailing
    # corner by 3 tan(theta) h / W = 40%; there 0.6 tan(30) > tan(15), so no contact slips
    # and the displacement is the elastic tau / ks (at 20 deg the trailing corner slips)
    theta = 15.0
    model, up = _model(0.3, 0.1, gravity=_gravity(theta))
    c = Contacts.build(model, [], {"flaw": FRICTION})
    assert c.count > 0  # touching blocks: contacts from detection at build time
    s = Solver(model)
    st = model.state()
    run(s, st, c, 20000, chunk=5000)
    bottom = up[np.isclose(model.node_x0[up, 1], H)]
    bottom = bottom[np.argsort(model.node_x0[bottom, 0])]
    L = np.full(len(bottom), 0.025)
    L[[0, -1]] = 0.0125  # tributary lengths of the bottom nodes
    ux = st.node_x[bottom, 0] - model.node_x0[bottom, 0]
    u1 = float((L * ux).sum() / L.sum())
    tau = ROCK.density * H * G * math.sin(math.radians(theta))
    # 1%: acceptance; the settled damped state is exact up to the unbalanced force
    assert u1 == pytest.approx(tau / KS, rel=0.01)
    run(s, st, c, 100_000, chunk=50_000)
    ux = st.node_x[bottom, 0] - model.node_x0[bottom, 0]
    u2 = float((L * ux).sum() / L.sum())
    # no creep: 1e-6 relative over 1e5 steps (round-off level drift only)
    assert abs(u2 - u1) < 1e-6 * abs(u1)
    assert not np.any(c.mode == MODE_SLIP)
    print(f"incline stick: displacement err {u1 / (tau / KS) - 1:.2e}, "
          f"drift over 1e5 steps {abs(u2 - u1) / abs(u1):.1e}")


def test_block_on_incline_slides_above_friction_angle():
    theta = 40.0
    # settle under the normal component with damping, then tilt gravity, no damping
    m0, up = _model(0.5, 0.025, gravity=(0.0, -G * math.cos(math.radians(theta))))
    c = Contacts.build(m0, [], {"flaw": FRICTION})
    st = m0.state()
    run(Solver(m0), st, c, 10000, chunk=5000)
    m1, _ = _model(0.5, 0.025, gravity=_gravity(theta))
    s = Solver(m1, damping="none")
    mass = np.asarray(m1.node_mass)[up]
    rows = np.array(run(s, st, c, 30000, chunk=100,
                        probe=lambda st: (st.time, (mass * st.node_v[up, 0]).sum() / mass.sum())))
    t, v = rows[:, 0], rows[:, 1]
    late = t > t[0] + 0.2 * (t[-1] - t[0])
    a = np.polyfit(t[late], v[late], 1)[0]
    a_exp = G * (math.sin(math.radians(theta)) - math.cos(math.radians(theta))
                 * math.tan(math.radians(PHI)))
    # 1%: acceptance; the block's elastic vibration (undamped) averages out over the fit
    assert a == pytest.approx(a_exp, rel=0.01)
    print(f"incline slide: acceleration err {a / a_exp - 1:.2e}")


def test_large_sliding_ten_zone_lengths():
    sn, V, zone = 1.0e6, 1.0, 0.025
    model, up = _model(0.5, 0.025, vx_top=V, sn_top=sn)
    c = Contacts.build(model, [], {"flaw": FRICTION})
    s = Solver(model)
    st = model.state()
    lower_top = np.flatnonzero(np.isclose(model.node_x0[:, 1], H))
    lower_top = lower_top[lower_top < up[0]]
    bottom = up[np.isclose(model.node_x0[up, 1], H)]
    first = np.flatnonzero(c.node == bottom[2])
    edge0 = int(c.edge[first[0]])

    def probe(st):
        f = block_force(c, 1)
        # penetration of upper bottom nodes below the lower top and of lower top nodes
        # into the upper bottom (straight lines of the undeformed faces, deformation
        # is 1e-4 of the zone)
        ybot = st.node_x[bottom, 1].min()
        pen = max(H - ybot, 0.0)
        xs = st.node_x[bottom, 0]
        under = (st.node_x[lower_top, 0] > xs.min()) & (st.node_x[lower_top, 0] < xs.max())
        if under.any():
            ytop = np.interp(st.node_x[lower_top[under], 0], xs, st.node_x[bottom, 1])
            pen = max(pen, float((st.node_x[lower_top[under], 1] - ytop).max()))
        return st.time * V, -f[0] / 0.1, -f[1] / 0.1, pen

    steps = int(10 * zone / (V * s.dt)) + 1
    rows = np.array(run(s, st, c, steps, chunk=25, probe=probe))
    d, tau, sig, pen = rows.T
    sliding = d > 0.5 * zone
    # shear stress over windows of 20 samples = 500 steps = 0.11 zone of sliding: a contact
    # that enters under the moving block's corner sticks for ~20 steps (its shear stress
    # builds up from 0), which dips the instantaneous sum by up to one contact's share
    k = 20
    tw = tau[sliding][: (sliding.sum() // k) * k].reshape(-1, k).mean(axis=1)
    ratio = tw / sn
    # 3%: acceptance; all contacts slip so tau/sigma_n = tan(phi) at every contact, and the
    # dead normal load is carried by the contacts in steady sliding
    err = np.abs(ratio / math.tan(math.radians(PHI)) - 1)
    assert len(err) > 50 and np.all(err < 0.03)
    # elastic overlap sn/kn = 1e-4 m = 0.4% of the zone; corners may not dig deeper than 1%
    assert pen.max() < 0.01 * zone
    # the contact of one bottom node has been handed over ~10 edges along the lower block
    k = np.flatnonzero(c.node == bottom[2])
    assert len(k) >= 1 and c.target_block()[k[0]] == 0
    assert abs(int(c.edge[k[0]]) - edge0) >= 9  # top edges run right to left (CCW)
    inst = np.abs(tau[sliding] / sn / math.tan(math.radians(PHI)) - 1).max()
    print(f"large sliding: max |tau/(sn tan phi) - 1| {err.max():.2e} (instantaneous "
          f"{inst:.2e}),"
          f" max penetration {pen.max() / zone:.2e} zone, rebuilds {c.refresh_count},"
          f" detection share {c.detect_seconds:.3f} s")


def test_dropped_block_comes_to_rest_in_contact():
    gap = 0.03  # m, more than the skin: the contacts must come from detection in flight
    model, up = _model(0.3, 0.1, gap=gap, gravity=(0.0, -G))
    c = Contacts.build(model, [], {"flaw": FRICTION})
    assert c.count == 0
    s = Solver(model)
    st = model.state()
    run(s, st, c, 60000, chunk=5000)
    assert c.count > 0 and c.refresh_count > 1
    bottom = up[np.isclose(model.node_x0[up, 1], H + gap)]
    y = st.node_x[bottom, 1]
    sn = ROCK.density * H * G
    # at rest on the lower block: overlap = sn / kn (2.9e-7 m); 1e-3 of the zone size
    # bounds the settling of the damped run
    assert np.all(np.abs(y - (H - sn / KN)) < 2.5e-5)
    assert np.abs(st.node_v[up]).max() < 1e-3
    f = block_force(c, 1)
    assert f[1] == pytest.approx(sn * 0.1, rel=0.01)  # carries its weight


def test_friction_work_closes_the_energy_books():
    """Work of the contact forces on the blocks = - (stored contact energy + dissipated)."""
    sn, V = 1.0e6, 1.0
    model, up = _model(0.3, 0.025, vx_top=V, sn_top=sn)
    c = Contacts.build(model, [], {"flaw": FRICTION})
    s = Solver(model)
    st = model.state()
    run(s, st, c, 4000, chunk=1000)
    e = s.energy()
    stored = e["spring"]
    # sliding 2.2e-2 m at tau = 0.577 MPa over 0.1 m: ~1.3e3 J/m dissipated
    expect = math.tan(math.radians(PHI)) * sn * 0.1 * st.time * V
    assert c.friction_work == pytest.approx(expect, rel=0.03)  # 3%: the start-up transient
    # books: -W_contact = stored + dissipated; 1e-3: the solver's centred-velocity work vs
    # the contact's end-of-step slip increments differ by O(dt) per step
    assert -e["contact_work"] == pytest.approx(stored + c.friction_work, rel=1e-3)


def test_block_rests_on_a_rigid_platen():
    """A deformable block dropped onto a fixed rigid polygon: contacts with its slaved
    nodes work like any other (deformable nodes on the rigid edge, weight 1)."""
    gap = 0.02
    upper = single(0.1, H, 4, 2, x0=0.1, y0=H + gap)
    b = ModelBuilder()
    ru = b.add_blocks(upper, ROCK)
    body = b.add_rigid([[0.0, 0.0], [0.3, 0.0], [0.3, H], [0.0, H]], density=2000.0)
    b.fix_body(body)
    b.set_gravity((0.0, -G))
    model = b.finalize()
    c = Contacts.build(model, [], {"flaw": FRICTION})
    s = Solver(model)
    st = model.state()
    run(s, st, c, 60000, chunk=5000)
    up = np.arange(ru.start, ru.stop)
    bottom = up[np.isclose(model.node_x0[up, 1], H + gap)]
    sn = ROCK.density * H * G
    assert np.all(np.abs(st.node_x[bottom, 1] - (H - sn / KN)) < 2.5e-5)
    f = block_force(c, 0)  # force on the deformable block (block 0; the platen is block 1)
    assert f[1] == pytest.approx(sn * 0.1, rel=0.01)
    assert np.all(c.target_block() == 1) and np.allclose(c.length.sum(), 0.1)


def test_solver_run_includes_attached_contacts():
    """After ``attach``, ``Solver.run`` (with histories) runs the contacts and refreshes
    them between chunks: the dropped block lands as through run_with_contacts."""
    from dfem.mechanics.contact.driver import attach

    model, up = _model(0.3, 0.1, gap=0.03, gravity=(0.0, -G))
    c = Contacts.build(model, [], {"flaw": FRICTION})
    s = Solver(model)
    attach(s, c)
    s.add_history("time")
    st = model.state()
    s.run(st, 60000, history_every=5000)
    assert c.count > 0 and c.refresh_count > 1 and len(s.history["time"]) == 13
    assert block_force(c, 1)[1] == pytest.approx(ROCK.density * H * G * 0.1, rel=0.01)


def test_sliding_passes_from_one_block_onto_the_next():
    """The upper block slides across the (bonded) boundary between two lower blocks: its
    contacts pass from the first lower block's edges onto the second's (broad phase, at
    the corner), with no loss of support and no penetration."""
    from contact_fixtures import structured

    from dfem.meshing.zoning import split_blocks

    sn, V, zone = 1.0e6, 1.0, 0.025
    x, t = structured(0.4, H, 16, 2)
    lower = split_blocks(x, t, (x[t].mean(axis=1)[:, 0] > 0.15).astype(int))
    upper = single(0.1, H, 4, 2, x0=0.025, y0=H)
    b = ModelBuilder()
    rl = b.add_blocks(lower, ROCK)
    ru = b.add_blocks(upper, ROCK)
    b.fix(np.arange(rl.start, rl.stop), "xy")
    up = np.arange(ru.start, ru.stop)
    b.set_velocity(up, x=V)
    lp = upper.block_loops[0]
    seg = np.column_stack([lp, np.roll(lp, -1)])
    seg = seg[np.isclose(upper.node_x[seg].mean(axis=1)[:, 1], 2 * H)]
    b.apply_traction(seg + ru.start, (0.0, -sn))
    model = b.finalize()
    glue = ContactLaw(name="flaw", normal_stiffness=KN, shear_stiffness=KS, cohesion=1e9,
                      tensile_strength=1e9, friction_angle=PHI)
    c = Contacts.build(model, [(lower, rl.start)], {"flaw": glue})
    s = Solver(model)
    st = model.state()
    bottom = up[np.isclose(model.node_x0[up, 1], H)]

    def probe(st):
        return (st.time * V, -block_force(c, 2)[0] / 0.1,
                max(H - st.node_x[bottom, 1].min(), 0.0))

    steps = int(8 * zone / (V * s.dt))
    rows = np.array(run(s, st, c, steps, chunk=25, probe=probe))
    d, tau, pen = rows.T
    sliding = d > 0.5 * zone
    k = 20  # windows of 0.11 zone, as in the large-sliding test
    tw = tau[sliding][: (sliding.sum() // k) * k].reshape(-1, k).mean(axis=1)
    err = np.abs(tw / (sn * math.tan(math.radians(PHI))) - 1)
    assert err.max() < 0.03  # 3%: as in the large-sliding test
    assert pen.max() < 0.01 * zone
    own = c.contact_block() == 2
    assert set(c.target_block()[own]) == {1}  # all on the second lower block now
    assert c.crack_counts() == {"tension": 0, "shear": 0}  # the glued joint held
    print(f"block to block: max shear error {err.max():.2e}, max penetration "
          f"{pen.max() / zone:.2e} zone")


@pytest.mark.parametrize("apex", [20.0, 40.0])
def test_a_slender_tip_pushed_into_a_platen_meets_it(apex):
    """A triangle's tip (apex angle 20 or 40 degrees: neither side faces the platen) pushed
    0.3 mm up into a fixed rigid platen 50 um above it: the tip node gets a contact on the
    platen, keeps its sides when it springs back, and ends on the face. Without that the
    tip passed into the platen unresisted (a specimen's corner tip sank 0.26 mm into the
    biaxial example's platen and was thrown out at 100 m/s once a rebuild found it deep
    inside)."""
    from dfem.mechanics.contact.driver import attach
    from dfem.meshing.blockmesh import BlockMesh

    h, w, g0 = 0.05, 2 * 0.05 * math.tan(math.radians(apex / 2)), 5e-5
    tri = BlockMesh.from_blocks([(np.array([[0.0, 0.0], [w, 0.0], [w / 2, h]]),
                                  np.array([[0, 1, 2]], dtype=np.int64))])
    b = ModelBuilder()
    r = b.add_blocks(tri, ROCK)
    v, travel = 0.05, 3e-4
    b.set_velocity(np.arange(r.start, r.start + 2), x=0.0, y=v)  # the base moves up
    platen = b.add_rigid([[-0.05, h + g0], [w + 0.05, h + g0], [w + 0.05, h + g0 + 0.01],
                          [-0.05, h + g0 + 0.01]], density=2000.0)
    b.fix_body(platen)
    model = b.finalize()
    # a stiff contact (overlap well under a um here) and a skin of 0.4 mm, so the broad
    # phase is rebuilt every 0.2 mm of the tip's travel, as on 1 mm zones
    law = ContactLaw(name="flaw", normal_stiffness=1e13, shear_stiffness=5e12,
                     friction_angle=PHI)
    c = Contacts.build(model, [], {"flaw": law}, skin=4e-4)
    s = Solver(model)
    attach(s, c)  # the time step with the contact stiffness, before the steps are counted
    st = model.state()
    run(s, st, c, int(travel / v / s.dt), chunk=200)
    assert st.node_x[r.start, 1] == pytest.approx(travel, rel=1e-3)  # the base's travel
    tip = r.start + 2
    print(f"tip of {apex:g} deg: {1e6 * (st.node_x[tip, 1] - (h + g0)):.3f} um behind the "
          f"face, platen force {st.body_f[platen, 1]:.4g} N/m")
    assert np.any(c.target_block() == 1)
    # 5 um: the overlap of the contact under the tip's load (under 1 um at the end) and
    # the tip's vibration; without the contact the tip ends 0.25 mm behind the face
    assert st.node_x[tip, 1] - (h + g0) < 5e-6
    assert st.body_f[platen, 1] > 0.0  # the tip pushes the platen up
