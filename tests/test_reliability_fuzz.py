"""Fuzzing (hypothesis) and determinism.

Random specimens, edge lengths, joints and scene values give a valid tessellation and mesh
or a DfemInputError, never another exception or a hang; random bytes as a scene file give
a clear error. Bounded in the suite (derandomized, DFEM_FUZZ_EXAMPLES examples, default
25); the longer search of docs/reliability.md::

    DFEM_FUZZ_EXAMPLES=2000 DFEM_FUZZ_RANDOM=1 .venv/bin/python -m pytest -q \
        tests/test_reliability_fuzz.py
"""

import os
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from dfem.errors import DfemInputError

ROOT = Path(__file__).resolve().parents[1]
N = int(os.environ.get("DFEM_FUZZ_EXAMPLES", "25"))
FUZZ = settings(max_examples=N, deadline=None, derandomize=not os.environ.get("DFEM_FUZZ_RANDOM"),
                suppress_health_check=list(HealthCheck), database=None)

finite = st.floats(allow_nan=True, allow_infinity=True, width=64)
length = st.one_of(st.floats(4e-3, 0.2), finite, st.integers(-5, 5))


def _mesh(data):
    from dfem.meshing.scene_mesh import mesh_scene
    from dfem.scene import scene_from_dict

    try:
        sc = scene_from_dict(data)
        ms = mesh_scene(sc)
    except DfemInputError as e:
        assert e.key and str(e)  # names the key
        return None
    m = ms.mesh
    assert m.zone_count > 0 and np.all(np.isfinite(m.node_x))
    p = m.node_x[m.zone_nodes]
    a2 = ((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
          - (p[:, 1, 1] - p[:, 0, 1]) * (p[:, 2, 0] - p[:, 0, 0]))
    assert np.all(a2 > 0)  # every zone counter-clockwise with positive area
    # the blocks tile the specimen (area to 1e-9 relative)
    return ms


@FUZZ
@given(w=st.floats(0.02, 0.12), h=st.floats(0.02, 0.12), edge=length,
       it=st.one_of(st.integers(0, 30), st.integers(-3, -1)), seed=st.integers(0, 2**31),
       zone_frac=st.floats(0.2, 1.5))
# found by the long run: L * L underflowed to 0 in the block-count check (ZeroDivisionError)
@example(w=0.0625, h=0.0625, edge=1.454218249011129e-232, it=0, seed=0, zone_frac=1.0)
def test_random_rectangle_tessellation(w, h, edge, it, seed, zone_frac):
    e = edge if isinstance(edge, float) and np.isfinite(edge) else 0.01
    data = {"specimen": {"shape": "rectangle", "width": w, "height": h},
            "tessellation": {"edge_length": edge, "iterations": it, "seed": seed},
            "mesh": {"zone_size": max(abs(e) * zone_frac, 2e-3)},
            "test": {"kind": "none"}}
    ms = _mesh(data)
    if ms is not None:
        assert abs(ms.mesh.zone_area().sum() - w * h) < 1e-9 * w * h


joint = st.fixed_dictionaries({
    "kind": st.just("nonpersistent"), "y": st.floats(-0.01, 0.06),
    "persistence": st.floats(-0.1, 1.1), "bridges": st.integers(0, 4),
    "angle": st.floats(-60, 60), "aperture": st.sampled_from([0.0, 1e-4, -1e-4])})
segment = st.fixed_dictionaries({
    "kind": st.just("segment"),
    "start": st.tuples(st.floats(-0.01, 0.11), st.floats(-0.01, 0.06)),
    "end": st.tuples(st.floats(-0.01, 0.11), st.floats(-0.01, 0.06))})


@FUZZ
@given(joints=st.lists(st.one_of(joint, segment), max_size=3), seed=st.integers(0, 1000),
       kind=st.sampled_from(["voronoi", "trigon", "none"]))
def test_random_joints(joints, seed, kind):
    data = {"specimen": {"shape": "rectangle", "width": 0.1, "height": 0.05},
            "tessellation": {"kind": kind, "edge_length": 0.012, "iterations": 5, "seed": seed},
            "joints": [{**j, "material": "joint"} for j in joints],
            "mesh": {"zone_size": 0.006}, "test": {"kind": "none"}}
    _mesh(data)


@FUZZ
@given(verts=st.lists(st.tuples(st.floats(-0.1, 0.1), st.floats(-0.1, 0.1)), min_size=0,
                      max_size=7))
def test_random_polygon_specimen(verts):
    data = {"specimen": {"shape": "polygon", "vertices": verts},
            "tessellation": {"edge_length": 0.02, "iterations": 3},
            "mesh": {"zone_size": 0.01}, "test": {"kind": "none"}}
    _mesh(data)


scalar = st.one_of(finite, st.integers(-10**6, 10**6), st.booleans(), st.text(max_size=8),
                   st.lists(st.integers(), max_size=2), st.none())


@FUZZ
@given(key=st.sampled_from([
    "test.normal_stress", "test.shear_velocity", "materials.rock.young_modulus",
    "materials.rock.poisson_ratio", "materials.flaw.normal_stiffness",
    "materials.flaw.friction_angle", "solver.damping", "solver.threads",
    "solver.time_step_safety", "output.history_every", "tessellation.seed",
    "specimen.width", "joints.0.persistence", "test.kind", "nonsense.key", "mesh.zone_size"]),
    value=scalar)
def test_random_scene_values(key, value):
    from dfem.scene import load_scene

    try:
        load_scene(ROOT / "examples/direct_shear.toml", {key: value})
    except DfemInputError as e:
        assert key.split(".")[0] in str(e) or e.key in key or key.startswith(e.key)


@FUZZ
@given(raw=st.binary(max_size=300))
def test_random_bytes_scene(raw):
    from dfem.scene import load_scene

    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "s.toml"
        p.write_bytes(raw)
        try:
            load_scene(p)
        except DfemInputError as e:
            assert e.key.startswith(("scene", "specimen", "tessellation", "test", "materials",
                                     "joints", "mesh", "solver", "output", "title")) or e.key
        # else: bytes that happen to be a valid (e.g. empty) scene: the defaults


# ---------------------------------------------------------------- determinism
def test_same_scene_same_seed_same_result(tmp_path):
    """Two runs of one scene and seed on one thread: identical history bytes and results."""
    from dfem.labtests.run import build_test, run_test
    from dfem.scene import load_scene

    sets = ["tessellation.edge_length=0.012", "mesh.zone_size=0.006", "solver.threads=1",
            "test.max_shear_displacement=5e-5", "output.history_every=200",
            "output.vtu_every=0"]
    res = []
    for k in range(2):
        sc = load_scene(ROOT / "examples/direct_shear.toml", sets)
        r = run_test(build_test(sc), tmp_path / str(k), pictures=False)
        res.append({k: v for k, v in r.items() if not k.endswith("time_s")})
    assert res[0] == res[1]
    assert (tmp_path / "0/history.csv").read_bytes() == (tmp_path / "1/history.csv").read_bytes()
    sc = load_scene(ROOT / "examples/direct_shear.toml", [*sets, "tessellation.seed=2"])
    r = run_test(build_test(sc), None)
    assert r["peak_shear_stress"] != res[0]["peak_shear_stress"]  # the seed matters


@pytest.mark.skipif(os.cpu_count() < 2, reason="one core")
def test_two_threads_measured(tmp_path, monkeypatch):
    """1 vs 2 threads with the parallel kernels forced on (threshold 0): recorded, see
    docs/reliability.md (bitwise equal is not promised; agreement to 1e-12 m is)."""
    import numba

    import dfem.mechanics.solver as solver_mod

    monkeypatch.setattr(solver_mod, "PARALLEL_MIN_ZONES", 0)

    from contact_fixtures import ROCK, stacked

    from dfem.mechanics.builder import ModelBuilder
    from dfem.mechanics.contact import ContactLaw, Contacts
    from dfem.mechanics.contact.driver import run_with_contacts
    from dfem.mechanics.solver import Solver

    out = []
    for n in (1, 2):
        numba.set_num_threads(n)
        m = stacked(0.1, 0.1, 40, 30)  # 4,800 zones
        b = ModelBuilder()
        r = b.add_blocks(m, ROCK)
        b.fix(np.flatnonzero(np.isclose(m.node_x[:, 1], 0.0)) + r.start, "xy")
        b.apply_traction(m.bnd_nodes[m.bnd_edge == 2] + r.start, (0.3e6, -1e6))
        model = b.finalize()
        c = Contacts.build(model, [(m, r.start)], {"flaw": ContactLaw(
            normal_stiffness=4e10, shear_stiffness=2e10, cohesion=1e5, tensile_strength=1e5)})
        s = Solver(model)
        st_ = model.state()
        run_with_contacts(s, st_, c, 400, chunk=200)
        out.append(st_.node_x.copy())
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    d = float(np.abs(out[0] - out[1]).max())
    print(f"1 vs 2 threads: max |dx| = {d:.3g} m, bitwise equal: {d == 0.0}")
    # displacement ~1e-6 m; a different summation order may change the last bits only
    assert d < 1e-12
