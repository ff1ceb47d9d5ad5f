"""dfem side of the peer benchmark: the bar of ``bar.py`` as one deformable block.

Timed: ``Solver.run(state, steps)`` (dfem's compiled step loop: corotational zone forces,
node update, energy books, guards; damping "none"), after a throw-away solver has loaded
or compiled the kernels and ``warm`` untimed steps have run. Not timed: the model build,
the solver's set-up, the compile. Also the zone pass alone
(:func:`dfem.mechanics.kernels.zones.zone_forces_soa`, one thread), the kernel the step calls.
"""

from __future__ import annotations

import time

import numba
import numpy as np
from bar import DENSITY, POISSON, YOUNG


def build_model(mesh: dict):
    from dfem.mechanics.builder import ModelBuilder
    from dfem.mechanics.materials import ElasticMaterial
    from dfem.meshing.blockmesh import BlockMesh

    b = ModelBuilder()
    b.add_blocks(BlockMesh.from_blocks([(mesh["x"], mesh["tris"])]),
                 material=ElasticMaterial(YOUNG, POISSON, DENSITY))
    b.fix(mesh["fix_x"], "x")
    b.fix(mesh["fix_y"], "y")
    fx = np.asarray(mesh["load_fx"])
    nodes = np.asarray(mesh["load_nodes"])
    for val in np.unique(fx):  # apply_force takes one force per node set
        b.apply_force(nodes[fx == val], fx=float(val))
    return b.finalize()


def time_step(model) -> float:
    """dfem's own undamped step [s] for the model (used by both codes)."""
    from dfem.mechanics.solver import Solver

    return Solver(model, damping="none").dt


def peer_start(mesh: dict, dt: float) -> np.ndarray:
    """The initial ``node_v`` (at -dt/2) that makes dfem's first half step the peer's:
    Kratos' central differences start from v(0) = 0 with v(dt/2) = dt/2 a(0), dfem's
    leapfrog from v(-dt/2) = 0 with v(dt/2) = dt a(0); v(-dt/2) = -dt/2 a(0) gives
    the same v(dt/2). At rest only the load accelerates, a(0) = F / m on the loaded nodes."""
    from bar import lumped_mass

    v = np.zeros((len(mesh["x"]), 2))
    nodes = np.asarray(mesh["load_nodes"])
    v[nodes, 0] = -0.5 * dt * np.asarray(mesh["load_fx"]) / lumped_mass(mesh["x"],
                                                                          mesh["tris"])[nodes]
    return v


def run(model, dt: float, steps: int, warm: int, repeat: int, threads: int,
        force_parallel: bool = False, v0: np.ndarray | None = None, extra: int = 0) -> dict:
    """``warm`` + ``repeat`` x ``steps`` steps from rest (initial ``node_v`` ``v0``, zero by
    default), then ``extra`` more timed segments of ``steps`` (timing only: a segment of
    dfem is short, so one burst of another job on the machine would spoil a best of few);
    the best of all timed segments. Returns wall [s] per segment and, after the first
    ``warm + repeat x steps`` steps (the peer's count), displacements, velocities (at
    t - dt/2, as the leapfrog keeps them), time, dfem's energy balance and whether the
    parallel kernels ran."""
    import dfem.mechanics.solver as solver_mod
    from dfem.mechanics.solver import Solver

    numba.set_num_threads(threads)
    old = solver_mod.PARALLEL_MIN_ZONES
    if force_parallel:
        solver_mod.PARALLEL_MIN_ZONES = 0
    try:
        Solver(model, damping="none", dt=dt).run(model.state(), 2)  # load / compile
        sv = Solver(model, damping="none", dt=dt)
        st = model.state()
        if v0 is not None:
            st.node_v[:] = v0
        sv.run(st, warm)
        walls = []
        out = {}
        for k in range(repeat + extra):
            t0 = time.perf_counter()
            sv.run(st, steps)
            walls.append(time.perf_counter() - t0)
            if k == repeat - 1:
                out = {"u": st.node_u(model), "v": np.array(st.node_v), "time": st.time,
                       "balance_error": sv.energy()["balance_error"]}
        return {**out, "wall": min(walls), "walls": walls, "parallel": sv.use_parallel()}
    finally:
        solver_mod.PARALLEL_MIN_ZONES = old
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)


def zone_pass(model, steps: int, repeat: int) -> float:
    """Best wall [s] of ``steps`` calls of the serial zone pass on the reference state."""
    from dfem.mechanics.kernels import zones as kz

    numba.set_num_threads(1)
    zin, zout = kz.zone_soa_arrays(model.zone_dndx, model.zone_area, model.zone_lam,
                                   model.zone_mu)
    tri = np.ascontiguousarray(model.zone_nodes)
    x = np.array(model.node_x0)
    f = np.zeros_like(x)
    kz.zone_forces_soa(tri, zin, zout, x, f, False)
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(steps):
            kz.zone_forces_soa(tri, zin, zout, x, f, False)
        best = min(best, time.perf_counter() - t0)
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    return best
