"""Shared pieces of the cycle benchmarks: the kernels of one step timed one by one.

Not a benchmark itself (no ``bench_`` prefix): ``bench_cycle.py`` and ``bench_scaling.py``
import it. Every part is called ``n`` times inside one compiled loop (no Python between
steps), on COPIES of the state and contact arrays of a model, so each part sees the same
state as the whole cycle and nothing it does leaks into the next measurement:

* ``zones``: corotational zone forces scattered into the nodes, by the kernel the serial
  step uses (:func:`dfem.mechanics.kernels.zones.zone_forces_soa`);
* ``nodes``: the deformable node update (forces, local damping, velocity and position,
  energy books), by the kernel the serial step uses (:func:`dfem.mechanics.kernels.step.nodes_vec`);
* ``bodies``: rigid bodies and their slaved nodes
(:func:`dfem.mechanics.kernels.step.bodies_update`);
* ``contacts``: the per-step contact kernel (:func:`dfem.mechanics.kernels.contacts.contact_step`:
  update, law, scatter, rebuild check);
* ``cycle``: :func:`dfem.mechanics.kernels.step.run_steps`, the whole step as the solver runs it;
* ``detection``: one broad-phase rebuild (:func:`dfem.mechanics.kernels.contacts.detect` on copies);
* ``bare``: the bare kernel of ``bench_zones.py`` (zone forces + node update + local
  damping, nothing else) on the model's own zones;
* ``bare_vec``: the same work written for AVX2 (:func:`bare_kernel_vec`): dfem's
  vectorised zone pass and a branch-free node update. Since dfem's own zone pass became
  vectorised the scalar bare kernel is no longer the best this machine can
  do, so the all-in ratio of ``bench_cycle.py`` is taken against the faster of the two.
"""

from __future__ import annotations

import time

import numba
import numpy as np
from numba import njit

import dfem.mechanics.solver  # noqa: F401  (import order: dfem.mechanics.kernels.contacts needs it first)
from dfem.mechanics.kernels import contacts as kc
from dfem.mechanics.kernels import step as ks
from dfem.mechanics.kernels import zones as kz
from dfem.mechanics.kernels.zones import zone_forces_soa

#: contact arrays the kernel writes (indices into Contacts.kernel_args())
MUTABLE_CONTACT = (0, 1, 2, 3, 4, 5, 11, 13, 14, 15, 16)


@njit(cache=True)
def rep_zones(n, zone_nodes, zone_in, zone_out, node_x, node_f):
    e = 0.0
    for _ in range(n):
        e = zone_forces_soa(zone_nodes, zone_in, zone_out, node_x, node_f)
    return e


@njit(cache=True)
def rep_nodes(n, nodes, dt, dkind, alpha, cvisc, use_fc, use_fl, acc):
    for k in range(n):
        ks.nodes_vec(nodes, dt, dkind, alpha, cvisc, use_fc, use_fl, k == n - 1, acc)


@njit(cache=True)
def rep_bodies(n, bodies, node_x, node_v, node_fc, node_fl, node_fe, dt, dkind, alpha, cvisc,
               acc):
    for _ in range(n):
        ks.bodies_update(bodies, node_x, node_v, node_fc, node_fl, node_fe, dt, dkind, alpha,
                         cvisc, acc)


@njit(cache=True)
def bare_kernel(nsteps, dt, tri, dndx, area, lam, mu, mass, x, v, f, fixed, alpha):
    """The reference of bench_zones.py: corotational CST forces + node update + local
    damping, nothing else (the same code, repeated here so both benchmarks stand alone)."""
    for _ in range(nsteps):
        f[:] = 0.0
        for e in range(tri.shape[0]):
            a, b, c = tri[e, 0], tri[e, 1], tri[e, 2]
            g = dndx[e]
            f00 = x[a, 0] * g[0] + x[b, 0] * g[2] + x[c, 0] * g[4]
            f01 = x[a, 0] * g[1] + x[b, 0] * g[3] + x[c, 0] * g[5]
            f10 = x[a, 1] * g[0] + x[b, 1] * g[2] + x[c, 1] * g[4]
            f11 = x[a, 1] * g[1] + x[b, 1] * g[3] + x[c, 1] * g[5]
            p = f00 + f11
            q = f10 - f01
            r = np.sqrt(p * p + q * q)
            cs, sn = p / r, q / r
            exx = cs * f00 + sn * f10 - 1.0
            eyy = -sn * f01 + cs * f11 - 1.0
            exy = 0.5 * (cs * f01 + sn * f11 - sn * f00 + cs * f10)
            tr = lam[e] * (exx + eyy)
            sxx = tr + 2 * mu[e] * exx
            syy = tr + 2 * mu[e] * eyy
            sxy = 2 * mu[e] * exy
            p00 = area[e] * (cs * sxx - sn * sxy)
            p01 = area[e] * (cs * sxy - sn * syy)
            p10 = area[e] * (sn * sxx + cs * sxy)
            p11 = area[e] * (sn * sxy + cs * syy)
            for k, n in ((0, a), (1, b), (2, c)):
                f[n, 0] -= p00 * g[2 * k] + p01 * g[2 * k + 1]
                f[n, 1] -= p10 * g[2 * k] + p11 * g[2 * k + 1]
        for i in range(x.shape[0]):
            if fixed[i]:
                continue
            for d in range(2):
                fd = f[i, d] - alpha * abs(f[i, d]) * np.sign(v[i, d])
                v[i, d] += dt * fd / mass[i]
                x[i, d] += dt * v[i, d]


@njit(cache=True, error_model="numpy")
def _bare_nodes(dt, mass2, free, x, v, f, alpha):
    """Node update of :func:`bare_kernel_vec`: x, y as one flat loop with a per-DOF mass
    ``mass2`` and no branches (a ``free`` factor of 0 or 1 per DOF instead of skipping fixed
    nodes), so that it vectorises (an index ``k >> 1`` into per-node masses would keep it
    scalar, as in :func:`dfem.mechanics.kernels.step._nodes_flat`)."""
    xf = x.reshape(-1)
    vf = v.reshape(-1)
    ff = f.reshape(-1)
    for k in range(xf.shape[0]):
        fk = ff[k]
        vk = vf[k]
        sg = (vk > 0.0) * 1.0 - (vk < 0.0) * 1.0
        vk = vk + free[k] * (dt * (fk - alpha * abs(fk) * sg) / mass2[k])
        vf[k] = vk
        xf[k] += dt * vk


@njit(cache=True)
def bare_kernel_vec(nsteps, dt, tri, zin, zout, mass2, x, v, f, free, alpha):
    """The bare kernel at its best on this machine (AVX2): dfem's vectorised zone pass
    (:func:`dfem.mechanics.kernels.zones.zone_forces_soa`, without the strain energy), then a
    branch-free node update with local damping. Nothing else: no energies, contacts, bodies
    or prescribed velocities. ``zin`` holds the zones' fixed rows
    (:func:`dfem.mechanics.kernels.zones.zone_soa_arrays`)."""
    for _ in range(nsteps):
        zone_forces_soa(tri, zin, zout, x, f, False)
        _bare_nodes(dt, mass2, free, x, v, f, alpha)


def bare_vec_args(zone_nodes, zone_dndx, zone_area, zone_lam, zone_mu, fixed, node_mass):
    """(tri, zin, zout, mass2, free) for :func:`bare_kernel_vec` from a model's zone arrays,
    a per-node fixed flag and the node masses."""
    zin, zout = kz.zone_soa_arrays(zone_dndx, zone_area, zone_lam, zone_mu)
    free = np.repeat(np.where(np.asarray(fixed), 0.0, 1.0), 2)
    mass2 = np.repeat(np.asarray(node_mass, dtype=float), 2)
    return np.ascontiguousarray(zone_nodes), zin, zout, mass2, free


def _copy_args(solver, state, contacts):
    """Solver kernel arguments on copies of the state and of the mutable contact arrays."""
    st = state.copy()
    args = list(solver._kernel_args(st))
    args[1] = tuple(np.array(a) if k in (3, 4) else a for k, a in enumerate(args[1]))
    args[2] = tuple(np.array(a) if k < 3 else a for k, a in enumerate(args[2]))
    if contacts is not None:
        ca = contacts.kernel_args()
        ca = tuple(np.array(a) if k in MUTABLE_CONTACT else a for k, a in enumerate(ca))
        args[4] = ca
    return st, args


class Parts:
    """Callables ``f(n) -> seconds`` for each part of the step of ``solver`` at ``state``."""

    def __init__(self, solver, state, contacts=None):
        self.solver, self.state, self.contacts = solver, state, contacts
        self.model = solver.model
        self.n_zones = self.model.zone_count

    def _damping(self, args):
        d = args[6]
        return int(d[0]), float(d[1]), float(d[2])

    def zones(self, n):
        st, args = _copy_args(self.solver, self.state, self.contacts)
        z = args[0]
        f = np.zeros_like(st.node_x)
        t0 = time.perf_counter()
        rep_zones(n, z[0], z[7], z[8], st.node_x, f)
        return time.perf_counter() - t0

    def nodes(self, n):
        st, args = _copy_args(self.solver, self.state, self.contacts)
        dk, al, cv = self._damping(args)
        use_fc = len(args[4]) > 0 or args[3][0].shape[0] > 0
        use_fl = args[5][0].shape[0] > 0
        acc = np.zeros(ks.ENERGY_SIZE)
        t0 = time.perf_counter()
        rep_nodes(n, args[1], self.solver.dt, dk, al, cv, use_fc, use_fl, acc)
        return time.perf_counter() - t0

    def bodies(self, n):
        st, args = _copy_args(self.solver, self.state, self.contacts)
        dk, al, cv = self._damping(args)
        nodes = args[1]
        acc = np.zeros(ks.ENERGY_SIZE)
        t0 = time.perf_counter()
        rep_bodies(n, args[2], nodes[0], nodes[1], nodes[3], nodes[4], nodes[5],
                   self.solver.dt, dk, al, cv, acc)
        return time.perf_counter() - t0

    def contact(self, n):
        st, args = _copy_args(self.solver, self.state, self.contacts)
        fc = np.zeros_like(st.node_x)
        t0 = time.perf_counter()
        kc.repeat_contact_step(n, st.node_x, st.node_v, fc, args[4])
        return time.perf_counter() - t0

    def cycle(self, n):
        """run_steps over n steps in one call (a rebuild request ends it early: the steps
        actually done are returned with the time)."""
        st, args = _copy_args(self.solver, self.state, self.contacts)
        sv = self.solver
        acc = sv.acc.copy()
        floor = sv._energy_floor()
        t0 = time.perf_counter()
        k, _ = ks.run_steps(n, sv.dt, sv.use_parallel(), *args, acc, sv.energy0 + floor,
                            sv.guard_factor)
        return time.perf_counter() - t0, k

    def detection(self):
        """Seconds of one broad-phase rebuild (compaction + detect) on copies."""
        c = self.contacts
        et = c.et
        ci, cp, cs, cm, cside, cfo = (np.array(a) for a in (c.ci, c.cp, c.cs, c.cm, c.cside,
                                                            c.cfo))
        t0 = time.perf_counter()
        n = kc.compact(c.count, ci, cp, cs, cm, cside, cfo, c.skin)
        kc.detect(np.array(self.state.node_x, np.float64), et["bnodes"], c.node_block,
                  et["node_bwd"], et["node_fwd"], et["edge_nodes"], et["edge_block"],
                  et["edge_len0"], c.block_rigid, c.node_home, ci, cp, cs, cm, cside, cfo, n,
                  c.skin, c.pen_max, c.mat_params, c.default_mat, et["edge_next"],
                  et["edge_prev"], c.block_mat)
        return time.perf_counter() - t0

    def _bare_state(self):
        """Copies of the deformable nodes' x, v, a force buffer, and the fixed-node flags."""
        m = self.model
        nd = m.deformable_node_count
        x = np.array(self.state.node_x[:nd])
        return (x, np.array(self.state.node_v[:nd]), np.zeros_like(x),
                np.asarray(np.all(m.node_mode != 0, axis=1)))

    def bare(self, n):
        m = self.model
        x, v, f, fixed = self._bare_state()
        t0 = time.perf_counter()
        bare_kernel(n, self.solver.dt, np.asarray(m.zone_nodes), np.asarray(m.zone_dndx),
                    np.asarray(m.zone_area), np.asarray(m.zone_lam), np.asarray(m.zone_mu),
                    np.asarray(self.solver.node_mass), x, v, f, fixed, 0.8)
        return time.perf_counter() - t0

    def bare_vec(self, n):
        m = self.model
        x, v, f, fixed = self._bare_state()
        args = bare_vec_args(m.zone_nodes, m.zone_dndx, m.zone_area, m.zone_lam, m.zone_mu,
                             fixed, self.solver.node_mass)
        t0 = time.perf_counter()
        bare_kernel_vec(n, self.solver.dt, *args[:4], x, v, f, args[4], 0.8)
        return time.perf_counter() - t0


def serial(fn):
    """Run ``fn`` with numba on one thread (the serial kernels' setting in the solver)."""
    def wrapped(*a, **k):
        th = numba.get_num_threads()
        numba.set_num_threads(1)
        try:
            return fn(*a, **k)
        finally:
            numba.set_num_threads(th)
    return wrapped
