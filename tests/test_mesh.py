"""The mesh stage: gmsh zoning, interface pairing, dZ_min, Eq. (7), files."""

import subprocess
import sys

import numpy as np
import pytest

from dfem.errors import DfemInputError
from dfem.geometry.tessellation import JOINT, Tessellation
from dfem.meshing.blockmesh import BlockMesh
from dfem.meshing.zoning import (
    eq7_normal_stiffness,
    mesh_tessellation,
    node_tributary_lengths,
    quality,
    split_blocks,
)


def two_squares(joint=True) -> Tessellation:
    """Two unit squares side by side; their shared edge is a joint (or a flaw)."""
    V = np.array([[0, 0], [1, 0], [2, 0], [2, 1], [1, 1], [0, 1.0]])
    blocks = [np.array([0, 1, 4, 5]), np.array([1, 2, 3, 4])]
    edges = np.array([[0, 1], [1, 2], [2, 3], [3, 4], [4, 5], [0, 5], [1, 4]])
    eb = np.array([[0, -1], [1, -1], [1, -1], [1, -1], [0, -1], [0, -1], [0, 1]])
    ek = np.array([0, 0, 0, 0, 0, 0, JOINT if joint else 1], dtype=np.int8)
    ej = np.array([-1] * 6 + [0 if joint else -1])
    return Tessellation(V, blocks, edges, eb, ek, ej, V[[0, 2, 3, 5]])


def test_interface_nodes_coincide_and_pair_up():
    m = mesh_tessellation(two_squares(), 0.1)
    a, b = m.iface_nodes[:, :2], m.iface_nodes[:, 2:]
    # the two copies are the same gmsh node written twice: equal to round-off of nothing
    assert np.abs(m.node_x[a] - m.node_x[b]).max() <= 1e-12
    # each side's copy belongs to its own block
    nb = m.node_block()
    assert np.all(nb[a[:, 0]] == m.iface_blocks[:, 0])
    assert np.all(nb[b[:, 0]] == m.iface_blocks[:, 1])
    assert np.all(nb[a[:, 0]] != nb[b[:, 0]])
    # the segments cover the whole shared edge of length 1
    L = np.linalg.norm(m.node_x[a[:, 1]] - m.node_x[a[:, 0]], axis=1)
    assert L.sum() == pytest.approx(1.0, rel=1e-12)  # sum of floats of a unit edge
    assert np.all(m.iface_kind == JOINT)
    # tributary lengths: half of each adjoining segment; total = 1 on each side
    trib = node_tributary_lengths(m)
    assert trib[np.unique(a)].sum() == pytest.approx(1.0, rel=1e-12)


def test_zone_areas_sum_to_blocks_and_are_ccw():
    m = mesh_tessellation(two_squares(), 0.15)
    area = m.zone_area()
    assert np.all(area > 0)
    for b in range(2):
        z0, z1 = m.block_zone_start[b], m.block_zone_start[b + 1]
        assert area[z0:z1].sum() == pytest.approx(1.0, rel=1e-12)  # round-off only


def test_dzmin_hand_computed():
    """Interface along y=0 between a lower triangle (altitude 0.4) and an upper (0.25)."""
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [0.5, -0.4], [0.3, 0.25]])
    tris = np.array([[0, 2, 1], [0, 1, 3]])
    m = split_blocks(pts, tris, np.array([0, 1]))
    assert m.block_count == 2 and len(m.iface_nodes) == 1
    assert m.iface_dzmin[0] == pytest.approx(0.25, rel=1e-14)  # exact arithmetic case
    # Eq. (7): E = 4.5 GPa, nu = 0.2 -> K = 2.5 GPa, G = 1.875 GPa, K + 4G/3 = 5 GPa
    kn = eq7_normal_stiffness(4.5e9, 0.2, m.iface_dzmin)
    assert kn[0] == pytest.approx(5e9 / 0.25, rel=1e-14)
    assert eq7_normal_stiffness(4.5e9, 0.2, 0.25, factor=10.0) == pytest.approx(2e11, rel=1e-14)


def test_quality_report():
    m = mesh_tessellation(two_squares(), 0.1)
    q = quality(m)
    # Frontal-Delaunay on squares gives near-equilateral zones; 30 deg flags a broken mesher
    assert q.min_angle_deg > 30.0
    assert 0.0 < q.min_altitude < 0.1
    assert q.min_dzmin == pytest.approx(m.iface_dzmin.min())


def test_same_tessellation_same_mesh():
    a = mesh_tessellation(two_squares(), 0.07)
    b = mesh_tessellation(two_squares(), 0.07)
    assert np.array_equal(a.node_x, b.node_x)
    assert np.array_equal(a.zone_nodes, b.zone_nodes)
    assert np.array_equal(a.iface_nodes, b.iface_nodes)


def test_zone_size_validated():
    with pytest.raises(DfemInputError, match="mesh.zone_size"):
        mesh_tessellation(two_squares(), 0.0)
    with pytest.raises(DfemInputError, match="mesh.zone_size"):
        mesh_tessellation(two_squares(), 5.0)


def _assert_same(m: BlockMesh, r: BlockMesh):
    for k in (
        "node_x",
        "zone_nodes",
        "block_node_start",
        "block_zone_start",
        "iface_nodes",
        "iface_blocks",
        "iface_kind",
        "iface_joint",
        "bnd_nodes",
        "bnd_edge",
    ):
        assert np.array_equal(getattr(m, k), getattr(r, k)), k
    # dZ_min is recomputed from the same coordinates by the same formula: bitwise equal
    assert np.array_equal(m.iface_dzmin, r.iface_dzmin)
    assert all(np.array_equal(x, y) for x, y in zip(m.block_loops, r.block_loops, strict=True))


@pytest.mark.parametrize("suffix", ["msh", "vtu"])
def test_file_round_trip(tmp_path, suffix):
    from dfem.io.meshfiles import read_blockmesh, write_msh, write_vtu

    m = mesh_tessellation(two_squares(), 0.1)
    p = tmp_path / f"m.{suffix}"
    (write_msh if suffix == "msh" else write_vtu)(m, p)
    _assert_same(m, read_blockmesh(p))


def test_msh_bytes_deterministic(tmp_path):
    from dfem.io.meshfiles import write_msh

    write_msh(mesh_tessellation(two_squares(), 0.1), tmp_path / "a.msh")
    write_msh(mesh_tessellation(two_squares(), 0.1), tmp_path / "b.msh")
    assert (tmp_path / "a.msh").read_bytes() == (tmp_path / "b.msh").read_bytes()


def test_read_users_gmsh_file(tmp_path):
    """A user's gmsh model: two physical surfaces (blocks), a physical curve named joint."""
    import gmsh

    from dfem.io.meshfiles import read_gmsh_blocks

    gmsh.initialize(readConfigFiles=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        g = gmsh.model.geo
        pts = [
            g.addPoint(x, y, 0, 0.2) for x, y in [(0, 0), (1, 0), (2, 0), (2, 1), (1, 1), (0, 1)]
        ]
        lines = [g.addLine(pts[i], pts[(i + 1) % 6]) for i in range(6)]
        mid = g.addLine(pts[1], pts[4])
        c1 = g.addCurveLoop([lines[0], mid, lines[4], lines[5]])
        c2 = g.addCurveLoop([lines[1], lines[2], lines[3], -mid])
        s1, s2 = g.addPlaneSurface([c1]), g.addPlaneSurface([c2])
        g.synchronize()
        gmsh.model.addPhysicalGroup(2, [s1], name="left")
        gmsh.model.addPhysicalGroup(2, [s2], name="right")
        gmsh.model.addPhysicalGroup(1, [mid], name="joint_a")
        gmsh.model.addPhysicalGroup(1, [lines[0], lines[1]], name="base")
        gmsh.model.mesh.generate(2)
        gmsh.write(str(tmp_path / "user.msh"))
    finally:
        gmsh.finalize()
    m = read_gmsh_blocks(tmp_path / "user.msh")
    assert m.block_count == 2
    assert len(m.iface_nodes) > 0 and np.all(m.iface_kind == JOINT)
    L = np.linalg.norm(m.node_x[m.iface_nodes[:, 1]] - m.node_x[m.iface_nodes[:, 0]], axis=1)
    assert L.sum() == pytest.approx(1.0, rel=1e-12)  # the unit joint, to round-off
    assert np.abs(m.node_x[m.iface_nodes[:, :2]] - m.node_x[m.iface_nodes[:, 2:]]).max() == 0.0


def test_user_file_errors(tmp_path):
    from dfem.io.meshfiles import read_blockmesh, read_gmsh_blocks

    bad = tmp_path / "bad.msh"
    bad.write_text("this is not a mesh")
    with pytest.raises(DfemInputError, match="mesh file"):
        read_gmsh_blocks(bad)
    with pytest.raises(DfemInputError, match="mesh file"):
        read_blockmesh(bad)


def test_import_dfem_is_light():
    code = (
        "import sys, dfem, dfem.scene, dfem.meshing.zoning, dfem.meshing.scene_mesh;"
        "print(sorted(m for m in ('gmsh', 'pyvista', 'meshio', 'matplotlib') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
