"""The Contacts object: contact points with their history, buffers, broad phase, cracks.

Build it from a Model and the BlockMeshes it was made of::

    laws = {"flaw": ContactLaw(...), "joint": ContactLaw(..., name="joint")}
    contacts = Contacts.build(model, [(blockmesh, node_offset)], laws, joints=tess.joints)

Interfaces of the meshes start as contacts (bonded if their material has strength); any
other blocks that touch (rigid platens, blocks of different meshes, pieces that meet later)
get contacts from the broad phase. The solver calls the compiled per-step kernel
(:func:`dfem.mechanics.kernels.contacts.contact_step`) with :meth:`Contacts.kernel_args` and, when
the kernel raises its flag, :meth:`Contacts.refresh` between chunks.
"""

from __future__ import annotations

import math

import numpy as np

from dfem.errors import DfemInputError, require
from dfem.mechanics.contact import geometry as geo
from dfem.mechanics.contact.jointspec import joint_specs
from dfem.mechanics.contact.laws import FAIL_NAMES, FAIL_NONE, MODE_OPEN, MODE_STICK, ContactLaw
from dfem.mechanics.kernels import contacts as kc

#: default skin as a fraction of the median boundary edge length (the zone size): the
#: broad phase is rebuilt after a boundary node moved half the skin.
SKIN_FRACTION = 0.5


def _as_law(name, m) -> ContactLaw:
    if isinstance(m, ContactLaw):
        return m if m.name == name else ContactLaw(**{**m.__dict__, "name": name})
    return ContactLaw.from_scene(m, name)


def _block_moduli(model) -> np.ndarray:
    """The smallest constrained modulus (K + 4G/3 in plane strain) [Pa] of each block's
    zones; NaN for a rigid block."""
    nblk = len(model.block_loops)
    bmod = np.full(nblk, np.nan)
    zs = np.asarray(model.block_zone_start)
    lam2mu = np.asarray(model.zone_lam) + 2.0 * np.asarray(model.zone_mu)
    for b in range(min(nblk, len(zs) - 1)):
        if zs[b + 1] > zs[b]:
            bmod[b] = lam2mu[zs[b]:zs[b + 1]].min()
    return bmod


def _node_home(model, et, rows, dlaw: ContactLaw, bmod, edz) -> np.ndarray:
    """(node_count, 9) home material and stiffness of every node for contacts created
    later (see :meth:`Contacts.build`): columns 0-2 the node's, 3-5 and 6-8 its backward
    and forward sides' (material -1: none)."""
    eb = et["edge_block"]
    nn = model.node_count
    home = np.full((nn, 9), np.nan)
    home[:, [0, 3, 6]] = -1
    for node, side, _e, mat, _a, kn, ks, _h, _w in rows:
        if home[node, 0] < 0:
            home[node, :3] = (mat, kn, ks)
        c0 = 3 * int(side)
        if home[node, c0] < 0:
            home[node, c0:c0 + 3] = (mat, kn, ks)
    bn = et["bnodes"]
    for i in bn:
        if home[i, 0] >= 0:
            continue
        b = eb[et["node_fwd"][i]]
        dz = min(edz[et["node_fwd"][i]], edz[et["node_bwd"][i]])
        kn, ks = dlaw.stiffness(bmod[b] / dz if np.isfinite(dz) else math.nan)
        home[i, :3] = (-1, kn, ks)
    bad = ~np.isfinite(home[bn, 1])
    if np.any(bad):
        ok = home[bn[~bad], 1:3]
        fill = np.median(ok, axis=0) if len(ok) else None
        require(fill is not None, f"materials.{dlaw.name}.normal_stiffness", "auto",
                "a number [Pa/m]: no deformable block to take Eq. (7) from")
        home[bn[bad], 1:3] = fill
    return home


def _set_body_materials(obj, model, body_material, index: dict) -> None:
    """New contacts with rigid body ``body`` take material ``body_material[body]``."""
    blk_body = np.asarray(model.block_body)
    for body, name in (body_material or {}).items():
        require(name in index, f"contacts.body_material.{body}", name,
                f"one of {sorted(index)}")
        blocks = np.flatnonzero(blk_body == int(body))
        require(len(blocks) == 1, "contacts.body_material", body, "a rigid body id")
        obj.block_mat[blocks[0]] = index[name]


def _interface_rows(meshes, et, joints, block_rigid, index: dict, law_list, bmod,
                    bmed: float) -> list[tuple]:
    """The contacts of the meshes' interfaces, bonded as their materials say: rows
    (node, side, target edge, material, aperture, kn, ks, half length, weight), the
    stiffness by Eq. (7) on the two blocks' smaller constrained modulus."""
    eb = et["edge_block"]
    rows = []  # (node, side, target edge, mat, aperture, kn, ks, half_len, weight)
    for mesh, off, *rseg in meshes:
        r = geo.interface_sides(mesh, off, et, joints, block_rigid,
                                rseg[0] if rseg else None)
        for k in range(len(r["node"])):
            name = r["mat_name"][k]
            if name not in index:
                key = ("materials.flaw" if name == "flaw" else
                       f"joints.{int(mesh.iface_joint[r['segment'][k]])}.material")
                raise DfemInputError(key, name, f"a contact material: {sorted(index)}")
            law = law_list[index[name]]
            own = eb[et["node_fwd"][r["node"][k]]]
            tgt = eb[r["edge"][k]]
            pair = [v for v in (bmod[own], bmod[tgt]) if np.isfinite(v)]
            mod = min(pair) if pair else bmed
            kn, ks = law.stiffness(mod / r["dzmin"][k])
            rows.append((r["node"][k], r["side"][k], r["edge"][k], index[name],
                         r["aperture"][k], kn, ks, r["half_len"][k], r["weight"][k]))
    return rows


class Contacts:
    """Contact points between blocks: fixed-capacity buffers with their history.

    Build them with :meth:`Contacts.build`; the constructor is internal.

    Per-contact views (first :attr:`count` rows): :attr:`node`, :attr:`edge`,
    :attr:`sigma_n` [Pa] (compression positive), :attr:`tau` [Pa], :attr:`bonded`,
    :attr:`mode` (0 stick, 1 slip, 2 open), :attr:`fail` (0 none, 1 tension, 2 shear),
    :attr:`fail_time` [s], :attr:`fail_step`, :attr:`length` [m] (tributary length times
    weight), :attr:`un` [m] (effective gap), :attr:`damage` (the softening law's D).
    Crack bookkeeping: :attr:`cracks`, :meth:`crack_counts`, :attr:`crack_history`,
    :attr:`friction_work` [J/m].

    Parameters
    ----------
    model : Model
        The model the contacts belong to.
    et : dict
        The model's boundary edge tables.
    laws : list of ContactLaw
        The contact materials, indexed by the contacts' material index.
    capacity : int
        Initial buffer size (grown on overflow).
    skin : float
        Detection distance [m].
    node_home : ndarray of int
        Each node's own block.
    default_mat : int
        Material index of new contacts between nodes on no interface.
    """

    def __init__(self, model, et, laws: list[ContactLaw], *, capacity: int, skin: float,
                 node_home: np.ndarray, default_mat: int):
        self.model = model
        self.laws = laws
        self.law_index = {law.name: k for k, law in enumerate(laws)}
        self.et = et
        self.skin = float(skin)
        self.pen_max = 0.5 * self.skin
        self.node_home = node_home
        self.default_mat = int(default_mat)
        #: per-block material index for new contacts (-1: the node's own / default)
        self.block_mat = np.full(len(model.block_loops), -1, np.int64)
        self.block_rigid = (np.asarray(model.block_body) >= 0).astype(np.int8)
        nb = np.full(model.node_count, -1, np.int64)
        nb[et["edge_nodes"][:, 0]] = et["edge_block"]
        self.node_block = nb
        self.mat_params = np.array([law.params(1.0, 1.0) for law in laws]).reshape(-1, 6)
        self.params = np.zeros(kc.P_SIZE)
        self.params[kc.P_SKIN] = self.skin
        self.ctr = np.zeros(kc.C_SIZE, np.int64)
        #: node -> first contact, scratch of kc.neighbour_table (-1 between its calls)
        self.node_head = np.full(model.node_count, -1, np.int64)
        #: consistent integration only on boundary segments at least this long [m]
        #: (set_integration; 0 = on all of them)
        self.consistent_min_length = 0.0
        self._consistent = False
        #: solver.contact_gain = "gradual" (the default): a touching contact that gains a
        #: side no touching contact carried keeps its force at a rebuild (kc.keep_force)
        self.gradual_gain = True
        self._alloc(int(capacity))
        self.x_ref = np.array(model.node_x0, dtype=np.float64)
        self._cracks: list[tuple] = []
        self.crack_history: list[tuple] = []  #: (time [s], step, n_tension, n_shear) rows
        self.refresh_count = 0
        self.detect_seconds = 0.0

    # ------------------------------------------------------------------ construction
    @classmethod
    def build(cls, model, meshes=(), laws=None, *, joints=(), default_material=None,
              skin: float | None = None, capacity: int | None = None,
              body_material: dict | None = None) -> Contacts:
        """Contacts of ``model`` from its BlockMesh interfaces plus touching blocks.

        Parameters
        ----------
        model : dfem.mechanics.model.Model
        meshes : sequence of (BlockMesh, node_offset[, rigid_segments])
            The meshes added to the model builder and the first model node of each
            (``ModelBuilder.add_blocks`` returns the node range), or an array with the
            model node of each mesh node, and the rigid segments of
            :func:`dfem.mechanics.contact.geometry.interface_sides` (the band model's rigid blocks,
            :func:`dfem.labtests.base.add_specimen`).
        laws : dict name -> ContactLaw (or ``dfem.scene.ContactMaterial`` / dict)
            Must contain "flaw" if any mesh has flaw interfaces and every joint material.
        joints : sequence of :class:`dfem.mechanics.contact.JointSpec` (or material names, mappings
            ``{"material", "aperture"}``, or objects with those attributes such as
            :class:`dfem.geometry.JointSegment`; see :func:`dfem.mechanics.contact.joint_specs`),
            indexed by the meshes' ``iface_joint``: entry ``j`` is the material and aperture
            [m] of joint ``j``. A joint interface without an entry is material "joint",
            aperture 0.
        default_material : str or None
            Material of new contacts between nodes that are on no interface (specimen
            boundaries, rigid bodies); default "flaw" if given, else the first law. New
            contacts are unbonded with the residual friction of their material.
        skin : float [m] or None; default SKIN_FRACTION x the median boundary edge length.
        capacity : int or None; initial buffer size (grown on overflow).
        body_material : dict rigid body id -> material name, optional
            New contacts with that body use this material (its residual friction, no
            cohesion or tension) instead of the default: e.g. frictionless shear-box walls.
        """
        joints = joint_specs(joints)
        laws = dict(laws or {})
        if not laws:
            laws = {"flaw": ContactLaw(name="flaw")}
        law_list = [_as_law(k, v) for k, v in laws.items()]
        index = {law.name: k for k, law in enumerate(law_list)}
        if default_material is None:
            default_material = "flaw" if "flaw" in index else law_list[0].name
        require(default_material in index, "contacts.default_material", default_material,
                f"one of {sorted(index)}")
        et = geo.edge_tables(model.block_loops, model.node_count, model.node_x0)
        x0 = np.asarray(model.node_x0)
        # constrained modulus (K + 4G/3 in plane strain) per block, for Eq. (7)
        bmod = _block_moduli(model)
        edz = geo.boundary_dzmin(np.asarray(model.zone_nodes), x0, et)

        # a rigid-rigid interface (Voronoi blocks the band model made rigid) takes the
        # deformable blocks' median constrained modulus for Eq. (7)
        bmed = float(np.nanmedian(bmod)) if np.isfinite(bmod).any() else math.nan
        block_rigid = (np.asarray(model.block_body) >= 0).astype(np.int8)
        rows = _interface_rows(meshes, et, joints, block_rigid, index, law_list, bmod, bmed)
        # node home material/stiffness for contacts created later: columns 0-2 the node's
        # (its first interface's), 3-5 and 6-8 those of the interface its backward / forward
        # side lies on (material -1: none). A new contact that carries one side takes that
        # side's: at a node where a flaw meets a joint, the side along the joint is the
        # joint's, whichever interface the node's first row came from
        home = _node_home(model, et, rows, law_list[index[default_material]], bmod, edz)

        med = float(np.median(et["edge_len0"])) if len(et["edge_len0"]) else 1.0
        skin = SKIN_FRACTION * med if skin is None else float(skin)
        require(np.isfinite(skin) and skin > 0, "contacts.skin", skin, "must be > 0 [m]")
        cap = capacity or max(64, 2 * len(rows) + len(et["bnodes"]) // 2)
        obj = cls(model, et, law_list, capacity=cap, skin=skin, node_home=home,
                  default_mat=index[default_material])
        _set_body_materials(obj, model, body_material, index)
        obj._add_interface_rows(rows)
        obj.refresh(None)
        return obj

    def _add_interface_rows(self, rows):
        """Merge the (node, side) rows of one node against one target block with the same
        material and aperture into one contact carrying both half-lengths."""
        groups: dict = {}
        eb = self.et["edge_block"]
        for node, side, edge, mat, ap, kn, ks, half, w in rows:
            key = (int(node), int(eb[edge]), int(mat), float(ap))
            g = groups.setdefault(key, [0, edge, 0.0, 0.0, 0.0, 0.0])
            g[0] |= int(side)
            g[2] += half
            g[3] += kn * half
            g[4] += ks * half
            g[5] += w * half
        n = len(groups)
        while n > self.capacity:
            self._grow()
        soft_k: dict = {}  # softening material -> smallest (kn, ks) of its contacts
        for c, ((node, _b, mat, ap), (side, edge, half, knh, ksh, lw)) in \
                enumerate(groups.items()):
            law = self.laws[mat]
            p = law.params(knh / half, ksh / half)
            if law.softens:
                k0 = soft_k.get(mat, (math.inf, math.inf))
                soft_k[mat] = (min(k0[0], p[0]), min(k0[1], p[1]))
            bonded = law.has_strength or law.residual_angle != law.friction_angle
            self.ci[c] = (node, edge, mat, -1)
            # weight 1/2 (both passes) or 1 (against rigid)
            self.cp[c] = (*p, ap, lw, *law.fracture_energies())
            self.cs[c] = 0.0
            self.cs[c, kc.CS_FTIME] = np.nan
            self.cs[c, kc.CS_UN] = ap
            self.cm[c] = (1 if bonded else 0, MODE_STICK if ap == 0 else MODE_OPEN, FAIL_NONE)
            self.cside[c] = side
        for mat, (kn, ks) in soft_k.items():
            # the softest contact needs the largest G (T^2 / (2 kn))
            self.laws[mat].check_stiffness(kn, ks, f" at its softest contact (kn = {kn:.4g}, "
                                                   f"ks = {ks:.4g} Pa/m)")
        self.ctr[kc.C_COUNT] = n

    # ------------------------------------------------------------------ buffers
    def _alloc(self, cap: int):
        self.ci = np.zeros((cap, 4), np.int64)
        self.cp = np.zeros((cap, kc.CP_SIZE))
        self.cs = np.zeros((cap, kc.CS_SIZE))
        self.cm = np.zeros((cap, 3), np.int8)
        self.cside = np.zeros(cap, np.int8)
        self.cfo = np.zeros((cap, 2))
        # scratch rows of the vectorised first projection (kc.contact_rows), one block of
        # contacts at a time: no history
        self.crow_in = np.zeros((12, kc.CONTACT_BLOCK))
        self.crow_out = np.zeros((6, kc.CONTACT_BLOCK))
        # the neighbour table of the consistent integration (kc.neighbour_table, made by
        # kernel_args) and its scratch
        self._fit_scratch(cap)

    def _fit_scratch(self, cap: int) -> None:
        self.cnext = np.zeros(cap, np.int64)
        self.cnb = np.full((cap, 2), -1, np.int64)
        self.cnw = np.zeros((cap, 2))
        self.cdf = np.zeros((cap, 2))

    @property
    def capacity(self) -> int:
        return len(self.ci)

    def _grow(self):
        n = self.count
        old = (self.ci, self.cp, self.cs, self.cm, self.cside, self.cfo)
        self._alloc(2 * self.capacity)
        for new, o in zip((self.ci, self.cp, self.cs, self.cm, self.cside, self.cfo), old,
                          strict=True):
            new[:n] = o[:n]

    # ------------------------------------------------------------------ run interface
    def kernel_args(self) -> tuple:
        """The tuple for :func:`dfem.mechanics.kernels.contacts.contact_step` (rebuild after
        refresh); also
        makes the neighbour table of the consistent integration for the current points."""
        et = self.et
        if len(self.cnb) != self.capacity:  # buffers replaced (a checkpoint's restore)
            self._fit_scratch(self.capacity)
        sides = kc.neighbour_table(self.count, int(self.model.deformable_node_count), self.ci,
                                   self.cp, self.cside, et["edge_nodes"], et["edge_block"],
                                   et["edge_len0"], et["node_bwd"], et["node_fwd"],
                                   self.node_head, self.cnext, self.cnb, self.cnw,
                                   self.consistent_min_length)
        # the consistent pass only where the table has a neighbour: a model whose segments
        # are all shorter than consistent_min_length runs the lumped kernel path exactly
        self.params[kc.P_CONS] = 1.0 if self._consistent and sides > 0 else 0.0
        return (self.ci, self.cp, self.cs, self.cm, self.cside, self.cfo, et["edge_nodes"],
                et["edge_next"], et["edge_prev"], et["node_bwd"], et["node_fwd"], self.x_ref,
                et["bnodes"], self.params, self.ctr, self.crow_in, self.crow_out,
                self.cnb, self.cnw, self.cdf) + (
                    (kc.PARALLEL_MARK,) if self.params[kc.P_PAR] != 0.0 else ())

    #: the values of ``solver.contact_integration``
    INTEGRATIONS = ("lumped", "consistent")

    def set_integration(self, mode: str, min_length: float = 0.0) -> None:
        """How a contact point's force integrates the traction along its boundary:
        "lumped" (its own traction times its tributary length: the trapezoid rule) or
        "consistent" (the traction interpolated linearly between neighbouring points:
        exact for a linear gap; :func:`dfem.mechanics.kernels.contacts.consistent_forces`), the
        latter
        only on the boundary segments at least ``min_length`` [m] long (the others lumped)."""
        from dfem.errors import DfemInputError

        if mode not in self.INTEGRATIONS:
            raise DfemInputError("solver.contact_integration", mode,
                                 f"one of {list(self.INTEGRATIONS)}")
        if not min_length >= 0.0:
            raise DfemInputError("consistent_min_length", min_length, "a length >= 0 [m]")
        self._consistent = mode == "consistent"  # kernel_args sets P_CONS from it
        self.consistent_min_length = float(min_length)

    def set_run(self, dt: float, *, parallel: bool = False, time: float | None = None,
                step: int | None = None) -> None:
        """Time step [s], threading, and (optionally) the clock the kernel books failures on."""
        self.params[kc.P_DT] = float(dt)
        self.params[kc.P_PAR] = 1.0 if parallel else 0.0
        if time is not None:
            self.params[kc.P_TIME] = float(time)
        if step is not None:
            self.ctr[kc.C_STEP] = int(step)

    @property
    def pending(self) -> bool:
        """True when the kernel asked for a broad-phase rebuild."""
        return bool(self.ctr[kc.C_FLAG])

    def refresh(self, state) -> None:
        """Between chunks: log new cracks, drop far-apart contacts, detect new ones
        (growing the buffers on overflow), reset the rebuild reference."""
        import time as _time

        t0 = _time.perf_counter()
        node_x = self.model.node_x0 if state is None else state.node_x
        self.collect_cracks()
        et = self.et
        n = kc.compact(self.count, self.ci, self.cp, self.cs, self.cm, self.cside, self.cfo,
                       self.skin)
        while True:
            # a fresh writable copy: one compiled signature (model arrays are read-only)
            m = kc.detect(np.array(node_x, np.float64), et["bnodes"], self.node_block,
                          et["node_bwd"], et["node_fwd"], et["edge_nodes"], et["edge_block"],
                          et["edge_len0"], self.block_rigid, self.node_home, self.ci, self.cp,
                          self.cs, self.cm, self.cside, self.cfo, n, self.skin, self.pen_max,
                          self.mat_params, self.default_mat, et["edge_next"],
                          et["edge_prev"], self.block_mat, self.gradual_gain)
            if m >= 0:
                break
            self.ctr[kc.C_COUNT] = n
            self._grow()
        self.ctr[kc.C_COUNT] = m
        self.x_ref[:] = node_x
        self.ctr[kc.C_FLAG] = 0
        self.refresh_count += 1
        self.detect_seconds += _time.perf_counter() - t0

    def node_stiffness(self, *, potential: bool = True) -> np.ndarray:
        """(n,) [N/m/m] Gershgorin row sums of the contact stiffness, for the time step.

        With ``potential`` every boundary node also counts a contact it may form later
        (``2 max(kn, ks) L`` as contact node and the same again as edge node, L its full
        tributary length), so new contacts cannot make the step unstable.
        """
        n = self.count
        k = kc.node_stiffness_rows(n, self.model.node_count, self.ci, self.cp, self.cs,
                                   self.et["edge_nodes"])
        if potential:
            et = self.et
            bn = et["bnodes"]
            L = 0.5 * (et["edge_len0"][et["node_fwd"][bn]] + et["edge_len0"][et["node_bwd"][bn]])
            # the node's own stiffness and its sides' (a new contact may take either)
            kmax = np.nanmax(self.node_home[bn][:, [1, 2, 4, 5, 7, 8]], axis=1)
            rig = self.block_rigid[self.node_block[bn]] != 0
            pot = np.where(rig, 0.0, 4.0 * kmax * L)
            k[bn] = np.maximum(k[bn], pot)
        return k

    # ------------------------------------------------------------------ views
    @property
    def count(self) -> int:
        return int(self.ctr[kc.C_COUNT])

    def _v(self, a, col=None):
        return a[: self.count] if col is None else a[: self.count, col]

    node = property(lambda s: s._v(s.ci, kc.CI_NODE))
    edge = property(lambda s: s._v(s.ci, kc.CI_EDGE))
    material = property(lambda s: s._v(s.ci, kc.CI_MAT))
    fail_step = property(lambda s: s._v(s.ci, kc.CI_FSTEP))
    sigma_n = property(lambda s: s._v(s.cs, kc.CS_SN))
    tau = property(lambda s: s._v(s.cs, kc.CS_TAU))
    xi = property(lambda s: s._v(s.cs, kc.CS_XI))
    un = property(lambda s: s._v(s.cs, kc.CS_UN))
    shear_displacement = property(lambda s: s._v(s.cs, kc.CS_US))
    fail_time = property(lambda s: s._v(s.cs, kc.CS_FTIME))
    length = property(lambda s: s._v(s.cp, kc.CP_LW))
    #: damage D of the linear softening law (0 for brittle contacts, also failed ones)
    damage = property(lambda s: s._v(s.cs, kc.CS_D))
    #: inelastic opening [m] of the linear softening law
    inelastic_opening = property(lambda s: s._v(s.cs, kc.CS_UPN))
    bonded = property(lambda s: s._v(s.cm, kc.CM_BONDED))
    mode = property(lambda s: s._v(s.cm, kc.CM_MODE))
    fail = property(lambda s: s._v(s.cm, kc.CM_FAIL))
    force = property(lambda s: s._v(s.cfo))

    def target_block(self) -> np.ndarray:
        """(count,) block of each contact's current target edge."""
        return self.et["edge_block"][self.edge]

    def contact_block(self) -> np.ndarray:
        """(count,) block of each contact's node."""
        return self.node_block[self.node]

    def damaged(self) -> bool:
        """True once a contact of the linear softening law has started to soften (D > 0;
        always False for the brittle law)."""
        return bool(np.any(self.cs[: self.count, kc.CS_D] > 0.0))

    def open_count(self) -> int:
        return int(np.count_nonzero(self.mode == MODE_OPEN))

    # ------------------------------------------------------------------ cracks
    @property
    def friction_work(self) -> float:
        """Energy dissipated at contacts so far [J/m]: friction work plus the elastic energy
        released where bonds broke."""
        return float(self.params[kc.P_WFRIC])

    def crack_counts(self) -> dict:
        """``{"tension": n, "shear": n}`` failed contacts so far."""
        return {"tension": int(self.ctr[kc.C_NTEN]), "shear": int(self.ctr[kc.C_NSHEAR])}

    def collect_cracks(self) -> None:
        """Move failures booked by the kernel since the last call into :attr:`cracks`."""
        if self.ctr[kc.C_EVENTS] == 0:
            return
        n = self.count
        last = self._cracks[-1][4] if self._cracks else -1
        idx = np.flatnonzero((self.cm[:n, kc.CM_FAIL] != 0) & (self.ci[:n, kc.CI_FSTEP] > last))
        idx = idx[np.argsort(self.ci[idx, kc.CI_FSTEP], kind="stable")]
        for c in idx:
            self._cracks.append((float(self.cs[c, kc.CS_FX]), float(self.cs[c, kc.CS_FY]),
                                 int(self.cm[c, kc.CM_FAIL]), float(self.cs[c, kc.CS_FTIME]),
                                 int(self.ci[c, kc.CI_FSTEP]), int(self.ci[c, kc.CI_MAT]),
                                 int(self.ci[c, kc.CI_NODE])))
        self.ctr[kc.C_EVENTS] = 0
        cc = self.crack_counts()
        self.crack_history.append((float(self.params[kc.P_TIME]), int(self.ctr[kc.C_STEP]),
                                   cc["tension"], cc["shear"]))

    @property
    def cracks(self) -> dict:
        """Failed contacts in order of failure: dict of arrays ``x``, ``y`` [m] (contact
        node at failure), ``mode`` ("tension"/"shear"), ``time`` [s], ``step``,
        ``material`` (name), ``node``."""
        self.collect_cracks()
        rows = self._cracks
        a = np.array([r[:2] for r in rows]).reshape(-1, 2)
        return {"x": a[:, 0], "y": a[:, 1],
                "mode": np.array([FAIL_NAMES[r[2]] for r in rows], dtype=object),
                "time": np.array([r[3] for r in rows]),
                "step": np.array([r[4] for r in rows], np.int64),
                "material": np.array([self.laws[r[5]].name for r in rows], dtype=object),
                "node": np.array([r[6] for r in rows], np.int64)}
