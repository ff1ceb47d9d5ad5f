"""The Trigon tessellation (``tessellation.kind = "trigon"``): triangular blocks.

Geometry (tiling, angles, edges, determinism, joints), the mesh stage and the band model on
trigon blocks, and mechanics on a trigon-tessellated body: a jointed column between the
two energy bounds of its compliance, a bonded trigon block sliding down an incline, and a
short direct shear run.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import shapely
from contact_fixtures import ROCK, run, single
from test_geometry import L7, assert_tiling, joint_length

from dfem.errors import DfemInputError
from dfem.geometry import (
    FLAW,
    JOINT,
    disc,
    joint_set,
    nonpersistent,
    polygon,
    rectangle,
    segment,
    tessellate,
    tessellation_quality,
)
from dfem.geometry import trigon as tg

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "examples" / "direct_shear.toml"
SHEAR = rectangle(0.100, 0.050)  # the paper's direct shear specimen
UCS = rectangle(0.050, 0.100)
L_SHAPE = polygon([[0, 0], [0.1, 0], [0.1, 0.04], [0.04, 0.04], [0.04, 0.1], [0, 0.1]])
PENTAGON = polygon([[0, 0], [0.08, 0.01], [0.1, 0.06], [0.04, 0.09], [-0.01, 0.05]])
PAPER_JOINT = nonpersistent(SHEAR, y=0.025, persistence=0.5)


def trigon(region, L, **kw):
    return tessellate(region, L, kind="trigon", **kw)


def assert_triangles(t):
    assert all(len(b) == 3 for b in t.blocks)


# --------------------------------------------------------------------------- tiling
@pytest.mark.parametrize("name", ["shear", "shear+joint", "ucs", "disc", "L-shape", "pentagon"])
@pytest.mark.parametrize("L", [0.004, 0.007, 0.010])
def test_tiling_and_quality(name, L):
    region, js = {
        "shear": (SHEAR, []), "shear+joint": (SHEAR, PAPER_JOINT), "ucs": (UCS, []),
        "disc": (disc(0.05, L), []), "L-shape": (L_SHAPE, []), "pentagon": (PENTAGON, []),
    }[name]
    for seed in (1, 2, 3):
        t = trigon(region, L, seed=seed, joints=js)
        assert_tiling(t)  # exact tiling to 1e-12 of the area, conforming, edge kinds
        assert_triangles(t)
        q = tessellation_quality(t)
        # the bounds the perturbation is repaired to (trigon.MIN_ANGLE_DEG, MIN_EDGE); the
        # unperturbed gmsh triangles are better (>= 33 deg, >= 0.5 L) on these outlines
        assert q["min_angle_deg"] >= tg.MIN_ANGLE_DEG
        assert q["min_edge_ratio"] >= tg.MIN_EDGE * (1 - 1e-12)
        if name.startswith("shear") or name == "ucs":
            # measured 0.92-1.07 over seeds 1-10, 4-10 mm (docs/tessellation.md); 10 %
            # leaves room for other seeds, a wrong size factor (e.g. 1.0) misses it
            assert 0.9 <= q["mean_edge_ratio"] <= 1.1, q


def test_seeds_and_sizes_quality_table():
    """Over seeds 1-10 and 4-10 mm on the paper's specimen: the printed numbers are the
    ones in docs/tessellation.md."""
    for L in (0.004, 0.005, 0.007, 0.010):
        qs = [tessellation_quality(trigon(SHEAR, L, seed=s, joints=PAPER_JOINT))
              for s in range(1, 11)]
        ratio = [q["mean_edge_ratio"] for q in qs]
        ang = min(q["min_angle_deg"] for q in qs)
        emin = min(q["min_edge_ratio"] for q in qs)
        print(f"L = {L * 1e3:g} mm: blocks {min(q['blocks'] for q in qs)}-"
              f"{max(q['blocks'] for q in qs)}, mean edge / L {min(ratio):.3f}-{max(ratio):.3f}, "
              f"min angle {ang:.1f} deg, min edge / L {emin:.3f}")
        assert ang >= tg.MIN_ANGLE_DEG and emin >= tg.MIN_EDGE * (1 - 1e-12)
        assert 0.9 <= min(ratio) and max(ratio) <= 1.1  # see test_tiling_and_quality


def test_size_field_is_numpys_sum_to_the_bit():
    """The size field gmsh calls (plain floats, for speed) gives the bits of the same sum
    formed over numpy arrays, at random points and seeds, so a Trigon tessellation does not
    depend on which of the two forms computes it; the helper sums as numpy does at every
    length up to past its 128-term blocks. (numpy's cos is the C library's here; where a
    numpy build has its own, the numpy form itself would give other meshes.)"""
    rng = np.random.default_rng(11)
    for seed in range(1, 6):
        L = 0.004 + 0.002 * seed
        h = tg.size_field(L, np.random.default_rng(seed))
        g = np.random.default_rng(seed)  # the same draws as size_field's, in numpy form
        k = g.normal(size=(tg.WAVES, 2))
        k *= (2.0 * math.pi / (tg.WAVELENGTH * L)) / np.hypot(k[:, 0], k[:, 1])[:, None]
        phase = g.uniform(0.0, 2.0 * math.pi, size=tg.WAVES)
        a = tg.SIZE_VARIATION * math.sqrt(2.0 / tg.WAVES)
        for x, y in rng.uniform(-0.2, 0.2, size=(500, 2)).tolist():
            ref = tg.SIZE_FACTOR * L * math.exp(
                a * float(np.sum(np.cos(k[:, 0] * x + k[:, 1] * y + phase))))
            assert h(x, y) == ref
    for n in [*range(40), 127, 128, 129, 300]:
        for _ in range(20):
            v = (rng.normal(size=n) * 10.0 ** rng.uniform(-3, 3, size=n)).tolist()
            assert tg._numpy_sum(list(v)) == float(np.sum(np.array(v)))


def test_repair_is_needed_and_acts():
    """The raw perturbation makes triangles worse than the bounds (so the quality tests
    above can fail); after the repair none is left, and the nodes still moved."""
    L = 0.007
    broken = 0
    for seed in range(1, 6):
        rng = np.random.default_rng(seed)
        P, T, slide, _ = tg._gmsh_triangles(shapely.Polygon(SHEAR), [], tg.size_field(L, rng))
        assert tg._triangles_ok(P, T, L).all()  # gmsh's own triangles pass
        state = rng.bit_generator.state
        raw = P + tg.displacements(slide, L, rng)
        broken += int(not tg._triangles_ok(raw, T, L).all())
        rng.bit_generator.state = state
        Q = tg.perturb(P, T, slide, L, rng)
        assert tg._triangles_ok(Q, T, L).all()
        assert np.abs(Q - P).max() > 0.5 * tg.PERTURBATION * L
        assert np.all(Q[np.all(slide == 0.0, axis=1)] == P[np.all(slide == 0.0, axis=1)])
    assert broken >= 1


# --------------------------------------------------------------------------- determinism
def test_deterministic_and_seed_dependent():
    a = trigon(SHEAR, 0.007, seed=7, joints=PAPER_JOINT)
    b = trigon(SHEAR, 0.007, seed=7, joints=PAPER_JOINT)
    for f in ("vertices", "edges", "edge_blocks", "edge_kind", "edge_joint"):
        assert np.array_equal(getattr(a, f), getattr(b, f))  # bit for bit
    assert all(np.array_equal(x, y) for x, y in zip(a.blocks, b.blocks, strict=True))
    others = [trigon(SHEAR, 0.007, seed=s, joints=PAPER_JOINT) for s in (8, 9, 10)]
    for c in others:
        assert c.vertices.shape != a.vertices.shape or not np.array_equal(c.vertices, a.vertices)
    # the connectivity changes with the seed too (the random size field), not only the
    # node positions: block counts differ between seeds
    assert len({t.block_count for t in [a, *others]}) > 1


# --------------------------------------------------------------------------- joints
@pytest.mark.parametrize("k", [0.25, 0.5, 1.0])
@pytest.mark.parametrize("bridges", [1, 3])
def test_persistence_exact(k, bridges):
    js = nonpersistent(SHEAR, y=0.025, persistence=k, bridges=bridges, aperture=1e-4)
    for seed in (1, 2):
        t = trigon(SHEAR, 0.007, seed=seed, joints=js)
        assert_tiling(t)
        assert_triangles(t)  # the joints are constraints: no triangle is cut into a quad
        assert joint_length(t) / 0.100 == pytest.approx(k, abs=1e-9)  # round-off only
        for j in js:
            for p in (j.start, j.end):
                assert np.min(np.hypot(*(t.vertices - p).T)) < 1e-15
        assert all(t.joints[j].aperture == 1e-4 for j in t.edge_joint[t.edge_kind == JOINT])


def test_tilted_crossing_and_segment_joints():
    tilted = nonpersistent(SHEAR, y=0.025, persistence=0.6, angle=20.0)
    t = trigon(SHEAR, 0.007, joints=tilted)
    assert_tiling(t)
    assert joint_length(t) == pytest.approx(0.6 * 0.1 / math.cos(math.radians(20)), rel=1e-9)
    # two crossing joint sets with traces: crossings and tips are nodes of the triangulation
    js = (joint_set(SHEAR, dip=30.0, spacing=0.02, trace_length=0.03, bridge_length=0.01)
          + joint_set(SHEAR, dip=-45.0, spacing=0.025))
    t = trigon(SHEAR, 0.007, joints=js)
    assert_tiling(t)
    assert_triangles(t)
    req = sum(math.dist(j.start, j.end) for j in js)
    assert joint_length(t) == pytest.approx(req, rel=1e-9)
    (s,) = segment(SHEAR, (0.01, 0.01), (0.05, 0.03))
    t = trigon(SHEAR, 0.007, joints=[s])
    assert_tiling(t)
    assert joint_length(t) == pytest.approx(math.dist(s.start, s.end), rel=1e-12)


def test_no_triangle_straddles_a_bedding_joint():
    beds = joint_set(SHEAR, dip=0.0, spacing=0.0125)
    t = trigon(SHEAR, 0.005, joints=beds)
    assert_tiling(t)
    for b in range(t.block_count):
        y = t.block_polygon(b)[:, 1]
        lo = math.floor(y.mean() / 0.0125) * 0.0125  # joints at y = 12.5, 25, 37.5 mm
        assert y.min() >= lo - 1e-12 and y.max() <= lo + 0.0125 + 1e-12


# --------------------------------------------------------------------------- regions
def test_trigon_only_in_tess_region():
    box = [[0.02, 0.01], [0.08, 0.01], [0.08, 0.04], [0.02, 0.04]]
    t = trigon(SHEAR, 0.007, tess_region=box, joints=PAPER_JOINT)
    assert_tiling(t)
    from dfem.geometry.voronoi import reaches_into

    inside = reaches_into([t.block_polygon(b) for b in range(t.block_count)], box)
    assert all(len(t.blocks[b]) == 3 for b in np.flatnonzero(inside))
    # outside the window: the whole pieces between the joints and the window
    assert 2 <= np.count_nonzero(~inside) <= 6
    assert joint_length(t) == pytest.approx(0.05, rel=1e-9)


def test_band_model_keeps_the_full_trigon_blocks():
    from test_band_model import _key

    from dfem.geometry.voronoi import reaches_into
    from dfem.meshing.scene_mesh import band_region, mesh_scene, tessellate_scene
    from dfem.scene import load_scene

    base = ['tessellation.kind="trigon"']
    band = [*base, "tessellation.band_width=0.025", 'tessellation.outer="whole"']
    full_t = tessellate_scene(load_scene(SCENE, base))
    band_t = tessellate_scene(load_scene(SCENE, band))
    assert_tiling(band_t)
    strip = band_region(load_scene(SCENE, band))
    polys = [band_t.block_polygon(b) for b in range(band_t.block_count)]
    fpolys = [full_t.block_polygon(b) for b in range(full_t.block_count)]
    kin = reaches_into(polys, strip)
    fin = reaches_into(fpolys, strip)
    kept = sorted(map(_key, (p for p, k in zip(polys, kin, strict=True) if k)))
    assert kept == sorted(map(_key, (p for p, k in zip(fpolys, fin, strict=True) if k)))
    assert len(kept) >= 50
    assert np.count_nonzero(~kin) <= 4  # whole pieces above and below the band
    # the default band ("voronoi" outside: the blocks kept, zoned 4x coarser) meshes
    m = mesh_scene(load_scene(SCENE, [*base, "tessellation.band_width=0.025"]))
    assert m.mesh.block_count == full_t.block_count
    # "coarse": outer triangles merged in groups into bonded polygons; "rigid": all kept
    for outer, fewer in (("coarse", True), ("rigid", False)):
        sc = load_scene(SCENE, [*base, "tessellation.band_width=0.025",
                                f'tessellation.outer="{outer}"'])
        t = tessellate_scene(sc)
        assert_tiling(t)
        assert (t.block_count < full_t.block_count) == fewer
        assert mesh_scene(sc).mesh.block_count == t.block_count


def test_bad_kind_and_band_without_blocks():
    with pytest.raises(DfemInputError) as e:
        tessellate(SHEAR, 0.007, kind="delaunay")
    assert "trigon" in str(e.value)
    from dfem.meshing.scene_mesh import tessellate_scene
    from dfem.scene import load_scene

    with pytest.raises(DfemInputError) as e:
        tessellate_scene(load_scene(SCENE, ['tessellation.kind="none"',
                                            "tessellation.band_width=0.025"]))
    assert e.value.key == "tessellation.band_width"


# --------------------------------------------------------------------------- mesh stage
def test_mesh_stage_on_trigon_blocks():
    from dfem.meshing.zoning import mesh_tessellation, quality

    t = trigon(SHEAR, 0.007, joints=PAPER_JOINT)
    m = mesh_tessellation(t, 0.002)
    a, b = m.iface_nodes[:, :2], m.iface_nodes[:, 2:]
    assert np.abs(m.node_x[a] - m.node_x[b]).max() <= 1e-12  # the same gmsh node twice
    assert m.block_count == t.block_count
    # zone areas sum to the block areas (round-off only)
    area = m.zone_area()
    for bi in range(m.block_count):
        z0, z1 = m.block_zone_start[bi], m.block_zone_start[bi + 1]
        assert area[z0:z1].sum() == pytest.approx(t.block_areas()[m.block_tag[bi]], rel=1e-9)
    # interface lengths: flaws and joints as in the tessellation
    seg = np.linalg.norm(m.node_x[a[:, 1]] - m.node_x[a[:, 0]], axis=1)
    jl = seg[m.iface_kind == JOINT].sum()
    assert jl == pytest.approx(0.05, rel=1e-9)
    fl = t.edge_lengths()[t.edge_kind == FLAW].sum()
    assert seg[m.iface_kind == FLAW].sum() == pytest.approx(fl, rel=1e-9)
    # dZ_min: positive, at most the altitude of a zone onto its longest side
    assert np.all(m.iface_dzmin > 0)
    q = quality(m)
    assert q.min_dzmin > 0.1 * 0.002 and q.min_angle_deg > 20.0
    print(f"trigon mesh: {m.block_count} blocks, {m.zone_count} zones, min zone angle "
          f"{q.min_angle_deg:.1f} deg, min dZ_min {q.min_dzmin * 1e3:.3f} mm")


def test_cli_mesh_on_a_trigon_scene(tmp_path):
    import json
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-m", "dfem.cli", "mesh", str(SCENE), "-o",
                        str(tmp_path), "--set", 'tessellation.kind="trigon"'],
                       capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["area"] == pytest.approx(0.10 * 0.05, rel=1e-12)  # exact tiling, round-off
    assert s["joint_length"] == pytest.approx(0.05, rel=1e-9)
    assert s["interfaces"]["joint"] > 0 and s["interfaces"]["flaw"] > 0
    assert s["blocks"] > 150  # triangles: ~6x the 51 Voronoi blocks of the same edge length


# --------------------------------------------------------------------------- mechanics
def _column(kn_flaw, ks_flaw, seed, kn_joint=1.0e11, p=1.0e5):
    """A 50 x 100 mm trigon column (10 mm blocks) cut by three persistent horizontal joints,
    bottom on rollers, top under the traction p, lateral faces free, plane strain.

    Returns (measured compliance, C_col, dC_flaw) [1/Pa] (see the test) and the tessellation."""
    from dfem.mechanics.builder import ModelBuilder
    from dfem.mechanics.contact import ContactLaw, Contacts
    from dfem.mechanics.solver import Solver
    from dfem.meshing.zoning import mesh_tessellation

    W, H = 0.05, 0.1
    joints = joint_set(UCS, dip=0.0, spacing=0.025)  # y = 25, 50, 75 mm
    assert len(joints) == 3
    t = trigon(UCS, 0.010, seed=seed, joints=joints)
    mesh = mesh_tessellation(t, 0.010)
    b = ModelBuilder()
    r = b.add_blocks(mesh, ROCK)
    bot = np.unique(mesh.bnd_nodes[mesh.bnd_edge == 0].ravel())
    b.fix(bot, "y")
    b.fix(np.array([bot.min()]), "x")
    b.apply_traction(2, (0.0, -p))
    model = b.finalize()
    strong = dict(cohesion=1e12, tensile_strength=1e12, friction_angle=30.0)
    laws = {"flaw": ContactLaw(name="flaw", normal_stiffness=kn_flaw,
                               shear_stiffness=ks_flaw, **strong),
            "joint": ContactLaw(name="joint", normal_stiffness=kn_joint,
                                shear_stiffness=kn_joint, **strong)}
    c = Contacts.build(model, [(mesh, r.start)], laws, joints=t.joints)
    s = Solver(model)
    st = model.state()
    top_seg = mesh.bnd_nodes[mesh.bnd_edge == 2]
    seg_len = np.hypot(*(mesh.node_x[top_seg[:, 1]] - mesh.node_x[top_seg[:, 0]]).T)

    def work_mean_uy():
        # the work of the uniform top traction / (p W): each segment's mean displacement
        # weighted by its length (linear zones: exact)
        uy = st.node_x[:, 1] - model.node_x0[:, 1]
        return -float((seg_len * uy[top_seg].mean(axis=1)).sum() / W)

    prev = None
    for _ in range(80):
        run(s, st, c, 5000, chunk=5000)
        u = work_mean_uy()
        # settled: the work-mean displacement changes by < 2e-6 over 5000 steps; the stiff
        # flaws make a slow mode that creeps on at that level (measured: the last 1e5
        # steps move it by < 2e-5)
        if prev is not None and abs(u - prev) < 2e-6 * abs(u):
            break
        prev = u
    else:
        raise AssertionError("column did not settle")
    C = u / (p * H)
    C_col = 1.0 / ROCK.plane_modulus + 3.0 / (kn_joint * H)
    E = t.edges[t.edge_kind == FLAW]
    d = t.vertices[E[:, 1]] - t.vertices[E[:, 0]]
    ln = np.hypot(d[:, 0], d[:, 1])
    nx, ny = -d[:, 1] / ln, d[:, 0] / ln
    dC = float((ln * (ny**4 / kn_flaw + nx**2 * ny**2 / ks_flaw)).sum()) / (W * H)
    return C, C_col, dC, t


@pytest.mark.parametrize("seed", [1, 2])
def test_trigon_jointed_column_between_the_energy_bounds(seed):
    """Jointed column on trigon blocks. The joints' closed form 1/E_eff = 1/E' + 1/(kn s),
    s = H/3, holds for parallel joints only; the bonded trigon flaws add compliance of their
    own, and their spacing along the load is not uniform. What holds exactly (for the
    discrete static solution too) are the two energy bounds:

    * minimum potential energy, with the column's own solution (uniform strain, jumps on
      the joints, none on the flaws) as the trial field: C >= C_col = 1/E' + 3/(kn H);
    * minimum complementary energy, with the uniform stress sigma_yy = -p (statically
      admissible across every interface, as the patch test shows): C <= C_col + dC with
      dC = (1/A) sum over flaws of L_i (n_y^4 / kn + n_x^2 n_y^2 / ks).

    With stiff flaws (kn = 1e14, ks = 5e13 Pa/m) the bracket is 0.45 % wide and the column
    formula must hold to it; with the paper's flaw stiffnesses (40 / 20 GPa/m) the measured
    compliance must lie inside the (wide) bracket, and where it lies gives the effective
    flaw spacing."""
    C, C_col, dC, t = _column(1e14, 5e13, seed)
    # 1e-4: the settled state (2e-6 per 5000 steps, < 2e-5 still to go) and the geometric
    # non-linearity of the large-displacement update, of the order of the strain p/E = 2e-5
    tol = 1e-4
    print(f"stiff flaws: C / C_col - 1 = {C / C_col - 1:.2e}, bound gap dC / C_col = "
          f"{dC / C_col:.2e}")
    assert dC / C_col < 1e-2  # the bracket is narrow: this is the column formula to 1 %
    assert C_col * (1 - tol) <= C <= (C_col + dC) * (1 + tol)
    C, C_col, dC, t = _column(40e9, 20e9, seed)
    frac = (C - C_col) / dC
    flaw_len = t.edge_lengths()[t.edge_kind == FLAW].sum()
    s_eff = 1.0 / (40e9 * (C - C_col))
    print(f"paper flaws: C = {C:.4e}, bounds [{C_col:.4e}, {C_col + dC:.4e}], at {frac:.3f} "
          f"of the bracket; effective flaw spacing s = 1/(kn (C - C_col)) = {s_eff * 1e3:.2f} mm"
          f" (flaw length per area {flaw_len / 0.005:.0f} 1/m)")
    assert C_col * (1 - tol) <= C <= (C_col + dC) * (1 + tol)
    # the uniform-stress estimate is nearly attained: measured 0.971-0.975 of the bracket
    # (seeds 1-2); 0.9 says "the Reuss-type sum over the flaws is the closed form to 3 %",
    # and fails if the flaws were, e.g., twice as stiff as the law says (then ~0.5)
    assert frac > 0.9


G, PHI, HB = 9.81, 30.0, 0.05
# a new contact of a node on a flaw (a block corner on the base) takes the flaw's law
# (unbonded, its residual friction), one of any other node the default "base": the same
# friction for both, so the closed form does not depend on which
INCLINE_LAWS = {
    "flaw": dict(normal_stiffness=2e10, shear_stiffness=1e10, cohesion=1e12,
                 tensile_strength=1e12, friction_angle=PHI),
    "base": dict(normal_stiffness=1e10, shear_stiffness=0.5e10, friction_angle=PHI),
}


def _incline(kind, edge=0.010, zone=0.025):
    """A 100 x 50 mm body cut into ``edge`` [m] blocks of ``kind`` (strong bonded flaws),
    meshed at ``zone`` [m], resting on a fixed 0.5 m block; the contacts between them come
    from detection, law "base"."""
    from dfem.mechanics.builder import ModelBuilder
    from dfem.mechanics.contact import ContactLaw
    from dfem.meshing.zoning import mesh_tessellation

    body = np.array([[0.025, HB], [0.125, HB], [0.125, 2 * HB], [0.025, 2 * HB]])
    t = tessellate(body, edge, seed=3, kind=kind, iterations=5)
    upper = mesh_tessellation(t, zone)
    lower = single(0.5, HB, 20, 2)
    laws = {k: ContactLaw(name=k, **v) for k, v in INCLINE_LAWS.items()}

    def model(theta, normal_only=False):
        tr = math.radians(theta)
        b = ModelBuilder()
        rl = b.add_blocks(lower, ROCK)
        ru = b.add_blocks(upper, ROCK)
        b.fix(np.arange(rl.start, rl.stop), "xy")
        b.set_gravity((0.0 if normal_only else G * math.sin(tr), -G * math.cos(tr)))
        return b.finalize(), ru

    return t, upper, laws, model


# the trigon body meshed with zones no larger than its blocks, as every lab scene meshes
# them (2 mm zones on 7 mm blocks). With 25 mm zones each 10 mm triangle is one zone, the
# undamped body chatters on its base (about 5 base contacts touch at a time) and a contact
# loaded by an impact sticks until its shear spring catches up: +0.84 to +1.72 % over
# settling runs of 10,000 to 40,000 steps (benchmarks/trigon_incline.py --case 3 --settle N),
# so that case passed or failed 1 % by its settle length; 10 mm zones: +0.11 to +0.25 %.
# 20 mm triangles of one zone each are no test: -0.90 to +4.02 % by the machine's rounding
# and the settle length (docs/verification.md, "Not met")
@pytest.mark.parametrize("kind,edge,zone", [
    ("voronoi", 0.010, 0.025),
    ("trigon", 0.010, 0.010),
], ids=["voronoi", "trigon"])
def test_bonded_body_slides_down_an_incline(kind, edge, zone):
    """40 deg, friction 30 deg on the base, undamped after settling the normal load: the
    centre of mass accelerates at g (sin 40 - cos 40 tan 30) whatever the body's inner
    blocks do, as long as it holds together and every base contact slides (the closed form
    of the one-block case in tests/test_contact_sliding.py)."""
    from dfem.mechanics.contact import Contacts
    from dfem.mechanics.solver import Solver

    theta = 40.0
    t, upper, laws, model = _incline(kind, edge, zone)
    m0, ru = model(theta, normal_only=True)
    c = Contacts.build(m0, [(upper, ru.start)], laws, default_material="base")
    st = m0.state()
    run(Solver(m0), st, c, 10000, chunk=5000)
    m1, _ = model(theta)
    s = Solver(m1, damping="none")
    up = np.arange(ru.start, ru.stop)
    mass = np.asarray(m1.node_mass)[up]
    rows = np.array(run(s, st, c, 30000, chunk=100, probe=lambda st: (
        st.time, (mass * st.node_v[up, 0]).sum() / mass.sum())))
    tt, v = rows[:, 0], rows[:, 1]
    late = tt > tt[0] + 0.2 * (tt[-1] - tt[0])
    a = np.polyfit(tt[late], v[late], 1)[0]
    tr = math.radians(theta)
    a_exp = G * (math.sin(tr) - math.cos(tr) * math.tan(math.radians(PHI)))
    print(f"{kind} incline slide: {t.block_count} blocks, acceleration err {a / a_exp - 1:.2e}")
    # the body held together: no bonded flaw broke
    flaw = c.material == c.law_index["flaw"]
    assert np.all(c.fail[flaw] == 0)
    # 1 %: as for the one-block case (the undamped elastic vibration averages out)
    assert a == pytest.approx(a_exp, rel=0.01)


def test_short_direct_shear_on_trigon_runs(tmp_path):
    from dfem.labtests.run import run_scene
    from dfem.scene import load_scene

    sc = load_scene(SCENE, ['tessellation.kind="trigon"', "test.max_shear_displacement=2e-4",
                            "solver.threads=1", "output.vtu_every=0"])
    res = run_scene(sc, tmp_path, progress=False, pictures=False)
    print(f"short trigon direct shear: {res['blocks']} blocks, tau at 0.2 mm "
          f"{res['peak_shear_stress'] / 1e6:.3f} MPa, energy balance "
          f"{res['energy_balance_error']:.1e}")
    assert res["blocks"] > 150
    # 0.2 mm of shear on the bonded specimen: the stress builds up well above zero (about
    # 0.25 MPa measured; 0.1 MPa only says the box carries load), and the energy books close
    assert res["peak_shear_stress"] > 0.1e6
    assert np.isfinite(res["energy_balance_error"]) and res["energy_balance_error"] < 1e-3


# --------------------------------------------------------------------------- bridges cut
@pytest.mark.parametrize("kind", ["voronoi", "trigon"])
@pytest.mark.parametrize("k, bridges", [(0.0, 1), (0.5, 1), (0.7, 1), (0.5, 2)])
def test_bridge_material_cuts_the_whole_line(kind, k, bridges):
    """``bridge_material``: the bridges are cut along the joint line as segments of that
    material, so the tessellation conforms to the whole line; the joints keep their own
    length and material, and the two together cover the specimen's width exactly."""
    js = nonpersistent(SHEAR, y=0.025, persistence=k, bridges=bridges, bridge_material="flaw")
    assert sum(j.material == "flaw" for j in js) == bridges
    # the joints first, then the bridges
    assert [j.material for j in js] == ["joint"] * (len(js) - bridges) + ["flaw"] * bridges
    for seed in (1, 2):
        t = (tessellate(SHEAR, L7, joints=js, seed=seed) if kind == "voronoi"
             else trigon(SHEAR, L7, seed=seed, joints=js))
        assert_tiling(t)
        on = t.edge_kind == JOINT
        mats = np.array([t.joints[j].material for j in t.edge_joint[on]])
        lengths = t.edge_lengths()[on]
        # round-off only (1e-9 of the width): the line is cut end to end, nothing more
        assert lengths.sum() / 0.100 == pytest.approx(1.0, abs=1e-9)
        assert lengths[mats == "joint"].sum() / 0.100 == pytest.approx(k, abs=1e-9)
        # both ends of every edge on the line lie on it (the cut moved no vertex off it)
        assert np.allclose(t.vertices[t.edges[on]][..., 1], 0.025, atol=1e-12)
    # without it the bridges are the tessellation's own blocks, as before
    assert all(j.material == "joint" for j in
               nonpersistent(SHEAR, y=0.025, persistence=k, bridges=bridges))
