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

from numba import njit

from dfem.errors import require
from dfem.scene.softening_keys import check_softening, check_softening_stiffness

#: contact modes (``Contacts.mode``)
MODE_STICK = 0  #: in contact, elastic in shear (bonded or not)
MODE_SLIP = 1  #: in contact, at the Coulomb limit
MODE_OPEN = 2  #: separated (unbonded and un >= 0): carries nothing

#: failure codes (``Contacts.fail``) and law events
FAIL_NONE = 0
FAIL_TENSION = 1
FAIL_SHEAR = 2

MODE_NAMES = {MODE_STICK: "stick", MODE_SLIP: "slip", MODE_OPEN: "open"}
FAIL_NAMES = {FAIL_NONE: "none", FAIL_TENSION: "tension", FAIL_SHEAR: "shear"}


@njit(cache=True, inline="always", error_model="numpy")
def coulomb_update(un, dus, tau, bonded, kn, ks, coh, tanphi, ten, tanr):
    """One step of the Coulomb slip law with tension cutoff at one contact point.

    Parameters
    ----------
    un : float [m]
        Effective normal gap at the end of the step (positive open, negative overlap).
    dus : float [m]
        Shear displacement increment of the step (node relative to the opposite edge).
    tau : float [Pa]
        Shear stress at the start of the step.
    bonded : int
        1 if the contact is intact (cohesion and tension active), else 0.
    kn, ks : float [Pa/m]
        Normal and shear stiffness.
    coh : float [Pa]
        Cohesion c (bonded only).
    tanphi : float
        tan of the friction angle (bonded).
    ten : float [Pa]
        Tensile strength T >= 0 (bonded only).
    tanr : float
        tan of the residual friction angle (after failure and for unbonded contacts).

    Returns
    -------
    sn : float [Pa]
        Normal stress, compression positive.
    tau_new : float [Pa]
    bonded_new : int
    mode : int
        MODE_STICK, MODE_SLIP or MODE_OPEN.
    event : int
        FAIL_NONE, or FAIL_TENSION / FAIL_SHEAR if the bond broke in this step.
    diss : float [J/m^2]
        Energy dissipated per unit contact area in this step: friction work
        ``tau * (plastic slip)`` plus, on a bond failure, the elastic energy released.
    """
    sn = -kn * un
    event = FAIL_NONE
    diss = 0.0
    if bonded != 0:
        if sn < -ten:  # tension cutoff: the bond breaks, sn = 0, T = c = 0
            diss = 0.5 * (sn * sn / kn + tau * tau / ks)
            return 0.0, 0.0, 0, MODE_OPEN, FAIL_TENSION, diss
        tt = tau - ks * dus  # Eq. (3), elastic trial
        tmax = coh + sn * tanphi  # Eq. (2)
        if abs(tt) < tmax:
            return sn, tt, 1, MODE_STICK, FAIL_NONE, 0.0
        # Eq. (4): shear failure; residual strength from now on
        event = FAIL_SHEAR
        bonded = 0
        if sn <= 0.0:
            diss = 0.5 * (sn * sn / kn + tt * tt / ks)
            return 0.0, 0.0, 0, MODE_OPEN, event, diss
        tr = sn * tanr
        tnew = tr if tt > 0.0 else -tr
        # energy released by the stress drop from the trial (peak) to the residual value
        diss = 0.5 * (tt * tt - tnew * tnew) / ks
        return sn, tnew, 0, MODE_SLIP, event, diss
    if sn <= 0.0:
        return 0.0, 0.0, 0, MODE_OPEN, FAIL_NONE, 0.0
    tt = tau - ks * dus
    tmax = sn * tanr
    if abs(tt) <= tmax:
        return sn, tt, 0, MODE_STICK, FAIL_NONE, 0.0
    tnew = tmax if tt > 0.0 else -tmax  # Eq. (5)
    # plastic slip dup = (tnew - tt) / ks; dissipated work -tnew * dup >= 0
    diss = -tnew * (tnew - tt) / ks
    return sn, tnew, 0, MODE_SLIP, FAIL_NONE, diss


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
        :func:`dfem.mechanics.contact.softening.softening_update`)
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
