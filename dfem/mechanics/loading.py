"""Loads and boundary conditions: node selection, tractions, rigid polygons, servo specs.

Pure numpy helpers used by :class:`dfem.mechanics.builder.ModelBuilder`; units per unit thickness.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dfem.errors import DfemInputError, require

DOF_NAMES = {"x": 0, "y": 1, "r": 2}


def select_nodes(node_x, nodes, key: str) -> np.ndarray:
    """Node indices from a predicate ``f(x, y) -> bool array``, a bool mask or indices.

    Raises :class:`DfemInputError` (naming ``key``) if the set is empty or out of range.
    """
    n = len(node_x)
    if callable(nodes):
        mask = np.asarray(nodes(node_x[:, 0], node_x[:, 1]), dtype=bool)
        if mask.shape != (n,):
            mask = np.broadcast_to(mask, (n,))
        idx = np.flatnonzero(mask)
    else:
        arr = np.asarray(nodes)
        if arr.dtype == bool:
            require(arr.shape == (n,), key, arr.shape, f"a bool mask must have shape ({n},)")
            idx = np.flatnonzero(arr)
        else:
            idx = np.unique(arr.astype(np.int64).ravel())
            if len(idx) and (idx[0] < 0 or idx[-1] >= n):
                raise DfemInputError(key, f"indices {idx[0]}..{idx[-1]}",
                                     f"node indices must lie in [0, {n})")
    require(len(idx) > 0, key, "empty node set", "the selection must contain at least one node")
    return idx


def parse_dofs(dofs: str, key: str, allowed: str = "xy") -> list[int]:
    """``"xy"`` -> [0, 1]; ``"r"`` is the rotation of a rigid body."""
    require(isinstance(dofs, str) and len(dofs) > 0 and all(c in allowed for c in dofs),
            key, dofs, f"a string of the letters {allowed!r}")
    return sorted({DOF_NAMES[c] for c in dofs})


def segment_forces(node_x, seg_nodes, traction) -> np.ndarray:
    """Consistent nodal forces (n, 2) [N/m] of a uniform traction [Pa] on P1 segments.

    Each segment a-b of length L gives ``t L / 2`` to both ends (exact for P1 shape
    functions and uniform traction), on the reference configuration (dead load).
    """
    f = np.zeros((len(node_x), 2))
    seg_len = np.linalg.norm(node_x[seg_nodes[:, 1]] - node_x[seg_nodes[:, 0]], axis=1)
    half = 0.5 * seg_len[:, None] * np.asarray(traction, float)[None, :]
    np.add.at(f, seg_nodes[:, 0], half)
    np.add.at(f, seg_nodes[:, 1], half)
    return f


def polygon_properties(vertices) -> tuple[float, np.ndarray, float]:
    """(area [m^2], centroid (2,) [m], polar second moment about the centroid [m^4]).

    Counter-clockwise vertices give positive area; clockwise ones are accepted and reversed
    by the caller.
    """
    v = np.asarray(vertices, float)
    x, y = v[:, 0], v[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    area = 0.5 * cross.sum()
    cx = ((x + xn) * cross).sum() / (6 * area)
    cy = ((y + yn) * cross).sum() / (6 * area)
    ixx = ((y * y + y * yn + yn * yn) * cross).sum() / 12.0
    iyy = ((x * x + x * xn + xn * xn) * cross).sum() / 12.0
    j0 = ixx + iyy  # about the origin
    jc = j0 - area * (cx * cx + cy * cy)
    return float(area), np.array([cx, cy]), float(jc)


@dataclass(frozen=True)
class ServoSpec:
    """Servo on one rigid-body DOF: hold the force ``target_stress * area`` on the body.

    The body's velocity in ``dof`` is ``gain * (F_target + F_body)``, where ``F_body`` is
    the force the model exerts on the body and ``F_target = -target_stress * area *
    direction`` (compression positive when the platen pushes along ``-direction``).
    With ``gain=None`` the solver picks ``gain = gain_factor / (k_body dt)``, k_body the
    stiffness attached to the body; ``k gain dt < 1`` makes the discrete force error decay
    monotonically, and ``gain_factor`` < 1 leaves margin for the specimen's own dynamics.

    ``integral_steps`` (> 0) adds integral action: the proportional velocity is also summed,
    divided by ``integral_steps``, every step, and the sum is added to the body's velocity
    (a PI controller with integral time ``integral_steps * dt``). A proportional servo
    holding a specimen that dilates at rate ``v`` lags by ``v / gain`` in force; the
    integral removes that lag for a steady rate (docs/theory.md, "Servo").
    ``integral_steps = 0`` is the proportional servo alone.
    """

    dof: int
    target_force: float
    gain: float | None = None
    gain_factor: float = 0.2
    max_speed: float = np.inf
    integral_steps: float = 0.0
