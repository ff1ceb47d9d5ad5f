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
    """Static model data; never mutated by the solver (arrays are read-only).

    Attributes (n nodes = deformable ``n_def`` then slaved; m zones; nb blocks; nr bodies)
    ----------
    node_x0 : (n, 2) [m] reference positions.
    node_mass : (n_def,) [kg/m] lumped (physical) masses of deformable nodes.
    node_k : (n_def,) [N/m/m] Gershgorin stiffness bound of the zones per node.
    node_mode : (n_def, 2) int8, 0 free, 1 prescribed velocity (fixed: velocity 0).
    node_vpres : (n_def, 2) [m/s] prescribed velocities.
    node_fe : (n, 2) [N/m] static external forces (point loads, dead tractions, gravity).
    zone_nodes : (m, 3) int, zone_dndx : (m, 6) [1/m], zone_area : (m,) [m^2],
    zone_lam, zone_mu : (m,) [Pa] plane Lame constants, zone_density : (m,) [kg/m^3],
    zone_young : (m,) [Pa].
    node_zone_ptr, node_zone_idx : CSR of (3 * zone + local corner) per deformable node.
    block_node_start, block_zone_start : (nb + 1,) ranges; block_body : (nb,) rigid body
        id or -1; block_loops : list of CCW node-index loops.
    body_q0 : (nr, 3) [m, m, rad] centroid and angle; body_mass [kg/m]; body_inertia
        [kg m]; body_mode (nr, 3) int8 0 free / 1 velocity / 2 servo; body_vpres (nr, 3);
        body_fe (nr, 3) [N/m, N/m, N] static loads; body_node_ptr (nr + 1,) slaved node
        ranges (offset by n_def); slave_r (ns, 2) [m] offsets from the centroid at
        theta = 0; body_servo : tuple of ServoSpec or None per body.
    spring_a, spring_b, spring_k, spring_rest, spring_anchor : linear ties (see
        :func:`dfem.mechanics.kernels.interactions.spring_forces`).
    seg_nodes (s, 2), seg_pressure (s,) [Pa] : follower pressures.
    bnd_nodes (k, 2), bnd_edge (k,) : specimen boundary segments of the BlockMeshes.
    gravity : (2,) [m/s^2].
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
    """Dynamic state.

    Attributes
    ----------
    time : float [s]; step : int, steps taken.
    node_x : (n, 2) [m] positions at ``time``; node_v : (n, 2) [m/s] at ``time - dt/2``.
    node_f : (n, 2) [N/m] zone (internal) forces of the last step.
    body_q : (nr, 3) [m, m, rad]; body_v : (nr, 3) [m/s, m/s, rad/s];
    body_f : (nr, 3) [N/m, N/m, N] force and torque the model and loads exerted on each body
        in the last step (what a load cell on a platen reads).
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
