"""Joint segments: single segments, non-persistent joints along one line, joint sets.

All functions return :class:`~dfem.geometry.tessellation.JointSegment` objects clipped to
the specimen ``region`` (an ``(n, 2)`` vertex array or a shapely Polygon). Error messages
name the scene keys under ``key`` (default ``"joints.0"``), e.g. ``joints.3.persistence``.

Non-persistent layout (:func:`nonpersistent`, the paper's Fig. 12)
-----------------------------------------------------------------
The joint line crosses the specimen in a chord of length ``W`` (the specimen width along
the line). With persistence ``k`` and ``n`` bridges the layout is *periodic* with period
``W / n``: every period holds one intact rock bridge of length ``(1 - k) W / n`` centred in
it and joint length ``k W / n`` split over its two sides. So there are two end joints of
length ``k W / (2 n)`` that enter from both sides of the specimen and ``n - 1`` interior
joints of length ``k W / n``; the total joint length is exactly ``k W``. For one bridge this
is the paper's layout: one joint from each side, each ``k W / 2``, the bridge in the middle.
``k = 0`` gives no joint, ``k = 1`` a single persistent joint across the specimen.

Joint sets (:func:`joint_set`)
------------------------------
Parallel lines at ``dip`` degrees from the x axis (counter-clockwise), ``spacing`` apart
measured perpendicular to the lines; one line passes through the region centroid shifted by
``offset`` along the lines' normal ``(-sin dip, cos dip)``. Each line is clipped to the
region (lines that only touch the outline or run along it are dropped). With
``trace_length`` the lines are cut into traces of that length separated by rock bridges of
``bridge_length``, the pattern centred on the projection of the region centroid onto each
line (no stagger between lines); pieces are clipped to the region.
"""

from __future__ import annotations

import math

import numpy as np
import shapely

from dfem.errors import DfemInputError
from dfem.geometry.polygons import as_region
from dfem.geometry.tessellation import JointSegment

#: Relative tolerance (times the region size) for "on the boundary" / "inside" tests.
REL_EPS = 1e-9
#: Safety cap on the number of segments one joint specification may produce.
MAX_SEGMENTS = 100_000


def _size(poly: shapely.Polygon) -> float:
    x0, y0, x1, y1 = poly.bounds
    return max(x1 - x0, y1 - y0)


def _finite(value, key: str, allowed: str = "must be a finite number") -> float:
    if isinstance(value, bool):
        raise DfemInputError(key, value, allowed)
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise DfemInputError(key, value, allowed) from None
    if not math.isfinite(v):
        raise DfemInputError(key, value, allowed)
    return v


def _point(value, key: str) -> np.ndarray:
    try:
        p = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise DfemInputError(key, value, "must be a point [x, y] [m]") from None
    if p.shape != (2,) or not np.all(np.isfinite(p)):
        raise DfemInputError(key, value, "must be a point [x, y] with finite coordinates [m]")
    return p


def _aperture(value, key: str) -> float:
    a = _finite(value, f"{key}.aperture", "must be a finite number >= 0 [m]")
    if a < 0:
        raise DfemInputError(f"{key}.aperture", value, "must be a finite number >= 0 [m]")
    return a


def _pieces(line: shapely.LineString, poly: shapely.Polygon, eps: float) -> list[np.ndarray]:
    """Straight pieces (2, 2) of ``line`` inside ``poly``, longer than ``eps``, not on its edge."""
    inter = shapely.intersection(line, poly)
    out = []
    for g in shapely.get_parts(shapely.line_merge(inter) if not inter.is_empty else inter):
        if g.geom_type != "LineString" or g.length <= eps:
            continue
        c = np.asarray(g.coords)
        mid = shapely.Point(0.5 * (c[0] + c[-1]))
        if poly.exterior.distance(mid) <= eps:  # runs along the outline
            continue
        out.append(np.array([c[0], c[-1]]))
    d = np.asarray(line.coords)[1] - np.asarray(line.coords)[0]
    out.sort(key=lambda s: float(np.dot(s[0], d)))
    return out


def segment(region, start, end, *, aperture=0.0, material="joint",
            key="joints.0") -> list[JointSegment]:
    """One straight joint from ``start`` to ``end`` [m]; both must lie in the specimen.

    Returns a one-element list (like :func:`nonpersistent` and :func:`joint_set`, so the
    results of all three can be concatenated).
    """
    _, poly = as_region(region)
    eps = REL_EPS * _size(poly)
    a = _point(start, f"{key}.start")
    b = _point(end, f"{key}.end")
    grown = poly.buffer(eps, join_style="mitre")
    if not grown.covers(shapely.Point(a)):
        raise DfemInputError(f"{key}.start", list(start), "must lie inside the specimen")
    if not grown.covers(shapely.Point(b)):
        raise DfemInputError(f"{key}.end", list(end), "must lie inside the specimen")
    if np.hypot(*(b - a)) <= eps:
        raise DfemInputError(f"{key}.end", list(end), "must differ from the start point")
    if not grown.covers(shapely.LineString([a, b])):
        raise DfemInputError(f"{key}.end", list(end), "the segment must lie inside the specimen")
    return [JointSegment((float(a[0]), float(a[1])), (float(b[0]), float(b[1])),
                         _aperture(aperture, key), str(material))]


def nonpersistent(region, *, y, persistence, bridges=1, angle=0.0, aperture=0.0,
                  material="joint", bridge_material=None,
                  key="joints.0") -> list[JointSegment]:
    """Joints along one straight line with persistence ``k`` and ``bridges`` rock bridges.

    The line is horizontal at height ``y`` and tilted by ``angle`` degrees (CCW) about the
    midpoint of the horizontal chord; see the module docstring for the layout. With
    ``bridge_material`` the bridges are cut along the line too, as closed segments of that
    material (after the joints): the tessellation then conforms to the whole line, and the
    bridges' contacts carry that material (with ``"flaw"``, intact rock on a straight path).
    """
    _, poly = as_region(region)
    eps = REL_EPS * _size(poly)
    yv = _finite(y, f"{key}.y", "must be a finite height [m] inside the specimen")
    k = _finite(persistence, f"{key}.persistence", "must be a number in [0, 1]")
    if not 0.0 <= k <= 1.0:
        raise DfemInputError(f"{key}.persistence", persistence, "must be a number in [0, 1]")
    ang = _finite(angle, f"{key}.angle", "must be a finite angle [degrees]")
    ap = _aperture(aperture, key)
    x0, y0, x1, y1 = poly.bounds
    if not y0 < yv < y1:
        raise DfemInputError(f"{key}.y", y, f"must lie strictly inside the specimen ({y0}, {y1})")
    if 0.0 < k < 1.0:
        if isinstance(bridges, bool) or not isinstance(bridges, (int, np.integer)) or bridges < 1:
            raise DfemInputError(f"{key}.bridges", bridges,
                                 "must be an integer >= 1 when 0 < persistence < 1")
    span = 2.0 * (x1 - x0 + y1 - y0)
    hz = _pieces(shapely.LineString([(x0 - span, yv), (x1 + span, yv)]), poly, eps)
    if len(hz) != 1:
        raise DfemInputError(f"{key}.y", y, "the joint line must cross the specimen in one piece")
    c = 0.5 * (hz[0][0] + hz[0][1])
    t = math.radians(ang)
    d = np.array([math.cos(t), math.sin(t)])
    chords = _pieces(shapely.LineString([c - span * d, c + span * d]), poly, eps)
    if len(chords) != 1:
        raise DfemInputError(f"{key}.angle", angle,
                             "the tilted joint line must cross the specimen in one piece")
    p, q = chords[0]
    W = float(np.hypot(*(q - p)))
    u = (q - p) / W
    if k == 0.0:
        intervals = []
    elif k == 1.0:
        intervals = [(0.0, W)]
    else:
        n = int(bridges)
        period = W / n
        half = 0.5 * k * period
        intervals = [(0.0, half)]
        intervals += [(i * period - half, i * period + half) for i in range(1, n)]
        intervals.append((W - half, W))
    # the bridges: the gaps between the joints' intervals along the chord
    ends = [0.0] + [v for iv in intervals for v in iv] + [W]
    gaps = [(ends[i], ends[i + 1]) for i in range(0, len(ends), 2) if ends[i + 1] > ends[i]]
    out = []
    for (s0, s1), name, opening in [*((iv, material, ap) for iv in intervals),
                                    *((iv, bridge_material, 0.0) for iv in gaps
                                      if bridge_material is not None)]:
        a = q if s0 == W else p + s0 * u
        b = q if s1 == W else p + s1 * u
        out.append(JointSegment((float(a[0]), float(a[1])), (float(b[0]), float(b[1])),
                                opening, str(name)))
    return out


def joint_set(region, *, dip, spacing, trace_length=None, bridge_length=None, aperture=0.0,
              material="joint", offset=0.0, key="joints.0") -> list[JointSegment]:
    """Parallel joints at ``dip`` degrees, ``spacing`` apart; see the module docstring."""
    _, poly = as_region(region)
    size = _size(poly)
    eps = REL_EPS * size
    dip_v = _finite(dip, f"{key}.dip", "must be a finite angle [degrees]")
    sp = _finite(spacing, f"{key}.spacing", "must be a positive length [m]")
    if sp <= 0:
        raise DfemInputError(f"{key}.spacing", spacing, "must be a positive length [m]")
    off = _finite(offset, f"{key}.offset", "must be a finite length [m]")
    ap = _aperture(aperture, key)
    trace = bridge = None
    if trace_length is not None:
        trace = _finite(trace_length, f"{key}.trace_length", "must be a positive length [m]")
        if trace <= 0:
            raise DfemInputError(f"{key}.trace_length", trace_length, "must be a positive length")
        if bridge_length is None:
            raise DfemInputError(f"{key}.bridge_length", bridge_length,
                                 "must be given (a positive length [m]) with trace_length")
        bridge = _finite(bridge_length, f"{key}.bridge_length", "must be a positive length [m]")
        if bridge <= 0:
            raise DfemInputError(f"{key}.bridge_length", bridge_length,
                                 "must be a positive length [m]")
    elif bridge_length is not None:
        raise DfemInputError(f"{key}.bridge_length", bridge_length,
                             "only allowed together with trace_length")
    t = math.radians(dip_v)
    d = np.array([math.cos(t), math.sin(t)])
    nrm = np.array([-d[1], d[0]])
    ctr = np.asarray(poly.centroid.coords[0])
    xy = np.asarray(poly.exterior.coords)
    h = xy @ nrm
    base = float(ctr @ nrm) + off
    i0 = math.ceil((h.min() - base) / sp)
    i1 = math.floor((h.max() - base) / sp)
    if i1 - i0 + 1 > MAX_SEGMENTS:
        raise DfemInputError(f"{key}.spacing", spacing,
                             f"too small: more than {MAX_SEGMENTS} joints in the specimen")
    span = 2.0 * size
    out: list[JointSegment] = []
    for i in range(i0, i1 + 1):
        c = ctr + (off + i * sp) * nrm
        line = shapely.LineString([c - span * d, c + span * d])
        for p, q in _pieces(line, poly, eps):
            if trace is None:
                pieces = [(p, q)]
            else:
                period = trace + bridge
                s_p, s_q = float((p - c) @ d), float((q - c) @ d)
                j0 = math.floor((s_p + 0.5 * trace) / period)
                j1 = math.ceil((s_q - 0.5 * trace) / period)
                if j1 - j0 + 1 + len(out) > MAX_SEGMENTS:
                    raise DfemInputError(f"{key}.trace_length", trace_length,
                                         f"too small: more than {MAX_SEGMENTS} joint segments")
                pieces = []
                for j in range(j0, j1 + 1):
                    a = max(s_p, j * period - 0.5 * trace)
                    b = min(s_q, j * period + 0.5 * trace)
                    if b - a > eps:
                        pa = p if a == s_p else c + a * d
                        pb = q if b == s_q else c + b * d
                        pieces.append((pa, pb))
            for a, b in pieces:
                out.append(JointSegment((float(a[0]), float(a[1])), (float(b[0]), float(b[1])),
                                        ap, str(material)))
    return out
