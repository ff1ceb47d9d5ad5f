"""Hard cases, each on one and on two threads: no NaN, energy books closed to 1 %,
interpenetration below 1 % of the zone size.

Two threads: the small models here sit below the solver's parallel threshold
(PARALLEL_MIN_ZONES), so it is lowered to 0 for the 2-thread runs: the parallel zone and
contact kernels really run on two threads.
"""

import math
from pathlib import Path

import numba
import numpy as np
import pytest
from contact_fixtures import ROCK, run, single, stacked

import dfem.mechanics.solver as solver_mod
from dfem.mechanics.builder import ModelBuilder
from dfem.mechanics.contact import ContactLaw, Contacts
from dfem.mechanics.materials import ElasticMaterial
from dfem.mechanics.solver import Solver
from dfem.meshing.zoning import eq7_normal_stiffness, quality

ROOT = Path(__file__).resolve().parents[1]
ENERGY_TOL = 0.01  # acceptance: energy balance error below 1 %
PEN_TOL = 0.01  # acceptance: interpenetration below 1 % of the zone size


@pytest.fixture(params=[1, 2], ids=["1thread", "2threads"])
def threads(request, monkeypatch):
    if request.param > numba.config.NUMBA_NUM_THREADS:
        pytest.skip("one core")
    old = numba.get_num_threads()
    numba.set_num_threads(request.param)
    if request.param > 1:
        monkeypatch.setattr(solver_mod, "PARALLEL_MIN_ZONES", 0)
    yield request.param
    numba.set_num_threads(old)


def _check(s, st, c, zone, *, name):
    assert np.all(np.isfinite(st.node_x)) and np.all(np.isfinite(st.node_v)), name
    assert np.all(np.isfinite(st.body_q)), name
    e = s.energy()
    assert e["balance_error"] < ENERGY_TOL, (name, e)
    pen = max(0.0, -float(c.un.min())) if c.count else 0.0  # overlap of the contact gaps
    assert pen < PEN_TOL * zone, (name, pen / zone)
    print(f"{name}: energy balance error {e['balance_error']:.2e}, max overlap "
          f"{pen / zone:.2e} zone")
    return e


def _compressed_stack(law, *, nx=4, ny=2, rows=2, sn=1e6, material=ROCK):
    """Bonded stack of ``rows`` blocks (0.1 m wide), bottom fixed, dead load on top."""
    m = stacked(0.1, 0.1, nx, ny, rows=rows)
    b = ModelBuilder()
    r = b.add_blocks(m, material)
    x0 = m.node_x
    b.fix(np.flatnonzero(np.isclose(x0[:, 1], 0.0)) + r.start, "xy")
    top = m.bnd_nodes[m.bnd_edge == 2]
    b.apply_traction(top + r.start, (0.0, -sn))
    model = b.finalize()
    c = Contacts.build(model, [(m, r.start)], {"flaw": law})
    return model, c, m


def test_stiffness_ten_times_eq7(threads):
    m = stacked(0.1, 0.1, 4, 2)
    kn7 = float(eq7_normal_stiffness(ROCK.young_modulus, ROCK.poisson_ratio,
                                     quality(m).min_dzmin))
    law = ContactLaw(normal_stiffness=10 * kn7, shear_stiffness=10 * kn7, cohesion=1e6,
                     tensile_strength=1e6, friction_angle=30.0)
    model, c, _ = _compressed_stack(law)
    s = Solver(model)
    st = model.state()
    run(s, st, c, 4000, chunk=2000)
    _check(s, st, c, 0.025, name="kn = 10 x Eq. (7)")


def test_voronoi_without_relaxation(threads):
    """Slivers and short edges: 0 Lloyd iterations, bonded flaws, compressed."""
    from dfem.labtests.base import contact_laws, elastic
    from dfem.meshing.scene_mesh import mesh_scene
    from dfem.scene import load_scene

    sc = load_scene("examples/ucs.toml", ["tessellation.iterations=0",
                                          "tessellation.edge_length=0.01",
                                          "mesh.zone_size=0.005"])
    ms = mesh_scene(sc)
    b = ModelBuilder()
    r = b.add_blocks(ms.mesh, elastic(sc))
    x0 = ms.mesh.node_x
    b.fix(np.flatnonzero(np.isclose(x0[:, 1], x0[:, 1].min())) + r.start, "xy")
    top = ms.mesh.bnd_nodes[ms.mesh.bnd_edge == 2]
    b.apply_traction(top + r.start, (0.0, -1e6))
    model = b.finalize()
    c = Contacts.build(model, [(ms.mesh, r.start)], contact_laws(sc),
                       joints=ms.tessellation.joints, default_material="flaw")
    s = Solver(model)
    st = model.state()
    run(s, st, c, 2000, chunk=1000)
    _check(s, st, c, 0.005, name="Voronoi 0 iterations")


def _two_blocks(*, gap, v_top=(0.0, 0.0), omega=0.0, top_mat=ROCK, kn=None, damping="none"):
    lower = single(0.2, 0.05, 8, 2)
    upper = single(0.1, 0.05, 4, 2, x0=0.05, y0=0.05 + gap)
    b = ModelBuilder()
    rl = b.add_blocks(lower, ROCK)
    ru = b.add_blocks(upper, top_mat)
    b.fix(np.arange(rl.start, rl.stop)[np.isclose(lower.node_x[:, 1], 0.0)], "xy")
    model = b.finalize()
    if kn is None:  # Eq. (7) of the stiffer block on these 0.025 m zones
        kn = float(eq7_normal_stiffness(max(ROCK.young_modulus, top_mat.young_modulus),
                                        0.2, 0.025 / math.sqrt(2)))
    law = ContactLaw(normal_stiffness=kn, shear_stiffness=kn / 2, friction_angle=30.0)
    c = Contacts.build(model, [], {"flaw": law})
    s = Solver(model, damping=damping)
    st = model.state()
    up = np.arange(ru.start, ru.stop)
    xc = model.node_x0[up].mean(axis=0)
    st.node_v[up, 0] = v_top[0] - omega * (model.node_x0[up, 1] - xc[1])
    st.node_v[up, 1] = v_top[1] + omega * (model.node_x0[up, 0] - xc[0])
    return model, c, s, st, up


def test_block_strikes_another_at_10_m_s(threads):
    model, c, s, st, up = _two_blocks(gap=0.002, v_top=(0.0, -10.0))
    steps = int(3 * 0.002 / 10.0 / s.dt)  # flight, impact and rebound
    pen = run(s, st, c, steps, chunk=20, probe=lambda st: -float(c.un.min()) if c.count else 0)
    assert max(pen) < PEN_TOL * 0.025, max(pen) / 0.025  # during the impact
    # it hit: the block's mean downward speed is gone (rebound; no damping)
    assert st.node_v[up, 1].mean() > -5.0, st.node_v[up, 1].mean()
    _check(s, st, c, 0.025, name="impact 10 m/s")


def test_spinning_block_in_contact(threads):
    # 50 rad/s: rim speed 1.4 m/s on the 0.1 m block, resting on the lower one
    model, c, s, st, up = _two_blocks(gap=0.0, omega=50.0)
    pen = run(s, st, c, 4000, chunk=50, probe=lambda st: -float(c.un.min()) if c.count else 0)
    assert max(pen) < PEN_TOL * 0.025, max(pen) / 0.025
    _check(s, st, c, 0.025, name="spinning block")


def test_every_bond_released_at_once(threads):
    from dfem.mechanics.kernels import contacts as kc

    law = ContactLaw(normal_stiffness=4e10, shear_stiffness=2e10, cohesion=2e6,
                     tensile_strength=1e6, friction_angle=35.0, residual_friction_angle=30.0)
    model, c, _ = _compressed_stack(law, rows=3, ny=1)
    s = Solver(model)
    st = model.state()
    run(s, st, c, 6000, chunk=2000)  # loaded, bonded
    assert np.all(c.bonded == 1)
    c.cm[: c.count, kc.CM_BONDED] = 0  # every bond released at once (loaded)
    run(s, st, c, 6000, chunk=2000)
    _check(s, st, c, 0.025, name="all bonds released")


def test_stiffness_contrast_100(threads):
    hard = ElasticMaterial(young_modulus=100 * ROCK.young_modulus, poisson_ratio=0.2,
                           density=1200.0)
    model, c, s, st, up = _two_blocks(gap=0.0, top_mat=hard, damping="local")
    st.node_v[up, 1] = -0.05  # pressed onto the soft block
    run(s, st, c, 6000, chunk=200)
    _check(s, st, c, 0.025, name="stiffness contrast 100")


def test_sliding_ten_zone_lengths(threads):
    from test_contact_sliding import FRICTION, _model

    V, zone = 2.0, 0.025  # 2 m/s: half the steps of the 1 m/s sliding test
    model, up = _model(0.5, 0.025, vx_top=V, sn_top=1e6)
    c = Contacts.build(model, [], {"flaw": FRICTION})
    s = Solver(model)
    st = model.state()
    run(s, st, c, int(10 * zone / (V * s.dt)) + 1, chunk=500)
    # ~10 zone lengths: the driven block starts from rest (one step of lag per chunk start)
    assert st.node_x[up, 0].min() - model.node_x0[up, 0].min() >= 9.5 * zone
    _check(s, st, c, zone, name="sliding 10 zones")


def test_blow_up_under_a_servo_is_an_instability_error_not_a_crash(tmp_path):
    """The example direct shear at time_step_safety 0.95 with local damping 0.6 blows up
    within ~60 steps (the stable step with local damping alpha and mass scaling is about
    1.15 / sqrt(1 + alpha) of the critical one: 0.909 for 0.6; for the example's own 0.4
    it is 0.972, and 0.95 runs). The
    servo platen follows the blow-up and its reaction work grows as fast as the kinetic
    energy, so the energy guard alone missed it; positions then ran to 1e39 m and contact
    detection crashed the process (SIGSEGV). The motion check after each chunk stops it:
    exit status 1 and the solver's message, in a subprocess so a crash fails the test
    instead of killing the suite."""
    import subprocess
    import sys

    out = tmp_path / "o"
    r = subprocess.run(
        [sys.executable, "-m", "dfem.cli", "run", str(ROOT / "examples" / "direct_shear.toml"),
         "-o", str(out), "--quiet", "--set", "joints.0.persistence=0.5",
         "--set", "test.normal_stress=0.3e6", "--set", "output.vtu_every=0",
         "--set", "solver.time_step_safety=0.95", "--set", "solver.damping_coefficient=0.6"],
        capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert r.returncode == 1, (r.returncode, r.stderr[-2000:])
    assert "unstable run at step" in r.stderr and "Traceback" not in r.stderr, r.stderr
