"""A gravity model of a specimen polygon: fixed base, rollers on the sides, gravity down.

Used by the slope scene (:mod:`dfem.labtests.slope`) and by the limit-equilibrium checks:
any scene whose ``specimen`` is a polygon (``shape = "polygon"``) becomes a model whose
bottom nodes (at the lowest y) are fixed in x and y, whose nodes on the leftmost and
rightmost x are fixed in x (rollers), under gravity ``(0, -g)``. Then the elastic stage
brings it to gravity equilibrium with no contact able to fail or slip
(:func:`dfem.labtests.srm.set_unbreakable`); the strengths are switched on afterwards.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dfem.labtests import srm
from dfem.labtests.base import build_common


@dataclass
class GravityModel:
    meshed: object
    model: object
    solver: object
    contacts: object
    state: object
    setup_time_s: float
    #: model node indices of the monitored points (name -> node)
    monitors: dict
    #: steps of the elastic stage and whether it met its ratio
    elastic_steps: int = 0
    elastic_settled: bool = False

    @property
    def watch(self) -> np.ndarray:
        """The nodes the failure criterion watches: every deformable node."""
        return np.arange(self.model.deformable_node_count)


def nearest_boundary_node(model, point) -> int:
    """The deformable boundary node nearest to ``point`` [m]."""
    bn = np.unique(np.asarray(model.bnd_nodes))
    x = model.node_x0[bn]
    return int(bn[np.argmin(np.hypot(x[:, 0] - point[0], x[:, 1] - point[1]))])


def build_gravity(scene, gravity: float, points: dict) -> GravityModel:
    """The model of ``scene`` (a polygon specimen) under gravity ``gravity`` [m/s^2], with
    the monitored ``points`` (name -> (x, y) [m]) mapped to their nearest boundary nodes."""
    outline = np.asarray(scene.specimen.vertices, float)
    x0, x1 = outline[:, 0].min(), outline[:, 0].max()
    y0 = outline[:, 1].min()
    eps = 1e-9 * float(np.ptp(outline, axis=0).max())

    def supports(b, meshed):
        b.fix(lambda x, y: y <= y0 + eps, "xy")
        b.fix(lambda x, y: (x <= x0 + eps) | (x >= x1 - eps), "x")
        b.set_gravity((0.0, -float(gravity)))
        return {}

    meshed, model, solver, contacts, state, _, t = build_common(scene, supports)
    mon = {k: nearest_boundary_node(model, p) for k, p in points.items()}
    return GravityModel(meshed, model, solver, contacts, state, t, mon)


def elastic_stage(gm: GravityModel, *, ratio: float, max_steps: int,
                  check_every: int = 500, callback=None) -> np.ndarray:
    """Gravity equilibrium with no contact able to fail or slip; returns the materials'
    real strengths (:func:`dfem.labtests.srm.material_strengths`, taken before they were
    raised) for :func:`dfem.labtests.srm.set_strengths` to switch on.

    Every contact law here is rate-independent, so the equilibrium does not depend on how
    it was reached; the unbalanced force ratio below ``ratio`` ends the stage.
    ``callback(state)`` runs every ``check_every`` steps."""
    from dfem.mechanics.contact.driver import run_with_contacts

    strengths = srm.material_strengths(gm.contacts)
    srm.set_unbreakable(gm.contacts)
    taken = 0
    while taken < max_steps:
        n = min(check_every, max_steps - taken)
        run_with_contacts(gm.solver, gm.state, gm.contacts, n, chunk=n)
        taken += n
        if callback is not None:
            callback(gm.state)
        if gm.solver.unbalanced_ratio() < ratio:
            gm.elastic_settled = True
            break
    gm.elastic_steps = taken
    return strengths
