"""Checks of the softening keys of a contact material (``[materials.<name>]``: softening,
fracture_energy_tension, fracture_energy_shear), shared by the scene
(:mod:`dfem.scene`) and :class:`dfem.mechanics.contact.ContactLaw`; docs/theory.md 10.7."""

from __future__ import annotations

import math

from dfem.errors import DfemInputError


def check_softening(key: str, m) -> None:
    """Raise DfemInputError unless the softening keys of contact material ``m`` (a
    ContactMaterial or ContactLaw) fit together; ``key`` = "materials.<name>".

    softening = "linear" needs both fracture energies > 0, a tensile strength and a
    cohesion > 0 (the strengths that soften), and the tension cutoff at or before the
    Coulomb apex (T tan(phi) <= c), so the Coulomb limit c (1 - D) + sn tan(phi) stays >= 0
    at every admissible tension. With "brittle" the fracture energies must not be set."""
    g = {f: getattr(m, f) for f in ("fracture_energy_tension", "fracture_energy_shear")}
    if m.softening == "brittle":
        for f, v in g.items():
            if v is not None:
                raise DfemInputError(f"{key}.{f}", v, 'acts only with softening = "linear"; '
                                     'set that too, or remove this key')
        return
    if m.softening != "linear":
        raise DfemInputError(f"{key}.softening", m.softening, 'one of "brittle", "linear"')
    for f, v in g.items():
        if v is None or not (math.isfinite(float(v)) and v > 0):
            raise DfemInputError(f"{key}.{f}", v, 'required > 0 [J/m^2] when softening = '
                                 '"linear"')
    for f in ("tensile_strength", "cohesion"):
        if not getattr(m, f) > 0:
            raise DfemInputError(f"{key}.{f}", getattr(m, f), 'must be > 0 [Pa] when '
                                 'softening = "linear" (the strength that softens)')
    apex = m.cohesion / math.tan(math.radians(m.friction_angle)) if m.friction_angle > 0 \
        else math.inf
    # 1e-12: T set to c / tan(phi) computed elsewhere may differ from apex by round-off
    if m.tensile_strength > apex * (1 + 1e-12):
        raise DfemInputError(f"{key}.tensile_strength", m.tensile_strength,
                             f'must be <= c / tan(phi) = {apex:.6g} Pa (the Coulomb apex) '
                             'when softening = "linear"')
    kn, ks = m.normal_stiffness, m.shear_stiffness
    kn = math.nan if kn == "auto" else float(kn)
    ks = kn if ks == "auto" else float(ks)
    check_softening_stiffness(key, m, kn, ks)


def check_softening_stiffness(key: str, m, kn: float, ks: float, where: str = "") -> None:
    """Raise DfemInputError unless the softening branch of contact material ``m`` is longer
    than its elastic one at stiffnesses ``kn``, ``ks`` [Pa/m]: ``G_I > T^2 / (2 kn)`` and
    ``G_II > c^2 / (2 ks)``. A smaller G would make the stress-displacement curve snap back
    (the inelastic displacement to failure shorter than the elastic one at the peak): under
    a prescribed displacement the bond could not follow it and would fail at once,
    dissipating the elastic energy at the peak instead of G. NaN stiffnesses ("auto" before
    the contacts are built, where ``where`` names the contact) pass."""
    for f, s, k, what in (("fracture_energy_tension", m.tensile_strength, kn, "T^2 / (2 kn)"),
                          ("fracture_energy_shear", m.cohesion, ks, "c^2 / (2 ks)")):
        g = getattr(m, f)
        gmin = s * s / (2.0 * k)
        if g <= gmin:  # False for NaN
            raise DfemInputError(f"{key}.{f}", g, f"must exceed {what} = {gmin:.6g} J/m^2"
                                 f"{where} (the elastic energy at the peak): with less the "
                                 "softening branch would snap back")
