"""ModelBuilder: assemble deformable BlockMeshes, rigid bodies, loads and ties by hand.

>>> b = ModelBuilder()
>>> b.add_blocks(mesh, material=ElasticMaterial(10e9, 0.25, 2600.0))   # doctest: +SKIP
>>> b.fix(lambda x, y: y < 1e-9, "y")                                   # doctest: +SKIP
>>> platen = b.add_rigid([(0, 1), (1, 1), (1, 1.1), (0, 1.1)], density=7800.0)
>>> model = b.finalize(); state = model.state()                         # doctest: +SKIP

Deformable node indices are final as soon as their BlockMesh is added (add order); rigid
points are referred to with :class:`RigidPoint` handles, resolved by :meth:`finalize`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dfem.errors import require
from dfem.mechanics.loading import ServoSpec, parse_dofs, polygon_properties, select_nodes
from dfem.mechanics.materials import ElasticMaterial


@dataclass(frozen=True)
class RigidPoint:
    """Handle on a slaved node of rigid body ``body`` (``index`` in its slaved list)."""

    body: int
    index: int


@dataclass
class _Body:
    vertices: np.ndarray
    centroid: np.ndarray
    mass: float
    inertia: float
    points: list
    mode: np.ndarray
    vpres: np.ndarray
    force: np.ndarray
    servo: ServoSpec | None = None


#: default integral time of a servo, in steps, times its gain factor a: against the stiffness
#: the gain was sized for, the discrete PI loop is critically damped at 4 / a steps and
#: overshoots below; 8 / a (40 steps at a = 0.2) keeps a factor 2 of margin, as a = 0.2 does
#: for the proportional part (docs/theory.md, "Servo")
SERVO_INTEGRAL_FACTOR = 8.0


class ModelBuilder:
    """Build a model by hand: deformable and rigid blocks, loads, supports, ties.

    Add deformable blocks (:meth:`add_blocks`, from a :class:`dfem.BlockMesh`) and rigid
    ones (:meth:`add_rigid`); fix or drive nodes (:meth:`fix`, :meth:`set_velocity`) and
    bodies (:meth:`fix_body`, :meth:`set_body_velocity`, :meth:`servo_body`); load them
    (:meth:`apply_force`, :meth:`apply_traction`, :meth:`apply_pressure`,
    :meth:`set_gravity`); then :meth:`finalize` gives the :class:`dfem.Model`. Nodes are
    chosen by index arrays or by a predicate of the reference position,
    ``nodes_where(lambda x, y: y < 1e-9)``. Units are SI, per unit thickness (plane
    strain): forces [N/m], masses [kg/m].

    The contacts between blocks are not part of the model: build them with
    :meth:`dfem.Contacts.build` on the finalized model.

    Examples
    --------
    >>> import dfem
    >>> b = dfem.ModelBuilder()
    >>> base = b.add_rigid([(0, 0), (1, 0), (1, 0.1), (0, 0.1)], density=2600.0)
    >>> b.fix_body(base)
    >>> b.set_gravity((0.0, -9.81))
    >>> model = b.finalize()
    """

    def __init__(self):
        self._meshes = []  # (blockmesh, per-block materials, node offset)
        self._n_def = 0
        self._bodies: list[_Body] = []
        self._node_mode = []  # (idx, dof, velocity)
        self._node_force = []  # (idx, (fx, fy))
        self._tractions = []  # (segments, traction)
        self._pressures = []  # (segments, p)
        self._springs = []  # (a, b, (kx, ky), anchor)
        self._gravity = np.zeros(2)

    # ----------------------------------------------------------------- geometry
    def add_blocks(self, blockmesh, material: ElasticMaterial, block_material=None) -> range:
        """Add every block of a BlockMesh as a deformable block.

        Parameters
        ----------
        blockmesh : BlockMesh
            The blocks and their zones (:func:`dfem.mesh_scene`, :func:`dfem.read_gmsh_blocks`
            or :meth:`dfem.BlockMesh.from_blocks`), coordinates [m].
        material : ElasticMaterial
            The material of every block.
        block_material : dict or sequence of ElasticMaterial, optional
            Per-block materials (block index -> material) overriding ``material``.

        Returns
        -------
        range
            The model node indices of the mesh's nodes (``range.start`` is the offset that
            :meth:`dfem.Contacts.build` needs).
        """
        require(isinstance(material, ElasticMaterial), "material", type(material).__name__,
                "an ElasticMaterial")
        nb = blockmesh.block_count
        mats = [material] * nb
        if block_material is not None:
            items = (block_material.items() if isinstance(block_material, dict)
                     else enumerate(block_material))
            for b, m in items:
                require(0 <= int(b) < nb, "block_material", b, f"block index in [0, {nb})")
                require(isinstance(m, ElasticMaterial), f"block_material[{b}]", m,
                        "an ElasticMaterial")
                mats[int(b)] = m
        planes = {m.plane for m in mats} | {m.plane for _, ms, _ in self._meshes for m in ms}
        require(len(planes) == 1, "materials.plane", sorted(planes),
                "all blocks of a model must use the same plane assumption")
        area = blockmesh.zone_area()
        require(bool(np.all(area > 0)), "blockmesh.zone_nodes", "degenerate zone",
                "every zone must have a positive area")
        start = self._n_def
        self._meshes.append((blockmesh, mats, start))
        self._n_def += blockmesh.node_count
        return range(start, self._n_def)

    def add_rigid(self, vertices, *, density=None, mass=None, inertia=None) -> int:
        """Add a rigid polygon block (3 DOF: x, y, rotation).

        Its vertices become slaved nodes and its boundary loop. Give ``density``, or ``mass``
        and ``inertia``.

        Parameters
        ----------
        vertices : array_like, shape (k, 2)
            [m] polygon corners, k >= 3, either orientation.
        density : float, optional
            [kg/m^3]; mass and polar inertia from the polygon.
        mass : float, optional
            [kg/m] when no density is given.
        inertia : float, optional
            [kg m] polar inertia per unit thickness about the centroid, with ``mass``.

        Returns
        -------
        int
            The body id (for :meth:`fix_body`, :meth:`set_body_velocity`, ...).
        """
        v = np.asarray(vertices, float)
        require(v.ndim == 2 and v.shape[1] == 2 and len(v) >= 3, "rigid.vertices", v.shape,
                "an (k >= 3, 2) array of polygon vertices [m]")
        area, c, j = polygon_properties(v)
        if area < 0:
            v = v[::-1]
            area, c, j = polygon_properties(v)
        require(area > 0, "rigid.vertices", "zero area", "a polygon with positive area")
        if density is not None:
            require(np.isfinite(density) and density > 0, "rigid.density", density,
                    "must be > 0 [kg/m^3]")
            mass, inertia = density * area, density * j
        require(mass is not None and np.isfinite(mass) and mass > 0, "rigid.mass", mass,
                "must be > 0 [kg/m] (or give density)")
        require(inertia is not None and np.isfinite(inertia) and inertia > 0, "rigid.inertia",
                inertia, "must be > 0 [kg m] (or give density)")
        self._bodies.append(_Body(v, c, float(mass), float(inertia), [p for p in v],
                                  np.zeros(3, np.int8), np.zeros(3), np.zeros(3)))
        return len(self._bodies) - 1

    def rigid_point(self, body: int, point) -> RigidPoint:
        """A slaved node of a rigid body at a given point (e.g. a spring anchor).

        Parameters
        ----------
        body : int
            The body id (:meth:`add_rigid`).
        point : array_like, shape (2,)
            [m] the point, in world coordinates at the reference position.

        Returns
        -------
        RigidPoint
            The slaved node, for :meth:`add_spring` and :meth:`apply_force`.
        """
        b = self._body(body)
        b.points.append(np.asarray(point, float))
        return RigidPoint(body, len(b.points) - 1)

    # ----------------------------------------------------------------- selections
    def deformable_x(self) -> np.ndarray:
        """(n_def, 2) [m] reference positions of the deformable nodes added so far."""
        if not self._meshes:
            return np.zeros((0, 2))
        return np.vstack([m.node_x for m, _, _ in self._meshes])

    def nodes_where(self, predicate) -> np.ndarray:
        """Deformable node indices where ``predicate(x, y)`` holds.

        Parameters
        ----------
        predicate : callable ``(x, y) -> bool array``
            Called once with the x and y coordinates [m] of every deformable node added so
            far (two arrays of shape (n,), reference positions), vectorised: use numpy
            operators, e.g. ``lambda x, y: y < 1e-9`` or ``lambda x, y: np.abs(x) < 0.01``.

        Returns
        -------
        (k,) int64 array of node indices (model numbering: the add order of the meshes,
        see :meth:`add_blocks`), sorted. Raises DfemInputError if no node matches.

        The result (or the predicate itself, a bool mask or an index array) can be given to
        :meth:`fix`, :meth:`set_velocity` and :meth:`apply_force`.
        """
        return select_nodes(self.deformable_x(), predicate, "nodes")

    def boundary_segments(self, edge: int) -> np.ndarray:
        """(k, 2) node pairs of specimen-boundary segments with ``bnd_edge == edge``."""
        segs = [m.bnd_nodes[m.bnd_edge == edge] + off for m, _, off in self._meshes]
        segs = np.vstack(segs) if segs else np.zeros((0, 2), np.int64)
        require(len(segs) > 0, "segments", edge, "a bnd_edge index with segments")
        return segs.astype(np.int64)

    def segments_where(self, predicate) -> np.ndarray:
        """(k, 2) specimen-boundary segments whose two nodes both satisfy
        ``predicate(x, y)`` (e.g. the top edge of a specimen)."""
        segs = [m.bnd_nodes + off for m, _, off in self._meshes]
        segs = np.vstack(segs).astype(np.int64) if segs else np.zeros((0, 2), np.int64)
        x = self.deformable_x()
        ok = np.asarray(predicate(x[:, 0], x[:, 1]), dtype=bool) if len(x) else np.zeros(0, bool)
        segs = segs[ok[segs[:, 0]] & ok[segs[:, 1]]] if len(segs) else segs
        require(len(segs) > 0, "segments", "none", "a predicate that holds on boundary segments")
        return segs

    # ----------------------------------------------------------------- node loads
    def fix(self, nodes, dofs: str = "xy") -> None:
        """Fix degrees of freedom (velocity 0) of a set of deformable nodes.

        Parameters
        ----------
        nodes : callable, bool array or int array
            The node set: a predicate ``(x, y) -> bool array`` of the reference positions [m]
            (see :meth:`nodes_where`), a mask over the deformable nodes added so far, or node
            indices.
        dofs : str
            Which DOFs: ``"x"``, ``"y"`` or ``"xy"``.
        """
        self.set_velocity(nodes, **{c: 0.0 for c in "xy" if c in dofs}, _key="fix.nodes")

    def set_velocity(self, nodes, x: float | None = None, y: float | None = None,
                     _key: str = "velocity.nodes") -> None:
        """Prescribe the velocity of a set of deformable nodes.

        Parameters
        ----------
        nodes : callable, bool array or int array
            The node set: a predicate ``(x, y) -> bool array`` of the reference positions [m]
            (see :meth:`nodes_where`), a mask over the deformable nodes added so far, or node
            indices.
        x, y : float or None
            [m/s] the velocity of each DOF; None leaves that DOF free.
        """
        idx = select_nodes(self.deformable_x(), nodes, _key)
        for d, val in enumerate((x, y)):
            if val is not None:
                require(np.isfinite(val), f"velocity.{'xy'[d]}", val, "a finite number [m/s]")
                self._node_mode.append((idx, d, float(val)))

    def apply_force(self, nodes, fx: float = 0.0, fy: float = 0.0) -> None:
        """Apply a constant force to every node of a set (or to a RigidPoint).

        Parameters
        ----------
        nodes : callable, bool array or int array
            The node set: a predicate ``(x, y) -> bool array`` of the reference positions [m]
            (see :meth:`nodes_where`), a mask over the deformable nodes added so far, or node
            indices.
            Or a :class:`RigidPoint` of :meth:`rigid_point`.
        fx, fy : float
            [N/m] force per node, per unit thickness.
        """
        require(np.isfinite(fx) and np.isfinite(fy), "force", (fx, fy), "finite numbers [N/m]")
        if isinstance(nodes, RigidPoint):
            self._node_force.append((nodes, (fx, fy)))
        else:
            self._node_force.append((select_nodes(self.deformable_x(), nodes, "force.nodes"),
                                     (fx, fy)))

    def _segments(self, segments) -> np.ndarray:
        if np.isscalar(segments):
            return self.boundary_segments(int(segments))
        s = np.asarray(segments, np.int64)
        require(s.ndim == 2 and s.shape[1] == 2 and len(s) > 0, "segments", s.shape,
                "a bnd_edge index or a (k, 2) array of CCW node pairs")
        return s

    def apply_traction(self, segments, traction) -> None:
        """Apply a uniform dead traction to boundary segments.

        Parameters
        ----------
        segments : int or array_like of int, shape (k, 2)
            A specimen-boundary edge index (``bnd_edge``) or node pairs (e.g. from
            :meth:`segments_where`).
        traction : array_like, shape (2,)
            [Pa] (tx, ty), fixed in direction as the body deforms.
        """
        t = np.asarray(traction, float)
        require(t.shape == (2,) and np.all(np.isfinite(t)), "traction", traction,
                "two finite numbers [Pa]")
        self._tractions.append((self._segments(segments), t))

    def apply_pressure(self, segments, pressure: float) -> None:
        """Apply a follower pressure to boundary segments.

        Parameters
        ----------
        segments : int or array_like of int, shape (k, 2)
            A specimen-boundary edge index (``bnd_edge``) or node pairs.
        pressure : float
            [Pa]; positive pushes inward, along each segment's current (deformed) normal.
        """
        require(np.isfinite(pressure), "pressure", pressure, "a finite number [Pa]")
        self._pressures.append((self._segments(segments), float(pressure)))

    def set_gravity(self, g) -> None:
        """Set the gravity acceleration on every mass of the model.

        Parameters
        ----------
        g : array_like, shape (2,)
            [m/s^2] (gx, gy), e.g. ``(0.0, -9.81)``.
        """
        g = np.asarray(g, float)
        require(g.shape == (2,) and np.all(np.isfinite(g)), "gravity", g, "two finite numbers")
        self._gravity = g

    # ----------------------------------------------------------------- rigid controls
    def _body(self, body: int) -> _Body:
        require(isinstance(body, int | np.integer) and 0 <= body < len(self._bodies), "body",
                body, f"a body id in [0, {len(self._bodies)})")
        return self._bodies[body]

    def fix_body(self, body: int, dofs: str = "xyr") -> None:
        """Fix degrees of freedom of a rigid body.

        Parameters
        ----------
        body : int
            The body id (:meth:`add_rigid`).
        dofs : str
            Any of ``"x"``, ``"y"``, ``"r"`` (rotation); default all three.
        """
        b = self._body(body)
        for d in parse_dofs(dofs, "fix_body.dofs", "xyr"):
            b.mode[d], b.vpres[d] = 1, 0.0

    def set_body_velocity(self, body: int, x=None, y=None, r=None) -> None:
        """Prescribe the velocity of a rigid body.

        Parameters
        ----------
        body : int
            The body id (:meth:`add_rigid`).
        x, y : float or None
            [m/s] velocity of the centroid; None leaves the DOF free.
        r : float or None
            [rad/s] angular velocity, counter-clockwise positive; None leaves it free.
        """
        b = self._body(body)
        for d, val in enumerate((x, y, r)):
            if val is not None:
                require(np.isfinite(val), f"body_velocity.{'xyr'[d]}", val, "a finite number")
                b.mode[d], b.vpres[d] = 1, float(val)

    def apply_body_force(self, body: int, fx=0.0, fy=0.0, torque=0.0) -> None:
        """Apply a constant force and torque to a rigid body.

        Parameters
        ----------
        body : int
            The body id (:meth:`add_rigid`).
        fx, fy : float
            [N/m] force at the centroid, per unit thickness.
        torque : float
            [N] torque per unit thickness (N m/m), counter-clockwise positive.
        """
        self._body(body).force[:] += (fx, fy, torque)

    def servo_body(self, body: int, dof: str, stress: float, area: float, *, push: float = -1,
                   gain: float | None = None, gain_factor: float = 0.2,
                   max_speed: float = np.inf, integral_steps: float | None = None) -> None:
        """Servo-control one DOF of a rigid body to hold a stress on the specimen.

        The body's velocity along ``dof`` follows the force error (a PI controller; see
        :class:`dfem.mechanics.loading.ServoSpec` and docs/theory.md, "Servo").

        Parameters
        ----------
        body : int
            The body id (:meth:`add_rigid`).
        dof : {"x", "y"}
            The servo-controlled DOF.
        stress : float
            [Pa] the stress to hold.
        area : float
            [m^2/m] the area it acts on, per unit thickness (e.g. the platen width [m]).
        push : {-1, +1}
            The direction the body pushes the specimen along ``dof`` (-1 for a top platen
            pressing down).
        gain : float or None
            [(m/s) / (N/m)] proportional gain; None: ``gain_factor / (k_body dt)``, with k_body the
            stiffness attached to the body.
        gain_factor : float
            In (0, 1), used when ``gain`` is None.
        max_speed : float
            [m/s] cap on the servo velocity.
        integral_steps : float or None
            Integral time in steps (>= 1), 0 for the proportional servo alone; None: the
            default for ``gain_factor``.
        """
        b = self._body(body)
        d = parse_dofs(dof, "servo.dof", "xy")
        require(len(d) == 1, "servo.dof", dof, "one of 'x', 'y'")
        require(np.isfinite(stress), "servo.stress", stress, "a finite number [Pa]")
        require(np.isfinite(area) and area > 0, "servo.area", area, "must be > 0 [m^2/m]")
        require(push in (-1, 1), "servo.push", push, "+1 or -1")
        require(0 < gain_factor < 1, "servo.gain_factor", gain_factor, "must lie in (0, 1)")
        if integral_steps is None:
            integral_steps = SERVO_INTEGRAL_FACTOR / gain_factor
        require(np.isfinite(integral_steps) and (integral_steps == 0 or integral_steps >= 1),
                "servo.integral_steps", integral_steps,
                "0 (proportional only) or a number of steps >= 1")
        b.servo = ServoSpec(d[0], float(push * stress * area), gain, gain_factor, max_speed,
                            float(integral_steps))
        b.mode[d[0]] = 2

    # ----------------------------------------------------------------- springs
    def add_spring(self, a, b=None, stiffness=1.0, anchor=None) -> None:
        """Tie two points with a linear spring (or one point to the ground).

        The rest length is the points' reference separation.

        Parameters
        ----------
        a : int or RigidPoint
            A deformable node index or a :meth:`rigid_point`.
        b : int, RigidPoint or None
            The other end; None ties ``a`` to the ground at ``anchor``.
        stiffness : float or array_like, shape (2,)
            [N/m/m] k, or (kx, ky).
        anchor : array_like, shape (2,), optional
            [m] the ground point when ``b`` is None (default: ``a``'s reference position).
        """
        k = np.broadcast_to(np.asarray(stiffness, float), (2,)).copy()
        require(bool(np.all(np.isfinite(k)) and np.all(k >= 0) and k.max() > 0),
                "spring.stiffness", stiffness, "values >= 0 [N/m/m], not all zero")
        self._springs.append((a, b, k, None if anchor is None else np.asarray(anchor, float)))

    # ----------------------------------------------------------------- finalize
    def finalize(self):
        """Build the frozen model from what was added.

        Returns
        -------
        Model
            The model for :class:`dfem.Solver` and :meth:`dfem.Contacts.build`; its initial
            state is :meth:`dfem.Model.state`.
        """
        from dfem.mechanics.assemble import finalize

        require(self._n_def > 0 or self._bodies, "model", "empty",
                "add at least one block or rigid body")
        return finalize(self)


__all__ = ["ModelBuilder", "RigidPoint"]

