"""The linear softening contact law: Coulomb slip with tension cutoff whose tensile strength
and cohesion fall linearly to zero with the inelastic opening and slip (docs/theory.md,
"Displacement softening of the bonds").

One damage variable ``D`` in [0, 1] per contact, irreversible, driven by the inelastic
displacements normalised by their final values (linear softening in each pure mode):

    dD = d(upn) / dn_f + |d(usp)| / ds_f,   dn_f = 2 G_I / T,   ds_f = 2 G_II / c

with the strengths ``T (1 - D)`` (tension cutoff) and ``c (1 - D) + sn tan(phi)``
(Coulomb). Unloading is elastic (kn, ks), from the inelastic opening ``upn`` and slip: the
stored energy stays ``(sn^2 / kn + tau^2 / ks) / 2``, as in the brittle law. The work spent
on the bond's strength is ``W_I = int T (1 - D) d(upn)`` plus ``W_II = int c (1 - D)
|d(usp)|``; by the rule above ``W_I / G_I + W_II / G_II = 1 - (1 - D)^2`` on every path
(a linear energy-interaction criterion), so the bond fails (``D = 1``) when
``W_I / G_I + W_II / G_II = 1``. Past failure the contact follows
:func:`dfem.mechanics.contact.laws.coulomb_update` unbonded (residual friction), exactly as a bond
broken by the brittle law.
"""

from __future__ import annotations

from numba import njit

from dfem.mechanics.kernels.coulomb import (
    FAIL_NONE,
    FAIL_SHEAR,
    FAIL_TENSION,
    MODE_OPEN,
    MODE_SLIP,
    MODE_STICK,
)


# over 80 lines on purpose: one pass whose locals numba keeps in registers; split into
# calls it would pass a dozen arrays per item (tests/test_room_sizes.py, KERNELS)
@njit(cache=True, error_model="numpy")
def softening_update(un, dus, tau, dmg, upn, dmg_n, kn, ks, coh, tanphi, ten, tanr, g1, g2):
    """One step of the linear softening law at one BONDED contact point.

    Parameters
    ----------
    un : float [m]
        Effective normal gap at the end of the step (positive open).
    dus : float [m]
        Shear displacement increment of the step (node relative to the opposite edge).
    tau : float [Pa]
        Shear stress at the start of the step.
    dmg : float
        Damage D at the start of the step, in [0, 1).
    upn : float [m]
        Inelastic opening at the start of the step (>= 0).
    dmg_n : float
        The part of D that the inelastic opening made (the rest the slip): decides the
        failure code when D reaches 1.
    kn, ks : float [Pa/m]
    coh : float [Pa] > 0
        Cohesion c of the intact bond.
    tanphi, tanr : float
        tan of the friction angle (bonded) and of the residual one (after failure).
    ten : float [Pa] > 0
        Tensile strength T of the intact bond (T tan(phi) <= c: the tension cutoff is not
        beyond the Coulomb apex).
    g1, g2 : float [J/m^2] > 0
        Fracture energies G_I (opening) and G_II (slip, the cohesive part), with
        ``g1 > T^2 / (2 kn)`` and ``g2 > c^2 / (2 ks)`` (no snap-back).

    Returns
    -------
    (sn [Pa], tau [Pa], bonded, mode, event, diss [J/m^2], D, upn [m], D_n)
        As :func:`dfem.mechanics.contact.laws.coulomb_update` plus the new history. ``diss`` is the
        work spent on the strength (exact integral along the softening line), the friction
        work ``sn tan(phi) |d usp|`` during slip and, when the bond fails, the elastic
        energy the failure releases (computed as the brittle law does).
    """
    dnf = 2.0 * g1 / ten
    dsf = 2.0 * g2 / coh
    diss = 0.0
    # ---------------------------------------------------------------- normal (tension)
    e = un - upn
    if un < 0.0:
        sn = -kn * un  # faces in contact: compression
    elif e > 0.0:
        sn = -kn * e  # tension in the (partly damaged) bond
    else:
        sn = 0.0  # 0 <= un <= upn: the opened bond is slack
    ft = ten * (1.0 - dmg)
    if -sn > ft:
        dup = (-sn - ft) / (kn - ten / dnf)
        a = dup / dnf
        if dmg + a >= 1.0:
            # the opening exhausts the bond: remaining strength work G_I (1 - D)^2
            a = 1.0 - dmg
            diss = g1 * a * a + 0.5 * tau * tau / ks
            ev = FAIL_TENSION if dmg_n + a >= 0.5 else FAIL_SHEAR
            return 0.0, 0.0, 0, MODE_OPEN, ev, diss, 1.0, upn + a * dnf, dmg_n + a
        diss = 2.0 * g1 * a * (1.0 - dmg - 0.5 * a)
        dmg += a
        dmg_n += a
        upn += dup
        sn = -kn * (un - upn)
    # ---------------------------------------------------------------- shear (Coulomb)
    tt = tau - ks * dus
    att = abs(tt)
    tmax = coh * (1.0 - dmg) + sn * tanphi
    if tmax < 0.0:  # past the Coulomb apex (excluded by T tan(phi) <= c, but for safety)
        diss += 0.5 * (sn * sn / kn + tt * tt / ks)
        ev = FAIL_TENSION if dmg_n >= 0.5 else FAIL_SHEAR
        return 0.0, 0.0, 0, MODE_OPEN, ev, diss, 1.0, upn, dmg_n
    if att <= tmax:
        return sn, tt, 1, MODE_STICK, FAIL_NONE, diss, dmg, upn, dmg_n
    dusp = (att - tmax) / (ks - coh / dsf)
    b = dusp / dsf
    sg = 1.0 if tt > 0.0 else -1.0
    if dmg + b >= 1.0:
        # the slip exhausts the cohesion: remaining strength work G_II (1 - D)^2, friction
        # over the slip to failure, then the drop to the residual friction
        b = 1.0 - dmg
        dusp = b * dsf
        diss += g2 * b * b + sn * tanphi * dusp
        m2 = att - ks * dusp  # |tau| at D = 1 (>= sn tan(phi))
        ev = FAIL_TENSION if dmg_n >= 0.5 else FAIL_SHEAR
        if sn <= 0.0:
            diss += 0.5 * (sn * sn / kn + m2 * m2 / ks)
            return 0.0, 0.0, 0, MODE_OPEN, ev, diss, 1.0, upn, dmg_n
        tr = sn * tanr
        diss += 0.5 * (m2 * m2 - tr * tr) / ks
        return sn, sg * tr, 0, MODE_SLIP, ev, diss, 1.0, upn, dmg_n
    diss += 2.0 * g2 * b * (1.0 - dmg - 0.5 * b) + sn * tanphi * dusp
    dmg += b
    return sn, sg * (att - ks * dusp), 1, MODE_SLIP, FAIL_NONE, diss, dmg, upn, dmg_n
