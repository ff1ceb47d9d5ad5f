"""VTU frames and the PVD series round-trip: meshio and pyvista read back what the State had."""

from __future__ import annotations

import numpy as np
import pytest
from output_fixtures import ROCK, build
from scipy.linalg import polar

from dfem.io.fields import STATE_NAMES, contact_arrays, zone_stress_fields
from dfem.io.vtu import FrameWriter, PvdSeries, zones_mesh
from dfem.mechanics.builder import ModelBuilder
from dfem.mechanics.kernels.zones import zone_force_one
from dfem.meshing.blockmesh import BlockMesh

meshio = pytest.importorskip("meshio")


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """Run the fixture 600 steps, writing a frame every 200 steps; keep what was written."""
    from dfem.mechanics.contact.driver import run_with_contacts

    folder = tmp_path_factory.mktemp("run")
    model, state, contacts, solver, _ = build(steps=0)
    writer = FrameWriter(folder, every=200)
    snaps = []

    def frame(s):
        if writer.maybe_write(model, s, contacts):
            snaps.append((s.copy(), contact_arrays(contacts, s.node_x)))

    frame(state)  # step 0
    run_with_contacts(solver, state, contacts, 600, chunk=100, callback=frame)
    writer.write_final(model, state, contacts)  # already written at step 600: no new frame
    return folder, model, state, contacts, writer, snaps


def test_zone_stress_agrees_with_the_solver_kernel(run):
    # f_a = -A sigma R g_a with the global stress and R from scipy's polar decomposition
    # must equal the kernel's corotational forces; 1e-9 relative: round-off of sums of
    # terms of size |sigma| A |g| (the stress itself comes from differences ~1e-4 of
    # positions, so ~1e-12 relative noise is expected, 1e-9 leaves margin)
    _, model, state, *_ = run
    f = zone_stress_fields(model, state.node_x)
    s = f["stress"]
    g = np.asarray(model.zone_dndx).reshape(-1, 3, 2)
    err, scale = 0.0, 0.0
    for e in range(model.zone_count):
        xe = state.node_x[model.zone_nodes[e]]
        F = xe.T @ g[e]
        R, _ = polar(F)
        sig = np.array([[s[e, 0], s[e, 3]], [s[e, 3], s[e, 1]]])
        mine = -model.zone_area[e] * (sig @ R @ g[e].T).T  # (3, 2)
        ker = np.array(zone_force_one.py_func(e, model.zone_nodes, model.zone_dndx,
                                              model.zone_area, model.zone_lam, model.zone_mu,
                                              state.node_x)[:6]).reshape(3, 2)
        err = max(err, np.abs(mine - ker).max())
        scale = max(scale, np.abs(ker).max())
    assert scale > 0
    assert err <= 1e-9 * scale


def test_uniaxial_strain_hand_case_and_sign():
    # one triangle, x-stretch 1e-4: sxx = (lam + 2 mu) 1e-4, syy = szz = lam 1e-4 (plane
    # strain), tension positive; von Mises = |sxx - syy|; exact up to the strain's round-off
    x = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    b = ModelBuilder()
    b.add_blocks(BlockMesh.from_blocks([(x, np.array([[0, 1, 2]]))]), ROCK)
    model = b.finalize()
    state = model.state()
    state.node_x[:, 0] *= 1 + 1e-4
    f = zone_stress_fields(model, state.node_x)
    lam, mu = ROCK.lame_2d
    want = np.array([(lam + 2 * mu) * 1e-4, lam * 1e-4, lam * 1e-4, 0, 0, 0])
    np.testing.assert_allclose(f["stress"][0], want, rtol=1e-9, atol=1e-3)  # 1e-3 Pa: noise
    np.testing.assert_allclose(f["von_mises"][0], 2 * mu * 1e-4, rtol=1e-9)
    np.testing.assert_allclose(f["principal_max"][0], want[0], rtol=1e-9)
    np.testing.assert_allclose(np.abs(f["principal_max_dir"][0]), [1, 0, 0], atol=1e-12)
    # plane stress: no out-of-plane stress
    assert zone_stress_fields(model, state.node_x, plane="stress")["stress"][0, 2] == 0.0


def test_stress_rotates_with_a_rigid_rotation(run):
    # rotating the deformed specimen by 30 deg rotates the tensor (Q s Q^T) and keeps the
    # invariants; 1e-9 relative: round-off only
    _, model, state, *_ = run
    a = np.radians(30)
    Q = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    f0 = zone_stress_fields(model, state.node_x)
    f1 = zone_stress_fields(model, state.node_x @ Q.T)
    s0 = f0["stress"]
    t0 = np.stack([np.stack([s0[:, 0], s0[:, 3]], -1), np.stack([s0[:, 3], s0[:, 1]], -1)], 1)
    rot = np.einsum("ij,mjk,lk->mil", Q, t0, Q)
    s1 = f1["stress"]
    scale = np.abs(s0).max()
    np.testing.assert_allclose(s1[:, 0], rot[:, 0, 0], atol=1e-9 * scale)
    np.testing.assert_allclose(s1[:, 3], rot[:, 0, 1], atol=1e-9 * scale)
    np.testing.assert_allclose(f1["von_mises"], f0["von_mises"], atol=1e-9 * scale)


def test_every_frame_round_trips_through_meshio(run):
    # binary float64 in the VTU is exact: compare with assert_array_equal
    folder, model, state, contacts, writer, snaps = run
    assert [s.step for s, _ in snaps] == [0, 200, 400, 600]
    assert np.abs(snaps[-1][0].node_u(model)).max() > 1e-6  # real displacement (>1 um)
    nz = model.zone_count
    for s, arr in snaps:
        z = meshio.read(folder / f"vtu/zones_{s.step:06d}.vtu")
        np.testing.assert_array_equal(z.points[:, :2], s.node_x)
        np.testing.assert_array_equal(z.points[:, 2], 0.0)
        np.testing.assert_array_equal(z.point_data["displacement"][:, :2], s.node_x - model.node_x0)
        np.testing.assert_array_equal(z.point_data["velocity"][:, :2], s.node_v)
        assert z.cells[0].type == "triangle"
        np.testing.assert_array_equal(z.cells[0].data, model.zone_nodes)
        want = zone_stress_fields(model, s.node_x)
        for k, v in want.items():
            assert z.cell_data[k][0].shape == v.shape
            np.testing.assert_array_equal(z.cell_data[k][0], v)
        assert s.step == 0 or np.abs(want["stress"]).max() > 1e3  # a real field (> 1 kPa)
        np.testing.assert_array_equal(z.cell_data["block_id"][0],
                                      np.repeat(np.arange(model.block_count),
                                                np.diff(model.block_zone_start)))
        np.testing.assert_array_equal(z.cell_data["material_id"][0], np.zeros(nz))
        # the rigid square: one polygon cell with its loop, its block and body id
        assert z.cells[1].type == "polygon"
        np.testing.assert_array_equal(z.cells[1].data[0], model.block_loops[-1])
        assert z.cell_data["block_id"][1][0] == model.block_count - 1
        assert z.cell_data["body_id"][1][0] == 0
        assert z.field_data["TimeValue"][0] == s.time
        c = meshio.read(folder / f"vtu/contacts_{s.step:06d}.vtu")
        r = c.cell_data["contact_id"][0]
        np.testing.assert_array_equal(r, arr.cell_row)
        for name, attr in (("normal_stress", "sigma_n"), ("shear_stress", "tau"),
                           ("normal_displacement", "un"), ("shear_displacement", "us"),
                           ("state", "state"), ("failure_time", "fail_time"),
                           ("node_id", "node"), ("damage", "damage")):
            np.testing.assert_array_equal(c.cell_data[name][0], getattr(arr, attr)[r])
        np.testing.assert_array_equal(c.points[:, :2].reshape(-1, 2, 2), arr.seg)
        for code, name in STATE_NAMES.items():
            assert c.field_data[f"state_{name}"][0] == code
    last = snaps[-1][1]
    assert np.count_nonzero(last.state >= 3) > 0 and np.count_nonzero(last.state == 0) > 0


def test_pvd_lists_every_frame_and_pyvista_steps_through_it(run):
    pv = pytest.importorskip("pyvista")
    folder, model, state, contacts, writer, snaps = run
    times = [s.time for s, _ in snaps]
    series = PvdSeries.read(folder / "run.pvd")
    assert series.times() == times  # repr() of the times: exact
    reader = pv.PVDReader(str(folder / "run.pvd"))
    assert reader.time_values == pytest.approx(times, rel=1e-15, abs=0)  # exact up to parse
    for (s, arr), t in zip(snaps, reader.time_values, strict=True):
        reader.set_active_time_value(t)
        mb = reader.read()
        assert len(mb) == 2  # part 0 zones, part 1 contacts
        zones, lines = mb[0], mb[1]
        assert zones.n_cells == model.zone_count + 1
        np.testing.assert_array_equal(np.asarray(zones.points)[:, :2], s.node_x)
        assert lines.n_cells == len(arr.cell_row)
        np.testing.assert_array_equal(lines.cell_data["state"], arr.state[arr.cell_row])
    assert writer.frames_written == 4
    assert not list(folder.glob(".*")) and not list((folder / "vtu").glob(".*"))  # no temps


def test_vtu_every_zero_writes_the_final_state_only(tmp_path):
    model, state, contacts, *_ = build(steps=100)
    w = FrameWriter(tmp_path, every=0)
    assert not w.maybe_write(model, state, contacts)
    w.write_final(model, state, contacts)
    w.write_final(model, state, contacts)  # same step: not written twice
    assert [e.file for e in PvdSeries.read(tmp_path / "run.pvd").entries] == [
        "vtu/zones_000100.vtu", "vtu/contacts_000100.vtu"]


@pytest.mark.parametrize("background", [True, False])
def test_a_failed_write_leaves_the_previous_series_intact(tmp_path, monkeypatch, background):
    """On the writer thread (the default) the error comes out of the next flush (or the
    next frame, or write_final); written at once, out of write itself."""
    model, state, contacts, *_ = build(steps=0)
    w = FrameWriter(tmp_path, every=1, background=background)
    w.write(model, state, contacts)
    w.flush()
    before = (tmp_path / "run.pvd").read_bytes()
    state.step, state.time = 1, 1e-6

    def broken(path, mesh, **kw):
        with open(path, "wb") as fh:
            fh.write(b"<VTKFile half")
        raise OSError("disk full")

    monkeypatch.setattr(meshio.vtu, "write", broken)
    with pytest.raises(OSError, match="disk full"):
        w.write(model, state, contacts)
        w.flush()
    assert (tmp_path / "run.pvd").read_bytes() == before
    assert sorted(p.name for p in (tmp_path / "vtu").iterdir()) == [
        "contacts_000000.vtu", "zones_000000.vtu"]


def test_zones_mesh_without_rigid_blocks_has_one_cell_block():
    x = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    b = ModelBuilder()
    b.add_blocks(BlockMesh.from_blocks([(x, np.array([[0, 1, 2]]))]), ROCK)
    model = b.finalize()
    m = zones_mesh(model, model.state())
    assert [c.type for c in m.cells] == ["triangle"]


def test_frame_meshes_share_no_memory_with_the_state_or_the_contacts():
    """What the writer thread reads while the solver goes on: no array of a frame's meshes
    may be a view of the state's or the contacts' arrays (the solver changes those in
    place)."""
    from dfem.io.vtu import contacts_mesh

    model, state, contacts, *_ = build(steps=200)
    meshes = [zones_mesh(model, state), contacts_mesh(contact_arrays(contacts, state.node_x))]
    frame = [a for m in meshes for a in (
        [m.points] + [c.data for c in m.cells] + list(m.point_data.values())
        + [b for v in m.cell_data.values() for b in v])]
    live = [v for obj in (state, contacts) for v in vars(obj).values()
            if isinstance(v, np.ndarray)]
    assert len(frame) > 10 and len(live) > 10
    assert not any(np.shares_memory(a, b) for a in frame for b in live)


def test_frames_on_the_writer_thread_are_those_written_at_once(tmp_path):
    """background=True (what `dfem run` uses) writes the same bytes as writing each frame
    at once, although the solver changes the state in place while the thread compresses,
    and run.pvd lists every frame after write_final."""
    from dfem.mechanics.contact.driver import run_with_contacts

    folders = {}
    for background in (False, True):
        model, state, contacts, solver, _ = build(steps=0)
        folder = tmp_path / f"bg{int(background)}"
        w = FrameWriter(folder, every=100, background=background)

        def frame(s, w=w, model=model, contacts=contacts):
            w.maybe_write(model, s, contacts)

        frame(state)
        run_with_contacts(solver, state, contacts, 600, chunk=100, callback=frame)
        w.write_final(model, state, contacts)
        assert w.frames_written == 7 and w._pool is None  # the thread is gone
        folders[background] = folder
    a, b = (sorted(p.relative_to(f) for f in [folders[k]] for p in f.rglob("*.vtu"))
            for k in (False, True))
    assert a == b and len(a) == 14
    for rel in a:
        assert (folders[False] / rel).read_bytes() == (folders[True] / rel).read_bytes(), rel
    assert (folders[False] / "run.pvd").read_bytes() == (folders[True] / "run.pvd").read_bytes()
