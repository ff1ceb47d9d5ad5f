"""Model (static, built once) and State (dynamic); :class:`dfem.mechanics.builder.ModelBuilder`
assembles a Model by hand.

Node numbering: the deformable nodes of every BlockMesh added, in order, then the slaved
nodes of every rigid body (its polygon vertices, then any extra rigid points), body by
body. Rigid bodies thus appear to the contact layer as loops of node indices in the same
``node_x`` array as deformable blocks: ``model.block_loops[b]`` is a counter-clockwise loop
of node indices for every block b, deformable or rigid. Slaved nodes are placed from the
body pose each step and their forces are reduced to the body's force and torque.

All quantities are per unit thickness: masses [kg/m], forces [N/m], energies [J/m].
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np


def _ro(a):
    a = np.ascontiguousarray(a)
    a.flags.writeable = False
    return a


@dataclass(frozen=True)
class Model:
    """Static model data, made by :meth:`dfem.ModelBuilder.finalize`.

    Never mutated by the solver (the arrays are read-only). Sizes: n nodes (the ``n_def``
    deformable ones first, then the rigid bodies' slaved ones), m zones, nb blocks, nr rigid
    bodies. Units per unit thickness (plane strain).

    Attributes
    ----------
    node_x0 : ndarray, shape (n, 2)
        [m] reference positions.
    node_mass : ndarray, shape (n_def,)
        [kg/m] lumped (physical) masses of the deformable nodes.
    node_k : ndarray, shape (n_def,)
        [N/m/m] Gershgorin stiffness bound of the zones per node.
    node_mode : ndarray of int8, shape (n_def, 2)
        0 free, 1 prescribed velocity (fixed: velocity 0), per DOF.
    node_vpres : ndarray, shape (n_def, 2)
        [m/s] prescribed velocities.
    node_fe : ndarray, shape (n, 2)
        [N/m] static external forces (point loads, dead tractions, gravity).
    zone_nodes : ndarray of int, shape (m, 3)
        The zones' corner nodes, counter-clockwise.
    zone_dndx : ndarray, shape (m, 6)
        [1/m] shape-function gradients.
    zone_area : ndarray, shape (m,)
        [m^2].
    zone_lam, zone_mu : ndarray, shape (m,)
        [Pa] plane Lame constants.
    zone_density : ndarray, shape (m,)
        [kg/m^3].
    zone_young : ndarray, shape (m,)
        [Pa] Young's modulus.
    node_zone_ptr, node_zone_idx : ndarray of int
        CSR of (3 x zone + local corner) per deformable node.
    block_node_start, block_zone_start : ndarray of int, shape (nb + 1,)
        Node and zone ranges of each block.
    block_body : ndarray of int, shape (nb,)
        Rigid body id of each block, or -1 (deformable).
    block_loops : tuple of ndarray
        Each block's outline, counter-clockwise node indices.
    body_q0 : ndarray, shape (nr, 3)
        [m, m, rad] centroid and angle of each rigid body.
    body_mass : ndarray, shape (nr,)
        [kg/m].
    body_inertia : ndarray, shape (nr,)
        [kg m] rotational inertia per unit thickness.
    body_mode : ndarray of int8, shape (nr, 3)
        0 free, 1 prescribed velocity, 2 servo, per DOF (x, y, rotation).
    body_vpres : ndarray, shape (nr, 3)
        [m/s, m/s, rad/s] prescribed velocities.
    body_fe : ndarray, shape (nr, 3)
        [N/m, N/m, N] static loads.
    body_node_ptr : ndarray of int, shape (nr + 1,)
        Slaved node ranges of each body (offset by ``n_def``).
    slave_r : ndarray, shape (ns, 2)
        [m] slaved nodes' offsets from their body's centroid at angle 0.
    body_servo : tuple
        A ServoSpec or None per body.
    spring_a, spring_b, spring_k, spring_rest, spring_anchor : ndarray
        Linear ties between nodes or to anchors: end nodes, stiffness [N/m/m], rest
        separation [m], anchor point [m].
    seg_nodes : ndarray of int, shape (s, 2)
        Boundary segments under a follower pressure.
    seg_pressure : ndarray, shape (s,)
        [Pa] their pressures.
    bnd_nodes : ndarray of int, shape (k, 2)
        Specimen boundary segments of the block meshes.
    bnd_edge : ndarray of int, shape (k,)
        The outline edge each boundary segment lies on.
    gravity : ndarray, shape (2,)
        [m/s^2].
    """

    node_x0: np.ndarray
    node_mass: np.ndarray
    node_k: np.ndarray
    node_mode: np.ndarray
    node_vpres: np.ndarray
    node_fe: np.ndarray
    zone_nodes: np.ndarray
    zone_dndx: np.ndarray
    zone_area: np.ndarray
    zone_lam: np.ndarray
    zone_mu: np.ndarray
    zone_density: np.ndarray
    zone_young: np.ndarray
    node_zone_ptr: np.ndarray
    node_zone_idx: np.ndarray
    block_node_start: np.ndarray
    block_zone_start: np.ndarray
    block_body: np.ndarray
    block_loops: tuple
    body_q0: np.ndarray
    body_mass: np.ndarray
    body_inertia: np.ndarray
    body_mode: np.ndarray
    body_vpres: np.ndarray
    body_fe: np.ndarray
    body_node_ptr: np.ndarray
    slave_r: np.ndarray
    body_servo: tuple
    spring_a: np.ndarray
    spring_b: np.ndarray
    spring_k: np.ndarray
    spring_rest: np.ndarray
    spring_anchor: np.ndarray
    seg_nodes: np.ndarray
    seg_pressure: np.ndarray
    bnd_nodes: np.ndarray
    bnd_edge: np.ndarray
    gravity: np.ndarray = field(default_factory=lambda: np.zeros(2))

    def __post_init__(self):
        for k, v in self.__dict__.items():
            if isinstance(v, np.ndarray):
                object.__setattr__(self, k, _ro(v))

    @property
    def node_count(self) -> int:
        return len(self.node_x0)

    @property
    def deformable_node_count(self) -> int:
        return len(self.node_mass)

    @property
    def zone_count(self) -> int:
        return len(self.zone_nodes)

    @property
    def block_count(self) -> int:
        return len(self.block_node_start) - 1

    @property
    def body_count(self) -> int:
        return len(self.body_mass)

    def block_is_rigid(self) -> np.ndarray:
        """(nb,) bool."""
        return self.block_body >= 0

    def node_block(self) -> np.ndarray:
        """(n,) block index of every node."""
        return np.repeat(np.arange(self.block_count), np.diff(self.block_node_start))

    def nodes_where(self, predicate) -> np.ndarray:
        """Deformable node indices where ``predicate(x, y)`` (reference coordinates) holds."""
        x = self.node_x0[: self.deformable_node_count]
        return np.flatnonzero(np.asarray(predicate(x[:, 0], x[:, 1]), dtype=bool))

    def boundary_segments(self, edge: int) -> np.ndarray:
        """(k, 2) node pairs of the specimen-boundary segments on outline edge ``edge``."""
        return self.bnd_nodes[self.bnd_edge == edge]

    def body_nodes(self, body: int) -> np.ndarray:
        """Slaved node indices of rigid body ``body``."""
        n0 = self.deformable_node_count
        return np.arange(n0 + self.body_node_ptr[body], n0 + self.body_node_ptr[body + 1])

    def with_controls(self, **changes) -> Model:
        """A copy with some arrays replaced (e.g. ``body_vpres`` for a new loading stage)."""
        return replace(self, **changes)

    def state(self) -> State:
        """A fresh State at rest in the reference configuration."""
        nr = self.body_count
        return State(
            time=0.0,
            step=0,
            node_x=np.array(self.node_x0),
            node_v=np.zeros((self.node_count, 2)),
            node_f=np.zeros((self.node_count, 2)),
            body_q=np.array(self.body_q0).reshape(nr, 3),
            body_v=np.zeros((nr, 3)),
            body_f=np.zeros((nr, 3)),
        )


@dataclass
class State:
    """The dynamic state of a model: positions, velocities and forces at one time.

    Made by :meth:`dfem.Model.state`; the solver advances it in place.

    Parameters
    ----------
    time : float
        [s].
    step : int
        Steps taken.
    node_x : ndarray, shape (n, 2)
        [m] node positions at ``time``.
    node_v : ndarray, shape (n, 2)
        [m/s] node velocities at ``time - dt/2``.
    node_f : ndarray, shape (n, 2)
        [N/m] zone (internal) forces of the last step.
    body_q : ndarray, shape (nr, 3)
        [m, m, rad] rigid bodies' centroids and angles.
    body_v : ndarray, shape (nr, 3)
        [m/s, m/s, rad/s] rigid bodies' velocities.
    body_f : ndarray, shape (nr, 3)
        [N/m, N/m, N] force and torque the model and loads exerted on each body in the last
        step (what a load cell on a platen reads).
    """

    time: float
    step: int
    node_x: np.ndarray
    node_v: np.ndarray
    node_f: np.ndarray
    body_q: np.ndarray
    body_v: np.ndarray
    body_f: np.ndarray

    def node_u(self, model: Model) -> np.ndarray:
        """Displacements (n, 2) [m] from the reference positions."""
        return self.node_x - model.node_x0

    def copy(self) -> State:
        return State(self.time, self.step, *(np.array(a) for a in (
            self.node_x, self.node_v, self.node_f, self.body_q, self.body_v, self.body_f)))

    def place_slaves(self, model: Model) -> None:
        """Set slaved node positions and velocities from the body poses."""
        for b in range(model.body_count):
            idx = model.body_nodes(b)
            r = model.slave_r[model.body_node_ptr[b]:model.body_node_ptr[b + 1]]
            c, s = np.cos(self.body_q[b, 2]), np.sin(self.body_q[b, 2])
            rx = c * r[:, 0] - s * r[:, 1]
            ry = s * r[:, 0] + c * r[:, 1]
            self.node_x[idx, 0] = self.body_q[b, 0] + rx
            self.node_x[idx, 1] = self.body_q[b, 1] + ry
            self.node_v[idx, 0] = self.body_v[b, 0] - self.body_v[b, 2] * ry
            self.node_v[idx, 1] = self.body_v[b, 1] + self.body_v[b, 2] * rx


__all__ = ["Model", "State"]
