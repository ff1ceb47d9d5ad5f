"""Explicit solver: critical time step, damping, the run loop, histories, energy, guards.

Central difference in velocity-Verlet form (``v(t+dt/2) = v(t-dt/2) + dt F/m``,
``x(t+dt) = x(t) + dt v(t+dt/2)``), run in chunks of many steps per compiled call
(:func:`dfem.mechanics.kernels.step.run_steps`). See docs/theory.md for the equations.

Contact hook: the contact layer adds its forces inside the kernel loop (slot
:func:`dfem.mechanics.kernels.interactions.interaction_forces`) and its stiffness here through
:meth:`Solver.add_stiffness_contribution`, so the critical time step includes it.
"""

from __future__ import annotations

import math
import warnings

import numba
import numpy as np
from numba.core.errors import NumbaPerformanceWarning

from dfem.errors import DfemInputError, InstabilityError, require
from dfem.mechanics.kernels import step as ks
from dfem.mechanics.kernels import zones as kz
from dfem.meshing.fem import zone_stress

DAMPING_KINDS = {"none": ks.DAMP_NONE, "local": ks.DAMP_LOCAL, "viscous": ks.DAMP_VISCOUS}

#: Zones below which the serial kernel is used even with several threads. Measured with
#: benchmarks/bench_zones.py on a quiet moment of this 2-core machine: 2 threads beat the
#: serial path from ~1,000 zones (22 vs 27 ns per zone-cycle at 968 zones, 19 vs 27 at
#: 2,048). But on a busy machine the OpenMP regions wait for a descheduled thread every
#: step: the paper's direct shear specimen (2,702 zones, ~1,300 contacts) took 43.6 ms per
#: step on 2 threads against 0.75 ms serial at a load average of ~5. Below 20,000 zones the
#: gain when quiet (< 1.4x) is not worth that risk, so small models run serial.
PARALLEL_MIN_ZONES = 20_000

#: Runaway guard: stop when kinetic energy exceeds this many times the energy put in.
#: A stable run keeps E_kin <= E_in (energy balance) up to O(dt^2) errors, so 1e6 never
#: fires on a sane run; an unstable mode grows by a factor >= ~4 per step and passes the
#: threshold within a few tens of steps, before overflow.
GUARD_FACTOR = 1e6

__all__ = ["InstabilityError", "Solver"]


def local_damping_step_fraction(alpha: float) -> float:
    """The largest stable step of central differences with Cundall's local damping
    ``alpha``, as a fraction of the undamped critical step: ``1 / sqrt(1 + alpha)`` (a
    decelerating node's force grows to (1 + alpha) |F|; exact for one degree of freedom,
    docs/theory.md section 4)."""
    return 1.0 / math.sqrt(1.0 + alpha)


def _ro(a):
    a = np.ascontiguousarray(a)
    a.flags.writeable = False
    return a


class Solver:
    """Explicit dynamic / quasi-static solver of a :class:`dfem.Model`.

    Parameters
    ----------
    model : Model
        The model (:meth:`dfem.ModelBuilder.finalize`).
    damping : {"local", "viscous", "none"}
        Local (Cundall, ``F_d = -alpha |F| sign(v)`` per DOF), mass-proportional viscous
        (``F_d = -c m v``), or none (dynamics).
    damping_coefficient : float
        In [0, 1): ``alpha`` for local damping (0.8, the quasi-static default); for viscous
        the fraction of critical damping ``xi`` at ``damping_frequency`` (c = 4 pi f xi).
    damping_frequency : float or None
        [Hz], required for viscous damping.
    time_step_safety : float
        In (0, 1]: dt = safety x 2 / omega_bound.
    dt : float or None
        [s]; overrides the computed step (e.g. to test stability).
    mass_scaling : bool
        Scale node masses so every node has the step ``mass_scaling_dt`` (default: the
        unscaled critical step). Only for quasi-static runs.
    mass_scaling_dt : float or None
        [s]; the step mass scaling aims at; None: the unscaled critical step times
        ``time_step_safety``.
    mass_scaling_quantile : float or None
        In (0, 1]; with ``mass_scaling``, only make nodes heavier: the step becomes the one
        of the node at this quantile of the unscaled node steps, and nodes whose own step is
        shorter get just the mass that makes them stable at it (the lab tests' option:
        physical velocities and masses everywhere else).
    guard_factor : float
        [-]; the run stops with ``InstabilityError`` once the kinetic energy exceeds this
        many times the energy put in (a runaway step).
    """

    def __init__(self, model, *, damping: str = "local", damping_coefficient: float = 0.8,
                 damping_frequency: float | None = None, time_step_safety: float = 0.8,
                 dt: float | None = None, mass_scaling: bool = False,
                 mass_scaling_dt: float | None = None,
                 mass_scaling_quantile: float | None = None,
                 guard_factor: float = GUARD_FACTOR):
        require(damping in DAMPING_KINDS, "solver.damping", damping,
                f"one of {sorted(DAMPING_KINDS)}")
        require(np.isfinite(damping_coefficient) and 0.0 <= damping_coefficient < 1.0,
                "solver.damping_coefficient", damping_coefficient, "must lie in [0, 1)")
        require(np.isfinite(time_step_safety) and 0.0 < time_step_safety <= 1.0,
                "solver.time_step_safety", time_step_safety, "must lie in (0, 1]")
        if damping == "viscous":
            require(damping_frequency is not None and np.isfinite(damping_frequency)
                    and damping_frequency > 0, "solver.damping_frequency", damping_frequency,
                    "viscous damping needs a frequency > 0 [Hz]")
        if dt is not None:
            require(np.isfinite(dt) and dt > 0, "solver.dt", dt, "must be > 0 [s]")
        if mass_scaling_quantile is not None:
            require(np.isfinite(mass_scaling_quantile) and 0.0 < mass_scaling_quantile <= 1.0,
                    "solver.mass_scaling_quantile", mass_scaling_quantile, "must lie in (0, 1]")
        self.model = model
        self.damping = damping
        self.damping_coefficient = float(damping_coefficient)
        self.damping_frequency = damping_frequency
        self.time_step_safety = float(time_step_safety)
        self.dt_override = dt
        self.mass_scaling = bool(mass_scaling)
        self.mass_scaling_dt = mass_scaling_dt
        self.mass_scaling_quantile = mass_scaling_quantile
        self.guard_factor = float(guard_factor)
        self.info: dict = {}
        self._k_extra = np.zeros(model.node_count)
        self._probes: dict = {}
        self._rows: dict = {}
        self.acc = np.zeros(ks.ENERGY_SIZE)
        self.energy0: float | None = None
        # arrays derived from the model's zones and from node_mass for the vectorised
        # passes (zone rows, per-DOF mass): built by _derived when what they come from is a
        # different object, not at every _kernel_args call
        self._derived_src: tuple = ()
        #: the Contacts, set by :func:`dfem.mechanics.contact.driver.attach`; when given,
        #: :meth:`run` delegates to :func:`dfem.mechanics.contact.driver.run_with_contacts`
        self.contacts = None
        #: arrays handed, as one tuple, to the contact slot of the kernel loop
        #: (:func:`dfem.mechanics.kernels.interactions.interaction_forces`); empty without contacts
        self.contact_arrays: tuple = ()
        self._servo = None  # the servo table, made by _update_time_step (_build_servo)
        self._update_time_step()

    # ------------------------------------------------------------------ time step
    def add_stiffness_contribution(self, node_k_extra) -> None:
        """Add per-node stiffness [N/m/m], shape (node_count,), to the time-step estimate.

        THE contact hook for the critical step: give, per node, the Gershgorin row sum of
        the attached contact stiffness (for a contact of stiffness ``k = max(kn, ks) L``
        between two nodes add ``2 k`` to both; against ground or a fixed body add ``k``).
        Rigid-body slaved nodes count towards their body. Recomputes ``dt`` and servo gains.
        """
        k = np.asarray(node_k_extra, float)
        require(k.shape == (self.model.node_count,) and bool(np.all(k >= 0)),
                "node_k_extra", k.shape, f"({self.model.node_count},) array of values >= 0")
        self._k_extra = self._k_extra + k
        self._update_time_step()

    def node_stiffness(self) -> np.ndarray:
        """(n,) [N/m/m] Gershgorin bound of zones + springs + added contributions."""
        m = self.model
        k = np.zeros(m.node_count)
        k[: m.deformable_node_count] = m.node_k
        ks_ = m.spring_k.max(axis=1) if len(m.spring_k) else np.zeros(0)
        two_ended = m.spring_b >= 0
        np.add.at(k, m.spring_a, np.where(two_ended, 2.0, 1.0) * ks_)
        np.add.at(k, m.spring_b[two_ended], 2.0 * ks_[two_ended])
        return k + self._k_extra

    def _update_time_step(self) -> None:
        m = self.model
        s = self.time_step_safety
        k = self.node_stiffness()
        n_def = m.deformable_node_count
        kd = k[:n_def]
        free = np.any(m.node_mode == 0, axis=1) if n_def else np.zeros(0, bool)
        with np.errstate(divide="ignore"):
            dt_nodes = 2.0 * np.sqrt(m.node_mass / kd) if n_def else np.zeros(0)
        dt_def = dt_nodes[free].min() if free.any() else np.inf
        dt_body = np.inf
        for b in range(m.body_count):
            idx = m.body_nodes(b)
            r = m.slave_r[m.body_node_ptr[b]:m.body_node_ptr[b + 1]]
            kt = k[idx].sum()
            kr = (k[idx] * (r**2).sum(axis=1)).sum()
            fr = m.body_mode[b] == 0
            w2 = fr[0] * kt / m.body_mass[b] + fr[1] * kt / m.body_mass[b]
            w2 += fr[2] * kr / m.body_inertia[b]
            if w2 > 0:
                dt_body = min(dt_body, 2.0 / np.sqrt(w2))
        dt_crit = min(dt_def, dt_body)
        self.info["dt_critical"] = dt_crit
        self.node_mass = np.array(m.node_mass)
        if self.mass_scaling and n_def:
            q = self.mass_scaling_quantile
            if q is not None and self.mass_scaling_dt is None:
                # heavier nodes only: never below the physical mass, and the rigid bodies'
                # own limit still holds
                target = min(s * float(np.quantile(dt_nodes[free], q)) if free.any()
                             else s * dt_crit, s * dt_body)
                self.node_mass = np.maximum(m.node_mass, kd * (target / (2.0 * s)) ** 2)
            else:
                target = self.mass_scaling_dt or s * dt_crit
                self.node_mass = np.maximum(kd * (target / (2.0 * s)) ** 2, 1e-300)
            ratio = self.node_mass / m.node_mass
            self.info["mass_scaling"] = {
                "dt": target, "mass_ratio_min": float(ratio.min()),
                "mass_ratio_max": float(ratio.max()),
                "added_mass_fraction": float(self.node_mass.sum() / m.node_mass.sum() - 1.0)}
            dt = target
        else:
            self.info.pop("mass_scaling", None)
            dt = s * dt_crit
        if self.dt_override is not None:
            dt = self.dt_override
        require(np.isfinite(dt), "solver.dt", dt,
                "no stiffness to set the time step: give dt= or attach springs")
        self.dt = float(dt)
        self.info["dt"] = self.dt
        self._build_servo(k)

    def _build_servo(self, k, keep_target: bool = False) -> None:
        """The servo table the kernel reads: (dof, target force, gain, max speed,
        1 / integral steps, integral velocity, target stiffness, reference position).

        The last three columns are state (the PI integral, written by the kernel, and the
        moving target of :meth:`set_servo_stiffness`) and are kept; ``keep_target`` keeps
        the current target forces too (else the ServoSpec's)."""
        m = self.model
        old = self._servo
        servo = np.zeros((m.body_count, ks.SERVO_COLUMNS))
        if old is not None and old.shape == servo.shape:
            servo[:, 5:] = old[:, 5:]
        for b, sv in enumerate(m.body_servo):
            if sv is None:
                continue
            # the loop sees the stiffness on the body plus the target's own (a constant
            # normal stiffness test moves its target with the body)
            kb = k[m.body_nodes(b)].sum() + abs(servo[b, 6])
            gain = sv.gain
            if gain is None:
                # no stiffness yet (contacts are attached after the solver is made): the
                # servo waits with gain 0 until add_stiffness_contribution gives it some
                gain = sv.gain_factor / (kb * self.dt) if kb > 0 else 0.0
            target = old[b, 1] if keep_target and old is not None else sv.target_force
            servo[b, :5] = (sv.dof, target, gain, sv.max_speed,
                            1.0 / sv.integral_steps if sv.integral_steps > 0 else 0.0)
        self._servo = servo
        self.info["servo_gain"] = servo[:, 2].copy()

    def set_servo_stiffness(self, body: int, stiffness: float, position: float) -> None:
        """Let ``body``'s servo target move with the body: target force + ``stiffness`` x
        (q - ``position``) [N/m per m], q the servo DOF, never past zero (a platen does not
        pull). A constant normal stiffness test: stiffness = push x k_n x area. The gain is
        re-sized for the body's stiffness plus this one."""
        require(0 <= body < self.model.body_count and self.model.body_servo[body] is not None,
                "servo.body", body, "a rigid body with a servo")
        require(np.isfinite(stiffness), "servo.stiffness", stiffness, "a finite number")
        self._servo[body, 6:8] = (float(stiffness), float(position))
        self._build_servo(self.node_stiffness(), keep_target=True)

    def set_servo_target(self, body: int, force: float) -> None:
        """Change the target force [N/m] of ``body``'s servo (signed as
        ``ModelBuilder.servo_body`` makes it: push x stress x area) for the next steps."""
        require(0 <= body < self.model.body_count and self.model.body_servo[body] is not None,
                "servo.body", body, "a rigid body with a servo")
        self._servo[body, 1] = float(force)

    # ------------------------------------------------------------------ histories
    def add_history(self, name: str, probe=None) -> None:
        """Record a scalar each history row: ``probe(model, state, solver) -> float``, or a
        named probe (``probe=None`` uses ``name``): "time", "step", "kinetic_energy",
        "strain_energy", "spring_energy", "damping_work", "boundary_work",
        "energy_error", "unbalanced_ratio", "node_ux:i", "node_uy:i", "node_vx:i",
        "node_vy:i", "body_x:b", "body_y:b", "body_theta:b", "body_vx:b", "body_vy:b",
        "body_omega:b", "body_fx:b", "body_fy:b", "body_torque:b"."""
        spec = name if probe is None else probe
        if isinstance(spec, str):
            spec = _named_probe(spec)
        require(callable(spec), f"history.{name}", probe, "a callable or a named probe")
        self._probes[name] = spec
        self._rows[name] = []

    @property
    def history(self) -> dict:
        """Recorded histories, name -> (rows,) numpy array."""
        return {k: np.array(v) for k, v in self._rows.items()}

    def _record(self, state) -> None:
        for k, p in self._probes.items():
            self._rows[k].append(float(p(self.model, state, self)))

    # ------------------------------------------------------------------ energy
    def energy(self) -> dict:
        """Energy terms [J/m]: strain, kinetic, spring (stored), damping work, boundary work
        (external + contact/spring + reactions), initial energy and the balance error."""
        a = self.acc
        # works reported at time t (the kinetic and strain energies' time): drop the second
        # half of the last step's increments
        w = {k: a[i] - a[i + 4] for k, i in (("external_work", ks.W_EXT),
                                              ("contact_work", ks.W_CONTACT),
                                              ("damping_work", ks.W_DAMP),
                                              ("reaction_work", ks.W_REACT))}
        wb = w["external_work"] + w["contact_work"] + w["reaction_work"]
        e0 = self.energy0 or 0.0
        stored = a[ks.E_STRAIN] + a[ks.E_KIN] + w["damping_work"]
        # scale: the energy in play now (stored spring energy included, so the error of an
        # oscillator is not divided by a vanishing kinetic energy at its turning points)
        scale = max(abs(e0) + abs(wb), abs(stored) + a[ks.E_SPRING], 1e-300)
        return {"strain": a[ks.E_STRAIN], "kinetic": a[ks.E_KIN], "spring": a[ks.E_SPRING],
                **w, "boundary_work": wb, "initial": e0,
                "balance_error": abs(e0 + wb - stored) / scale}

    def unbalanced_ratio(self) -> float:
        """Largest unbalanced force over free DOFs / mean force magnitude per DOF."""
        return self.acc[ks.F_UNBAL] / max(self.acc[ks.F_MEAN], 1e-300)

    def _initial_energy(self, state) -> float:
        m = self.model
        e = 0.0
        if m.zone_count:
            s, eps = zone_stress(state.node_x, m.zone_nodes, m.zone_dndx, m.zone_lam, m.zone_mu,
                                 corotated=True)
            e += 0.5 * float((m.zone_area * (s[:, 0] * eps[:, 0] + s[:, 1] * eps[:, 1]
                                             + 2 * s[:, 2] * eps[:, 2])).sum())
        n = m.deformable_node_count
        e += 0.5 * float((self.node_mass * (state.node_v[:n] ** 2).sum(axis=1)).sum())
        e += 0.5 * float((m.body_mass[:, None] * state.body_v[:, :2] ** 2).sum())
        e += 0.5 * float((m.body_inertia * state.body_v[:, 2] ** 2).sum())
        return e

    # ------------------------------------------------------------------ run
    def use_parallel(self) -> bool:
        return numba.get_num_threads() > 1 and self.model.zone_count >= PARALLEL_MIN_ZONES

    def _derived(self) -> None:
        """The vectorised passes' arrays, rebuilt only when the arrays they are made from
        are other objects than last time (the model is frozen; a new ``node_mass`` comes
        from the time-step update or a checkpoint, a new model from ``with_controls``):
        the zone rows of :func:`dfem.mechanics.kernels.zones.zone_forces_soa` with the zones' fixed
        data, and the per-DOF mass and scratch rows of
        :func:`dfem.mechanics.kernels.step.nodes_vec`."""
        m = self.model
        src = (m.zone_dndx, m.zone_area, m.zone_lam, m.zone_mu, self.node_mass)
        if len(src) == len(self._derived_src) and all(
                a is b for a, b in zip(src, self._derived_src, strict=True)):
            return
        self._zone_in, self._zone_out = kz.zone_soa_arrays(m.zone_dndx, m.zone_area,
                                                           m.zone_lam, m.zone_mu)
        # the mass of each deformable DOF (x, y side by side) and the node pass's scratch
        self._node_mass2 = np.repeat(np.asarray(self.node_mass, dtype=float), 2)
        self._node_rows = np.zeros((5, self._node_mass2.shape[0]))
        self._derived_src = src

    def _kernel_args(self, state):
        m = self.model
        self._derived()
        zones = (m.zone_nodes, m.zone_dndx, m.zone_area, m.zone_lam, m.zone_mu,
                 m.node_zone_ptr, m.node_zone_idx, self._zone_in, self._zone_out)
        n = m.node_count
        if not hasattr(self, "_work") or self._work[0].shape[0] != n:
            self._work = (np.zeros((n, 2)), np.zeros((n, 2)))
        nodes = (state.node_x, state.node_v, state.node_f, self._work[0], self._work[1],
                 m.node_fe, _ro(self.node_mass), m.node_mode, m.node_vpres, self._node_rows,
                 self._node_mass2)
        bodies = (state.body_q, state.body_v, state.body_f, m.body_mass, m.body_inertia,
                  m.body_fe, m.body_mode, m.body_vpres, self._servo, m.body_node_ptr,
                  m.slave_r)
        springs = (m.spring_a, m.spring_b, m.spring_k, m.spring_rest, m.spring_anchor)
        loads = (m.seg_nodes, m.seg_pressure)
        c = self.damping_coefficient
        cv = 4 * np.pi * (self.damping_frequency or 0.0) * c if self.damping == "viscous" else 0.0
        damping = np.array([DAMPING_KINDS[self.damping], c, cv])
        return zones, nodes, bodies, springs, self.contact_arrays, loads, damping

    def run(self, state, steps: int, *, history_every: int | None = None):
        """Advance ``state`` in place by ``steps`` steps; record histories every
        ``history_every`` steps (default: once at the end). Returns ``state``.

        Raises :class:`InstabilityError` at the first non-finite or runaway kinetic energy;
        ``state`` and the histories recorded so far stay available.
        """
        require(isinstance(steps, int | np.integer) and steps >= 0, "steps", steps,
                "an integer >= 0")
        state.place_slaves(self.model)
        if self.energy0 is None:
            self.energy0 = self._initial_energy(state)
            if self._probes and not any(self._rows.values()):
                self._record(state)
        chunk = int(history_every or steps or 1)
        require(chunk > 0, "history_every", history_every, "an integer > 0")
        if self.contacts is not None:  # contacts: broad-phase refresh between chunks
            from dfem.mechanics.contact.driver import run_with_contacts

            return run_with_contacts(self, state, self.contacts, steps, chunk=chunk,
                                     callback=self._record)
        args = self._kernel_args(state)
        par = self.use_parallel()
        floor = self._energy_floor()
        done = 0
        while done < steps:
            n = min(chunk, steps - done)
            with warnings.catch_warnings():  # see zones_and_nodes_ser: expected at compile
                warnings.simplefilter("ignore", NumbaPerformanceWarning)
                # None: the serial pass alone is compiled (dfem.mechanics.kernels.step.zone_pass)
                k, status = ks.run_steps(n, self.dt, True if par else None, *args, self.acc,
                                         self.energy0 + floor, self.guard_factor)
            done += k
            state.step += k
            state.time += k * self.dt
            if status != ks.STATUS_OK:
                self._record(state)
                raise self._instability(state, status)
            self._record(state)
        return state

    def run_to_equilibrium(self, state, *, ratio: float = 1e-6, max_steps: int = 1_000_000,
                           check_every: int = 200):
        """Run until :meth:`unbalanced_ratio` < ``ratio``; returns the steps taken."""
        taken = 0
        while taken < max_steps:
            self.run(state, min(check_every, max_steps - taken))
            taken += min(check_every, max_steps - taken)
            if self.unbalanced_ratio() < ratio:
                break
        return taken

    def _energy_floor(self) -> float:
        # energy of a 1e-9 strain over the model: far above round-off (~1e-32 relative),
        # far below anything physical; keeps the runaway guard quiet on a model at rest.
        m = self.model
        e = 0.5 * float((m.zone_young * m.zone_area).sum()) * 1e-18
        return e + 0.5 * float(m.body_mass.sum()) * 1e-18 + 1e-300

    def _instability(self, state, status, what: str | None = None) -> InstabilityError:
        m = self.model
        speed = np.linalg.norm(state.node_v, axis=1)
        speed = np.where(np.isfinite(speed), speed, np.inf)
        node_block = m.node_block()
        worst = int(node_block[int(np.argmax(speed))]) if len(speed) else -1
        if what is None:
            what = ("kinetic energy is not finite" if status == ks.STATUS_NONFINITE else
                    f"kinetic energy exceeds {self.guard_factor:g} x the energy put in")
        ms = self.info.get("mass_scaling")
        if ms:  # the step that matters is the one of the scaled masses
            crit = (f"critical step with the scaled masses {ms['dt'] / self.time_step_safety:.4g}"
                    f" s (unscaled {self.info['dt_critical']:.4g} s)")
        else:
            crit = f"computed critical step {self.info['dt_critical']:.4g} s"
        if self.damping == "local" and self.damping_coefficient > 0.0:
            a = self.damping_coefficient
            crit += (f"; with local damping {a:g} the explicit step is stable only below "
                     f"1/sqrt(1 + {a:g}) = {local_damping_step_fraction(a):.3g} of the true "
                     f"critical step")
        msg = (f"unstable run at step {state.step} (t = {state.time:.6g} s): {what}; worst "
               f"block {worst} (largest velocity). dt = {self.dt:.4g} s, {crit}: lower "
               f"solver.time_step_safety (now "
               f"{self.time_step_safety}), lower contact/spring stiffness, or remove very small "
               f"zones; with dt= given, use a smaller dt")
        return InstabilityError(msg, step=state.step, block=worst, state=state)


def _named_probe(spec: str):
    name, _, arg = spec.partition(":")
    energy = {"strain_energy": "strain", "kinetic_energy": "kinetic", "spring_energy": "spring",
              "damping_work": "damping_work", "boundary_work": "boundary_work",
              "energy_error": "balance_error"}
    if name in energy:
        return lambda m, s, sv: sv.energy()[energy[name]]
    if name == "time":
        return lambda m, s, sv: s.time
    if name == "step":
        return lambda m, s, sv: s.step
    if name == "unbalanced_ratio":
        return lambda m, s, sv: sv.unbalanced_ratio()
    try:
        i = int(arg)
    except ValueError:
        raise DfemInputError("history", spec, "a named probe, e.g. 'node_uy:12'") from None
    node = {"node_ux": lambda m, s: s.node_x[i, 0] - m.node_x0[i, 0],
            "node_uy": lambda m, s: s.node_x[i, 1] - m.node_x0[i, 1],
            "node_vx": lambda m, s: s.node_v[i, 0], "node_vy": lambda m, s: s.node_v[i, 1],
            "body_x": lambda m, s: s.body_q[i, 0], "body_y": lambda m, s: s.body_q[i, 1],
            "body_theta": lambda m, s: s.body_q[i, 2], "body_vx": lambda m, s: s.body_v[i, 0],
            "body_vy": lambda m, s: s.body_v[i, 1], "body_omega": lambda m, s: s.body_v[i, 2],
            "body_fx": lambda m, s: s.body_f[i, 0], "body_fy": lambda m, s: s.body_f[i, 1],
            "body_torque": lambda m, s: s.body_f[i, 2]}
    if name not in node:
        raise DfemInputError("history", spec, f"one of {sorted(node) + sorted(energy)}")
    f = node[name]
    return lambda m, s, sv: f(m, s)
