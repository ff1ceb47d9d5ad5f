"""Output fields of a model state, as plain numpy arrays (no meshio, no pyvista).

Zones: the stress of every constant-strain triangle from the same corotational formula as
the solver kernel (:func:`dfem.meshing.fem.zone_stress`, the vectorised twin of
:func:`dfem.mechanics.kernels.zones.zone_force_one`), in the global frame, **tension positive**,
[Pa];
principal stresses and directions, von Mises stress.

Contacts: :class:`ContactArrays`, a small duck-typed table (one row per contact point, one
or two line cells per row) that :mod:`dfem.io.vtu` writes and :mod:`dfem.io.render` draws;
:func:`contact_arrays` fills it from a :class:`dfem.mechanics.contact.Contacts`. The contact normal
stress is **compression positive**, as in the seed paper's Eqs. (1)-(6).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: contact state codes written as ``state`` (see docs/output.md)
STATE_INTACT = 0  #: in contact, elastic in shear, never failed
STATE_SLIP = 1  #: in contact, sliding at the Coulomb limit, never failed
STATE_OPEN = 2  #: separated (carries nothing), never failed
STATE_FAILED_TENSION = 3  #: bond broken in tension (whatever it does now)
STATE_FAILED_SHEAR = 4  #: bond broken in shear (whatever it does now)
STATE_NAMES = {STATE_INTACT: "intact", STATE_SLIP: "slipping", STATE_OPEN: "open",
               STATE_FAILED_TENSION: "failed_tension", STATE_FAILED_SHEAR: "failed_shear"}

PLANES = ("strain", "stress")


def zone_block(model) -> np.ndarray:
    """(m,) int64 block index of every zone."""
    return np.repeat(np.arange(model.block_count), np.diff(model.block_zone_start)).astype(
        np.int64)


def zone_material_id(model) -> np.ndarray:
    """(m,) int64 material id: index of the distinct elastic constants (lam, mu, density)
    of each zone, numbered in order of first appearance (0 = the first material added)."""
    key = np.column_stack([model.zone_lam, model.zone_mu, model.zone_density])
    if len(key) == 0:
        return np.zeros(0, np.int64)
    _, first, inv = np.unique(key, axis=0, return_index=True, return_inverse=True)
    rank = np.empty(len(first), np.int64)
    rank[np.argsort(first)] = np.arange(len(first))
    return rank[inv.ravel()]


def stress_invariants(sxx, syy, sxy, szz):
    """Principal stresses, directions and von Mises stress of plane stress tensors.

    Parameters
    ----------
    sxx, syy, sxy, szz : (m,) [Pa], tension positive.

    Returns
    -------
    dict of ``principal_max``, ``principal_min`` (m,) [Pa] (in-plane, max >= min, so with
    tension positive ``principal_min`` is the most compressive in-plane stress),
    ``principal_max_dir``, ``principal_min_dir`` (m, 3) unit vectors (z = 0, sign
    arbitrary), ``von_mises`` (m,) [Pa] of the 3D tensor including ``szz``.
    """
    c = 0.5 * (sxx + syy)
    d = 0.5 * (sxx - syy)
    r = np.hypot(d, sxy)
    theta = 0.5 * np.arctan2(sxy, d)  # angle of the max principal direction from x
    ct, st = np.cos(theta), np.sin(theta)
    z = np.zeros_like(ct)
    vm = np.sqrt(0.5 * ((sxx - syy) ** 2 + (syy - szz) ** 2 + (szz - sxx) ** 2)
                 + 3.0 * sxy**2)
    return {"principal_max": c + r, "principal_min": c - r,
            "principal_max_dir": np.column_stack([ct, st, z]),
            "principal_min_dir": np.column_stack([-st, ct, z]), "von_mises": vm}


def zone_stress_fields(model, node_x, *, plane: str = "strain") -> dict:
    """Zone stress fields at positions ``node_x`` (n, 2) [m].

    Parameters
    ----------
    model : dfem.mechanics.model.Model
    node_x : (n, 2) [m] node positions (``state.node_x``).
    plane : {"strain", "stress"}
        The plane assumption of the blocks (``materials.rock.plane``); sets the out-of-plane
        stress ``szz = lam2 (exx + eyy)`` (plane strain, = nu (sxx + syy)) or 0.

    Returns
    -------
    dict of (m,) / (m, k) arrays [Pa]: ``stress`` (m, 6) in ParaView's symmetric-tensor
    order (xx, yy, zz, xy, yz, xz), global frame, tension positive, and the entries of
    :func:`stress_invariants`.
    """
    from dfem.meshing.fem import zone_stress

    if plane not in PLANES:
        raise ValueError(f"plane must be one of {PLANES}, not {plane!r}")
    m = model.zone_count
    if m == 0:
        s = np.zeros((0, 3))
    else:
        s = zone_stress(np.asarray(node_x), model.zone_nodes, model.zone_dndx, model.zone_lam,
                        model.zone_mu)
    sxx, syy, sxy = s[:, 0], s[:, 1], s[:, 2]
    if plane == "strain":
        # sxx + syy = 2 (lam2 + mu) tr(e), and szz = lam2 tr(e)
        szz = model.zone_lam / (2.0 * (model.zone_lam + model.zone_mu)) * (sxx + syy)
    else:
        szz = np.zeros(m)
    z = np.zeros(m)
    out = {"stress": np.column_stack([sxx, syy, szz, sxy, z, z])}
    out.update(stress_invariants(sxx, syy, sxy, szz))
    return out


def contact_state(bonded, mode, fail) -> np.ndarray:
    """(k,) int8 state codes (:data:`STATE_NAMES`) from ``mode`` (0 stick, 1 slip, 2 open)
    and ``fail`` (0 none, 1 tension, 2 shear); a failure code wins over the mode."""
    mode = np.asarray(mode, np.int8)
    fail = np.asarray(fail, np.int8)
    st = np.where(mode == 2, STATE_OPEN, np.where(mode == 1, STATE_SLIP, STATE_INTACT))
    st = np.where(fail == 1, STATE_FAILED_TENSION, st)
    st = np.where(fail == 2, STATE_FAILED_SHEAR, st)
    return st.astype(np.int8)


@dataclass
class ContactArrays:
    """Contact points as a table; the duck-typed input of the contact writers and renderers.

    Row arrays (k contact points):

    position : (k, 2) [m] contact point (the contact node) now.
    sigma_n : (k,) [Pa] normal stress, compression positive.
    tau : (k,) [Pa] shear stress along the contact tangent.
    un : (k,) [m] normal displacement: the effective gap, positive open.
    us : (k,) [m] accumulated shear displacement.
    state : (k,) int8, :data:`STATE_NAMES`.
    fail_time : (k,) [s], NaN where intact.
    bonded, mode, fail : (k,) int8 raw codes of the contact law (0/1; 0 stick, 1 slip,
        2 open; 0 none, 1 tension, 2 shear).
    material : (k,) int64 contact material index; node : (k,) int64 contact node (or -1).
    active : (k,) int8, 1 for a live contact, 0 for a crack whose contact was dropped.
    damage : (k,) damage D of the linear softening law in [0, 1]: 1 for every failed
        contact (either law), 0 for an intact brittle one.

    Line cells (q >= k, a contact drawn as the half-edges it carries):

    seg : (q, 2, 2) [m] end points of each line cell; cell_row : (q,) int64 its row.

    ``material_names`` : tuple of str, name of each material index.
    """

    position: np.ndarray
    sigma_n: np.ndarray
    tau: np.ndarray
    un: np.ndarray
    us: np.ndarray
    state: np.ndarray
    fail_time: np.ndarray
    bonded: np.ndarray
    mode: np.ndarray
    fail: np.ndarray
    material: np.ndarray
    node: np.ndarray
    seg: np.ndarray
    cell_row: np.ndarray
    material_names: tuple = ()
    active: np.ndarray | None = None
    damage: np.ndarray | None = None

    def __post_init__(self):
        if self.active is None:
            self.active = np.ones(len(self.sigma_n), np.int8)
        if self.damage is None:
            self.damage = np.where(np.asarray(self.fail) != 0, 1.0, 0.0)

    @property
    def count(self) -> int:
        return len(self.sigma_n)

    @classmethod
    def from_points(cls, position, tangent, length, *, sigma_n, tau, un, us, mode, fail,
                    fail_time=None, bonded=None, material=None, node=None,
                    material_names=()) -> ContactArrays:
        """Build from contact points: each drawn as one line cell of ``length`` [m] centred
        on ``position`` (k, 2) [m] along the unit ``tangent`` (k, 2)."""
        p = np.asarray(position, float).reshape(-1, 2)
        k = len(p)
        t = np.asarray(tangent, float).reshape(k, 2)
        h = 0.5 * np.asarray(length, float).reshape(k)[:, None]
        seg = np.stack([p - h * t, p + h * t], axis=1)

        def col(a, default, dt):
            return np.full(k, default, dt) if a is None else np.asarray(a, dt).reshape(k)

        fail = col(fail, 0, np.int8)
        mode = col(mode, 0, np.int8)
        bonded = col(bonded, 0, np.int8)
        return cls(p, col(sigma_n, 0, float), col(tau, 0, float), col(un, 0, float),
                   col(us, 0, float), contact_state(bonded, mode, fail),
                   col(fail_time, np.nan, float), bonded, mode, fail,
                   col(material, 0, np.int64), col(node, -1, np.int64), seg,
                   np.arange(k, dtype=np.int64), tuple(material_names))


def _half_edges(node, side, x, et):
    """Line cells of contact rows: (seg (q, 2, 2), row (q,)), sorted by row."""
    side = np.where(side == 0, 3, side)
    segs, rows = [], []
    for bit, table, end in ((1, et["node_bwd"], 0), (2, et["node_fwd"], 1)):
        sel = np.flatnonzero((side & bit) != 0)
        e = table[node[sel]]
        ok = e >= 0
        sel, e = sel[ok], e[ok]
        mid = 0.5 * (x[et["edge_nodes"][e, 0]] + x[et["edge_nodes"][e, 1]])
        p = x[node[sel]]
        segs.append(np.stack([mid, p], axis=1) if end == 0 else np.stack([p, mid], axis=1))
        rows.append(sel)
    seg = np.concatenate(segs).reshape(-1, 2, 2)
    row = np.concatenate(rows).astype(np.int64)
    order = np.argsort(row, kind="stable")
    return seg[order], row[order]


def _lost_cracks(contacts, node, fail):
    """Indices into ``contacts.cracks`` of failures whose contact is no longer listed
    (dropped after its blocks moved apart): the crack-list entries beyond the failed
    contacts still present with the same (node, failure step)."""
    from collections import Counter

    cr = contacts.cracks
    failed = fail != 0
    fstep = np.asarray(contacts.fail_step, np.int64)[failed]
    have = Counter(zip(node[failed].tolist(), fstep.tolist(), strict=True))
    lost = []
    for i, key in enumerate(zip(cr["node"].tolist(), cr["step"].tolist(), strict=True)):
        if have[key] > 0:
            have[key] -= 1
        else:
            lost.append(i)
    return cr, np.array(lost, np.int64)


def contact_arrays(contacts, node_x, *, lost_cracks: bool = True) -> ContactArrays:
    """:class:`ContactArrays` of a :class:`dfem.mechanics.contact.Contacts` at positions ``node_x``.

    Each contact is drawn on its own block's boundary as the half-edges whose length it
    carries (``cside`` bit 0: the edge ending at the node, bit 1: the edge starting at it;
    both when the flag is empty): from the node to the midpoint of that edge, now.

    With ``lost_cracks``, failures of the crack list whose contact has since been dropped
    (blocks moved far apart) are added as rows with ``active = 0``, state failed, zero
    stresses and NaN displacements, drawn on both half-edges of their node, so a crack map
    shows every crack. (Reading ``contacts.cracks`` first moves pending kernel failures into
    the crack list, as the run driver does after every chunk.) A crack is matched to its
    contact by (node, failure step).
    """
    x = np.asarray(node_x, float)
    n = contacts.count
    node = np.array(contacts.node, np.int64)
    side = np.array(contacts.cside[:n], np.int64)
    bonded = np.array(contacts.bonded, np.int8)
    mode = np.array(contacts.mode, np.int8)
    fail = np.array(contacts.fail, np.int8)
    ft = np.array(contacts.fail_time, float)
    ft[fail == 0] = np.nan
    cols = dict(sigma_n=np.array(contacts.sigma_n, float), tau=np.array(contacts.tau, float),
                un=np.array(contacts.un, float),
                us=np.array(contacts.shear_displacement, float), fail_time=ft, bonded=bonded,
                mode=mode, fail=fail, material=np.array(contacts.material, np.int64),
                node=node, active=np.ones(n, np.int8),
                damage=np.where(fail != 0, 1.0, np.array(contacts.damage, float)))
    names = tuple(law.name for law in contacts.laws)
    if lost_cracks:
        cr, lost = _lost_cracks(contacts, node, fail)
        if len(lost):
            k = len(lost)
            code = {"tension": 1, "shear": 2}
            index = {nm: i for i, nm in enumerate(names)}
            extra = dict(sigma_n=np.zeros(k), tau=np.zeros(k), un=np.full(k, np.nan),
                         us=np.full(k, np.nan), fail_time=cr["time"][lost],
                         bonded=np.zeros(k, np.int8), mode=np.full(k, 2, np.int8),
                         fail=np.array([code[m] for m in cr["mode"][lost]], np.int8),
                         material=np.array([index.get(m, -1) for m in cr["material"][lost]],
                                           np.int64),
                         node=cr["node"][lost].astype(np.int64), active=np.zeros(k, np.int8),
                         damage=np.ones(k))
            cols = {c: np.concatenate([cols[c], extra[c]]) for c in cols}
            side = np.concatenate([side, np.full(k, 3, np.int64)])
    seg, row = _half_edges(cols["node"], side, x, contacts.et)
    return ContactArrays(position=x[cols["node"]],
                         state=contact_state(cols["bonded"], cols["mode"], cols["fail"]),
                         seg=seg, cell_row=row, material_names=names, **cols)
