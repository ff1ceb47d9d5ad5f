"""The linear softening contact law: fracture energies, peaks, unloading, mixed mode, input
checks, and one interface through the explicit solver.

The scalar law (:func:`dfem.mechanics.kernels.softening.softening_update`, through its ``py_func``)
is driven along prescribed displacement paths as the kernel drives it: bonded contacts
through the softening law, failed ones through :func:`coulomb_update` unbonded. The energy
dissipated is measured from the path alone, as the work put in (trapezoid rule on the
stresses before and after each step) minus the elastic energy stored at the end, and
compared with the fracture energy; the law's own booked dissipation must agree with it.
"""

import math

import numpy as np
import pytest
from contact_fixtures import ROCK, block_force, run, stacked
from hypothesis import given, settings
from hypothesis import strategies as st

from dfem.errors import DfemInputError
from dfem.io.fields import contact_arrays
from dfem.mechanics.builder import ModelBuilder
from dfem.mechanics.contact import FAIL_SHEAR, FAIL_TENSION, MODE_OPEN, ContactLaw, Contacts
from dfem.mechanics.contact.laws import coulomb_update
from dfem.mechanics.kernels import contacts as kc
from dfem.mechanics.kernels.softening import softening_update
from dfem.mechanics.solver import Solver
from dfem.scene import scene_from_dict

SOFT = softening_update.py_func
COUL = coulomb_update.py_func

#: parameter sets (kn, ks [Pa/m], c [Pa], phi [deg], T [Pa], G_I, G_II [J/m^2]): three
#: stiffnesses (1e10 to 4e12 Pa/m), strengths (0.5 to 3 MPa) and fracture energies
#: (2 to 300 J/m^2, 2.7 to 14 times the elastic energy at the peak)
SETS = [
    (1.0e10, 5.0e9, 1.0e6, 30.0, 0.5e6, 40.0, 300.0),
    (4.0e12, 2.0e12, 1.2e6, 37.0, 1.1e6, 2.0, 5.0),
    (2.0e11, 2.0e11, 3.0e6, 45.0, 2.0e6, 100.0, 60.0),
]
#: steps along a path to failure: the trapezoid rule's error on the work is of the order
#: of one step's share, 1 / N = 2.5e-4 of G, well inside the 1 % acceptance
N = 4000
#: the acceptance tolerance of the task (energies and peaks within 1 %)
TOL = 0.01


def _law(kn, ks, c, phi, ten, g1, g2, phir=None):
    return ContactLaw(normal_stiffness=kn, shear_stiffness=ks, cohesion=c, friction_angle=phi,
                      tensile_strength=ten, residual_friction_angle=phir, softening="linear",
                      fracture_energy_tension=g1, fracture_energy_shear=g2)


def _args(law):
    kn, ks, c, tp, ten, tr = law.params()
    return kn, ks, c, tp, ten, tr, *law.fracture_energies()


def drive(un, us, law):
    """Drive one contact along the gaps ``un`` and shear displacements ``us`` (arrays, from
    the unloaded state un[0] = us[0] = 0 or a closed start); returns a dict of arrays per
    point of the path (sn, tau, bonded, D, diss, event) and the sums."""
    kn, ks, c, tp, ten, tr, g1, g2 = _args(law)
    tau, bonded, dmg, upn, dn = 0.0, 1, 0.0, 0.0, 0.0
    out = {k: [] for k in ("sn", "tau", "bonded", "D", "diss", "event")}
    sn0 = -kn * un[0]
    for k in range(len(un)):
        dus = us[k] - us[k - 1] if k else us[0]
        if bonded:
            sn, tau, bonded, _m, ev, d, dmg, upn, dn = SOFT(un[k], dus, tau, dmg, upn, dn, kn,
                                                            ks, c, tp, ten, tr, g1, g2)
        else:
            sn, tau, bonded, _m, ev, d = COUL(un[k], dus, tau, 0, kn, ks, c, tp, ten, tr)
        for name, v in zip(out, (sn, tau, bonded, dmg, d, ev), strict=True):
            out[name].append(v)
    r = {k: np.array(v) for k, v in out.items()}
    # work put in by the prescribed path: the traction on the contact is -sn (normal) and
    # -tau (shear) along the displacements un, us
    sn = np.concatenate([[sn0], r["sn"]])
    tau = np.concatenate([[0.0], r["tau"]])
    dun = np.diff(np.concatenate([[un[0]], un]))
    dus = np.diff(np.concatenate([[0.0], us]))
    r["work"] = float(np.sum(-0.5 * (sn[1:] + sn[:-1]) * dun - 0.5 * (tau[1:] + tau[:-1]) * dus))
    r["stored"] = 0.5 * (sn[-1] ** 2 / kn + tau[-1] ** 2 / ks) - 0.5 * sn0**2 / kn
    r["dissipated"] = r["work"] - r["stored"]
    return r


def _ramp(a, b, n=N):
    return np.linspace(a, b, n + 1)[1:]


@pytest.mark.parametrize("p", SETS)
def test_pure_tension_dissipates_G_I_and_peaks_at_T(p):
    kn, ks, c, phi, ten, g1, g2 = p
    law = _law(*p)
    dnf = 2 * g1 / ten  # opening at failure
    un = _ramp(0.0, 1.2 * dnf)
    r = drive(un, np.zeros_like(un), law)
    fail = np.flatnonzero(r["event"])
    assert len(fail) == 1 and r["event"][fail[0]] == FAIL_TENSION
    # the bond fails where the softening line reaches zero stress, at dnf (one step)
    assert un[fail[0]] == pytest.approx(dnf, abs=1.5 * un[0])
    print(f"tension kn={kn:.1e}: dissipated/G_I - 1 = {r['dissipated'] / g1 - 1:.2e}, "
          f"booked {r['diss'].sum() / g1 - 1:.2e}, peak/T - 1 = {-r['sn'].min() / ten - 1:.2e}")
    assert r["dissipated"] == pytest.approx(g1, rel=TOL)
    assert r["diss"].sum() == pytest.approx(g1, rel=TOL)
    # peak: T, sampled every 1.2 dnf / N (0.02-0.1 % of T / kn here)
    assert -r["sn"].min() == pytest.approx(ten, rel=TOL)
    assert -r["sn"].min() <= ten * (1 + 1e-12)  # never above T (round-off only)
    # linear softening in the opening: halfway along the branch, half the strength
    mid = np.argmin(np.abs(un - 0.5 * (ten / kn + dnf)))
    assert -r["sn"][mid] == pytest.approx(0.5 * ten, rel=0.01)  # 1 %: a step of the path
    assert r["D"][-1] == 1.0 and r["bonded"][-1] == 0


@pytest.mark.parametrize("p", SETS)
@pytest.mark.parametrize("sn_frac", [0.0, 1.0])
def test_pure_shear_dissipates_G_II_plus_friction(p, sn_frac):
    """At zero and at a compressive normal stress (sn = c): the cohesive part of the work,
    the dissipated energy minus the friction work sn tan(phi) x inelastic slip, is G_II.
    The residual friction angle is the peak one, so after failure the contact slides on at
    the same friction (no stress drop to book) and the inelastic slip at the end of the
    path, us + tau / ks, is all slip at that friction."""
    kn, ks, c, phi, ten, g1, g2 = p
    law = _law(*p, phir=phi)
    sn = sn_frac * c
    tp = math.tan(math.radians(phi))
    peak = c + sn * tp
    usf = peak / ks + 2 * g2 / c  # slip at failure
    us = _ramp(0.0, 1.3 * usf)
    r = drive(np.full_like(us, -sn / kn), us, law)
    fail = np.flatnonzero(r["event"])
    assert len(fail) == 1 and r["event"][fail[0]] == FAIL_SHEAR
    # at failure the inelastic slip is 2 G_II / c and tau = sn tan(phi)
    assert us[fail[0]] == pytest.approx(2 * g2 / c + sn * tp / ks, abs=1.5 * us[0])
    slip = us[-1] + r["tau"][-1] / ks  # tau = -ks (us - inelastic slip)
    cohesive = r["dissipated"] - sn * tp * slip
    print(f"shear kn={kn:.1e} sn={sn:.3g}: cohesive/G_II - 1 = {cohesive / g2 - 1:.2e}, "
          f"peak - 1 = {-r['tau'].min() / peak - 1:.2e}")
    assert cohesive == pytest.approx(g2, rel=TOL)
    assert r["diss"].sum() == pytest.approx(r["dissipated"], rel=TOL)
    assert -r["tau"].min() == pytest.approx(peak, rel=TOL)  # c + sn tan(phi)
    assert -r["tau"].min() <= peak * (1 + 1e-12)
    assert np.allclose(r["sn"], sn, rtol=1e-12, atol=1e-9 * c)
    # residual friction afterwards
    assert -r["tau"][-1] == pytest.approx(sn * tp, rel=1e-9, abs=1e-9 * c)


def _mixed_path(law, alpha, beta, n=N):
    """A proportional opening + slip path un = alpha lam, us = beta lam (both > 0) to past
    failure: at 1.5 (dnf + T / kn) / alpha the inelastic opening alone exceeds dnf."""
    kn, ks, c, tp, ten, tr, g1, g2 = _args(law)
    lam = _ramp(0.0, 1.5 * min((2 * g1 / ten + ten / kn) / alpha,
                               (2 * g2 / c + c / ks) / beta), n)
    return alpha * lam, beta * lam


def _mode_works(r, un, us, law):
    """(W_I, W_II, friction) measured from the path while bonded: the work of the tension
    on the inelastic opening un - t / kn and of the shear stress less sn tan(phi) on the
    inelastic slip us + tau / ks (midpoint stresses), up to and including the failure
    step."""
    kn, ks, c, tp, *_ = _args(law)
    t = np.concatenate([[0.0], -r["sn"]])
    tau = np.concatenate([[0.0], r["tau"]])
    sn = np.concatenate([[0.0], r["sn"]])
    u = np.concatenate([[0.0], un])
    s = np.concatenate([[0.0], us])
    upn = np.where(t > 0, u - t / kn, u)
    usp = s + tau / ks
    k = np.flatnonzero(r["bonded"] == 0)[0] + 1  # through the failure step
    tm = 0.5 * (t[1:k + 1] + t[:k])
    am = 0.5 * (np.abs(tau[1:k + 1]) + np.abs(tau[:k]))
    sm = 0.5 * (sn[1:k + 1] + sn[:k])
    dup = np.diff(upn[:k + 1])
    dsp = np.abs(np.diff(usp[:k + 1]))
    fric = float(np.sum(sm * tp * dsp))
    return float(np.sum(tm * dup)), float(np.sum(am * dsp)) - fric, fric


def test_mixed_mode_frictionless_energy_is_the_rule_s_prediction():
    """tan(phi) = 0, both modes reach their peaks together (alpha / beta = (T / kn) /
    (c / ks)): then dD / dlam is constant, the opening's share rho of D too, and the energy
    to failure is rho G_I + (1 - rho) G_II, with (from dD = dupn / dnf + dusp / dsf and
    dun = dupn - (T / kn) dD, dus = dusp - (c / ks) dD)
    rho = (alpha + (T / kn) D') / (dnf D'),  D' = (alpha / dnf + beta / dsf) /
    (1 - T / (kn dnf) - c / (ks dsf))."""
    for kn, ks, c, ten, g1, g2 in ((1e10, 5e9, 1e6, 0.5e6, 40.0, 300.0),
                                   (2e11, 1e11, 3e6, 2e6, 100.0, 180.0)):
        law = _law(kn, ks, c, 0.0, ten, g1, g2)
        beta = 1.0
        alpha = (ten / kn) / (c / ks)
        dnf, dsf = 2 * g1 / ten, 2 * g2 / c
        dprime = (alpha / dnf + beta / dsf) / (1 - ten / (kn * dnf) - c / (ks * dsf))
        rho = (alpha + ten / kn * dprime) / (dnf * dprime)
        pred = rho * g1 + (1 - rho) * g2
        un, us = _mixed_path(law, alpha, beta)
        r = drive(un, us, law)
        w1, w2, _ = _mode_works(r, un, us, law)
        print(f"mixed frictionless kn={kn:.0e}: rho {rho:.4f}, dissipated/pred - 1 = "
              f"{r['dissipated'] / pred - 1:.2e}, W_I/G_I + W_II/G_II = {w1 / g1 + w2 / g2:.5f}")
        assert 0.05 < rho < 0.95  # a real mix of the two modes
        assert r["dissipated"] == pytest.approx(pred, rel=TOL)
        assert r["diss"].sum() == pytest.approx(pred, rel=TOL)
        assert w1 / g1 + w2 / g2 == pytest.approx(1.0, rel=TOL)
        assert np.flatnonzero(r["event"]).size == 1


@settings(max_examples=25, deadline=None)
@given(p=st.sampled_from(SETS), frac=st.floats(0.05, 0.95),
       kfac=st.floats(2.0, 10.0))
def test_mixed_mode_energy_interaction_criterion(p, frac, kfac):
    """Any proportional opening + slip path with friction: at failure W_I / G_I + W_II /
    G_II = 1 (the linear energy-interaction criterion), W_I, W_II measured from the path;
    the dissipated energy is W_I + W_II plus the friction work (negative in tension: the
    Coulomb limit c (1 - D) + sn tan(phi) is lower there); the law books that."""
    kn, ks, c, phi, ten, g1, g2 = p
    g1 = kfac * ten**2 / (2 * kn)  # G_I from 2 to 10 times the peak elastic energy
    g2 = (12.0 - kfac) * c**2 / (2 * ks)
    law = _law(kn, ks, c, phi, ten, g1, g2)
    alpha = frac * ten / kn
    beta = (1 - frac) * c / ks
    un, us = _mixed_path(law, alpha, beta)
    r = drive(un, us, law)
    w1, w2, fric = _mode_works(r, un, us, law)
    assert np.flatnonzero(r["event"]).size == 1
    assert w1 / g1 + w2 / g2 == pytest.approx(1.0, rel=TOL)
    assert r["dissipated"] == pytest.approx(w1 + w2 + fric, rel=TOL)
    assert r["diss"].sum() == pytest.approx(r["dissipated"], rel=TOL)


def test_tension_unloading_is_elastic_then_slack_then_contact():
    """Hand-computed: T = 0.5 MPa, kn = 1e10 Pa/m, G_I = 40 J/m^2 -> dnf = 160 um. Load to
    D = 1/2 (inelastic opening 80 um, t = T/2 at un = 80 um + 25 um); unload with slope kn
    to zero at un = 80 um, slack down to un = 0, contact below; reload elastically to T/2 at
    the same point, then further along the same softening line."""
    kn, ks, c, phi, ten, g1, g2 = SETS[0]
    args = _args(_law(*SETS[0]))
    dnf = 2 * g1 / ten
    u1 = 0.5 * dnf + 0.5 * ten / kn
    hist = (0.0, 0.0, 0.0)
    for u in np.linspace(0, u1, 801)[1:]:
        sn, tau, b, m, ev, d, *hist = SOFT(u, 0.0, 0.0, *hist, *args)
    assert hist[0] == pytest.approx(0.5, rel=1e-9) and hist[1] == pytest.approx(0.5 * dnf)
    assert sn == pytest.approx(-0.5 * ten, rel=1e-9)
    cases = [(u1 - 0.2 * ten / kn, -0.3 * ten), (0.5 * dnf, 0.0), (0.25 * dnf, 0.0),
             (0.0, 0.0), (-1e-6, kn * 1e-6), (u1 - 1e-12 * dnf, -0.5 * ten)]
    for u, expect in cases:
        sn, tau, b, m, ev, d, *h = SOFT(u, 0.0, 0.0, *hist, *args)
        assert sn == pytest.approx(expect, rel=1e-9, abs=1e-9 * ten)
        assert h == hist and d == 0.0 and b == 1  # no new damage, nothing dissipated
    # past u1 the softening line continues: at 3/4 of the way, T/4 and D = 3/4
    u2 = 0.75 * dnf + 0.25 * ten / kn
    sn, tau, b, m, ev, d, *h = SOFT(u2, 0.0, 0.0, *hist, *args)
    assert sn == pytest.approx(-0.25 * ten, rel=1e-9) and h[0] == pytest.approx(0.75)
    # the strength work of D from 1/2 to 3/4: G_I ((1/2)^2 - (1/4)^2)
    assert d == pytest.approx(g1 * (0.25 - 0.0625), rel=1e-9)


def test_shear_unloading_is_elastic_and_reverse_slip_softens_further():
    """Hand-computed at sn = 1 MPa: slip to D = 0.4; reversing, tau changes by ks per unit
    slip (no damage) until -(c (1 - D) + sn tan(phi)); reverse slip then adds to D."""
    kn, ks, c, phi, ten, g1, g2 = SETS[0]
    args = _args(_law(*SETS[0]))
    tp = math.tan(math.radians(phi))
    sn = 1e6
    un = -sn / kn
    dsf = 2 * g2 / c
    # forward: elastic to the peak, then 0.4 dsf of inelastic slip
    us1 = (c + sn * tp) / ks + 0.4 * dsf - 0.4 * c / ks
    tau, hist = 0.0, (0.0, 0.0, 0.0)
    for dus in np.diff(np.linspace(0, us1, 1001)):
        s, tau, b, m, ev, d, *hist = SOFT(un, dus, tau, *hist, *args)
    assert hist[0] == pytest.approx(0.4, rel=1e-9)
    lim = c * 0.6 + sn * tp
    assert tau == pytest.approx(-lim, rel=1e-9)
    # back by 1.5 lim / ks: elastic, tau = -lim + 1.5 lim = +0.5 lim, D unchanged
    s, t2, b, m, ev, d, *h = SOFT(un, -1.5 * lim / ks, tau, *hist, *args)
    assert t2 == pytest.approx(0.5 * lim, rel=1e-9) and h == hist and d == 0.0
    # back by 2.5 lim / ks: trial +1.5 lim, yields in reverse; D grows by b, with
    # 1.5 lim - ks b dsf = c (0.6 - b) + sn tan(phi) -> b = 0.5 lim / (ks dsf - c)
    s, t3, b, m, ev, d, *h = SOFT(un, -2.5 * lim / ks, tau, *hist, *args)
    bb = 0.5 * lim / (ks * dsf - c)
    assert h[0] == pytest.approx(0.4 + bb, rel=1e-9)
    assert t3 == pytest.approx(c * (0.6 - bb) + sn * tp, rel=1e-9)


def test_brittle_is_the_coulomb_law_and_the_kernel_flag():
    """softening = "brittle" (the default) gives G = 0 in the contact buffers: the kernel
    takes the Coulomb law for those contacts, whose compiled form equals its py_func."""
    law = ContactLaw(normal_stiffness=1e10, shear_stiffness=5e9, cohesion=1e6,
                     friction_angle=30.0, tensile_strength=0.5e6)
    assert law.fracture_energies() == (0.0, 0.0) and not law.softens
    rng = np.random.default_rng(3)
    for _ in range(200):
        a = (rng.normal(0, 1e-4), rng.normal(0, 1e-4), rng.normal(0, 1e6), 1, *law.params())
        assert coulomb_update(*a) == COUL(*a)
    soft = _law(*SETS[0])
    for _ in range(200):
        a = (rng.normal(0, 5e-5), rng.normal(0, 5e-5), rng.normal(0, 5e5), rng.uniform(0, 0.99),
             rng.uniform(0, 1e-5), 0.0, *_args(soft))
        a = a[:5] + (rng.uniform(0, a[3]),) + a[6:]
        assert softening_update(*a) == SOFT(*a)


def test_before_the_peak_softening_equals_brittle():
    """Below the peak both laws are the same elastic law, to the bit."""
    law = _law(*SETS[0])
    brittle = ContactLaw(**{**law.__dict__, "softening": "brittle",
                            "fracture_energy_tension": None, "fracture_energy_shear": None})
    rng = np.random.default_rng(5)
    for _ in range(200):
        un = rng.uniform(-1e-4, 0.9 * 0.5e6 / 1e10)
        dus, tau = rng.normal(0, 1e-6), rng.normal(0, 1e5)
        s = SOFT(un, dus, tau, 0.0, 0.0, 0.0, *_args(law))
        b = COUL(un, dus, tau, 1, *brittle.params())
        if s[3] == 0:  # both elastic
            assert s[:5] == b[:5] and s[5] == 0.0


# ------------------------------------------------------------------ input checks
def _scene(**flaw):
    base = {"cohesion": 1.2e6, "friction_angle": 37.0, "tensile_strength": 1.1e6}
    return {"materials": {"rock": {"young_modulus": 1e10, "poisson_ratio": 0.2,
                                   "density": 2500.0}, "flaw": {**base, **flaw}}}


@pytest.mark.parametrize("flaw,key", [
    ({"softening": "linear", "fracture_energy_shear": 10.0}, "fracture_energy_tension"),
    ({"softening": "linear", "fracture_energy_tension": 10.0}, "fracture_energy_shear"),
    ({"softening": "linear", "fracture_energy_tension": 0.0, "fracture_energy_shear": 1.0},
     "fracture_energy_tension"),
    ({"fracture_energy_tension": 10.0}, "fracture_energy_tension"),  # brittle: not used
    ({"softening": "cubic"}, "softening"),
    ({"softening": "linear", "fracture_energy_tension": 10.0, "fracture_energy_shear": 10.0,
      "tensile_strength": 2.0e6}, "tensile_strength"),  # beyond the apex c / tan(phi)
    ({"softening": "linear", "fracture_energy_tension": 10.0, "fracture_energy_shear": 10.0,
      "cohesion": 0.0, "tensile_strength": 0.0}, "tensile_strength"),
    # kn given: G_I = 0.05 < T^2 / (2 kn) = 0.0605 J/m^2
    ({"softening": "linear", "fracture_energy_tension": 0.05, "fracture_energy_shear": 10.0,
      "normal_stiffness": 1e13}, "fracture_energy_tension"),
])
def test_bad_softening_keys_name_the_key(flaw, key):
    with pytest.raises(DfemInputError) as e:
        s = scene_from_dict(_scene(**flaw))
        ContactLaw.from_scene(s.flaw, "flaw")
    assert e.value.key == f"materials.flaw.{key}"
    print(e.value)


def test_scene_keys_reach_the_law():
    # the default flaw stiffness 4e10 / 2e10 Pa/m: G_I > 15.1, G_II > 36 J/m^2
    s = scene_from_dict(_scene(softening="linear", fracture_energy_tension=20.0,
                               fracture_energy_shear=50.0))
    law = ContactLaw.from_scene(s.flaw, "flaw")
    assert law.softens and law.fracture_energies() == (20.0, 50.0)
    assert scene_from_dict(_scene()).flaw.softening == "brittle"


# ------------------------------------------------------------------ through the solver
W = 0.1  # interface length [m]
KLAW = dict(normal_stiffness=1.0e10, shear_stiffness=0.5e10, cohesion=0.5e6,
            friction_angle=35.0, tensile_strength=0.3e6, residual_friction_angle=35.0)
V = 0.01  # m/s, prescribed velocity of the upper block


def _two_blocks(law, *, vx=None, vy=None, normal_stress=0.0):
    mesh = stacked(W, 0.1, 4, 2, joint=True)
    b = ModelBuilder()
    r = b.add_blocks(mesh, ROCK)
    nb = np.asarray(mesh.node_block())
    lower, upper = np.flatnonzero(nb == 0), np.flatnonzero(nb == 1)
    b.fix(lower, "xy")
    if vx is not None:
        b.set_velocity(upper, x=vx)
    if vy is not None:
        b.set_velocity(upper, y=vy)
    if normal_stress:
        b.apply_traction(2, (0.0, -normal_stress))
    model = b.finalize()
    joints = [type("J", (), {"material": "joint", "aperture": 0.0})()]
    c = Contacts.build(model, [(mesh, r.start)], {"joint": law}, joints=joints)
    return model, c, Solver(model)


@pytest.mark.parametrize("gfac", [3.0, 8.0])
def test_kernel_interface_in_tension_dissipates_G_I(gfac):
    # G_I = 3 and 8 x the peak elastic energy: 13.5 and 36 J/m^2
    g1 = gfac * KLAW["tensile_strength"] ** 2 / (2 * KLAW["normal_stiffness"])
    law = ContactLaw(name="joint", softening="linear", fracture_energy_tension=g1,
                     fracture_energy_shear=100.0, **KLAW)
    model, c, s = _two_blocks(law, vy=V)
    assert np.all(c.cp[: c.count, kc.CP_GI] == g1)
    st_ = model.state()
    steps = int(1.8 * 2 * g1 / KLAW["tensile_strength"] / (V * s.dt))  # past failure
    rows = np.array(run(s, st_, c, steps, chunk=2,
                        probe=lambda st: (st.time * V, block_force(c, 1)[1] / W,
                                          c.damage.mean(),
                                          contact_arrays(c, st.node_x).damage.mean())))
    un, sn, dmg = rows[:, 0], rows[:, 1], rows[:, 2]
    assert np.all(np.diff(dmg) >= 0) and dmg[0] == 0 and dmg[-1] == 1  # irreversible
    np.testing.assert_array_equal(rows[:, 3], dmg)  # the VTU field is the state's D
    ten = KLAW["tensile_strength"]
    work = float(np.sum(-0.5 * (sn[1:] + sn[:-1]) * np.diff(un)) - 0.5 * sn[0] * un[0])
    print(f"kernel tension G_I {g1:.3g}: peak/T - 1 {-sn.min() / ten - 1:.2e}, booked/G_I - 1 "
          f"{c.friction_work / W / g1 - 1:.2e}, work/G_I - 1 {work / g1 - 1:.2e}")
    # 1 %: acceptance; the sample every 2 steps (2e-7 m of a 9e-5 m branch) and the one-step
    # lag of the force sample are well below it
    assert -sn.min() == pytest.approx(ten, rel=TOL)
    assert c.friction_work / W == pytest.approx(g1, rel=TOL)
    assert work == pytest.approx(g1, rel=TOL)
    # at half the branch, half the strength (linear softening through the kernel)
    dnf = 2 * g1 / ten
    mid = np.argmin(np.abs(un - 0.5 * (ten / 1e10 + dnf)))
    assert -sn[mid] == pytest.approx(0.5 * ten, rel=0.02)  # 2 %: a 2-step sample, 1-step lag
    assert dmg[mid] == pytest.approx(0.5, rel=0.02)  # D = (u - T / kn) / (dnf - T / kn)
    assert np.all(c.fail == FAIL_TENSION) and np.all(c.mode == MODE_OPEN)
    assert c.crack_counts() == {"tension": c.count, "shear": 0}
    assert np.all(c.damage == 1.0)


def test_kernel_interface_in_shear_dissipates_G_II_plus_friction():
    sn = 1.0e6
    ks = KLAW["shear_stiffness"]
    coh = KLAW["cohesion"]
    g2 = 2 * coh**2 / (2 * ks)  # 50 J/m^2
    law = ContactLaw(name="joint", softening="linear", fracture_energy_tension=50.0,
                     fracture_energy_shear=g2, **KLAW)
    model, c, s = _two_blocks(law, vx=V, normal_stress=sn)
    st_ = model.state()
    # past failure (at 2 G_II / c of inelastic slip plus the elastic sn tan(phi) / ks,
    # 340 um) by 1.3 x, 440 um: the upper block's end nodes then still face the lower
    # block (at 0.5 mm they run off its corner, open, and their elastic energy leaves the
    # books)
    steps = int(1.3 * (sn * 0.7 / ks + 2 * g2 / coh) / (V * s.dt))
    rows = np.array(run(s, st_, c, steps, chunk=5,
                        probe=lambda st: (st.time * V, -block_force(c, 1)[0] / W,
                                          block_force(c, 1)[1] / W)))
    us, tau, snm = rows[:, 0], rows[:, 1], rows[:, 2]
    tp = math.tan(math.radians(KLAW["friction_angle"]))
    peak = coh + sn * tp
    usp = us - tau / ks  # the inelastic slip (tau positive on the upper block here)
    fric = float(np.sum(0.5 * (snm[1:] + snm[:-1]) * tp * np.diff(usp)))
    cohesive = c.friction_work / W - fric
    print(f"kernel shear: peak - 1 {tau.max() / peak - 1:.2e}, cohesive/G_II - 1 "
          f"{cohesive / g2 - 1:.2e}")
    # 1 %: acceptance (the sample every 5 steps = 5e-7 m of a 2e-4 m branch, 0.25 %)
    assert tau.max() == pytest.approx(peak, rel=TOL)
    assert cohesive == pytest.approx(g2, rel=TOL)
    assert c.crack_counts()["shear"] == c.count and c.crack_counts()["tension"] == 0
    assert tau[-len(tau) // 10:].mean() == pytest.approx(sn * tp, rel=TOL)  # residual
