"""Small models for the contact tests: stacked blocks with a bonded interface, loose blocks."""

from __future__ import annotations

import numpy as np

from dfem.geometry.tessellation import JOINT
from dfem.mechanics.kernels.contacts import contact_step_in
from dfem.mechanics.materials import ElasticMaterial
from dfem.meshing.blockmesh import BlockMesh
from dfem.meshing.zoning import split_blocks

ROCK = ElasticMaterial(young_modulus=4.5e9, poisson_ratio=0.2, density=1200.0)


def serial_contact_step(node_x, node_v, node_fc, contacts):
    """One contact step through the serial run's entry (``parallel=None``), the one every
    serial run takes and ``dfem compile`` caches: calling ``contact_step`` from Python
    would compile its parallel loop as well (about 50 s on a cold cache), which the tests
    of the parallel loop (test_contact_kernels.py) do on purpose."""
    contact_step_in(node_x, node_v, node_fc, contacts, None)


def structured(width, height, nx, ny, x0=0.0, y0=0.0):
    """(points, tris) of a rectangle cut into nx*ny cells, two triangles each."""
    xs, ys = np.meshgrid(np.linspace(x0, x0 + width, nx + 1),
                         np.linspace(y0, y0 + height, ny + 1))
    x = np.column_stack([xs.ravel(), ys.ravel()])
    idx = np.arange((nx + 1) * (ny + 1)).reshape(ny + 1, nx + 1)
    tris = []
    for j in range(ny):
        for i in range(nx):
            a, b, c, d = idx[j, i], idx[j, i + 1], idx[j + 1, i + 1], idx[j + 1, i]
            tris += [(a, b, c), (a, c, d)] if (i + j) % 2 == 0 else [(a, b, d), (b, c, d)]
    return x, np.array(tris, dtype=np.int64)


def stacked(width=0.1, height=0.1, nx=4, ny=4, *, joint=False, rows=2):
    """``rows`` blocks stacked in y (equal heights) sharing conforming interfaces.

    With ``joint`` the interfaces are JOINT segments (joint index = interface row), else
    flaws. Block 0 is the bottom one. Specimen boundary edges: 0 bottom, 1 right, 2 top,
    3 left.
    """
    x, t = structured(width, height, nx, ny * rows)
    cy = x[t].mean(axis=1)[:, 1]
    blk = np.minimum((cy / (height / (ny * rows)) // ny).astype(int), rows - 1)
    info = {}
    if joint:
        for r in range(1, rows):
            y = r * height / rows
            on = np.flatnonzero(np.isclose(x[:, 1], y))
            on = on[np.argsort(x[on, 0])]
            for a, b in zip(on[:-1], on[1:], strict=True):
                info[(min(a, b), max(a, b))] = (JOINT, r - 1)
    region = np.array([[0, 0], [width, 0], [width, height], [0, height]], float)
    return split_blocks(x, t, blk, info, region=region)


def single(width, height, nx, ny, x0=0.0, y0=0.0) -> BlockMesh:
    """One block (no interfaces)."""
    x, t = structured(width, height, nx, ny, x0, y0)
    return BlockMesh.from_blocks([(x, t)])


def run(solver, state, contacts, steps, *, chunk=500, probe=None):
    """Run with contacts; returns the list of ``probe(state)`` values after every chunk."""
    from dfem.mechanics.contact.driver import run_with_contacts

    rows = []
    cb = None if probe is None else (lambda s: rows.append(probe(s)))
    run_with_contacts(solver, state, contacts, steps, chunk=chunk, callback=cb)
    return rows


def block_force(contacts, block):
    """Total contact force (fx, fy) [N/m] on ``block`` (both passes)."""
    f = contacts.force
    own = contacts.contact_block() == block
    tgt = contacts.target_block() == block
    return f[own].sum(axis=0) - f[tgt].sum(axis=0)
