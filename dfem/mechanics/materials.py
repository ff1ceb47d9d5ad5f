"""Linear elastic isotropic block material: validation and 2D constants.

All quantities are per unit thickness (plane analysis). Plane strain (default) and plane
stress use the same constitutive form ``s = lam2 tr(e) I + 2 mu e`` with

* plane strain: ``lam2 = E nu / ((1 + nu)(1 - 2 nu))``, ``mu = E / (2 (1 + nu))``;
* plane stress: ``lam2 = E nu / (1 - nu^2)``, ``mu = E / (2 (1 + nu))``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from dfem.errors import require

PLANES = ("strain", "stress")


@dataclass(frozen=True)
class ElasticMaterial:
    """Isotropic linear elastic material.

    Parameters
    ----------
    young_modulus : float [Pa], > 0
    poisson_ratio : float [-], in (-1, 0.5)
    density : float [kg/m^3], > 0
    plane : {"strain", "stress"}
    name : str
        Used in error messages (``materials.<name>.<field>``).
    """

    young_modulus: float
    poisson_ratio: float
    density: float
    plane: str = "strain"
    name: str = "rock"

    def __post_init__(self):
        key = f"materials.{self.name}"
        e, nu, rho = self.young_modulus, self.poisson_ratio, self.density
        require(_finite(e) and e > 0, f"{key}.young_modulus", e, "must be a number > 0 [Pa]")
        require(
            _finite(nu) and -1.0 < nu < 0.5, f"{key}.poisson_ratio", nu, "must lie in (-1, 0.5)"
        )
        require(_finite(rho) and rho > 0, f"{key}.density", rho, "must be a number > 0 [kg/m^3]")
        require(self.plane in PLANES, f"{key}.plane", self.plane, f"one of {PLANES}")

    @property
    def shear_modulus(self) -> float:
        """mu = E / (2 (1 + nu)) [Pa]."""
        return self.young_modulus / (2.0 * (1.0 + self.poisson_ratio))

    @property
    def lame_2d(self) -> tuple[float, float]:
        """(lam2, mu) [Pa] of the plane law ``s = lam2 tr(e) I + 2 mu e``."""
        e, nu = self.young_modulus, self.poisson_ratio
        mu = self.shear_modulus
        if self.plane == "strain":
            lam = e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu))
        else:
            lam = e * nu / (1.0 - nu * nu)
        return lam, mu

    @property
    def plane_modulus(self) -> float:
        """Uniaxial-stress modulus in the plane, lateral strain free [Pa].

        Plane strain: ``E / (1 - nu^2)``; plane stress: ``E``.
        """
        if self.plane == "strain":
            return self.young_modulus / (1.0 - self.poisson_ratio**2)
        return self.young_modulus

    @property
    def constrained_modulus(self) -> float:
        """lam2 + 2 mu [Pa]: stiffness in uniaxial strain (the P-wave modulus in plane strain)."""
        lam, mu = self.lame_2d
        return lam + 2.0 * mu

    @property
    def p_wave_speed(self) -> float:
        """sqrt((lam2 + 2 mu) / rho) [m/s]; plane strain: sqrt(E(1-nu)/(rho(1+nu)(1-2nu)))."""
        return math.sqrt(self.constrained_modulus / self.density)


def _finite(v) -> bool:
    try:
        return math.isfinite(float(v))
    except (TypeError, ValueError):
        return False
