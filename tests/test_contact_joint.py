"""Joint laboratory tests through the explicit solver: shear, tension, open joint, column.

Two blocks, one interface (JOINT segments from the BlockMesh). In the shear and tension
tests the lower block is held fixed and every node of the upper block has a prescribed
velocity along the test direction (free in the other), so the interface sees a uniform
relative displacement and the measured stress is the law's, not the blocks' elasticity.
Joint stress = total contact force on the upper block / interface length.
"""

import math

import numpy as np
import pytest
from contact_fixtures import ROCK, block_force, run, stacked

from dfem.mechanics.builder import ModelBuilder
from dfem.mechanics.contact import FAIL_TENSION, MODE_OPEN, ContactLaw, Contacts
from dfem.mechanics.solver import Solver

W = 0.1  # interface length [m]
KN, KS = 1.0e10, 0.5e10  # Pa/m
LAW = dict(normal_stiffness=KN, shear_stiffness=KS, cohesion=0.5e6, friction_angle=35.0,
           tensile_strength=0.3e6, residual_friction_angle=25.0)
V = 0.01  # m/s, prescribed velocity of the upper block (quasi-static: 1e-7 m per step)


def _two_blocks(*, vx=None, vy=None, normal_stress=0.0, aperture=0.0, law=LAW, rows=2,
                damping="local"):
    mesh = stacked(W, 0.1, 4, 2, joint=True, rows=rows)
    b = ModelBuilder()
    r = b.add_blocks(mesh, ROCK)
    nb = np.asarray(mesh.node_block())
    lower, upper = np.flatnonzero(nb == 0), np.flatnonzero(nb == rows - 1)
    b.fix(lower, "xy")
    if vx is not None:
        b.set_velocity(upper, x=vx)
    if vy is not None:
        b.set_velocity(upper, y=vy)
    if normal_stress:
        b.apply_traction(2, (0.0, -normal_stress))
    model = b.finalize()
    joints = [type("J", (), {"material": "joint", "aperture": aperture})()] * (rows - 1)
    c = Contacts.build(model, [(mesh, r.start)], {"joint": ContactLaw(name="joint", **law)},
                       joints=joints)
    return model, c, Solver(model, damping=damping)


@pytest.mark.parametrize("sn", [0.5e6, 1.0e6, 2.0e6])
def test_joint_shear_slope_peak_residual(sn):
    model, c, s = _two_blocks(vx=V, normal_stress=sn)
    st = model.state()
    # 5 steps per sample: 2.8e-7 m of shear, 0.1% of the peak displacement
    rows = np.array(run(s, st, c, 9000, chunk=5,
                        probe=lambda st: (st.time * V, -block_force(c, 1)[0] / W)))
    us, tau = rows[:, 0], rows[:, 1]
    peak = tau.max()
    tp = LAW["cohesion"] + sn * math.tan(math.radians(LAW["friction_angle"]))
    tr = sn * math.tan(math.radians(LAW["residual_friction_angle"]))
    # elastic branch: fit over 10%-80% of the peak (after the normal load has settled)
    el = (tau > 0.1 * tp) & (tau < 0.8 * tp) & (us < tp / KS)
    slope = np.polyfit(us[el], tau[el], 1)[0]
    # 1%: the acceptance tolerance; what remains is the 1-step lag of the force sample
    # (1e-7 m in ~1e-4 m, 0.1%) and the normal-stress settling of the damped block
    res = tau[-len(tau) // 5:].mean()
    print(f"joint shear sn={sn:.3g}: slope err {slope / KS - 1:.2e}, peak err "
          f"{peak / tp - 1:.2e}, residual err {res / tr - 1:.2e}")
    assert slope == pytest.approx(KS, rel=0.01)
    assert peak == pytest.approx(tp, rel=0.01)
    assert tau[-len(tau) // 5:].mean() == pytest.approx(tr, rel=0.01)
    assert c.crack_counts()["shear"] == c.count and c.crack_counts()["tension"] == 0
    cr = c.cracks
    assert len(cr["x"]) == c.count and set(cr["mode"]) == {"shear"}
    assert np.all(np.abs(cr["y"] - 0.05) < 1e-3) and np.all(cr["time"] > 0)
    assert c.friction_work > 0


def test_joint_tension_peak_then_zero():
    model, c, s = _two_blocks(vy=V)
    st = model.state()
    rows = np.array(run(s, st, c, 800, chunk=2,
                        probe=lambda st: (st.time * V, block_force(c, 1)[1] / W)))
    un, sn = rows[:, 0], rows[:, 1]  # sn: compression positive
    T = LAW["tensile_strength"]
    # 2 steps per sample = 1.1e-7 m of opening = 1.1e3 Pa of stress: 0.4% of T
    print(f"joint tension: peak err {-sn.min() / T - 1:.2e}")
    assert -sn.min() == pytest.approx(T, rel=0.01)
    after = un > 1.2 * T / KN
    assert np.all(np.abs(sn[after]) < 1e-9 * T)
    assert np.all(c.fail == FAIL_TENSION) and np.all(c.mode == MODE_OPEN)
    assert c.crack_counts() == {"tension": c.count, "shear": 0}


def test_open_joint_carries_nothing_until_the_aperture_closes():
    a = 2.0e-5  # m
    law = dict(normal_stiffness=KN, shear_stiffness=KS, friction_angle=30.0)
    model, c, s = _two_blocks(vy=-V, aperture=a, law=law)
    st = model.state()
    rows = np.array(run(s, st, c, 700, chunk=5,
                        probe=lambda st: (st.time * V, block_force(c, 1)[1] / W)))
    closure, sn = rows[:, 0], rows[:, 1]
    # 1e-9 relative: nothing at all is transmitted before closure (exact zero in the law)
    assert np.all(np.abs(sn[closure < 0.97 * a]) <= 1e-9 * KN * a)
    late = closure > 1.5 * a
    # after closure: kn (closure - a); 1%: the 1-step lag of the sample (V dt / closure)
    k = np.polyfit(closure[late], sn[late], 1)
    print(f"open joint: kn err {k[0] / KN - 1:.2e}, closure-at-contact err "
          f"{-k[1] / k[0] / a - 1:.2e}")
    assert k[0] == pytest.approx(KN, rel=0.01)
    assert -k[1] / k[0] == pytest.approx(a, rel=0.01)


def test_jointed_column_effective_modulus():
    """1/E_eff = 1/E' + 1/(kn s): 4 blocks, 3 joints; over the column height H the joints
    add 3/kn of compliance, i.e. s = H/3 (H / number of joints). Lateral faces free, so in
    plane strain the blocks' uniaxial modulus is E' = E/(1 - nu^2) (sigma_zz = nu sigma_yy
    keeps eps_zz = 0)."""
    H, p, kn = 0.1, 1.0e6, 1.0e11
    mesh = stacked(W, H, 4, 2, joint=True, rows=4)
    b = ModelBuilder()
    r = b.add_blocks(mesh, ROCK)
    bot = mesh.bnd_nodes[mesh.bnd_edge == 0].ravel()
    b.fix(bot, "y")
    b.fix(np.array([bot.min()]), "x")
    b.apply_traction(2, (0.0, -p))
    model = b.finalize()
    law = ContactLaw(name="joint", normal_stiffness=kn, shear_stiffness=kn,
                     friction_angle=30.0, cohesion=1e9, tensile_strength=1e9)
    joints = [type("J", (), {"material": "joint", "aperture": 0.0})()] * 3
    c = Contacts.build(model, [(mesh, r.start)], {"joint": law}, joints=joints)
    s = Solver(model)
    st = model.state()
    run(s, st, c, 30000, chunk=5000)
    top = np.unique(mesh.bnd_nodes[mesh.bnd_edge == 2].ravel())
    eps = -(st.node_x[top, 1] - model.node_x0[top, 1]).mean() / H
    e_eff = p / eps
    e_exp = 1.0 / (1.0 / ROCK.plane_modulus + 1.0 / (kn * H / 3))
    # 1%: acceptance; the damped run is converged to < 1e-4 (unbalanced force), and the
    # lateral expansion is uniform (no joint shear), so the discrete answer is exact
    assert e_eff == pytest.approx(e_exp, rel=0.01)
    print(f"jointed column E_eff {e_eff:.6g} expected {e_exp:.6g} "
          f"error {abs(e_eff / e_exp - 1):.2e}")
