"""The band model of the direct shear test: Voronoi flaws only in a band around the shear plane.

``tessellation.band_width`` keeps the blocks of the full tessellation that lie mostly inside
the band and merges the others into whole blocks; ``mesh.outer_zone_size`` zones those
coarser. Small specimens and short runs keep the whole file to seconds.
"""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import shapely
from test_geometry import assert_tiling

from dfem.errors import DfemInputError
from dfem.geometry import FLAW
from dfem.geometry.voronoi import REACH_FRACTION, reaches_into
from dfem.meshing.scene_mesh import band_region, mesh_scene, outer_blocks, tessellate_scene
from dfem.scene import load_scene

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "examples" / "direct_shear.toml"
H = 0.05  # specimen height of the example [m]
BAND = [f"tessellation.band_width={0.5 * H}", 'tessellation.outer="whole"']


def scene(*sets):
    # the numbers below were measured with 5 Lloyd steps (the example's value); pinned so a
    # change of the example does not move them
    return load_scene(SCENE, ["tessellation.iterations=5", *sets])


# --------------------------------------------------------------------------- validation
@pytest.mark.parametrize(
    "sets,key",
    [
        (["tessellation.band_width=-0.01"], "tessellation.band_width"),
        (["tessellation.band_width=0"], "tessellation.band_width"),
        (['tessellation.band_width="wide"'], "tessellation.band_width"),
        (["mesh.outer_zone_size=0"], "mesh.outer_zone_size"),
        (['tessellation.outer="elastic"'], "tessellation.outer"),
        (["mesh.grading=-0.5"], "mesh.grading"),
    ],
)
def test_bad_values_refused_at_load(sets, key):
    with pytest.raises(DfemInputError) as e:
        scene(*sets)
    assert e.value.key == key


@pytest.mark.parametrize(
    "sets,key,words",
    [
        # narrower than two box gaps (2 x 0.1 H = 5 mm here)
        (["tessellation.band_width=0.009"], "tessellation.band_width", ">= 0.01"),
        # the band must lie inside the specimen: 40 mm around y = 25 mm reaches 45 mm, but
        # around y = 35 mm it would reach 55 mm
        (["tessellation.band_width=0.04", "test.shear_plane_y=0.035"],
         "tessellation.band_width", "inside the specimen"),
        (["tessellation.band_width=0.02", "tessellation.region=[[0,0],[0.1,0],[0.1,0.02]]"],
         "tessellation.band_width", "tessellation.region"),
        (["tessellation.band_width=0.02", 'tessellation.kind="none"'],
         "tessellation.band_width", "voronoi"),
        (['tessellation.outer="voronoi"'], "tessellation.outer", "band_width"),
        # the coarse block size only means something for coarse outer blocks
        (["tessellation.band_width=0.02", "tessellation.outer_edge_length=0.014"],
         "tessellation.outer_edge_length", "coarse"),
        # coarser, never finer than the band's blocks
        (["tessellation.band_width=0.02", 'tessellation.outer="coarse"',
          "tessellation.outer_edge_length=0.005"], "tessellation.outer_edge_length", ">="),
        # no band: there is nothing outside it to zone coarser
        (["mesh.outer_zone_size=0.01"], "mesh.outer_zone_size", "band_width"),
        # coarser, never finer than the band's zones
        (["tessellation.band_width=0.02", "mesh.outer_zone_size=0.001"],
         "mesh.outer_zone_size", ">= mesh.zone_size"),
        # grading coarsens the band towards its outline: no band, nothing to grade
        (["mesh.grading=0.5"], "mesh.grading", "band model"),
    ],
)
def test_bad_combinations_refused_at_mesh(sets, key, words):
    with pytest.raises(DfemInputError) as e:
        mesh_scene(scene(*sets))
    assert e.value.key == key and words in e.value.allowed, str(e.value)


def test_cli_bad_band_is_one_error_line(tmp_path):
    r = subprocess.run(
        [sys.executable, "-m", "dfem.cli", "mesh", str(SCENE), "-o", str(tmp_path),
         "--set", "tessellation.band_width=0.001"],
        capture_output=True, text=True, cwd=ROOT,
    )
    assert r.returncode == 2, r.stderr[-500:]
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:"), r.stderr
    assert "tessellation.band_width" in lines[0]


def test_band_region_centred_on_shear_plane():
    b = band_region(scene("tessellation.band_width=0.02", "test.shear_plane_y=0.02"))
    # exact: the strip is built from these numbers without any arithmetic beyond +-
    assert b[:, 1].min() == pytest.approx(0.01, abs=1e-15)
    assert b[:, 1].max() == pytest.approx(0.03, abs=1e-15)
    assert b[:, 0].min() == 0.0 and b[:, 0].max() == pytest.approx(0.1, abs=1e-15)
    assert band_region(scene()) is None
    # the minimum itself, 2 box gaps = 0.2 H = 10 mm, is allowed (round-off of 0.2 * 0.05)
    assert band_region(scene("tessellation.band_width=0.01")) is not None


# --------------------------------------------------------------------------- tessellation
def test_voronoi_only_in_the_band():
    full = tessellate_scene(scene())
    band = tessellate_scene(scene(*BAND))
    assert_tiling(band)
    strip = band_region(scene(*BAND))
    polys = [band.block_polygon(b) for b in range(band.block_count)]
    inside = reaches_into(polys, strip)
    # the blocks outside the band are whole: at most one per connected piece above and
    # below the band (the 50 % rule may leave a piece split where a band block reaches the
    # outline; 4 allows one such split on each side, a failed merge leaves ~15)
    assert 2 <= np.count_nonzero(~inside) <= 4
    # the blocks kept are those of the full tessellation (same seed) mostly in the band,
    # vertex for vertex
    fpolys = [full.block_polygon(b) for b in range(full.block_count)]
    fin = reaches_into(fpolys, strip)
    kept_full = sorted(map(_key, (p for p, k in zip(fpolys, fin, strict=True) if k)))
    kept_band = sorted(map(_key, (p for p, k in zip(polys, inside, strict=True) if k)))
    assert kept_full == kept_band and len(kept_band) >= 10
    # no flaw between two outer blocks: every flaw edge has a band block on one side
    fl = band.edge_kind == FLAW
    eb = band.edge_blocks[fl]
    assert np.all(inside[eb[:, 0]] | inside[eb[:, 1]])
    # the joint is untouched
    assert band.edge_lengths()[band.edge_kind == 2].sum() == pytest.approx(
        full.edge_lengths()[full.edge_kind == 2].sum(), rel=1e-12)  # round-off only
    # the band blocks cover most of the band; the rest are the parts of outer blocks that
    # poke into it (each has < REACH_FRACTION of its area inside). Measured 79 % for this
    # seed; 60 % fails if the half-area rule is lost (no block kept: 0 %) while leaving room
    # for other seeds
    band_area = sum(shapely.Polygon(p).intersection(shapely.Polygon(strip)).area
                    for p, k in zip(polys, inside, strict=True) if k)
    assert band_area > 0.6 * shapely.Polygon(strip).area
    assert REACH_FRACTION == 0.5


def _key(p):
    """A polygon as a hashable, start-independent key (coordinates rounded to 1 nm)."""
    q = np.round(np.asarray(p) * 1e9).astype(np.int64)
    k = int(np.lexsort((q[:, 1], q[:, 0]))[0])
    return tuple(map(tuple, np.roll(q, -k, axis=0)))


# --------------------------------------------------------------------------- meshing
def test_band_alone_keeps_the_voronoi_blocks_with_4x_zones_outside():
    """band_width alone: outer = "voronoi" and mesh.outer_zone_size = 4 x zone_size (the
    setting measured within 3 % of the full model; whole outer blocks were 9-19 % off)."""
    from dfem.meshing.scene_mesh import block_zone_sizes

    band = mesh_scene(scene(f"tessellation.band_width={0.5 * H}"))
    full = mesh_scene(scene())
    assert band.mesh.block_count == full.mesh.block_count  # no block merged
    sizes = block_zone_sizes(band.scene, band.tessellation)
    zs = band.scene.mesh.zone_size
    assert set(np.round(sizes / zs, 12)) == {1.0, 4.0}
    assert band.mesh.zone_count < 0.9 * full.mesh.zone_count


def test_outer_zones_coarser_and_interface_conforming():
    fine = mesh_scene(scene(*BAND))
    coarse = mesh_scene(scene(*BAND, "mesh.outer_zone_size=0.01"))
    assert fine.mesh.block_count == coarse.mesh.block_count
    outer = outer_blocks(coarse.scene, coarse.tessellation)
    assert outer.any() and not outer.all()

    def mean_zone_area(m, mask):
        a = m.mesh.zone_area()
        zb = np.repeat(np.arange(m.mesh.block_count), np.diff(m.mesh.block_zone_start))
        return a[mask[zb]].mean(), np.count_nonzero(mask[zb])

    a_out_f, n_out_f = mean_zone_area(fine, outer)
    a_out_c, n_out_c = mean_zone_area(coarse, outer)
    a_in_f, n_in_f = mean_zone_area(fine, ~outer)
    a_in_c, n_in_c = mean_zone_area(coarse, ~outer)
    # 4x the size would be 16x the area far from the band; grading from the fine band
    # outline over the ~12 mm high outer blocks gives less: measured 1.93x the mean zone
    # area and 0.52x the zones. Uniform sizes (the key ignored) would give ~1.0x and 1.0x
    assert a_out_c > 1.6 * a_out_f and n_out_c < 0.65 * n_out_f
    # the band's zones do not change: their corners keep zone_size (5 %: gmsh places the
    # nodes on the band outline from the same 1D sizes, the interiors may differ by a few)
    assert n_in_c == pytest.approx(n_in_f, rel=0.05)
    assert a_in_c == pytest.approx(a_in_f, rel=0.05)
    # the interface between outer and band blocks: every segment has coincident node pairs
    # on both sides (one 1D mesh per shared edge) and together they cover the outline
    m = coarse.mesh
    ib = m.iface_blocks
    cross = outer[ib[:, 0]] != outer[ib[:, 1]]
    assert cross.sum() > 10
    x = m.node_x
    n = m.iface_nodes[cross]
    # exact: both copies come from the same gmsh node
    assert np.array_equal(x[n[:, 0]], x[n[:, 2]]) and np.array_equal(x[n[:, 1]], x[n[:, 3]])
    assert np.all(m.iface_kind[cross] == FLAW)
    t = coarse.tessellation
    eb = t.edge_blocks
    on_outline = (eb[:, 1] >= 0) & (outer[eb[:, 0]] != outer[np.maximum(eb[:, 1], 0)])
    seg = np.linalg.norm(x[n[:, 1]] - x[n[:, 0]], axis=1).sum()
    # 1e-9: the segments are pieces of the same straight edges (round-off only)
    assert seg == pytest.approx(t.edge_lengths()[on_outline].sum(), rel=1e-9)


def test_grading_coarsens_the_band_away_from_the_gap_only():
    """mesh.grading: zone_size + grading x (distance from the box gap) at the band blocks'
    corners, so the band keeps its fine zones along the gap and coarsens towards its
    outline; the outer blocks keep their size."""
    band = [f"tessellation.band_width={0.2 * H}", "mesh.outer_zone_size=0.032"]
    flat = mesh_scene(scene(*band))
    graded = mesh_scene(scene(*band, "mesh.grading=0.5"))
    assert graded.mesh.block_count == flat.mesh.block_count

    def mean_area_in_gap(m):
        """Mean area of the zones with their centroid inside the box gap."""
        x = m.mesh.node_x[m.mesh.zone_nodes].mean(axis=1)
        near = np.abs(x[:, 1] - H / 2) < 0.05 * H  # the box gap is 0.1 H, centred
        return m.mesh.zone_area()[near].mean()

    a_f = mean_area_in_gap(flat)
    a_g = mean_area_in_gap(graded)
    # inside the gap the corner sizes are zone_size in both (d = 0 there), but the zones
    # of a block that reaches from the gap to the band's outline grade across it: measured
    # 1.30x the mean zone area of the flat band there. 1.5 leaves room for that: a grading
    # that counted d from the plane instead would give corners of up to 2 + 0.5 x 2.5 =
    # 3.25 mm inside the gap, 2.6x the area of 2 mm zones
    assert a_g < 1.5 * a_f
    # away from the gap the band coarsens: measured 0.60x the zones (1021 against 1689);
    # the key ignored would give 1.0x
    assert graded.mesh.zone_count < 0.75 * flat.mesh.zone_count


def test_outline_contacts_are_bonded_flaws():
    from dfem.labtests.base import contact_laws, elastic
    from dfem.mechanics.builder import ModelBuilder
    from dfem.mechanics.contact import Contacts

    s = scene(*BAND, "mesh.outer_zone_size=0.01")
    meshed = mesh_scene(s)
    b = ModelBuilder()
    nodes = b.add_blocks(meshed.mesh, elastic(s))
    model = b.finalize()
    c = Contacts.build(model, [(meshed.mesh, nodes.start)], contact_laws(s),
                       joints=meshed.tessellation.joints, default_material="flaw")
    outer = outer_blocks(s, meshed.tessellation)
    cb, tb = c.contact_block(), c.target_block()
    cross = outer[cb] != outer[tb]
    # both sides of every outline segment carry contacts: at least one per segment node
    m = meshed.mesh
    nseg = int(np.count_nonzero(outer[m.iface_blocks[:, 0]] != outer[m.iface_blocks[:, 1]]))
    assert cross.sum() >= nseg
    # and they start bonded (the flaw law has cohesion and tension)
    assert np.all(c.bonded[cross] == 1)


def test_outer_voronoi_keeps_flaws_and_zones_them_coarser():
    full = mesh_scene(scene())
    vor = mesh_scene(scene(*BAND, 'tessellation.outer="voronoi"', "mesh.outer_zone_size=0.01"))
    # the tessellation is the full one (exact: same seed, same code path)
    assert np.array_equal(vor.tessellation.vertices, full.tessellation.vertices)
    assert vor.mesh.block_count == full.mesh.block_count
    outer = outer_blocks(vor.scene, vor.tessellation)
    assert outer.any() and not outer.all()
    zb_f = np.repeat(np.arange(full.mesh.block_count), np.diff(full.mesh.block_zone_start))
    zb_v = np.repeat(np.arange(vor.mesh.block_count), np.diff(vor.mesh.block_zone_start))
    # outer blocks: far fewer zones (4x the size; 7 mm blocks keep only a few triangles,
    # half the count is a clear change), band blocks: the same within 5 % (gmsh's interior
    # nodes near coarser neighbours may shift)
    assert np.count_nonzero(outer[zb_v]) < 0.5 * np.count_nonzero(outer[zb_f])
    assert np.count_nonzero(~outer[zb_v]) == pytest.approx(
        np.count_nonzero(~outer[zb_f]), rel=0.05)
    # the flaws outside the band are still there, as interfaces
    ib = vor.mesh.iface_blocks
    assert np.count_nonzero(outer[ib[:, 0]] & outer[ib[:, 1]]) > 10


def test_outer_coarse_merges_groups_of_outer_blocks():
    """outer = "coarse": the band's blocks are the full tessellation's; outside it the fine
    blocks merge in groups into bonded blocks of about outer_edge_length (default 2 L)."""
    bw = f"tessellation.band_width={0.3 * H}"
    full = tessellate_scene(scene())
    coarse = scene(bw, 'tessellation.outer="coarse"')
    whole = scene(bw, 'tessellation.outer="whole"')
    tc = tessellate_scene(coarse)
    assert_tiling(tc)
    strip = band_region(coarse)
    fp = [full.block_polygon(b) for b in range(full.block_count)]
    cp = [tc.block_polygon(b) for b in range(tc.block_count)]
    fin, cin = reaches_into(fp, strip), reaches_into(cp, strip)
    # the band blocks vertex for vertex
    assert sorted(map(_key, (p for p, k in zip(fp, fin, strict=True) if k))) == \
        sorted(map(_key, (p for p, k in zip(cp, cin, strict=True) if k)))
    # outside: fewer, larger blocks than Voronoi, more than whole pieces
    n_vor = np.count_nonzero(~fin)
    n_coarse = np.count_nonzero(~cin)
    n_whole = np.count_nonzero(outer_blocks(whole, tessellate_scene(whole)))
    assert n_whole < n_coarse < n_vor
    # mean area of the coarse outer blocks against the fine ones: 4x in an open domain;
    # measured 2.3x here, where the 17.5 mm strips outside the band are thinner than a
    # 14 mm-edge block (~28 mm across) and the band and the outline cut the groups. 1.5
    # fails if nothing merges (1.0); 6 fails if the groups ignore the coarse generators
    a_f = np.mean([shapely.Polygon(p).area for p, k in zip(fp, fin, strict=True) if not k])
    a_c = np.mean([shapely.Polygon(p).area for p, k in zip(cp, cin, strict=True) if not k])
    assert 1.5 < a_c / a_f < 6.0
    # bonded flaws remain between coarse outer blocks (unlike whole pieces)
    fl = tc.edge_kind == FLAW
    eb = tc.edge_blocks[fl]
    assert np.count_nonzero(~cin[eb[:, 0]] & ~cin[eb[:, 1]]) > 5
    # deterministic: the same scene twice, the same blocks
    assert np.array_equal(tessellate_scene(coarse).vertices, tc.vertices)
    # the zones outside are coarser by default, as for "voronoi"
    from dfem.meshing.scene_mesh import block_zone_sizes

    assert set(np.round(block_zone_sizes(coarse, tc) / coarse.mesh.zone_size, 12)) == {1.0, 4.0}


# --------------------------------------------------------------------------- a short run
#: a coarse specimen (12 mm blocks, 6 mm zones), no frames: a short run takes seconds
SHORT = ["tessellation.edge_length=0.012", "mesh.zone_size=0.006", "output.vtu_every=0",
         "output.history_every=200", "solver.mass_scaling=true"]


def test_short_band_direct_shear_runs(tmp_path):
    from dfem.labtests.run import run_scene

    short = [*SHORT, "test.max_shear_displacement=2e-4"]
    band = scene(*short, f"tessellation.band_width={0.5 * H}", "mesh.outer_zone_size=0.012")
    res = run_scene(band, tmp_path, progress=False, pictures=False)
    full = mesh_scene(scene(*short))
    assert res["zones"] < full.mesh.zone_count
    assert res["shear_displacement_at_peak"] > 0
    # 0.2 mm of shear on a bonded specimen: the stress has built up well above zero (the
    # full model gives about 0.5 MPa here; 0.1 MPa only says the box carries load)
    assert res["peak_shear_stress"] > 0.1e6
    assert np.isfinite(res["energy_balance_error"])
    assert (tmp_path / "history.csv").exists()


def _contacts_of(s):
    """Build a scene's direct shear test; (lab, outer mask per mesh block)."""
    from dfem.labtests.run import build_test

    lab = build_test(s)
    outer = outer_blocks(s, lab.meshed.tessellation)
    return lab, outer


def test_outer_rigid_blocks_keep_the_flaws_as_bonded_contacts():
    """outer = "rigid": every block outside the band is one rigid body (no zones), and the
    flaws between them and along the band's outline are bonded contacts carrying the same
    interface length as in the all-deformable model: weight 1/2 on both passes between
    blocks of one kind, weight 1 on the deformable side against a rigid block."""
    bw = f"tessellation.band_width={0.3 * H}"
    vor_lab, outer = _contacts_of(scene(bw, 'tessellation.outer="voronoi"'))
    rig_lab, outer_r = _contacts_of(scene(bw, 'tessellation.outer="rigid"'))
    assert np.array_equal(outer, outer_r) and outer.any() and not outer.all()
    n_outer = int(outer.sum())
    # the box has 6 rigid bodies of its own
    assert rig_lab.model.body_count == n_outer + 6
    # zones only in the band: the voronoi model's band zones, exactly (same mesh, subset)
    zb = vor_lab.meshed.mesh.zone_block()
    assert len(rig_lab.model.zone_nodes) == np.count_nonzero(~outer[zb])
    # the bonded flaw length: every interface of the mesh carried once (1e-9: sums of the
    # same segment lengths in another order)
    m = vor_lab.meshed.mesh
    x = m.node_x
    fl = m.iface_nodes[m.iface_kind == FLAW]  # the joint (c = T = 0) starts unbonded
    seg = np.linalg.norm(x[fl[:, 1]] - x[fl[:, 0]], axis=1).sum()
    for lab in (vor_lab, rig_lab):
        c = lab.contacts
        assert float(c.length[c.bonded == 1].sum()) == pytest.approx(seg, rel=1e-9)
    # no contact node of a rigid block against a deformable block's edge at the start
    c = rig_lab.contacts
    rigid_blk = np.asarray(rig_lab.model.block_body) >= 0
    cb, tb = c.contact_block(), c.target_block()
    assert not np.any(rigid_blk[cb] & ~rigid_blk[tb] & (c.bonded == 1))


def test_short_rigid_band_direct_shear_runs(tmp_path):
    """A short run of the rigid band model: it drops most zones, carries load and
    conserves energy."""
    from dfem.labtests.run import run_scene

    short = [*SHORT, "test.max_shear_displacement=3e-4"]
    s = scene(*short, f"tessellation.band_width={0.3 * H}", 'tessellation.outer="rigid"')
    res = run_scene(s, tmp_path, progress=False, pictures=False)
    full = mesh_scene(scene(*short))
    assert res["zones"] < 0.7 * full.mesh.zone_count  # most of the zones are gone
    # as test_short_band_direct_shear_runs: well above zero after 0.3 mm
    assert res["peak_shear_stress"] > 0.1e6
    # 1e-6 of the work put in: the same bookkeeping as the deformable model (measured
    # 1e-8 to 1e-9)
    assert abs(res["energy_balance_error"]) < 1e-6


#: the 0.3 H band of docs/performance.md on the direct shear example (16x zones outside,
#: graded 0.1)
BAND_03H = [f"tessellation.band_width={0.3 * H:g}", "mesh.outer_zone_size=0.032",
            "mesh.grading=0.1"]


@pytest.mark.parametrize("example,sets", [("direct_shear.toml", []), ("ucs.toml", []),
                                          ("brazilian.toml", []),
                                          ("direct_shear.toml", BAND_03H)])
def test_coarse_rule_on_the_examples(example, sets):
    """The default ``solver.contact_integration = "coarse"`` leaves the shipped examples
    exactly lumped: gmsh keeps every specimen segment of their uniform meshes below
    COARSE_SEGMENT x mesh.zone_size, so no point gets a consistent side and the kernel
    takes its lumped path. The band model of the example has such segments.
    ``pytest -s -k coarse_rule`` prints the longest segment and the share above the cut."""
    from dfem.labtests.base import COARSE_SEGMENT
    from dfem.labtests.run import build_test
    from dfem.mechanics.contact.state import kc  # the kernels as the contacts import them

    s = load_scene(ROOT / "examples" / example, sets)
    assert s.solver.contact_integration == "coarse"  # the default
    lab = build_test(s)
    c = lab.contacts
    et = c.et
    m = et["edge_nodes"][:, 0] < c.model.deformable_node_count
    ratio = et["edge_len0"][m] / s.mesh.zone_size
    print(f"{example} {' '.join(sets)}: {m.sum()} specimen segments, longest "
          f"{ratio.max():.4f} x zone_size, {100 * (ratio > COARSE_SEGMENT).mean():.1f} % "
          f"above {COARSE_SEGMENT}")
    assert c.consistent_min_length == pytest.approx(COARSE_SEGMENT * s.mesh.zone_size)
    c.kernel_args()  # makes the neighbour table and sets P_CONS
    band = bool(sets)
    # a weight (h w / 3) exactly where a neighbour is set
    assert np.all((c.cnb[: c.count] >= 0) == (c.cnw[: c.count] > 0))
    assert (ratio.max() > COARSE_SEGMENT) == band
    assert bool((c.cnb[: c.count] >= 0).any()) == band
    assert c.params[kc.P_CONS] == (1.0 if band else 0.0)
