"""One degree of freedom's step and its energy books (numba, inlined into the node and body
updates of :mod:`dfem.mechanics.kernels.step` and :mod:`dfem.mechanics.kernels.bodies`), and
the indices of the step's accumulators (energy, damping kinds, status codes)."""

from __future__ import annotations

from numba import njit

#: columns of the servo table (bodies_update)
SERVO_COLUMNS = 8

# indices into the ``energy`` accumulator array
E_STRAIN = 0  # strain energy of the zones at t [J/m]
E_KIN_HALF = 1  # kinetic energy at t + dt/2 [J/m]
E_KIN = 2  # kinetic energy at t, 0.5 m v(t-dt/2).v(t+dt/2) [J/m]
# works accumulated through t + dt/2 (centred velocity), in this order:
W_EXT = 3  # work of applied forces, tractions, pressures, gravity [J/m]
W_CONTACT = 4  # work of interaction forces (springs, contacts) on the model [J/m]
W_DAMP = 5  # work dissipated by damping [J/m]
W_REACT = 6  # work of reactions at prescribed-velocity DOFs (incl. servo) [J/m]
# ... and the second half of the last step's increments (subtract to report at time t)
W_EXT_H2 = 7
W_CONTACT_H2 = 8
W_DAMP_H2 = 9
W_REACT_H2 = 10
E_SPRING = 11  # energy stored in springs at t [J/m]
E_IN_ABS = 12  # sum of |work increments| put in, for the guard [J/m]
F_UNBAL = 13  # largest |unbalanced force| over free DOFs at the last step [N/m]
F_MEAN = 14  # mean |zone + external + contact force| per DOF at the last step [N/m]
ENERGY_SIZE = 15

DAMP_NONE = 0
DAMP_LOCAL = 1
DAMP_VISCOUS = 2

STATUS_OK = 0
STATUS_NONFINITE = 1
STATUS_RUNAWAY = 2
STATUS_CONTACTS = 3  # the contact layer needs Python (broad-phase rebuild): call again


@njit(cache=True, inline="always", error_model="numpy")
def dof_update(m, v, f_all, mode, v_pres, dt, dkind, alpha, cvisc):
    """One degree of freedom: returns (v_new, f_damp, f_react) [m/s, N/m, N/m].

    ``f_all`` is the total force; ``mode`` 0 = free, 1 = prescribed velocity ``v_pres``
    (``f_react`` is then the reaction that imposes it, ``m dv/dt - f_all``). For a free DOF
    ``v_pres`` is the reference velocity of local damping (0 unless a test sets it): the
    damping force opposes the velocity relative to it, so a part that a test moves steadily
    (the upper half of a shear box) is not dragged by -alpha |F| sign(v).

    Both the free and the prescribed results are formed and one is returned (no early
    return): that lets a loop of it vectorise (:func:`_nodes_flat`) and changes no value.
    """
    if dkind == DAMP_LOCAL:
        s = 0.0
        rel = v - v_pres
        if rel > 0.0:
            s = 1.0
        elif rel < 0.0:
            s = -1.0
        fd = -alpha * abs(f_all) * s
        vf = v + dt * (f_all + fd) / m
    elif dkind == DAMP_VISCOUS:
        h = 0.5 * cvisc * dt
        vf = (v * (1.0 - h) + dt * f_all / m) / (1.0 + h)
        fd = m * (vf - v) / dt - f_all
    else:
        vf = v + dt * f_all / m
        fd = 0.0
    fr = m * (v_pres - v) / dt - f_all
    if mode != 0:
        return v_pres, 0.0, fr
    return vf, fd, 0.0


@njit(cache=True, inline="always", error_model="numpy")
def dof_books(v, vn, dt, f_load, f_con, f_damp, f_react):
    """One DOF's work increments: (ext, contact, damping dissipated, reaction) over the full
    step with the centred velocity, then the same over the step's second half
    (``f v(t+dt/2) dt/2``, subtracted to report the books at time t)."""
    va = 0.5 * (v + vn) * dt
    h = 0.5 * vn * dt
    return (f_load * va, f_con * va, -f_damp * va, f_react * va,
            f_load * h, f_con * h, -f_damp * h, f_react * h)


@njit(cache=True, error_model="numpy")
def _store(acc, keh, ke, fun, fref, n_def, w0, w1, w2, w3, w4, w5, w6, w7):
    """Book one step of the deformable nodes (works in :func:`dof_books` order)."""
    acc[E_KIN_HALF] = keh
    acc[E_KIN] = ke
    acc[W_EXT] += w0
    acc[W_CONTACT] += w1
    acc[W_DAMP] += w2
    acc[W_REACT] += w3
    acc[W_EXT_H2] = w4
    acc[W_CONTACT_H2] = w5
    acc[W_DAMP_H2] = w6
    acc[W_REACT_H2] = w7
    acc[E_IN_ABS] += abs(w0) + abs(w1) + abs(w3)
    acc[F_UNBAL] = fun
    acc[F_MEAN] = fref / max(1, 2 * n_def)
