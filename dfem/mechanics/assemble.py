"""Turn a :class:`dfem.mechanics.builder.ModelBuilder` into a frozen
:class:`dfem.mechanics.model.Model`."""

from __future__ import annotations

import numpy as np

from dfem.errors import require
from dfem.mechanics.loading import segment_forces
from dfem.mechanics.model import Model
from dfem.meshing.fem import node_stiffness_bound, p1_operators


def node_zone_csr(node_count, zone_nodes):
    """CSR (ptr (n+1,), idx) listing ``3 * zone + corner`` for each node."""
    flat = zone_nodes.ravel()
    order = np.argsort(flat, kind="stable").astype(np.int64)
    ptr = np.zeros(node_count + 1, np.int64)
    np.add.at(ptr, flat + 1, 1)
    return np.cumsum(ptr), order


def _gather_meshes(bld):
    """Per added BlockMesh (in add order): node positions, zones (model numbering), zone
    density, Lame constants and Young's modulus, block loops and ranges, boundary
    segments: lists to concatenate."""
    xs, zs, dens, lam, mu, young, loops = [], [], [], [], [], [], []
    bns, bzs, bnd, bedge = [0], [0], [], []
    for mesh, mats, off in bld._meshes:
        zoff = sum(len(z) for z in zs)
        xs.append(mesh.node_x)
        zs.append(mesh.zone_nodes + off)
        zb = mesh.zone_block()
        for attr, lst in ((lambda m: m.density, dens), (lambda m: m.lame_2d[0], lam),
                          (lambda m: m.lame_2d[1], mu), (lambda m: m.young_modulus, young)):
            lst.append(np.array([attr(m) for m in mats])[zb])
        bns.extend((mesh.block_node_start[1:] + off).tolist())
        bzs.extend((mesh.block_zone_start[1:] + zoff).tolist())
        loops.extend(np.asarray(lp, np.int64) + off for lp in mesh.block_loops)
        bnd.append(mesh.bnd_nodes + off)
        bedge.append(mesh.bnd_edge)
    return xs, zs, dens, lam, mu, young, loops, bns, bzs, bnd, bedge


def _node_loads(bld, n_def: int, node_x0, node_mass, resolve):
    """Prescribed velocities, static forces (point loads, tractions, gravity) and follower
    pressure segments of the nodes."""
    n = len(node_x0)
    node_mode = np.zeros((n_def, 2), np.int8)
    node_vpres = np.zeros((n_def, 2))
    for idx, d, val in bld._node_mode:
        node_mode[idx, d] = 1
        node_vpres[idx, d] = val
    node_fe = np.zeros((n, 2))
    for nodes, f in bld._node_force:
        node_fe[resolve(nodes) if hasattr(nodes, "body") else nodes] += f
    for segs, t in bld._tractions:
        node_fe += segment_forces(node_x0, segs, t)
    node_fe[:n_def] += node_mass[:, None] * bld._gravity[None, :]
    seg_nodes = (np.vstack([s for s, _ in bld._pressures]) if bld._pressures
                 else np.zeros((0, 2), np.int64))
    seg_pressure = (np.concatenate([np.full(len(s), p) for s, p in bld._pressures])
                    if bld._pressures else np.zeros(0))
    return node_mode, node_vpres, node_fe, seg_nodes, seg_pressure


def _springs(bld, node_x0, resolve):
    """The springs' end nodes, stiffnesses, rest vectors and anchors (lists)."""
    sa, sb, sk, srest, sanc = [], [], [], [], []
    for a, b, k, anchor in bld._springs:
        ia, ib = resolve(a), resolve(b)
        require(ia >= 0, "spring.a", a, "a node index or RigidPoint (not None)")
        if ib < 0:
            anc = node_x0[ia] if anchor is None else anchor
            rest = anc - node_x0[ia]
        else:
            anc = np.zeros(2)
            rest = node_x0[ib] - node_x0[ia]
        sa.append(ia)
        sb.append(ib)
        sk.append(k)
        srest.append(rest)
        sanc.append(anc)
    return sa, sb, sk, srest, sanc


def finalize(bld) -> Model:
    n_def = bld._n_def
    # ---------------- deformable part
    xs, zs, dens, lam, mu, young, loops, bns, bzs, bnd, bedge = _gather_meshes(bld)
    def cat(a, shape, dt=float):
        return (np.concatenate(a) if a else np.zeros(shape, dt))
    node_x_def = cat(xs, (0, 2))
    zone_nodes = cat(zs, (0, 3), np.int64).astype(np.int64)
    zone_density, zone_lam, zone_mu = cat(dens, 0), cat(lam, 0), cat(mu, 0)
    zone_young = cat(young, 0)
    if len(zone_nodes):
        zone_dndx, zone_area, node_mass = p1_operators(node_x_def, zone_nodes, zone_density)
        node_k = node_stiffness_bound(n_def, zone_nodes, zone_dndx, zone_area, zone_lam, zone_mu)
    else:
        zone_dndx, zone_area = np.zeros((0, 6)), np.zeros(0)
        node_mass, node_k = np.zeros(0), np.zeros(0)
    require(bool(np.all(node_mass > 0)), "blockmesh.node_x", "node without zone",
            "every deformable node must belong to a zone")
    nz_ptr, nz_idx = node_zone_csr(n_def, zone_nodes)

    # ---------------- rigid bodies: slaved nodes after the deformable ones
    bodies = bld._bodies
    nr = len(bodies)
    body_node_ptr = np.zeros(nr + 1, np.int64)
    slave_x = []
    for b, body in enumerate(bodies):
        body_node_ptr[b + 1] = body_node_ptr[b] + len(body.points)
        slave_x.extend(body.points)
        loops.append(n_def + body_node_ptr[b] + np.arange(len(body.vertices)))
        bns.append(n_def + body_node_ptr[b + 1])
        bzs.append(bzs[-1])
    slave_x = np.array(slave_x).reshape(-1, 2)
    body_q0 = np.array([[*body.centroid, 0.0] for body in bodies]).reshape(nr, 3)
    body_of_slave = np.repeat(np.arange(nr), np.diff(body_node_ptr))
    slave_r = slave_x - body_q0[body_of_slave, :2] if nr else np.zeros((0, 2))
    node_x0 = np.vstack([node_x_def, slave_x])

    def resolve(ref):
        if ref is None:
            return -1
        if hasattr(ref, "body"):
            return n_def + int(body_node_ptr[ref.body]) + ref.index
        require(0 <= int(ref) < n_def, "spring.node", ref, f"a node index in [0, {n_def})")
        return int(ref)

    node_mode, node_vpres, node_fe, seg_nodes, seg_pressure = _node_loads(
        bld, n_def, node_x0, node_mass, resolve)
    sa, sb, sk, srest, sanc = _springs(bld, node_x0, resolve)

    body_fe = np.array([b.force for b in bodies]).reshape(nr, 3)
    body_mass = np.array([b.mass for b in bodies])
    body_fe[:, :2] += body_mass[:, None] * bld._gravity[None, :]
    return Model(
        node_x0=node_x0, node_mass=node_mass, node_k=node_k, node_mode=node_mode,
        node_vpres=node_vpres, node_fe=node_fe, zone_nodes=zone_nodes, zone_dndx=zone_dndx,
        zone_area=zone_area, zone_lam=zone_lam, zone_mu=zone_mu, zone_density=zone_density,
        zone_young=zone_young, node_zone_ptr=nz_ptr, node_zone_idx=nz_idx,
        block_node_start=np.array(bns, np.int64), block_zone_start=np.array(bzs, np.int64),
        block_body=np.concatenate([np.full(len(bns) - 1 - nr, -1), np.arange(nr)]).astype(
            np.int64),
        block_loops=tuple(loops), body_q0=body_q0, body_mass=body_mass,
        body_inertia=np.array([b.inertia for b in bodies]),
        body_mode=np.array([b.mode for b in bodies], np.int8).reshape(nr, 3),
        body_vpres=np.array([b.vpres for b in bodies]).reshape(nr, 3), body_fe=body_fe,
        body_node_ptr=body_node_ptr, slave_r=slave_r,
        body_servo=tuple(b.servo for b in bodies),
        spring_a=np.array(sa, np.int64), spring_b=np.array(sb, np.int64),
        spring_k=np.array(sk).reshape(-1, 2), spring_rest=np.array(srest).reshape(-1, 2),
        spring_anchor=np.array(sanc).reshape(-1, 2), seg_nodes=seg_nodes.astype(np.int64),
        seg_pressure=seg_pressure,
        bnd_nodes=cat(bnd, (0, 2), np.int64).astype(np.int64), bnd_edge=cat(bedge, 0, np.int64),
        gravity=bld._gravity.copy(),
    )
