"""The calibration never tries a value the scene does not allow: with the linear
softening law a cohesion below T tan(phi) (the law's Coulomb apex) is an input error, so
the bracket stops at it."""

import math

import pytest

from dfem.scene import load_scene
from dfem.studies.calibrate import _lowest_valid, _valid

SOFT = ['materials.flaw.softening="linear"', "materials.flaw.fracture_energy_tension=2.0",
        "materials.flaw.fracture_energy_shear=20.0", 'materials.flaw.normal_stiffness="auto"',
        'materials.flaw.shear_stiffness="auto"']


@pytest.mark.parametrize("T, phi", [(1.1e6, 37.0), (0.5e6, 30.0)])
def test_lowest_cohesion_is_the_apex(T, phi):
    sc = load_scene("examples/ucs.toml", SOFT + [f"materials.flaw.tensile_strength={T}",
                                                 f"materials.flaw.friction_angle={phi}",
                                                 "materials.flaw.cohesion=2.0e6"])
    apex = T * math.tan(math.radians(phi))
    low = _lowest_valid(sc, "materials.flaw.cohesion", 0.1e6, 2.0e6)
    # the bisection stops within 1e-4 of the valid end, above the apex
    assert apex <= low <= apex * (1 + 2e-4)
    assert _valid(sc, "materials.flaw.cohesion", low)
    assert not _valid(sc, "materials.flaw.cohesion", apex * 0.999)


def test_brittle_allows_any_cohesion():
    sc = load_scene("examples/ucs.toml")
    assert _lowest_valid(sc, "materials.flaw.cohesion", 1.0, 1.2e6) == 1.0
