"""The peer benchmark's harness (benchmarks/peers/) without the peer: its mesh builder,
its energy books and dfem's side of the run, on a tiny bar."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

PEERS = Path(__file__).resolve().parents[1] / "benchmarks" / "peers"
sys.path.insert(0, str(PEERS))

import bar  # noqa: E402
import dfem_side  # noqa: E402


@pytest.mark.parametrize("elements", [200, 1000])
def test_bar_mesh_covers_the_bar_and_carries_the_load(elements):
    m = bar.bar_mesh(elements)
    nx, ny = int(m["nx"]), int(m["ny"])
    assert len(m["tris"]) == 2 * nx * ny and nx == 4 * ny
    # about the asked size: ny is rounded, so 2 nx ny = 8 ny^2 lies within one ny step
    assert abs(len(m["tris"]) - elements) <= 8 * (2 * ny + 1)
    p = m["x"][m["tris"]]
    two_a = ((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
             - (p[:, 1, 1] - p[:, 0, 1]) * (p[:, 2, 0] - p[:, 0, 0]))
    assert np.all(two_a > 0)  # counter-clockwise, none degenerate
    assert 0.5 * two_a.sum() == pytest.approx(bar.LENGTH * bar.HEIGHT, rel=1e-12)
    assert m["load_fx"].sum() == pytest.approx(bar.SIGMA * bar.HEIGHT, rel=1e-12)
    assert np.allclose(m["x"][m["fix_x"], 0], 0.0) and len(m["fix_y"]) == 1
    nodes, fx = bar.bar_mesh_load(m["x"])
    assert np.array_equal(nodes, m["load_nodes"]) and np.allclose(fx, m["load_fx"])
    assert bar.lumped_mass(m["x"], m["tris"]).sum() == pytest.approx(
        bar.DENSITY * bar.LENGTH * bar.HEIGHT, rel=1e-12)


@pytest.mark.parametrize("eps", [1e-4, -3e-5])
def test_strain_energy_of_the_uniaxial_state(eps):
    """The static answer (uniaxial stress, plane strain): u = (eps x, -nu/(1-nu) eps y)
    stores sigma eps / 2 per unit volume with sigma = E eps / (1 - nu^2)."""
    m = bar.bar_mesh(400)
    nu = bar.POISSON
    u = np.column_stack([eps * m["x"][:, 0], -nu / (1 - nu) * eps * m["x"][:, 1]])
    sigma = bar.YOUNG * eps / (1 - nu**2)
    expected = 0.5 * sigma * eps * bar.LENGTH * bar.HEIGHT
    assert bar.strain_energy(m["x"], m["tris"], u) == pytest.approx(expected, rel=1e-10)


def test_dfem_side_runs_and_balances_its_energy():
    m = bar.bar_mesh(200)
    model = dfem_side.build_model(m)
    assert model.zone_count == len(m["tris"])
    assert np.array_equal(np.asarray(model.node_x0), m["x"])  # same node numbering
    dt = dfem_side.time_step(model)
    r = dfem_side.run(model, dt, steps=40, warm=5, repeat=2, threads=1)
    assert r["wall"] > 0 and len(r["walls"]) == 2
    assert r["time"] == pytest.approx(85 * dt, rel=1e-12)
    tip = float(r["u"][m["tip"], 0].mean())
    # pulled from rest, undamped: the tip moves out and stays below twice the static
    # elongation (the overshoot of a suddenly applied load) plus 10 % for the 2D waves
    assert 0 < tip < 2.2 * bar.static_tip()
    e = bar.energy_check(m["x"], m["tris"], r["u"], r["v"])
    # the kinetic energy uses the leapfrog's velocity half a step behind u: an O(dt)
    # error, measured 0.2 % here; 3 % is the harness's ENERGY_TOL
    assert e["balance_error"] < 0.03
    assert e["strain_energy"] > 0 and e["kinetic_energy"] > 0
    assert r["balance_error"] < 1e-6  # dfem's own books (exact up to rounding)
    assert dfem_side.zone_pass(model, steps=5, repeat=1) > 0


def test_peer_start_gives_the_peers_first_half_step():
    """Kratos' central differences: v(dt/2) = dt/2 a(0); dfem started from peer_start
    reaches the same after one step (at rest only the load accelerates)."""
    from dfem.mechanics.solver import Solver

    m = bar.bar_mesh(200)
    model = dfem_side.build_model(m)
    # the lumped masses the start (and the peer) use are dfem's
    assert np.allclose(np.asarray(model.node_mass), bar.lumped_mass(m["x"], m["tris"]),
                       rtol=1e-12)
    dt = dfem_side.time_step(model)
    st = model.state()
    st.node_v[:] = dfem_side.peer_start(m, dt)
    Solver(model, damping="none", dt=dt).run(st, 1)
    nodes = m["load_nodes"]
    a0 = m["load_fx"] / np.asarray(model.node_mass)[nodes]
    assert np.allclose(st.node_v[nodes, 0], 0.5 * dt * a0, rtol=1e-12)
    others = np.setdiff1d(np.arange(len(m["x"])), nodes)
    # the zones at rest give forces of rounding size only (F = I up to one ulp)
    assert np.abs(st.node_v[others]).max() < 1e-8 * np.abs(st.node_v[nodes, 0]).max()


def _check(field=1e-5, energy=0.003):
    books = {"balance_error": energy}
    return {"dfem_energy": books,
            "SmallDisplacementElement2D3N": {"field_diff": field, "tip_diff": field,
                                             "energy": books}}


def test_sanity_fails_on_disagreement_or_broken_books():
    import importlib.util

    # loaded under its own name: benchmarks/run.py is another module called "run"
    spec = importlib.util.spec_from_file_location("peers_run", PEERS / "run.py")
    run = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(run)

    assert run.sanity([_check()])
    assert not run.sanity([_check(field=2 * run.FIELD_TOL)])
    assert not run.sanity([_check(energy=2 * run.ENERGY_TOL)])
    assert not run.sanity([_check(), _check(field=float("nan"))])
