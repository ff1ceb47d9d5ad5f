"""Trigon tessellation: the specimen cut into triangular blocks (UDEC "Trigon").

Internal module of :mod:`dfem.geometry.voronoi` (``tessellate(kind="trigon")``); the
choice of construction and the measured numbers are in ``docs/tessellation.md``.

1. **Triangulation.** gmsh (OpenCASCADE kernel) triangulates the tessellated domain with
   every joint piece inside it fragmented in as a constraint curve (crossing joints are
   noded by the fragment, a joint tip becomes a mesh node), Frontal-Delaunay. The target
   size is a random field drawn from ``numpy.random.default_rng(seed)``:
   ``SIZE_FACTOR * L * exp(SIZE_VARIATION * f(x, y))`` with ``f`` a sum of ``WAVES``
   plane waves of wavelength ``WAVELENGTH * L``, random directions and phases, scaled to
   unit variance; so the triangles, their number and their connectivity change with the
   seed. At a tight spot (a geometric point closer than ``TIGHT`` x the size to a line not
   connected to it) the size is capped so that the triangles grade down to that distance.
   gmsh runs single-threaded with a fixed seed of its own: the same input gives the same
   triangles.
2. **Random perturbation** (the same generator, one draw per node in gmsh node order):
   interior nodes move uniformly in a disc of radius ``PERTURBATION * L``,
   nodes on an outline edge or a joint slide along that straight line by up to the same
   distance, geometric points (outline corners, joint ends and crossings) stay.
3. **Quality repair.** Every triangle must stay counter-clockwise with its smallest angle
   >= ``MIN_ANGLE_DEG`` and its shortest edge >= ``MIN_EDGE * L``; the perturbation of the
   three nodes of a triangle that is not is halved, repeatedly (``REPAIR_ROUNDS`` times,
   then set to zero), so the result is the perturbed mesh where it is good and gmsh's
   own mesh where it is not.

The inner triangle edges are returned as linework; :func:`dfem.geometry.voronoi.tessellate`
nodes and polygonizes them with the outline and the joints exactly as it does the
Voronoi ridges, so the joints, joint tips, ``tess_region`` and the band model work the
same way for both kinds.
"""

from __future__ import annotations

import math

import numpy as np
import shapely

from dfem.geometry._gmsh import gmsh_session

#: gmsh target size / requested mean edge length: gmsh's frontal triangles come out shorter
#: than the target (docs/tessellation.md, measured ratio)
SIZE_FACTOR = 1.12
#: standard deviation of the log of the target size (the random size field)
SIZE_VARIATION = 0.15
#: plane waves in the size field, and their wavelength / L
WAVES = 8
WAVELENGTH = 3.0
#: largest random node displacement / L: a quarter of an edge moves the nodes far enough to
#: make the frontal mesh's near-equilateral triangles irregular; the repair below keeps the
#: angle and edge bounds (the raw perturbation breaks them on some seeds, tested)
PERTURBATION = 0.25
#: smallest interior angle [deg] of a triangle after the perturbation
MIN_ANGLE_DEG = 25.0
#: shortest edge / L after the perturbation
MIN_EDGE = 0.3
#: halvings of a bad triangle's node displacements before they are set to zero
REPAIR_ROUNDS = 30


def _triangles_ok(P: np.ndarray, T: np.ndarray, L: float) -> np.ndarray:
    """Boolean per triangle: CCW, smallest angle >= MIN_ANGLE_DEG, shortest edge >= MIN_EDGE L."""
    A, B, C = P[T[:, 0]], P[T[:, 1]], P[T[:, 2]]
    cr = (B[:, 0] - A[:, 0]) * (C[:, 1] - A[:, 1]) - (B[:, 1] - A[:, 1]) * (C[:, 0] - A[:, 0])
    s = np.sort(np.stack([np.hypot(*(B - C).T), np.hypot(*(C - A).T),
                          np.hypot(*(A - B).T)], axis=1), axis=1)
    # the smallest angle is opposite the shortest side: sin = 2 area / (other two sides)
    with np.errstate(divide="ignore", invalid="ignore"):
        sin_min = cr / (s[:, 1] * s[:, 2])
    return (cr > 0) & (sin_min >= math.sin(math.radians(MIN_ANGLE_DEG))) & (s[:, 0] >= MIN_EDGE * L)


def size_field(L: float, rng):
    """The random target size [m] as a function ``h(x, y)`` (step 1 of the module docstring)."""
    k = rng.normal(size=(WAVES, 2))
    k *= (2.0 * math.pi / (WAVELENGTH * L)) / np.hypot(k[:, 0], k[:, 1])[:, None]
    phase = rng.uniform(0.0, 2.0 * math.pi, size=WAVES)
    h0 = SIZE_FACTOR * L
    a = SIZE_VARIATION * math.sqrt(2.0 / WAVES)  # each cos has variance 1/2
    waves = list(zip(k[:, 0].tolist(), k[:, 1].tolist(), phase.tolist(), strict=True))
    cos = math.cos

    # gmsh calls this once per mesh point (about 50,000 times on the paper's specimen at 4 mm):
    # plain floats, a fifth of the time of the same sum over numpy arrays, and the same bits
    # (each term as numpy forms it, summed in numpy's order: tests/test_trigon.py)
    def h(x, y):
        return h0 * math.exp(a * _numpy_sum([cos(kx * x + ky * y + p) for kx, ky, p in waves]))

    return h


def _numpy_sum(v: list[float]) -> float:
    """``float(np.sum(v))`` of a short list of floats, added in numpy's order (its pairwise
    sum: below 8 terms one after the other; from 8 to 128 eight running sums, combined in
    pairs, then the rest one after the other), so the result is numpy's to the bit."""
    n = len(v)
    if n < 8:
        s = 0.0
        for t in v:
            s += t
        return s
    if n > 128:
        return float(np.sum(v))
    r = v[:8]
    m = n - n % 8
    for i in range(8, m, 8):
        for j in range(8):
            r[j] += v[i + j]
    s = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
    for t in v[m:]:
        s += t
    return s


#: a point closer than this * the target size to a line not connected to it is a tight spot;
#: at half, the rectangles and the 50 mm disc at 4 and 7 mm have none (their tessellations are
#: those of the field alone, compared bit for bit), a joint tip 0.1 L from another joint has
TIGHT = 0.5
#: growth of the size away from a tight spot (size / distance): the triangles next to a
#: joint tip close to another line grow by about half their size per layer
GRADING = 0.5


def _feature_points(gmsh, size) -> np.ndarray:
    """(k, 3) rows (x, y, d) of the geometric points that are closer than TIGHT x the target
    size to a curve that does not touch any of their own curves (a joint tip near another joint or
    near the outline); d is that distance. The size field is capped there
    (:func:`_graded`), so the triangles between the point and the line are about d small
    instead of slivers. (The neighbours' curves are left out: they meet the point's own
    curves at an angle, which a smaller size does not widen.)"""
    curves = []
    for _, tag in gmsh.model.getEntities(1):
        ends = [t for _, t in gmsh.model.getBoundary([(1, tag)], oriented=False)]
        curves.append((set(ends), shapely.LineString(
            [gmsh.model.getValue(0, t, [])[:2] for t in ends])))
    out = []
    for _, tag in gmsh.model.getEntities(0):
        x, y = gmsh.model.getValue(0, tag, [])[:2]
        p = shapely.Point(x, y)
        star = set().union(*(ends for ends, _ in curves if tag in ends))
        d = min((ln.distance(p) for ends, ln in curves if not ends & star), default=math.inf)
        if d < TIGHT * size(x, y):
            out.append((x, y, d))
    return np.array(out, dtype=float).reshape(-1, 3)


def _graded(size, feats: np.ndarray):
    """``size`` capped by d + GRADING * distance around every feature point."""
    if not len(feats):
        return size

    def h(x, y):
        cap = feats[:, 2] + GRADING * np.hypot(feats[:, 0] - x, feats[:, 1] - y)
        return min(size(x, y), float(cap.min()))

    return h


def _gmsh_triangles(D: shapely.Polygon, pieces: list[np.ndarray], size):
    """gmsh triangulation of ``D`` with the straight ``pieces`` (2, 2) as constraints and
    the target size ``size(x, y)`` [m].

    Returns nodes (n, 2), CCW triangles (m, 3), per node the unit direction it may slide
    along (zero: fixed point; nan: interior, free) and the edges (k, 2) that lie on the
    outline or on a joint (gmsh's line elements).
    """
    gmsh = gmsh_session()
    try:
        gmsh.model.add("trigon")
        occ = gmsh.model.occ
        xy = np.asarray(D.exterior.coords)[:-1]
        pts = [occ.addPoint(float(x), float(y), 0.0) for x, y in xy]
        loop = occ.addCurveLoop([occ.addLine(pts[i], pts[(i + 1) % len(pts)])
                                 for i in range(len(pts))])
        surf = occ.addPlaneSurface([loop])
        cuts = []
        for a, b in pieces:
            pa = occ.addPoint(float(a[0]), float(a[1]), 0.0)
            pb = occ.addPoint(float(b[0]), float(b[1]), 0.0)
            cuts.append((1, occ.addLine(pa, pb)))
        if cuts:
            occ.fragment([(2, surf)], cuts)
        occ.synchronize()
        h = _graded(size, _feature_points(gmsh, size))
        gmsh.option.setNumber("Mesh.Algorithm", 6)  # Frontal-Delaunay: the best angles
        gmsh.model.mesh.setSizeCallback(lambda dim, tag, x, y, z, lc: h(x, y))
        gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)  # the callback alone sets it
        gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
        gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
        gmsh.model.mesh.generate(2)
        tags, coords, _ = gmsh.model.mesh.getNodes()
        order = np.argsort(tags)
        tags = tags[order].astype(np.int64)
        P = coords.reshape(-1, 3)[order, :2].copy()
        index = np.full(int(tags.max()) + 1, -1, dtype=np.int64)
        index[tags] = np.arange(len(tags))
        slide = np.full((len(P), 2), np.nan)
        on_curve = []
        for _, tag in gmsh.model.getEntities(0):
            nt, _, _ = gmsh.model.mesh.getNodes(0, tag)
            slide[index[nt.astype(np.int64)]] = 0.0
        for _, tag in gmsh.model.getEntities(1):
            nt, _, _ = gmsh.model.mesh.getNodes(1, tag, includeBoundary=False)
            ends = [t for _, t in gmsh.model.getBoundary([(1, tag)], oriented=False)]
            p0, p1 = (np.array(gmsh.model.getValue(0, t, [])[:2]) for t in ends)
            d = (p1 - p0) / float(np.hypot(*(p1 - p0)))
            slide[index[nt.astype(np.int64)]] = d
            et, _, en = gmsh.model.mesh.getElements(1, tag)
            on_curve.append(index[np.asarray(en[0], dtype=np.int64)].reshape(-1, 2))
        tris = []
        for _, tag in gmsh.model.getEntities(2):
            et, _, en = gmsh.model.mesh.getElements(2, tag)
            if len(et) != 1 or et[0] != 2:
                raise RuntimeError("gmsh did not triangulate the trigon domain")
            tris.append(index[np.asarray(en[0], dtype=np.int64)].reshape(-1, 3))
    finally:
        gmsh.finalize()
    T = np.vstack(tris)
    A, B, C = P[T[:, 0]], P[T[:, 1]], P[T[:, 2]]
    cw = (B[:, 0] - A[:, 0]) * (C[:, 1] - A[:, 1]) - (B[:, 1] - A[:, 1]) * (C[:, 0] - A[:, 0]) < 0
    T[cw] = T[cw][:, ::-1]
    on_curve = np.sort(np.vstack(on_curve), axis=1) if on_curve else np.zeros((0, 2), np.int64)
    return P, T, slide, on_curve


def displacements(slide: np.ndarray, L: float, rng) -> np.ndarray:
    """The random node displacements (n, 2) before the repair (step 2 of the docstring)."""
    n = len(slide)
    r = PERTURBATION * L * np.sqrt(rng.uniform(size=n))  # uniform in the disc
    th = rng.uniform(0.0, 2.0 * math.pi, size=n)
    t = rng.uniform(-1.0, 1.0, size=n) * PERTURBATION * L
    free = np.isnan(slide[:, 0])
    return np.where(free[:, None], np.column_stack([r * np.cos(th), r * np.sin(th)]),
                    t[:, None] * np.nan_to_num(slide))


def perturb(P: np.ndarray, T: np.ndarray, slide: np.ndarray, L: float, rng) -> np.ndarray:
    """Randomly moved node positions (steps 2-3 of the module docstring)."""
    d = displacements(slide, L, rng)
    for _ in range(REPAIR_ROUNDS):
        bad = ~_triangles_ok(P + d, T, L)
        if not bad.any():
            return P + d
        d[np.unique(T[bad])] *= 0.5
    d[np.unique(T[~_triangles_ok(P + d, T, L)])] = 0.0
    return P + d


def trigon_lines(D: shapely.Polygon, joints, L: float, rng, eps: float) -> np.ndarray:
    """Triangle edges of a Trigon tessellation of ``D`` as shapely LineStrings."""
    pieces = []
    for js in joints:
        inter = shapely.intersection(shapely.LineString([js.start, js.end]), D)
        for g in shapely.get_parts(shapely.line_merge(inter) if not inter.is_empty else inter):
            if g.geom_type == "LineString" and g.length > eps:
                c = np.asarray(g.coords)
                pieces.append(np.array([c[0], c[-1]]))
    P, T, slide, on_curve = _gmsh_triangles(D, pieces, size_field(L, rng))
    Q = perturb(P, T, slide, L, rng)
    E = np.unique(np.sort(np.concatenate([T[:, [0, 1]], T[:, [1, 2]], T[:, [2, 0]]]),
                          axis=1), axis=0)
    # the edges on the outline and on the joints are left out: those lines are in the
    # linework already, and a nearly collinear copy of a slanted line can be noded into a
    # spurious crossing; the inner edges end on them exactly at the (slid) nodes
    n = len(Q)
    E = E[~np.isin(E[:, 0] * n + E[:, 1], on_curve[:, 0] * n + on_curve[:, 1])]
    return shapely.linestrings(np.stack([Q[E[:, 0]], Q[E[:, 1]]], axis=1))
