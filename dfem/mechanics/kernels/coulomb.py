"""The Coulomb slip law with tension cutoff as a compiled scalar function (the law itself:
sign conventions and states in :mod:`dfem.mechanics.contact.laws`); the contact kernels
(:mod:`dfem.mechanics.kernels.contacts`) inline it for every contact point."""

from __future__ import annotations

from numba import njit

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
