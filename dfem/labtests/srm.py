"""Strength reduction to failure: trials at reduced strength, and the bisection on F.

The strength reduction method (SRM): the cohesion ``c``, the friction ``tan(phi)`` (and the
residual ``tan(phi_r)`` of broken bonds and unbonded joints) and, by default, the tensile
strength ``T`` of every contact (flaws and joints) are divided by a factor F; from the
gravity equilibrium the model is run until it is in equilibrium again or has failed. The
factor of safety is the F between the largest F found stable and the smallest found failed,
bisected to a stated tolerance.

The verdict of one trial (:func:`run_trial`), checked every ``check_every`` steps:

* **failed** as soon as a watched node has moved more than ``Criteria.displacement`` [m]
  since the trial began (a failing slope accelerates without bound, a stable one stops
  after an elastic-plastic adjustment far below it). The slope procedures watch every
  node, not only the monitored crest, face and toe: a wedge sliding out of the face
  between those points is a failure too (seen in the example slope: a 1 m wedge near the
  toe slid 1 cm while the three points moved 1.4 um);
* **stable** when the unbalanced force ratio (largest unbalanced force of a free degree of
  freedom over the mean force magnitude per degree of freedom,
  :meth:`dfem.solver.Solver.unbalanced_ratio`) is below ``Criteria.ratio`` and no
  monitored point has passed the displacement limit;
* **failed** (``"max_steps"``, not converged) when neither came within
  ``Criteria.max_steps`` steps: a slope still moving at that point is counted as failing,
  so a trial cut short never overstates F (it may understate it where a loose block far
  from the monitored points converges slowly; a larger ``max_steps`` tells). A verdict
  from the monitored displacement rate (failed when it does not decay) was tried and
  dropped: the rate of a block near its friction limit fluctuates from window to window,
  and it passed trials whose unbalanced force ratio was still 0.1, overstating the
  frictional planar case by 12 %.

Each trial starts from the same saved state (the gravity equilibrium), so the trials do
not depend on each other or on their order.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field

import numpy as np

import dfem.mechanics.contact  # noqa: F401  (the contact package first: it imports the kernels in order)
from dfem.errors import require
from dfem.mechanics.kernels import contact_layout as kc

#: the strength columns of the contact buffers (``Contacts.cp``): c, tan phi, T, tan phi_r
STRENGTH_COLUMNS = (kc.CP_C, kc.CP_TAN, kc.CP_T, kc.CP_TANR)
#: the same quantities in ``Contacts.mat_params`` (kn, ks, c, tan phi, T, tan phi_r), the
#: parameters of contacts the broad phase creates later
MAT_COLUMNS = (2, 3, 4, 5)
#: a strength [Pa] no stress of a slope reaches (the elastic stage): 1e20 Pa is 1e11 x
#: the stress under a 10 km column of rock, yet far from overflow in c (1 - D) + sn tan(phi)
UNBREAKABLE = 1.0e20
#: tan(phi_r) of the elastic stage: unbonded contacts then stick (a slip needs
#: |tau| > 1e6 sn)
UNBREAKABLE_TAN = 1.0e6


@dataclass(frozen=True)
class Criteria:
    """When a trial is in equilibrium or has failed (see the module docstring)."""

    ratio: float = 1.0e-5  #: unbalanced force ratio below which a trial is in equilibrium
    displacement: float = 0.1  #: [m] monitored displacement beyond which a trial failed
    max_steps: int = 200_000  #: steps after which an undecided trial counts as failed
    check_every: int = 500  #: steps between the checks

    def __post_init__(self):
        require(self.ratio > 0 and math.isfinite(self.ratio), "slope.equilibrium_ratio",
                self.ratio, "must be a number > 0")
        require(self.displacement > 0 and math.isfinite(self.displacement),
                "slope.failure_displacement", self.displacement, "must be a length > 0 [m]")
        require(self.max_steps >= 1, "slope.max_trial_steps", self.max_steps,
                "must be an integer >= 1")
        require(self.check_every >= 1, "slope.check_every", self.check_every,
                "must be an integer >= 1")


@dataclass
class Trial:
    """The outcome of one trial."""

    factor: float
    stable: bool
    reason: str  #: "equilibrium", "displacement" or "max_steps"
    steps: int
    displacement: float  #: [m] largest monitored displacement at the end
    ratio: float  #: unbalanced force ratio at the end
    cracks: dict = field(default_factory=dict)

    def row(self) -> dict:
        return {"factor": self.factor, "stable": self.stable, "reason": self.reason,
                "steps": self.steps, "displacement": self.displacement, "ratio": self.ratio,
                "cracks": dict(self.cracks)}


class Snapshot:
    """The arrays and scalars of a solver, state and contacts, to start trials from."""

    def __init__(self, solver, state, contacts):
        self.objs = (solver, state, contacts)
        self.saved = [_save(o) for o in self.objs]
        self.cracks = (list(contacts._cracks), list(contacts.crack_history))

    def restore(self) -> None:
        for o, snap in zip(self.objs, self.saved, strict=True):
            for k, v in snap.items():
                _put(o, k, v)
        contacts = self.objs[2]
        contacts._cracks, contacts.crack_history = (list(self.cracks[0]),
                                                    list(self.cracks[1]))


def _put(obj, k, v) -> None:
    """Set ``obj.k`` to a copy of ``v``: arrays in place where the shape and type match
    (the compiled kernels then see the same array objects and flags as before: no new
    compilation), else a new copy with ``v``'s write flag."""
    cur = getattr(obj, k, None)
    if isinstance(v, np.ndarray):
        if (isinstance(cur, np.ndarray) and cur.shape == v.shape and cur.dtype == v.dtype
                and cur.flags.writeable):
            cur[...] = v
            return
        new = np.array(v)
        new.flags.writeable = v.flags.writeable
        setattr(obj, k, new)
        return
    setattr(obj, k, copy.deepcopy(v))


def _save(obj) -> dict:
    return {k: copy.deepcopy(v) for k, v in vars(obj).items()
            if isinstance(v, np.ndarray | int | float | bool | type(None) | dict | list)}


def material_strengths(contacts) -> np.ndarray:
    """(materials, 4) c [Pa], tan phi, T [Pa], tan phi_r of every contact material (the
    values every contact of that material was built with). Take it before
    :func:`set_unbreakable`."""
    return np.array(contacts.mat_params[:, MAT_COLUMNS])


def set_strengths(contacts, strengths: np.ndarray, factor: float = 1.0, *,
                  tension: bool = True, tension_factor: float = 1.0, materials=None) -> None:
    """Every contact's strengths from its material's row of ``strengths``
    (:func:`material_strengths`) divided by ``factor`` (c, tan phi, tan phi_r; T too with
    ``tension``), T further multiplied by ``tension_factor``; the same for the materials of
    contacts made later. ``materials``: the material indices to change (None: all; the
    others keep their current values)."""
    require(factor > 0 and math.isfinite(factor), "srm.factor", factor, "must be > 0")
    require(tension_factor >= 0 and math.isfinite(tension_factor), "srm.tension_factor",
            tension_factor, "must be >= 0")
    n = contacts.count
    scale = np.array([1.0 / factor, 1.0 / factor,
                      (1.0 / factor if tension else 1.0) * tension_factor, 1.0 / factor])
    new = strengths * scale[None, :]
    nm = len(strengths)
    msel = np.ones(nm, bool) if materials is None else np.isin(np.arange(nm), list(materials))
    mat = contacts.ci[:n, kc.CI_MAT]
    sel = msel[mat]
    for j, col in enumerate(STRENGTH_COLUMNS):
        contacts.cp[:n, col] = np.where(sel, new[mat, j], contacts.cp[:n, col])
    for j, col in enumerate(MAT_COLUMNS):
        contacts.mat_params[:, col] = np.where(msel, new[:, j], contacts.mat_params[:, col])


def set_unbreakable(contacts) -> None:
    """The elastic stage: no contact fails or slips (c and T at :data:`UNBREAKABLE`,
    tan phi_r at :data:`UNBREAKABLE_TAN`); unbonded contacts may still open."""
    n = contacts.count
    contacts.cp[:n, kc.CP_C] = UNBREAKABLE
    contacts.cp[:n, kc.CP_T] = UNBREAKABLE
    contacts.cp[:n, kc.CP_TANR] = UNBREAKABLE_TAN
    contacts.mat_params[:, 2] = UNBREAKABLE
    contacts.mat_params[:, 4] = UNBREAKABLE
    contacts.mat_params[:, 5] = UNBREAKABLE_TAN


def displacement(state, monitors, x_start) -> float:
    """Largest displacement [m] of the monitored nodes from ``x_start``."""
    d = state.node_x[monitors] - x_start
    return float(np.max(np.hypot(d[:, 0], d[:, 1]))) if len(d) else 0.0


def run_trial(solver, state, contacts, monitors, criteria: Criteria, *, factor: float = 1.0,
              callback=None) -> Trial:
    """Run from the current state to equilibrium or failure (module docstring).

    ``callback(state)`` runs after every check (history rows, frames)."""
    from dfem.mechanics.contact.driver import run_with_contacts

    monitors = np.asarray(monitors, np.int64)
    x0 = np.array(state.node_x[monitors])
    taken = 0
    d = 0.0
    r = math.inf
    reason = "max_steps"
    while taken < criteria.max_steps:
        n = min(criteria.check_every, criteria.max_steps - taken)
        run_with_contacts(solver, state, contacts, n, chunk=n)
        taken += n
        d = displacement(state, monitors, x0)
        r = solver.unbalanced_ratio()
        if callback is not None:
            callback(state)
        if d > criteria.displacement:
            reason = "displacement"
            break
        if r < criteria.ratio:
            reason = "equilibrium"
            break
    return Trial(factor, reason == "equilibrium", reason, taken, d, r,
                 contacts.crack_counts())


def bisect_factor(trial, *, start: float = 1.0, tolerance: float = 0.01,
                  max_trials: int = 40) -> dict:
    """The factor of safety by bisection between a stable and a failed trial.

    ``trial(F) -> Trial``. The bracket is found by doubling (from a stable ``start``) or
    halving (from a failed one), then halved until ``(failed - stable) <= tolerance x
    stable``. Returns ``factor_of_safety`` (the bracket's middle),
    ``factor_of_safety_tolerance`` (half its width, [-]: the true limit lies within it of
    the middle), ``stable_factor``, ``failed_factor`` and ``trials`` (every trial's row)."""
    require(0 < tolerance < 1, "slope.srm_tolerance", tolerance, "must lie in (0, 1)")
    rows: list[Trial] = []

    def run(F):
        t = trial(F)
        rows.append(t)
        return t.stable

    F = float(start)
    lo = hi = None
    if run(F):
        lo = F
        while hi is None and len(rows) < max_trials:
            F *= 2.0
            if run(F):
                lo = F
            else:
                hi = F
    else:
        hi = F
        while lo is None and len(rows) < max_trials:
            F *= 0.5
            if run(F):
                lo = F
            else:
                hi = F
    converged = lo is not None and hi is not None
    while converged and hi - lo > tolerance * lo and len(rows) < max_trials:
        mid = 0.5 * (lo + hi)
        if run(mid):
            lo = mid
        else:
            hi = mid
    done = converged and hi - lo <= tolerance * lo
    return {
        "factor_of_safety": 0.5 * (lo + hi) if converged else None,
        "factor_of_safety_tolerance": 0.5 * (hi - lo) if converged else None,
        "srm_tolerance": tolerance,
        "srm_converged": bool(done),
        "stable_factor": lo,
        "failed_factor": hi,
        "trials": [t.row() for t in rows],
    }


def factor_of_safety(gm, strengths: np.ndarray, criteria: Criteria, *, tolerance: float = 0.01,
                     tension: bool = True, start: float = 1.0, on_trial=None,
                     before_trial=None, callback=None) -> dict:
    """The SRM factor of safety of a :class:`dfem.labtests.slope_model.GravityModel` whose
    state is the gravity equilibrium of the elastic stage; ``strengths`` the materials'
    real ones (:func:`material_strengths`). Every trial starts from that state (its step
    counter and clock go on from the trial before, so histories and frames stay in
    order); ``before_trial(F)`` runs before, ``callback(state)`` at every check and
    ``on_trial(trial)`` after each trial. The model is left in the state of the failed
    trial of the smallest F among those that failed by displacement (else among all that
    failed; the elastic state if none failed), so the pictures show the mechanism."""
    snap = Snapshot(gm.solver, gm.state, gm.contacts)
    monitors = gm.watch
    failed: list = []
    clock = [gm.state.step, gm.state.time]

    def trial(F):
        snap.restore()
        gm.state.step, gm.state.time = clock
        set_strengths(gm.contacts, strengths, F, tension=tension)
        if before_trial is not None:
            before_trial(F)
        t = run_trial(gm.solver, gm.state, gm.contacts, monitors, criteria, factor=F,
                      callback=callback)
        clock[:] = [gm.state.step, gm.state.time]
        # the picture's mechanism: the smallest F that failed by moving (a trial cut short
        # by max_steps may show too little), else the smallest F that failed at all
        rank = (t.reason != "displacement", F)
        if not t.stable and (not failed or rank <= failed[0][0]):
            failed[:] = [(rank, Snapshot(gm.solver, gm.state, gm.contacts))]
        if on_trial is not None:
            on_trial(t)
        return t

    res = bisect_factor(trial, start=start, tolerance=tolerance)
    if failed:
        failed[0][1].restore()
        gm.state.step, gm.state.time = clock  # the cycles of every trial, in order
    return res
