"""Dynamic verification: P-wave, energy conservation, rigid body on a spring, critical
time step and the instability guard, servo-controlled platen."""

from __future__ import annotations

import numpy as np
import pytest
from mechanics_fixtures import gmsh_rect, rect_blockmesh, report, rock, structured_rect

from dfem.mechanics.builder import ModelBuilder
from dfem.mechanics.solver import InstabilityError, Solver
from dfem.meshing.blockmesh import BlockMesh
from dfem.meshing.fem import element_stiffness, zone_stress


def test_p_wave_arrival():
    """Undamped bar in uniaxial strain (all nodes on y-rollers), velocity step v0 at x = 0.

    The front of a step is smeared by the grid's dispersion but its half-amplitude point
    travels at c_p, so arrival = first time the station's velocity reaches v0 / 2; the
    expected time is x_station / c_p with c_p = sqrt(E (1-nu) / (rho (1+nu) (1-2 nu)))."""
    mat = rock()
    length, height, nx, ny = 20.0, 0.4, 200, 4
    x, t = structured_rect(length, height, nx, ny)
    b = ModelBuilder()
    b.add_blocks(BlockMesh.from_blocks([(x, t)]), material=mat)
    b.fix(lambda x, y: np.ones_like(x, bool), "y")
    v0 = 0.01
    b.set_velocity(lambda x, y: x < 1e-9, x=v0)
    model = b.finalize()
    station_x = 10.0
    station = model.nodes_where(lambda x, y: np.abs(x - station_x) < 1e-9)
    solver = Solver(model, damping="none")
    solver.add_history("t", "time")
    solver.add_history("v", lambda m, s, sv: s.node_v[station, 0].mean())
    c_p = mat.p_wave_speed
    t_expected = station_x / c_p
    state = model.state()
    solver.run(state, int(1.5 * t_expected / solver.dt), history_every=1)
    h = solver.history
    # the velocity lives at t - dt/2; interpolate the first crossing of v0 / 2
    tv = h["t"] - 0.5 * solver.dt
    k = int(np.argmax(h["v"] >= 0.5 * v0))
    assert k > 0
    t_arr = tv[k - 1] + (0.5 * v0 - h["v"][k - 1]) / (h["v"][k] - h["v"][k - 1]) * (
        tv[k] - tv[k - 1])
    err = abs(t_arr / t_expected - 1)
    report("p_wave_arrival", relative_error=err, c_p=c_p, t_expected=t_expected,
           t_measured=t_arr)
    assert err < 0.02  # brief: 2%; the half-amplitude point of the dispersed front


def test_undamped_energy_conservation():
    """Free vibration, no damping: total energy drifts < 0.5% over 1e5 steps."""
    mat = rock()
    x, t = structured_rect(1.0, 1.0, 6, 6)
    b = ModelBuilder()
    b.add_blocks(BlockMesh.from_blocks([(x, t)]), material=mat)
    b.fix(lambda x, y: y < 1e-9)
    model = b.finalize()
    state = model.state()
    y = model.node_x0[:, 1]
    state.node_v[:, 0] = 0.1 * np.sin(0.5 * np.pi * y)  # first shear mode shape [m/s]
    state.node_v[:, 1] = 0.02 * np.sin(np.pi * y) * model.node_x0[:, 0]
    solver = Solver(model, damping="none")
    solver.add_history("total", lambda m, s, sv: sv.energy()["strain"] + sv.energy()["kinetic"])
    solver.run(state, 100_000, history_every=500)
    e = solver.history["total"][1:]
    e0 = solver.energy0
    drift = np.abs(e - e0).max() / e0
    report("energy_conservation", max_drift=drift, steps=state.step,
           balance_error=solver.energy()["balance_error"])
    assert drift < 5e-3  # brief: 0.5%; leapfrog's shadow energy oscillates O((w dt)^2)
    assert solver.energy()["balance_error"] < 5e-3


def test_rigid_block_on_spring_period():
    """Rigid square tied to ground at its centroid: period 2 pi sqrt(m / k) within 1%.

    time_step_safety 0.1 keeps the leapfrog period error (w dt)^2 / 24 below 0.1%."""
    b = ModelBuilder()
    body = b.add_rigid([(0, 0), (1, 0), (1, 1), (0, 1)], density=2600.0)
    k = 1e6
    b.add_spring(b.rigid_point(body, (0.5, 0.5)), None, stiffness=k)
    model = b.finalize()
    state = model.state()
    state.body_q[0, 0] += 0.01
    solver = Solver(model, damping="none", time_step_safety=0.1)
    solver.add_history("t", "time")
    solver.add_history("x", "body_x:0")
    period = 2 * np.pi * np.sqrt(model.body_mass[0] / k)
    solver.run(state, int(5.2 * period / solver.dt), history_every=1)
    tt, xx = solver.history["t"], solver.history["x"] - 0.5
    up = np.flatnonzero((xx[:-1] < 0) & (xx[1:] >= 0))
    tc = tt[up] - xx[up] * (tt[up + 1] - tt[up]) / (xx[up + 1] - xx[up])
    measured = np.diff(tc).mean()
    err = abs(measured / period - 1)
    report("rigid_on_spring_period", relative_error=err, periods=len(tc) - 1,
           balance_error=solver.energy()["balance_error"])
    assert len(tc) >= 4
    assert err < 0.01  # brief: 1%


def _omega_max(model):
    """Largest natural frequency [rad/s] of the free DOFs (scipy eigsh)."""
    import scipy.sparse as sp
    from scipy.sparse.linalg import eigsh

    ke = element_stiffness(model.zone_dndx, model.zone_area, model.zone_lam, model.zone_mu)
    dof = np.stack([2 * model.zone_nodes, 2 * model.zone_nodes + 1], axis=2).reshape(-1, 6)
    rows = np.repeat(dof, 6, axis=1).ravel()
    cols = np.tile(dof, (1, 6)).ravel()
    n = 2 * model.deformable_node_count
    k = sp.csr_matrix((ke.ravel(), (rows, cols)), shape=(n, n))
    free = np.flatnonzero(np.asarray(model.node_mode).ravel() == 0)
    minv = 1 / np.sqrt(np.repeat(model.node_mass, 2)[free])
    a = sp.diags(minv) @ k[free][:, free] @ sp.diags(minv)
    return float(np.sqrt(eigsh(a, k=1, which="LA", return_eigenvectors=False)[0]))


def test_critical_time_step_stable_and_guard_at_twice():
    """Stable at the computed step; at twice it the guard raises InstabilityError."""
    x, t = gmsh_rect(1.0, 1.0, 0.1)
    b = ModelBuilder()
    b.add_blocks(BlockMesh.from_blocks([(x, t)]), material=rock())
    b.fix(lambda x, y: y < 1e-9)
    model = b.finalize()
    rng = np.random.default_rng(1)
    solver = Solver(model, damping="none")
    dt_true = 2 / _omega_max(model)
    state = model.state()
    state.node_v[:] = 1e-3 * rng.standard_normal(state.node_v.shape)
    solver.add_history("e", lambda m, s, sv: sv.energy()["strain"] + sv.energy()["kinetic"])
    solver.run(state, 20_000, history_every=1000)
    e = solver.history["e"][1:]
    stable_ratio = e.max() / e.min()
    bad = Solver(model, damping="none", dt=2 * solver.dt)
    bad.add_history("ke", "kinetic_energy")
    state2 = model.state()
    state2.node_v[:] = 1e-3 * rng.standard_normal(state2.node_v.shape)
    with pytest.raises(InstabilityError) as info:
        bad.run(state2, 20_000, history_every=10_000)
    err = info.value
    report("critical_time_step", dt_computed=solver.dt, dt_true=dt_true,
           dt_true_over_estimate=dt_true / solver.info["dt_critical"],
           stable_energy_ratio=stable_ratio, unstable_detected_at_step=err.step)
    assert solver.info["dt_critical"] <= dt_true  # Gershgorin bound: never above the limit
    assert 2 * solver.dt > dt_true  # so the blow-up at twice the step is a real test
    # stable: the undamped energy stays put (random velocities excite the highest modes,
    # whose leapfrog energy E_s + E_k oscillates by O((w dt)^2 / 4); an unstable mode
    # would grow by orders of magnitude within 20 000 steps)
    assert stable_ratio < 1.1
    assert err.step < 2000 and "time_step_safety" in str(err)
    assert err.state is state2 and len(bad.history["ke"]) >= 1
    assert np.isfinite(state.node_x).all()


def test_guard_stops_within_a_few_steps_of_nan():
    """A NaN injected in the velocities stops the run after the very next step."""
    x, t = structured_rect(1.0, 1.0, 4, 4)
    b = ModelBuilder()
    b.add_blocks(BlockMesh.from_blocks([(x, t)]), material=rock())
    model = b.finalize()
    state = model.state()
    state.node_v[3, 0] = np.nan
    with pytest.raises(InstabilityError) as info:
        Solver(model).run(state, 1000)
    assert info.value.step == 1 and "not finite" in str(info.value)


SERVO_SIGMA = 3e6  #: the platen stress the servo tests hold [Pa]


def _platen_servo(v: float, integral_steps: float | None):
    """A rigid platen tied by springs to the top of a 1 x 2 block, servo-controlled in y to
    hold SERVO_SIGMA; the block's base moves up at ``v`` (0: fixed), so the platen has to
    retreat at ``v``, as a shear-box platen does over a dilating specimen."""
    mat = rock()
    w, h = 1.0, 2.0
    x, t = gmsh_rect(w, h, 0.25)
    mesh = rect_blockmesh(x, t, w, h)
    b = ModelBuilder()
    b.add_blocks(mesh, material=mat)
    bottom = b.nodes_where(lambda x, y: y < 1e-9)
    b.set_velocity(bottom, y=v)
    b.fix(bottom[:1], "x")
    platen = b.add_rigid([(0, h), (w, h), (w, h + 0.2), (0, h + 0.2)], density=7800.0)
    for i in b.nodes_where(lambda x, y: y > h - 1e-9):
        b.add_spring(int(i), b.rigid_point(platen, mesh.node_x[i]), stiffness=mat.young_modulus)
    b.fix_body(platen, "xr")
    b.servo_body(platen, "y", stress=SERVO_SIGMA, area=w, push=-1,
                 integral_steps=integral_steps)
    model = b.finalize()
    return model, Solver(model)


def test_servo_holds_platen_stress():
    """A rigid platen tied by springs to the top of a block, servo-controlled in y to hold
    sigma: the platen force and the block's stress settle on the target."""
    sigma, w = SERVO_SIGMA, 1.0
    model, solver = _platen_servo(0.0, None)
    state = model.state()
    solver.add_history("fy", "body_fy:0")
    solver.run(state, 40_000, history_every=200)
    fy = solver.history["fy"]
    s = zone_stress(state.node_x, model.zone_nodes, model.zone_dndx, model.zone_lam,
                    model.zone_mu)
    syy = (s[:, 1] * model.zone_area).sum() / model.zone_area.sum()
    err_f = abs(fy[-1] / (sigma * w) - 1)
    err_s = abs(-syy / sigma - 1)
    report("servo_platen", force_error=err_f, block_stress_error=err_s,
           gain=float(solver.info["servo_gain"][0]))
    assert err_f < 1e-3 and err_s < 1e-3  # settled to 0.1% of the target
    assert np.all(np.isfinite(fy)) and fy.max() < 1.5 * sigma * w  # no wild overshoot


def test_pi_servo_removes_the_lag_of_a_retreating_platen():
    """A proportional servo lags a steadily retreating specimen by v / gain in force; the
    default PI servo (integral time 8 / gain factor = 40 steps) holds the target."""
    sigma, w = SERVO_SIGMA, 1.0
    _, probe = _platen_servo(0.0, 0)
    g = float(probe.info["servo_gain"].max())
    v = 0.05 * sigma * w * g  # a lag of 5 % of the target for the proportional servo
    errs = {}
    for name, ti in (("P", 0), ("PI", None)):
        model, solver = _platen_servo(v, ti)
        state = model.state()
        solver.add_history("fy", "body_fy:0")
        solver.run(state, 40_000, history_every=200)
        fy = np.asarray(solver.history["fy"])
        errs[name] = float(fy[-50:].mean() / (sigma * w) - 1)  # the last 10,000 steps
        assert np.all(np.isfinite(fy))
    report("servo_pi_lag", p_error=errs["P"], pi_error=errs["PI"], predicted_p=0.05)
    # P: the lag v / gain (the base rises into the platen, which lags: + 5 % in force);
    # 2 % of the 5 % lag allows for the block's residual vibration in the last 10,000 steps
    assert errs["P"] == pytest.approx(0.05, rel=0.02)  # pressed harder: it lags behind
    # PI: under 1 % of the proportional lag (5e-4 of the target); the integral removes a
    # steady lag entirely, the rest is the same residual vibration
    assert abs(errs["PI"]) < 5e-4
