"""The contact law: Coulomb slip with tension cutoff (seed paper, Eqs. 1-5), per contact point.

Sign conventions (as the paper): the normal stress ``sn`` is positive in compression; the
normal displacement ``un`` [m] is the effective gap (positive = open), so Eq. (1),
``d sn = -kn d un``, integrates from the stress-free reference ``un = 0`` to
``sn = -kn un`` (kn is constant, so the incremental and the total forms are identical and
the total form cannot drift). The shear stress ``tau`` [Pa] is the stress the opposite block
exerts on the contact node along the contact tangent; Eq. (3) is ``d tau = -ks d us`` with
``d us`` the node's shear displacement increment relative to the opposite edge, so at slip
``tau = -sign(d us) tau_max`` in this frame: the paper's Eq. (5) with the stress counted on
the other side.

States: ``bonded`` contacts (intact flaws, joints with strength) take tension down to -T and
the Coulomb limit ``c + sn tan(phi)`` (Eq. 2). A bond breaks in tension when ``sn < -T``
(then ``sn = 0``) or in shear when ``|tau| >= tau_max`` (Eq. 4); afterwards ``c = T = 0``
and the residual friction ``phi_r`` applies for as long as the blocks touch: an open
(``un >= 0``) unbonded contact carries nothing, a closed one carries ``sn = -kn un`` and
``|tau| <= sn tan(phi_r)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from dfem.errors import require

# the modes, failure codes and the law's step live with the kernels that inline it;
# re-exported here, beside the law's parameters
from dfem.mechanics.kernels.coulomb import (  # noqa: F401
    FAIL_NAMES,
    FAIL_NONE,
    FAIL_SHEAR,
    FAIL_TENSION,
    MODE_NAMES,
    MODE_OPEN,
    MODE_SLIP,
    MODE_STICK,
    coulomb_update,
)
from dfem.scene.softening_keys import check_softening, check_softening_stiffness


def update(un, dus, tau, bonded, law: ContactLaw):
    """Python-callable form of :func:`coulomb_update` with the parameters of ``law``.

    Returns ``(sn [Pa], tau [Pa], bonded, mode, event, diss [J/m^2])`` as Python scalars.
    """
    r = coulomb_update.py_func(float(un), float(dus), float(tau), int(bonded), *law.params())
    return float(r[0]), float(r[1]), int(r[2]), int(r[3]), int(r[4]), float(r[5])


@dataclass(frozen=True)
class ContactLaw:
    """Parameters of one contact material (``[materials.<name>]`` of a scene).

    Parameters
    ----------
    normal_stiffness : float [Pa/m] or "auto"
        kn; "auto" is Eq. (7), ``(K + 4G/3) / dZ_min`` of the adjoining block material and
        the interface's dZ_min, times ``stiffness_factor``.
    shear_stiffness : float [Pa/m] or "auto"
        ks; "auto" = the normal stiffness (as the paper starts).
    stiffness_factor : float > 0, multiplies "auto" stiffnesses.
    cohesion : float [Pa] >= 0
    friction_angle : float [deg] in [0, 90)
    tensile_strength : float [Pa] >= 0
    residual_friction_angle : float [deg] in [0, 90) or None (= friction_angle)
    softening : "brittle" (c = T = 0 at once on failure: :func:`coulomb_update`) or
        "linear" (T and c fall linearly with the inelastic opening and slip:
        :func:`dfem.mechanics.kernels.softening.softening_update`)
    fracture_energy_tension, fracture_energy_shear : float [J/m^2] or None
        G_I and G_II of the "linear" law (required > 0 there, unset with "brittle").
    name : str, used in error messages (``materials.<name>.<field>``).
    """

    normal_stiffness: float | str = "auto"
    shear_stiffness: float | str = "auto"
    stiffness_factor: float = 1.0
    cohesion: float = 0.0
    friction_angle: float = 30.0
    tensile_strength: float = 0.0
    residual_friction_angle: float | None = None
    softening: str = "brittle"
    fracture_energy_tension: float | None = None
    fracture_energy_shear: float | None = None
    name: str = "flaw"

    def __post_init__(self):
        key = f"materials.{self.name}"
        for f in ("normal_stiffness", "shear_stiffness"):
            v = getattr(self, f)
            if isinstance(v, str):
                require(v == "auto", f"{key}.{f}", v, 'a number > 0 [Pa/m] or "auto"')
            else:
                require(_finite(v) and v > 0, f"{key}.{f}", v, 'a number > 0 [Pa/m] or "auto"')
        require(_finite(self.stiffness_factor) and self.stiffness_factor > 0,
                f"{key}.stiffness_factor", self.stiffness_factor, "must be a number > 0")
        for f in ("cohesion", "tensile_strength"):
            v = getattr(self, f)
            require(_finite(v) and v >= 0, f"{key}.{f}", v, "must be a number >= 0 [Pa]")
        for f in ("friction_angle", "residual_friction_angle"):
            v = getattr(self, f)
            if v is None and f == "residual_friction_angle":
                continue
            require(_finite(v) and 0.0 <= v < 90.0, f"{key}.{f}", v,
                    "must lie in [0, 90) degrees")
        # the stiffness part with numbers only; "auto" is checked per contact at build
        check_softening(key, self)

    @classmethod
    def from_scene(cls, material, name: str) -> ContactLaw:
        """From a ``dfem.scene.ContactMaterial`` (or any object/dict with the same fields)."""
        get = material.get if isinstance(material, dict) else (
            lambda k, d=None: getattr(material, k, d))
        kw = {f: get(f) for f in ("normal_stiffness", "shear_stiffness", "stiffness_factor",
                                   "cohesion", "friction_angle", "tensile_strength",
                                   "residual_friction_angle", "softening",
                                   "fracture_energy_tension", "fracture_energy_shear")
              if get(f) is not None}
        return cls(name=name, **kw)

    @property
    def residual_angle(self) -> float:
        """phi_r [deg] (defaults to the friction angle)."""
        r = self.residual_friction_angle
        return self.friction_angle if r is None else r

    @property
    def has_strength(self) -> bool:
        """True if the contact starts bonded (cohesion or tensile strength > 0)."""
        return self.cohesion > 0 or self.tensile_strength > 0

    def stiffness(self, auto_kn: float = math.nan) -> tuple[float, float]:
        """(kn, ks) [Pa/m]; ``auto_kn`` is Eq. (7) without the factor, for "auto"."""
        kn = self.normal_stiffness
        kn = self.stiffness_factor * auto_kn if kn == "auto" else float(kn)
        ks = self.shear_stiffness
        ks = kn if ks == "auto" else float(ks)
        return kn, ks

    @property
    def softens(self) -> bool:
        """True for the "linear" softening law."""
        return self.softening == "linear"

    def fracture_energies(self) -> tuple[float, float]:
        """``(G_I, G_II)`` [J/m^2] of the contact buffers (``cp`` columns CP_GI, CP_GII):
        (0, 0) for the brittle law, the flag the kernel branches on."""
        if not self.softens:
            return 0.0, 0.0
        return float(self.fracture_energy_tension), float(self.fracture_energy_shear)

    def check_stiffness(self, kn: float, ks: float, where: str = "") -> None:
        """:func:`dfem.scene.softening_keys.check_softening_stiffness` of this law at ``kn``, ``ks``
        [Pa/m] (G_I > T^2 / (2 kn), G_II > c^2 / (2 ks))."""
        check_softening_stiffness(f"materials.{self.name}", self, kn, ks, where)

    def params(self, kn: float | None = None, ks: float | None = None) -> tuple:
        """``(kn, ks, c, tan phi, T, tan phi_r)`` for :func:`coulomb_update`."""
        if kn is None:
            kn, ks = self.stiffness()
        return (float(kn), float(ks), float(self.cohesion),
                math.tan(math.radians(self.friction_angle)), float(self.tensile_strength),
                math.tan(math.radians(self.residual_angle)))


def _finite(v) -> bool:
    try:
        return math.isfinite(float(v))
    except (TypeError, ValueError):
        return False
