"""The peer benchmark's specimen, shared by both codes: numpy only (the peer's venv imports
it too, so nothing from dfem here).

A plane-strain bar ``[0, L] x [0, H]`` cut into ``nx x ny`` cells of two linear triangles
(alternating diagonals), ``nx = 4 ny``. The left edge slides (``ux = 0``, and ``uy = 0`` at
the bottom-left node only: a roller, so the static answer is the uniform uniaxial stress
state, which linear triangles reproduce exactly); a uniform traction ``SIGMA`` pulls the
right edge from ``t = 0`` on, lumped to its nodes (half a segment's force to each end).
Undamped: the bar rings about its static elongation
``u_static = SIGMA L (1 - nu^2) / E`` (plane strain), reaching ~2 u_static at the tip.
"""

from __future__ import annotations

import numpy as np

LENGTH = 4.0  # [m]
HEIGHT = 1.0  # [m]
YOUNG = 10e9  # [Pa]
POISSON = 0.25
DENSITY = 2600.0  # [kg/m^3]
SIGMA = 1e6  # [Pa] traction on the right edge


def cells_for(elements: int) -> tuple[int, int]:
    """(nx, ny) with nx = 4 ny and 2 nx ny closest to ``elements``."""
    ny = max(1, int(round(np.sqrt(elements / 8.0))))
    return 4 * ny, ny


def bar_mesh(elements: int) -> dict:
    """The specimen with about ``elements`` triangles: a dict of arrays ``x`` (n, 2) [m],
    ``tris`` (m, 3) counter-clockwise, ``fix_x`` (nodes with ux = 0), ``fix_y`` (nodes
    with uy = 0), ``load_nodes`` and ``load_fx`` [N/m] (the lumped traction), and ``tip``
    (the right-edge nodes)."""
    nx, ny = cells_for(elements)
    xs, ys = np.meshgrid(np.linspace(0.0, LENGTH, nx + 1), np.linspace(0.0, HEIGHT, ny + 1))
    x = np.column_stack([xs.ravel(), ys.ravel()])
    idx = np.arange((nx + 1) * (ny + 1)).reshape(ny + 1, nx + 1)
    a, b, c, d = idx[:-1, :-1], idx[:-1, 1:], idx[1:, 1:], idx[1:, :-1]
    even = ((np.arange(ny)[:, None] + np.arange(nx)[None, :]) % 2 == 0)[..., None]
    t1 = np.where(even, np.stack([a, b, c], -1), np.stack([a, b, d], -1))
    t2 = np.where(even, np.stack([a, c, d], -1), np.stack([b, c, d], -1))
    tris = np.stack([t1, t2], axis=2).reshape(-1, 3).astype(np.int64)
    left = idx[:, 0]
    tip = idx[:, -1]
    hy = HEIGHT / ny
    fx = np.full(ny + 1, SIGMA * hy)
    fx[[0, -1]] *= 0.5
    return {"x": x, "tris": tris, "fix_x": left, "fix_y": left[:1], "load_nodes": tip,
            "load_fx": fx, "tip": tip, "nx": np.int64(nx), "ny": np.int64(ny)}


def lame() -> tuple[float, float]:
    """Plane-strain (lambda, mu) [Pa]."""
    lam = YOUNG * POISSON / ((1 + POISSON) * (1 - 2 * POISSON))
    return lam, YOUNG / (2 * (1 + POISSON))


def static_tip() -> float:
    """Static elongation of the bar [m] (uniaxial stress, plane strain)."""
    return SIGMA * LENGTH * (1 - POISSON**2) / YOUNG


def lumped_mass(x, tris) -> np.ndarray:
    """(n,) [kg/m]: a third of each triangle's mass to each of its nodes."""
    p = x[tris]
    area = 0.5 * np.abs((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
                        - (p[:, 1, 1] - p[:, 0, 1]) * (p[:, 2, 0] - p[:, 0, 0]))
    m = np.zeros(len(x))
    np.add.at(m, tris.ravel(), np.repeat(DENSITY * area / 3.0, 3))
    return m


def strain_energy(x, tris, u) -> float:
    """Small-strain energy [J/m] of displacements ``u`` (n, 2) on the linear triangles."""
    lam, mu = lame()
    p = x[tris]
    x1, y1 = p[:, 0, 0], p[:, 0, 1]
    x2, y2 = p[:, 1, 0], p[:, 1, 1]
    x3, y3 = p[:, 2, 0], p[:, 2, 1]
    two_a = (x2 - x1) * (y3 - y1) - (x3 - x1) * (y2 - y1)
    bx = np.stack([y2 - y3, y3 - y1, y1 - y2], 1) / two_a[:, None]
    by = np.stack([x3 - x2, x1 - x3, x2 - x1], 1) / two_a[:, None]
    ue = u[tris]
    exx = (bx * ue[:, :, 0]).sum(1)
    eyy = (by * ue[:, :, 1]).sum(1)
    gxy = (by * ue[:, :, 0]).sum(1) + (bx * ue[:, :, 1]).sum(1)
    w = 0.5 * lam * (exx + eyy) ** 2 + mu * (exx**2 + eyy**2 + 0.5 * gxy**2)
    return float((0.5 * np.abs(two_a) * w).sum())


def energy_check(x, tris, u, v) -> dict:
    """Energy books of a state: external work of the constant load ``F . u``, strain and
    kinetic energy (``v`` at the time of ``u``), and the balance error
    ``|W - S - K| / W`` (undamped central differences conserve it up to O(dt^2))."""
    m = bar_mesh_load(x)
    work = float((m[1] * u[m[0], 0]).sum())
    se = strain_energy(x, tris, u)
    ke = 0.5 * float((lumped_mass(x, tris) * (v**2).sum(1)).sum())
    return {"external_work": work, "strain_energy": se, "kinetic_energy": ke,
            "balance_error": abs(work - se - ke) / max(abs(work), 1e-300)}


def bar_mesh_load(x) -> tuple[np.ndarray, np.ndarray]:
    """(load nodes, fx [N/m]) of a bar mesh from its node positions."""
    tip = np.flatnonzero(np.abs(x[:, 0] - LENGTH) < 1e-9 * LENGTH)
    tip = tip[np.argsort(x[tip, 1])]
    hy = np.diff(x[tip, 1])
    fx = np.zeros(len(tip))
    fx[:-1] += 0.5 * SIGMA * hy
    fx[1:] += 0.5 * SIGMA * hy
    return tip, fx
