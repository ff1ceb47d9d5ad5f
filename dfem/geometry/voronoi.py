"""Voronoi tessellation of a specimen into polygon blocks (UDEC ``voronoi`` command).

Algorithm (see ``docs/tessellation.md`` for the measured numbers)
-----------------------------------------------------------------
1. **Generators.** A centroidal Voronoi cell with mean edge length ``L`` is close to a
   regular hexagon of side ``L`` (area ``A_hex = 3 sqrt(3)/2 L^2``, generator spacing
   ``sqrt(3) L``). Fixed generators are put *on* the outline of the tessellated domain at
   spacing ``sqrt(3) L`` by arc length, always including the sharp corners (turn > 20 deg),
   so that Voronoi ridges meet the outline at right angles (the paper: "points are also
   distributed uniformly along each edge"). Every joint gets fixed *pairs* of generators
   mirrored at ``PAIR_OFFSET * L`` on both sides of it, spacing ``sqrt(3) L``: their ridge
   lies on the joint, so the joint becomes a chain of block edges without slivers and no
   generator sits on a joint line (blocks never straddle a joint: joints are constraints,
   the flaws are generated inside the units between them). The number of random interior
   generators (``numpy.random.default_rng(seed)``, uniform in the domain) is
   ``round(area / A_hex - 0.5 * n_fixed)`` (each fixed generator owns about half a cell).
2. **Lloyd relaxation.** ``iterations`` times, every interior generator moves to the
   centroid of its Voronoi cell clipped to the domain (vectorised: cells wholly inside a
   convex domain use the shoelace centroid, the others are clipped with shapely).
3. **Linework.** Voronoi ridges (clipped to the domain), the specimen outline, the
   ``tess_region`` outline and the joints are noded with ``shapely.unary_union`` and
   ``shapely.polygonize``-d into faces, so neighbouring faces share vertices exactly.
4. **Joint tips.** A joint end that lies inside the specimen (a non-persistent joint tip)
   would leave a dangling edge. The cut is continued from the tip *along the joint line*
   to the next line (ridge, outline or other joint) as a **FLAW** edge: the block stays a
   simple polygon, the joint length stays exact and the rock bridge stays bonded.
5. **Clean-up.** Edges shorter than ``merge_fraction * L`` (default 0.2) are collapsed,
   shortest first (vertex merge). Specimen corners, joint ends and joint crossings never
   move; vertices on the outline / on a joint only slide along that straight line, so the
   outline and the joint lengths are unchanged. A collapse is refused if it would make any
   block non-simple or inverted. Then *slivers* -- blocks with area
   ``< sliver_fraction * L^2`` or mean width ``2 A / P < sliver_fraction * L`` (default
   0.15; a regular hexagon has 2.6 L^2 and 0.87 L) -- are merged into the neighbour sharing
   the longest FLAW boundary with them (never across a joint or the outline).
6. **Order.** Vertices sorted lexicographically (x, then y), blocks by centroid, each
   block starting at its smallest vertex index, edges sorted: arrays are deterministic.

``kind="none"``: no Voronoi; every region between joints (after the tip continuations) is
one block. ``kind="trigon"``: the Voronoi ridges of steps 1-3 are replaced by the inner
edges of a triangulation (:mod:`dfem.geometry.trigon`) and step 5 is skipped; everything
else, including ``tess_region`` and ``detail_region``, is the same.

``tess_region``: Voronoi only inside that polygon (its outline becomes FLAW edges); every
connected piece of the specimen outside it (cut by joints) is one block. A piece that would
enclose the tessellated region is split by two horizontal FLAW cuts.

``detail_region`` (the band model): Voronoi in the whole specimen as usual, then every block
with less than half of its area inside that polygon is merged with its neighbours outside
it (across FLAW edges, never across a joint) into whole blocks. The blocks kept are exactly
those of the full tessellation with the same seed, and the outline between fine and whole
blocks follows Voronoi edges: no straight flaw line along the band edge (which would be a
persistent weak plane, see docs/tessellation.md and docs/performance.md "Band model").
"""

from __future__ import annotations

import math
from itertools import chain

import numpy as np
import shapely
from scipy.spatial import Voronoi, cKDTree

from dfem.errors import DfemInputError
from dfem.geometry._lloyd import HEX_AREA, _frame, _generators, _lloyd
from dfem.geometry._planar import Subdivision, cycle_area
from dfem.geometry.polygons import as_region
from dfem.geometry.tessellation import JointSegment, Tessellation
from dfem.geometry.trigon import trigon_lines

MERGE_FRACTION = 0.2
SLIVER_FRACTION = 0.15
MAX_BLOCKS = 400_000
REL_EPS = 1e-9  #: geometric tolerance relative to the specimen size
GRID = 1e-11  #: noding grid relative to the specimen size (snap rounding)
OVERSHOOT = 1e-3  #: cut continuations overshoot by this * L (the dangle is dropped)
TRIANGLE_AREA = 0.25 * math.sqrt(3.0)  #: area of an equilateral triangle of unit side


def _int(value, key, lo, allowed):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < lo:
        raise DfemInputError(key, value, allowed)
    return int(value)


def _fraction(value, key, hi):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise DfemInputError(key, value, f"must be a number in [0, {hi})") from None
    if not 0.0 <= v < hi:
        raise DfemInputError(key, value, f"must be a number in [0, {hi})")
    return v


def _check_joints(joints, poly, eps):
    grown = poly.buffer(eps, join_style="mitre")
    out = []
    for i, js in enumerate(joints):
        key = f"joints.{i}"
        if not isinstance(js, JointSegment):
            raise DfemInputError(key, js, "must be a JointSegment")
        a = np.asarray(js.start, dtype=float)
        b = np.asarray(js.end, dtype=float)
        if a.shape != (2,) or not np.all(np.isfinite(a)):
            raise DfemInputError(f"{key}.start", js.start, "must be a finite point [x, y]")
        if b.shape != (2,) or not np.all(np.isfinite(b)):
            raise DfemInputError(f"{key}.end", js.end, "must be a finite point [x, y]")
        if not grown.covers(shapely.Point(a)):
            raise DfemInputError(f"{key}.start", js.start, "must lie inside the specimen")
        if not grown.covers(shapely.Point(b)):
            raise DfemInputError(f"{key}.end", js.end, "must lie inside the specimen")
        if np.hypot(*(b - a)) <= eps:
            raise DfemInputError(f"{key}.end", js.end, "must differ from the start point")
        if not grown.covers(shapely.LineString([a, b])):
            raise DfemInputError(key, (js.start, js.end), "must lie inside the specimen")
        if not (math.isfinite(js.aperture) and js.aperture >= 0):
            raise DfemInputError(f"{key}.aperture", js.aperture, "must be >= 0 [m]")
        out.append(js)
    return out


def _ridges(P, D, L, joints):
    """Voronoi ridges as (m, 2, 2) segments, clipped near D; joint-collinear parts removed."""
    vor = Voronoi(np.vstack([P, _frame(D)]))
    rv = np.asarray(vor.ridge_vertices, dtype=np.int64)
    rp = np.asarray(vor.ridge_points, dtype=np.int64)
    keep = np.all(rv >= 0, axis=1) & np.any(rp < len(P), axis=1)
    S = vor.vertices[rv[keep]]
    x0, y0, x1, y1 = D.bounds
    m = L
    lo, hi = S.min(axis=1), S.max(axis=1)
    S = S[(hi[:, 0] >= x0 - m) & (lo[:, 0] <= x1 + m) & (hi[:, 1] >= y0 - m) & (lo[:, 1] <= y1 + m)]
    extra = []
    for js in joints:
        a, b = np.array(js.start), np.array(js.end)
        ln = float(np.hypot(*(b - a)))
        d = (b - a) / ln
        nrm = np.array([-d[1], d[0]])
        off = (S - a) @ nrm
        col = np.all(np.abs(off) < 1e-6 * L, axis=1)
        if not col.any():
            continue
        t = (S[col] - a) @ d
        for t0, t1 in np.sort(t, axis=1):
            if t0 < 0:
                extra.append([a + t0 * d, a + min(t1, 0.0) * d])
            if t1 > ln:
                extra.append([a + max(t0, ln) * d, a + t1 * d])
        S = S[~col]
    if extra:
        S = np.concatenate([S, np.array(extra)])
    lines = shapely.linestrings(S)
    clipped = shapely.intersection(lines, D.buffer(OVERSHOOT * L, join_style="mitre"))
    return clipped[~shapely.is_empty(clipped)]


def _segments(xy, closed=True):
    nxt = np.roll(xy, -1, axis=0) if closed else xy[1:]
    cur = xy if closed else xy[:-1]
    return shapely.linestrings(np.stack([cur, nxt], axis=1))


def _ray_hit(tree, geoms, tip, d, exclude, reach, min_dist):
    """Distance along the ray tip + t d to the nearest linework, ignoring ``exclude`` ids."""
    for r in reach:
        ray = shapely.LineString([tip, tip + r * d])
        cand = tree.query(ray, predicate="intersects")
        cand = cand[~np.isin(cand, exclude)]
        if len(cand):
            dist = shapely.distance(shapely.Point(tip), shapely.intersection(ray, geoms[cand]))
            dist = dist[dist > min_dist]
            if len(dist):
                return float(dist.min())
    return None


def _continuations(lines, owner, joints, L, size, corners=None):
    """FLAW cuts that continue each joint end along its line to the next linework.

    Ends covered by the polygon ``corners`` are skipped: there (the trigon kind's
    triangulated domain) every joint end is a corner of the linework already, and a cut
    would only overlap the triangle edge that may continue the joint."""
    tree = shapely.STRtree(lines)
    own = np.asarray(owner)
    out = []
    for j, js in enumerate(joints):
        a, b = np.array(js.start), np.array(js.end)
        d = (b - a) / float(np.hypot(*(b - a)))
        for tip, dirn in ((a, -d), (b, d)):
            if corners is not None and corners.covers(shapely.Point(tip)):
                continue
            hit = _ray_hit(tree, lines, tip, dirn, np.flatnonzero(own == j),
                           (3 * L, 4 * size), -1.0)
            if hit is None:
                continue
            out.append(shapely.LineString([tip, tip + (hit + OVERSHOOT * L) * dirn]))
    return out


def _hole_cuts(face, lines, L, eps):
    """Two horizontal FLAW cuts from each hole of ``face`` to the linework outside it."""
    tree = shapely.STRtree(lines)
    out = []
    for ring in face.interiors:
        c = np.asarray(ring.coords)[:-1]
        for p, dx in ((c[np.argmin(c[:, 0])], -1.0), (c[np.argmax(c[:, 0])], 1.0)):
            d = np.array([dx, 0.0])
            hit = _ray_hit(tree, lines, p, d, np.array([], dtype=np.int64),
                           (1e30,), eps)
            if hit is not None:
                out.append(shapely.LineString([p, p + (hit + OVERSHOOT * L) * d]))
    return out


def _faces(lines, reg, L, eps, size):
    """Polygonize the linework; faces inside ``reg`` as (vertices, CCW cycles)."""
    for _ in range(3):
        # snap-rounding noding on a fine grid merges numerically coincident nodes
        noded = shapely.unary_union(lines, grid_size=GRID * size)
        polys = shapely.get_parts(shapely.polygonize(shapely.get_parts(noded)))
        rep = shapely.get_coordinates(shapely.point_on_surface(polys))
        polys = polys[shapely.contains_xy(reg, rep[:, 0], rep[:, 1])]
        holed = [p for p in polys if len(p.interiors)]
        if not holed:
            break
        cuts = list(chain.from_iterable(_hole_cuts(p, lines, L, eps) for p in holed))
        lines = np.concatenate([lines, np.array(cuts, dtype=object)])
    else:
        raise RuntimeError("could not split blocks with holes")
    rings = [np.asarray(p.exterior.coords)[:-1] for p in polys]
    allc = np.concatenate(rings)
    verts, inv = np.unique(allc, axis=0, return_inverse=True)
    inv = inv.ravel()
    faces, k = [], 0
    for r in rings:
        f = inv[k: k + len(r)].tolist()
        k += len(r)
        if cycle_area(verts[f]) < 0:
            f.reverse()
        faces.append(f)
    return verts, faces


#: a block belongs to the detail region when at least this fraction of its area lies in it
#: (half: the band's blocks are those mostly inside it, so the detailed zone is about as
#: wide as the band; "any part inside" made it 2-3 block rows wider and saved few zones)
REACH_FRACTION = 0.5


def reaches_into(polygons, detail_region) -> np.ndarray:
    """Boolean mask: which of ``polygons`` ((k, 2) vertex arrays) have at least
    ``REACH_FRACTION`` of their area inside the polygon ``detail_region``."""
    _, D = as_region(detail_region, key="tessellation.band_width")
    polys = np.array([shapely.Polygon(p) for p in polygons], dtype=object)
    if not len(polys):
        return np.zeros(0, dtype=bool)
    inter = shapely.area(shapely.intersection(polys, D))
    return inter >= REACH_FRACTION * shapely.area(polys)


def _edge_length(edge_length, small: float) -> float:
    """``tessellation.edge_length`` as a float in (0, ``small``] (DfemInputError else)."""
    try:
        L = float(edge_length)
    except (TypeError, ValueError):
        raise DfemInputError("tessellation.edge_length", edge_length, "must be a number") from None
    if isinstance(edge_length, bool) or not (math.isfinite(L) and 0.0 < L <= small):
        raise DfemInputError("tessellation.edge_length", edge_length,
                             f"must be > 0 and <= {small:g} (smaller side of the specimen)")
    return L


def _tess_domain(reg, tess_region):
    """The part of the specimen ``reg`` inside ``tessellation.region``: one simple polygon."""
    _, T = as_region(tess_region, key="tessellation.region")
    D = shapely.intersection(reg, T)
    if D.geom_type != "Polygon" or D.area <= 1e-9 * reg.area or len(D.interiors):
        raise DfemInputError("tessellation.region", np.asarray(T.exterior.coords).tolist(),
                             "must overlap the specimen in one simple piece of area > 0")
    return shapely.Polygon(as_region(D)[0])


def _merge_outside_detail(sub, detail_region, outer_edge_length, reg, L, small, seed,
                          iterations, eps) -> None:
    """Merge the blocks outside ``detail_region`` into whole pieces, or with
    ``outer_edge_length`` into coarser Voronoi blocks (see :func:`tessellate`)."""
    fids = sorted(sub.faces)
    reach = reaches_into([sub.xy[sub.faces[f]] for f in fids], detail_region)
    out = [f for f, r in zip(fids, reach, strict=True) if not r]
    groups = None
    if outer_edge_length is not None:
        Lc = float(outer_edge_length)
        if not (math.isfinite(Lc) and L <= Lc <= small):
            raise DfemInputError("tessellation.outer_edge_length", outer_edge_length,
                                 f"must be >= tessellation.edge_length = {L:g} m and <= "
                                 f"{small:g} m (smaller side of the specimen)")
        # an independent stream of the same seed: the fine blocks stay those of the
        # full tessellation
        crng = np.random.default_rng([seed, 1])
        C, cfixed = _generators(reg, Lc, [], crng, eps)
        C = _lloyd(C, cfixed, reg, iterations, Lc)
        cent = np.array([sub.xy[sub.faces[f]].mean(axis=0) for f in out]).reshape(-1, 2)
        near = cKDTree(C).query(cent)[1]
        groups = {f: int(g) for f, g in zip(out, near, strict=True)}
    sub.merge_outside(out, groups)


def _cut_lines(reg_xy, reg, D, joints, kind, L, iterations, rng, eps, size):
    """Every line that cuts the specimen into blocks: its outline, the tessellated domain's
    outline, the joints and their continuations, the Voronoi ridges or Trigon lines."""
    parts = [_segments(reg_xy)]
    owner = [np.full(len(reg_xy), -1)]
    if D is not reg:
        dl = _segments(np.asarray(D.exterior.coords)[:-1])
        parts.append(dl)
        owner.append(np.full(len(dl), -1))
    if joints:
        parts.append(shapely.linestrings([[js.start, js.end] for js in joints]))
        owner.append(np.arange(len(joints)))
    if kind == "voronoi":
        P, nfixed = _generators(D, L, joints, rng, eps)
        P = _lloyd(P, nfixed, D, iterations, L)
        r = _ridges(P, D, L, joints)
        parts.append(r)
        owner.append(np.full(len(r), -1))
    elif kind == "trigon":
        r = trigon_lines(D, joints, L, rng, eps)
        parts.append(r)
        owner.append(np.full(len(r), -1))
    lines = np.concatenate(parts)
    own = np.concatenate(owner)
    if joints:
        corners = D.buffer(eps, join_style="mitre") if kind == "trigon" else None
        cont = _continuations(lines, own, joints, L, size, corners)
        lines = np.concatenate([lines, np.array(cont, dtype=object)])
    return lines


def tessellate(region, edge_length, *, iterations=100, seed=1, joints=(), kind="voronoi",
               tess_region=None, detail_region=None, outer_edge_length=None,
               merge_fraction=MERGE_FRACTION, sliver_fraction=SLIVER_FRACTION) -> Tessellation:
    """Cut ``region`` (CCW vertex array or shapely Polygon) into blocks of mean edge ``L``.

    Parameters
    ----------
    region : (n, 2) array-like or shapely.Polygon
        Specimen outline [m] (see :mod:`dfem.geometry.polygons`).
    edge_length : float
        Requested mean block edge length ``L`` [m], ``0 < L <= min(width, height)`` of the
        specimen's bounding box.
    iterations : int >= 0
        Lloyd relaxation iterations.
    seed : int >= 0
        Seed of ``numpy.random.default_rng``.
    joints : sequence of JointSegment
        Straight joints inside the specimen (see :mod:`dfem.geometry.joints`).
    kind : "voronoi", "trigon" or "none"
        "trigon": triangular blocks (:mod:`dfem.geometry.trigon`) instead of Voronoi
        polygons; ``iterations`` is not used, and there is no clean-up (the blocks stay
        triangles, their angles and edges bounded by construction).
    tess_region : optional polygon; Voronoi (or trigon) only inside it.
    detail_region : optional polygon; Voronoi everywhere, but blocks with less than half of
        their area in it (:func:`reaches_into`) are merged into whole blocks (module
        docstring).
    outer_edge_length : optional float [m], with ``detail_region``: the blocks outside it
        are merged into coarser blocks of about this mean edge length instead of whole
        pieces: a second, coarse set of Voronoi generators (same seed and relaxation) groups
        the fine blocks by the generator nearest their centroid, and each group's connected
        fine blocks become one block. The coarse blocks' outlines are fine Voronoi edges.
    merge_fraction, sliver_fraction : float
        Clean-up tolerances relative to ``L`` (module docstring).
    """
    reg_xy, reg = as_region(region)
    x0, y0, x1, y1 = reg.bounds
    size = max(x1 - x0, y1 - y0)
    eps = REL_EPS * size
    small = min(x1 - x0, y1 - y0)
    L = _edge_length(edge_length, small)
    iterations = _int(iterations, "tessellation.iterations", 0, "must be an integer >= 0")
    seed = _int(seed, "tessellation.seed", 0, "must be an integer >= 0")
    if kind not in ("voronoi", "trigon", "none"):
        raise DfemInputError("tessellation.kind", kind, "must be 'voronoi', 'trigon' or 'none'")
    mf = _fraction(merge_fraction, "tessellation.merge_fraction", 0.5)
    sf = _fraction(sliver_fraction, "tessellation.sliver_fraction", 1.0)
    joints = _check_joints(list(joints), reg, eps)
    D = reg if tess_region is None or kind == "none" else _tess_domain(reg, tess_region)
    cell = TRIANGLE_AREA if kind == "trigon" else HEX_AREA
    if reg.area > MAX_BLOCKS * cell * L * L:  # (no division: L * L may underflow to 0)
        raise DfemInputError("tessellation.edge_length", edge_length,
                             f"too small: more than {MAX_BLOCKS} blocks")
    rng = np.random.default_rng(seed)
    lines = _cut_lines(reg_xy, reg, D, joints, kind, L, iterations, rng, eps, size)
    if kind == "trigon":
        mf = sf = 0.0  # the blocks stay triangles: their quality is set by construction
    verts, faces = _faces(lines, reg, L, eps, size)
    sub = Subdivision(verts, faces, reg_xy, joints, L, eps)
    if mf > 0:
        sub.collapse_short(mf * L)
    if sf > 0:
        sub.merge_slivers(sf * L * L, sf * L)
    if detail_region is not None and kind != "none":
        _merge_outside_detail(sub, detail_region, outer_edge_length, reg, L, small, seed,
                              iterations, eps)
    return sub.to_tessellation(reg_xy, joints, seed, L)
