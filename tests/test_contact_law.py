"""The pure contact law (Eqs. 1-5) on hand-computed cases, and parameter validation."""

import math

import numpy as np
import pytest

from dfem.errors import DfemInputError
from dfem.mechanics.contact import (
    FAIL_NONE,
    FAIL_SHEAR,
    FAIL_TENSION,
    MODE_OPEN,
    MODE_SLIP,
    MODE_STICK,
    ContactLaw,
    coulomb_update,
    update,
)

KN, KS = 1.0e10, 5.0e9  # Pa/m
LAW = ContactLaw(normal_stiffness=KN, shear_stiffness=KS, cohesion=1.0e6, friction_angle=30.0,
                 tensile_strength=0.5e6, residual_friction_angle=20.0)
T30, T20 = math.tan(math.radians(30)), math.tan(math.radians(20))
# exact arithmetic of a few flops: compare to 1e-12 relative (round-off only)
REL = 1e-12


def test_normal_is_eq1_compression_positive():
    sn, tau, b, mode, ev, _ = update(-1e-4, 0.0, 0.0, 1, LAW)  # overlap 0.1 mm
    assert sn == pytest.approx(1e6, rel=REL) and tau == 0 and b == 1 and mode == MODE_STICK
    sn, *_ = update(2e-5, 0.0, 0.0, 1, LAW)  # bonded opening below T: tension 0.2 MPa
    assert sn == pytest.approx(-0.2e6, rel=REL)


def test_tension_cutoff_breaks_the_bond():
    # un = 6e-5 -> sn = -0.6 MPa < -T = -0.5 MPa: sigma_n = 0, bond gone, tension failure
    sn, tau, b, mode, ev, diss = update(6e-5, 0.0, 1e5, 1, LAW)
    assert (sn, tau, b, mode, ev) == (0.0, 0.0, 0, MODE_OPEN, FAIL_TENSION)
    # released elastic energy 0.5 (sn^2/kn + tau^2/ks)
    assert diss == pytest.approx(0.5 * (0.6e6**2 / KN + 1e5**2 / KS), rel=REL)
    # failed and open: carries nothing; closed again: compression and friction only
    assert update(1e-6, 1e-6, 0.0, 0, LAW)[:4] == (0.0, 0.0, 0, MODE_OPEN)
    sn, tau, b, mode, ev, _ = update(-1e-4, 1e-3, 0.0, 0, LAW)
    assert sn == pytest.approx(1e6) and tau == pytest.approx(-1e6 * T20, rel=REL)
    assert mode == MODE_SLIP and ev == FAIL_NONE


def test_elastic_shear_eq3_and_peak_eq2():
    sn, tau, b, mode, ev, _ = update(-1e-4, 1e-5, 0.0, 1, LAW)  # d tau = -ks d us
    assert tau == pytest.approx(-5e4, rel=REL) and mode == MODE_STICK and b == 1
    # trial |tau| = 5e9 * 5e-4 = 2.5 MPa > c + sn tan phi = 1 + 0.577 MPa -> shear failure,
    # residual sign follows the trial (Eq. 5 in the node frame), sn tan(phi_r)
    sn, tau, b, mode, ev, diss = update(-1e-4, -5e-4, 0.0, 1, LAW)
    assert ev == FAIL_SHEAR and b == 0 and mode == MODE_SLIP
    assert tau == pytest.approx(1e6 * T20, rel=REL)
    assert diss == pytest.approx(0.5 * (2.5e6**2 - (1e6 * T20) ** 2) / KS, rel=REL)


def test_just_below_peak_sticks():
    peak = 1e6 + 1e6 * T30
    dus = -0.999 * peak / KS
    sn, tau, b, mode, ev, _ = update(-1e-4, dus, 0.0, 1, LAW)
    assert (b, mode, ev) == (1, MODE_STICK, FAIL_NONE)
    assert tau == pytest.approx(0.999 * peak, rel=REL)


def test_unbonded_slip_dissipation_is_friction_work():
    # tau 1e5, trial 1e5 + 5e9*1e-4 = 6e5 > 1e6 tan20 = 3.64e5 -> slip, plastic slip
    # (tau_trial - tau_max)/ks, work tau_max * that
    sn, tau, b, mode, ev, diss = update(-1e-4, -1e-4, 1e5, 0, LAW)
    tm = 1e6 * T20
    assert tau == pytest.approx(tm, rel=REL) and mode == MODE_SLIP
    assert diss == pytest.approx(tm * (6e5 - tm) / KS, rel=REL)


def test_tensile_bond_fails_in_shear_when_tau_max_is_negative():
    law = ContactLaw(normal_stiffness=KN, shear_stiffness=KS, cohesion=0.1e6,
                     friction_angle=30.0, tensile_strength=0.5e6)
    # sn = -0.4 MPa (within T) but c + sn tan phi = 0.1 - 0.23 < 0: shear failure, open
    sn, tau, b, mode, ev, _ = update(4e-5, 0.0, 0.0, 1, law)
    assert (sn, tau, b, mode, ev) == (0.0, 0.0, 0, MODE_OPEN, FAIL_SHEAR)


def test_compiled_equals_python():
    rng = np.random.default_rng(0)
    for _ in range(200):
        args = (rng.normal(0, 1e-4), rng.normal(0, 1e-4), rng.normal(0, 1e6),
                int(rng.integers(0, 2)), *LAW.params())
        assert coulomb_update(*args) == coulomb_update.py_func(*args)


@pytest.mark.parametrize("field,value", [
    ("normal_stiffness", 0.0), ("normal_stiffness", -1e9), ("shear_stiffness", -1.0),
    ("normal_stiffness", "soft"), ("friction_angle", 90.0), ("friction_angle", -1.0),
    ("residual_friction_angle", 95.0), ("cohesion", -1.0), ("tensile_strength", -2.0),
    ("stiffness_factor", 0.0), ("cohesion", float("nan")),
])
def test_out_of_range_parameters_name_material_and_field(field, value):
    with pytest.raises(DfemInputError) as e:
        ContactLaw(name="flaw", **{field: value})
    assert e.value.key == f"materials.flaw.{field}"


def test_auto_stiffness_eq7_and_shear_equals_normal():
    law = ContactLaw(stiffness_factor=2.0)
    kn, ks = law.stiffness(3e12)
    assert kn == 6e12 and ks == 6e12
