"""The strength reduction method against Hoek & Bray's planar limit equilibrium.

A stiff block on one persistent daylighting joint (no flaws), gravity; the SRM factor of
safety (bisection to 1 %: the bracket's half width is at most 0.5 % of F) against
F = (c A + W cos psi tan phi) / (W sin psi), three (c, phi, psi) and the case with a dry
tension crack at the crest.
"""

import math

import pytest

from dfem.geometry.slope import planar_block, polygon_area
from dfem.labtests.limit_equilibrium import crack_depth_at, planar_factor_of_safety
from dfem.labtests.planar_check import planar_check

#: acceptance: the SRM within 3 % of limit equilibrium. The bisection contributes at most
#: 0.5 % (half its 1 % bracket); the rest is what the model adds to the rigid-block limit
#: (the elastic blocks' deformation, the contact discretisation along the joint)
LE_TOL = 0.03


@pytest.mark.parametrize("cohesion, phi, dip", [
    (0.0, 40.0, 35.0),    # frictional only: F = tan(phi) / tan(psi) = 1.198
    (20e3, 30.0, 35.0),   # cohesion and friction
    (40e3, 25.0, 45.0),   # a steeper plane, more cohesion
])
def test_srm_planar_sliding_matches_hoek_bray(cohesion, phi, dip):
    res = planar_check(cohesion=cohesion, friction_angle=phi, dip=dip)
    F, le = res["factor_of_safety"], res["limit_equilibrium"]
    print(f"planar c={cohesion:g} phi={phi:g} psi={dip:g}: F_SRM {F:.4f} +- "
          f"{res['factor_of_safety_tolerance']:.4f}, LE {le:.4f}, error {F / le - 1:+.2%}, "
          f"{len(res['trials'])} trials, {res['zones']} zones")
    assert res["elastic_settled"]
    assert res["srm_converged"]
    # the bisection's stated tolerance is met: half the bracket <= 0.5 % of F
    assert res["factor_of_safety_tolerance"] <= 0.5 * res["srm_tolerance"] * res["stable_factor"]
    assert F == pytest.approx(le, rel=LE_TOL)
    # the limit lies inside the bracket (one stable and one failed trial around it)
    assert res["stable_factor"] < le * (1 + LE_TOL) and res["failed_factor"] > le * (1 - LE_TOL)


def test_srm_planar_sliding_with_tension_crack_matches_hoek_bray():
    res = planar_check(cohesion=20e3, friction_angle=30.0, dip=35.0, crack=0.5)
    F, le = res["factor_of_safety"], res["limit_equilibrium"]
    z = res["geometry"]["crack_depth"]
    print(f"planar with crack z={z:.3f} m: F_SRM {F:.4f} +- "
          f"{res['factor_of_safety_tolerance']:.4f}, LE {le:.4f}, error {F / le - 1:+.2%}")
    assert z > 0
    assert res["srm_converged"]
    assert F == pytest.approx(le, rel=LE_TOL)
    # the crack matters: without it the same joint gives a higher F (1.553 against 1.425)
    no_crack = planar_factor_of_safety(height=8.0, face_angle=60.0, dip=35.0, cohesion=20e3,
                                       friction_angle=30.0, unit_weight=2500 * 9.81)["F"]
    assert le < no_crack - 0.1


@pytest.mark.parametrize("crack_x", [None, 6.0, 9.0])
def test_hoek_bray_weight_is_the_block_area(crack_x):
    """The closed form's W and A against the block polygon (the toe at the daylight
    point): the formula itself, checked by geometry."""
    H, beta, psi, gamma = 8.0, 60.0, 35.0, 25e3
    z = 0.0 if crack_x is None else crack_depth_at(H, psi, crack_x)
    le = planar_factor_of_safety(height=H, face_angle=beta, dip=psi, cohesion=1.0,
                                 friction_angle=0.0, unit_weight=gamma, crack_depth=z)
    block = planar_block(H, beta, psi, crack_x)
    # 1e-12: both are exact; only round-off differs
    assert le["W"] == pytest.approx(gamma * polygon_area(block), rel=1e-12)
    base = block[1] - block[0]
    assert le["A"] == pytest.approx(math.hypot(*base), rel=1e-12)
