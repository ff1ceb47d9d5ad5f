"""Rigid bodies in the step (numba): their slaved nodes' forces reduced to the body, the
update of (x, y, theta) with servo DOFs, and the slaved nodes placed from the new pose."""

from __future__ import annotations

import numpy as np
from numba import njit

from dfem.mechanics.kernels.dofs import (
    E_IN_ABS,
    E_KIN,
    E_KIN_HALF,
    W_EXT,
    W_EXT_H2,
    dof_books,
    dof_update,
)


# over 80 lines on purpose: one pass whose locals numba keeps in registers; split into
# calls it would pass a dozen arrays per item (tests/test_room_sizes.py, KERNELS)
@njit(cache=True, error_model="numpy")
def bodies_update(bodies, node_x, node_v, node_fc, node_fl, node_fe, dt, dkind, alpha, cvisc,
                  acc):
    """Rigid bodies: reduce slaved-node forces, integrate (x, y, theta), place slaved nodes.

    ``bodies = (body_q, body_v, body_f, body_mass, body_inertia, body_fe, body_mode,
    body_vpres, body_servo, body_node_ptr, slave_r)``; ``body_mode`` (nb, 3) is 0 free,
    1 prescribed velocity, 2 servo; ``body_servo`` (nb, SERVO_COLUMNS) = (dof, target force
    [N/m], gain [m/s per N/m], max speed [m/s], 1 / integral steps, integral velocity [m/s],
    target stiffness [N/m per m], reference position [m]); the integral velocity (the PI
    servo's state) is written here; the target is ``F0 + k (q - q0)``, not past zero;
    ``slave_r`` (ns, 2) [m] slaved-node offsets from
    the centroid at theta = 0; slaved nodes of body b are ``n_def + body_node_ptr[b] ...``.
    """
    (body_q, body_v, body_f, body_mass, body_inertia, body_fe, body_mode, body_vpres,
     body_servo, body_node_ptr, slave_r) = bodies
    n_def = node_x.shape[0] - slave_r.shape[0]
    keh = 0.0
    ke = 0.0
    w = np.zeros(8)
    fc = np.zeros(3)
    fl = np.zeros(3)
    for b in range(body_q.shape[0]):
        cx = body_q[b, 0]
        cy = body_q[b, 1]
        fc[:] = 0.0
        fl[0] = body_fe[b, 0]
        fl[1] = body_fe[b, 1]
        fl[2] = body_fe[b, 2]
        for s in range(body_node_ptr[b], body_node_ptr[b + 1]):
            i = n_def + s
            rx = node_x[i, 0] - cx
            ry = node_x[i, 1] - cy
            gx = node_fc[i, 0]
            gy = node_fc[i, 1]
            hx = node_fl[i, 0] + node_fe[i, 0]
            hy = node_fl[i, 1] + node_fe[i, 1]
            fc[0] += gx
            fc[1] += gy
            fc[2] += rx * gy - ry * gx
            fl[0] += hx
            fl[1] += hy
            fl[2] += rx * hy - ry * hx
            node_fc[i, 0] = 0.0
            node_fc[i, 1] = 0.0
            node_fl[i, 0] = 0.0
            node_fl[i, 1] = 0.0
        for d in range(3):
            body_f[b, d] = fc[d] + fl[d]
        for d in range(3):
            m = body_mass[b] if d < 2 else body_inertia[b]
            mode = body_mode[b, d]
            vp = body_vpres[b, d]
            if mode == 2:
                ft = body_servo[b, 1] + body_servo[b, 6] * (body_q[b, d] - body_servo[b, 7])
                if ft * body_servo[b, 6] < 0.0:
                    ft = 0.0  # a constant-stiffness target does not turn into a pull
                vprop = body_servo[b, 2] * (ft + body_f[b, d])
                vmax = body_servo[b, 3]
                vint = body_servo[b, 5] + vprop * body_servo[b, 4]
                vint = min(max(vint, -vmax), vmax)  # no wind-up beyond the speed limit
                body_servo[b, 5] = vint
                vp = min(max(vprop + vint, -vmax), vmax)
            v = body_v[b, d]
            vn, fd, fr = dof_update(m, v, body_f[b, d], 1 if mode != 0 else 0, vp, dt, dkind,
                                    alpha, cvisc)
            bk = dof_books(v, vn, dt, fl[d], fc[d], fd, fr)
            for j in range(8):
                w[j] += bk[j]
            body_v[b, d] = vn
            body_q[b, d] += dt * vn
            keh += 0.5 * m * vn * vn
            ke += 0.5 * m * v * vn
        cs = np.cos(body_q[b, 2])
        sn = np.sin(body_q[b, 2])
        om = body_v[b, 2]
        for s in range(body_node_ptr[b], body_node_ptr[b + 1]):
            i = n_def + s
            rx = cs * slave_r[s, 0] - sn * slave_r[s, 1]
            ry = sn * slave_r[s, 0] + cs * slave_r[s, 1]
            node_x[i, 0] = body_q[b, 0] + rx
            node_x[i, 1] = body_q[b, 1] + ry
            node_v[i, 0] = body_v[b, 0] - om * ry
            node_v[i, 1] = body_v[b, 1] + om * rx
    acc[E_KIN_HALF] += keh
    acc[E_KIN] += ke
    for j in range(4):
        acc[W_EXT + j] += w[j]
        acc[W_EXT_H2 + j] += w[4 + j]
    acc[E_IN_ABS] += abs(w[0]) + abs(w[1]) + abs(w[3])


@njit(cache=True, error_model="numpy")
def place_slaves(body_q, body_v, body_node_ptr, slave_r, node_x, node_v):
    """Slaved node positions and velocities from the body poses: the same formulas as the
    end of :func:`bodies_update` (so re-placing nodes it placed changes nothing)."""
    n_def = node_x.shape[0] - slave_r.shape[0]
    for b in range(body_q.shape[0]):
        cs = np.cos(body_q[b, 2])
        sn = np.sin(body_q[b, 2])
        om = body_v[b, 2]
        for s in range(body_node_ptr[b], body_node_ptr[b + 1]):
            i = n_def + s
            rx = cs * slave_r[s, 0] - sn * slave_r[s, 1]
            ry = sn * slave_r[s, 0] + cs * slave_r[s, 1]
            node_x[i, 0] = body_q[b, 0] + rx
            node_x[i, 1] = body_q[b, 1] + ry
            node_v[i, 0] = body_v[b, 0] - om * ry
            node_v[i, 1] = body_v[b, 1] + om * rx
