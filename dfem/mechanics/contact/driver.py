"""Run a :class:`dfem.mechanics.solver.Solver` with contacts.

The contact kernel sits in the solver's interaction slot
(:func:`dfem.mechanics.kernels.interactions.interaction_forces` calls
:func:`dfem.mechanics.kernels.contacts.contact_step` when it is given contact arrays), and
:func:`dfem.mechanics.kernels.step.run_steps` ends a chunk early with ``STATUS_CONTACTS`` when the
contact layer needs Python (broad-phase rebuild or buffer growth). This module hands the
contact arrays to the solver, gives it the contact stiffness for the critical step, and
runs the chunk loop that refreshes the contacts between chunks.
"""

from __future__ import annotations

import numba
import numpy as np

from dfem.mechanics.kernels import step as ks


def attach(solver, contacts) -> None:
    """Give the solver the contact stiffness for its critical time step (once per solver
    and contacts) and the contacts, so that ``solver.run`` includes them."""
    if getattr(solver, "_contacts_attached", None) is not contacts:
        solver.add_stiffness_contribution(contacts.node_stiffness())
        solver._contacts_attached = contacts
    solver.contact_arrays = contacts.kernel_args()
    solver.contacts = contacts  # Solver.run then delegates to run_with_contacts


def run_with_contacts(solver, state, contacts, steps: int, *, chunk: int = 2000,
                      callback=None):
    """Advance a model with contacts by a number of steps.

    Chunks that end early for a contact refresh are resumed to the chunk boundary.

    Parameters
    ----------
    solver : Solver
        The solver of the model.
    state : State
        The state to advance, in place.
    contacts : Contacts
        The contacts (:meth:`dfem.Contacts.build`); attached to the solver if not yet.
    steps : int
        Number of explicit steps.
    chunk : int
        Steps between broad-phase contact refreshes and ``callback`` calls.
    callback : callable or None
        ``callback(state)`` after every chunk and at the end (e.g. to record a history).

    Returns
    -------
    State
        ``state``, advanced.

    Raises
    ------
    InstabilityError
        On a non-finite or runaway step.
    """
    attach(solver, contacts)
    m = solver.model
    # compiled (State.place_slaves costs ~0.1 ms, ~1 % of a 100-step chunk of the paper's
    # direct shear specimen); the same formulas as the step's own placement
    ks.place_slaves(state.body_q, state.body_v, m.body_node_ptr, m.slave_r, state.node_x,
                    state.node_v)
    if solver.energy0 is None:
        solver.energy0 = solver._initial_energy(state)
    par = solver.use_parallel()
    contacts.set_run(solver.dt, parallel=par, time=state.time, step=state.step)
    threads = numba.get_num_threads()
    if not par:
        # the serial step loop: the contact prange loop then runs on one thread too
        numba.set_num_threads(1)
    try:
        _chunks(solver, state, contacts, steps, chunk, callback, par)
    finally:
        numba.set_num_threads(threads)
    return state


def _chunks(solver, state, contacts, steps, chunk, callback, par):
    floor = solver._energy_floor()
    x0 = solver.model.node_x0
    span = float(np.max(np.ptp(x0, axis=0))) if len(x0) else 1.0  # the model's size [m]
    done = 0
    while done < steps:
        n = min(chunk - done % chunk, steps - done)  # chunk ends on multiples of chunk
        solver.contact_arrays = contacts.kernel_args()
        args = list(solver._kernel_args(state))
        args[4] = solver.contact_arrays  # the contact slot of run_steps
        # None: the serial pass alone is compiled (dfem.mechanics.kernels.step.zone_pass)
        k, status = ks.run_steps(n, solver.dt, True if par else None, *args, solver.acc,
                                 solver.energy0 + floor, solver.guard_factor)
        done += k
        state.step += k
        state.time += k * solver.dt
        if status in (ks.STATUS_NONFINITE, ks.STATUS_RUNAWAY):
            raise solver._instability(state, status)
        _check_motion(solver, state, span)
        if contacts.pending:
            contacts.refresh(state)
        else:
            contacts.collect_cracks()
        if callback is not None and (done % chunk == 0 or done >= steps):
            callback(state)


#: a node farther than this many model sizes from where it started means a blow-up
RUNAWAY_SPANS = 100.0


def _check_motion(solver, state, span: float) -> None:
    """Raise the solver's InstabilityError when a node left the model (of size ``span``
    [m]) far behind.

    The energy guard compares kinetic energy with the work put in; a servo or a prescribed
    velocity that follows a blow-up puts in as much work as the blow-up gains, so that guard
    can miss it while the positions run off to 1e30 m and beyond (where contact detection
    would fail). Checked after every chunk: one pass over the node positions."""
    x0 = solver.model.node_x0
    if len(x0) == 0:
        return
    d = np.abs(state.node_x - x0)
    worst = float(d.max()) if np.all(np.isfinite(d)) else np.inf
    limit = RUNAWAY_SPANS * (span or 1.0)
    if worst > limit:
        raise solver._instability(
            state, None, what=f"a node moved {worst:.3g} m, more than {RUNAWAY_SPANS:g} x "
                              f"the model's size ({span:.3g} m)")
