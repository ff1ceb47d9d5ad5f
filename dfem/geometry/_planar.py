"""Planar subdivision (faces as vertex cycles) and its clean-up: edge collapse, sliver merge.

Internal module of :mod:`dfem.geometry.voronoi`. Vertices carry a *constraint* that says
where they may move when two vertices are merged:

* FIXED: specimen corners, joint end points, joint/joint and joint/boundary crossings;
* LINE: vertices on one straight specimen edge or on one joint segment (they may only
  slide along it, so the outline and the joint lengths stay exact);
* FREE: every other vertex (Voronoi corners, joint-tip continuations).

Edges carry their kind (BOUNDARY / FLAW / JOINT) and joint index.
"""

from __future__ import annotations

import numpy as np

from dfem.geometry.tessellation import BOUNDARY, FLAW, JOINT, Tessellation

FREE, LINE, FIXED = 0, 1, 2


def dist_to_segment(P: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distances of points ``P`` (n, 2) to the segment ``a``-``b``."""
    d = b - a
    dd = float(d @ d)
    t = np.clip(((P - a) @ d) / dd, 0.0, 1.0) if dd > 0 else np.zeros(len(P))
    return np.hypot(*(P - a - t[:, None] * d).T)


def _cross(u, v):
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def _segments_touch(p1, p2, q1, q2, tol):
    """Vectorised: do segments p1p2 and q1q2 intersect or touch (within ``tol``)?"""
    r, s = p2 - p1, q2 - q1
    d1 = _cross(s, p1 - q1)
    d2 = _cross(s, p2 - q1)
    d3 = _cross(r, q1 - p1)
    d4 = _cross(r, q2 - p1)
    ls = np.hypot(s[..., 0], s[..., 1]) * tol
    lr = np.hypot(r[..., 0], r[..., 1]) * tol
    hit = ((d1 * d2) <= 0) & ((d3 * d4) <= 0)
    # segments that are (near) collinear: touch iff the bounding boxes overlap
    col = (np.abs(d1) <= ls) & (np.abs(d2) <= ls) & (np.abs(d3) <= lr) & (np.abs(d4) <= lr)
    lo_p, hi_p = np.minimum(p1, p2), np.maximum(p1, p2)
    lo_q, hi_q = np.minimum(q1, q2), np.maximum(q1, q2)
    box = np.all((lo_p <= hi_q + tol) & (lo_q <= hi_p + tol), axis=-1)
    return np.where(col, box, hit)


def cycle_area(P: np.ndarray) -> float:
    x, y = P[:, 0], P[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


class Subdivision:
    """Faces (CCW vertex cycles) over shared vertices, with edge kinds and constraints."""

    def __init__(self, xy, faces, region, joints, L, eps):
        self.xy = np.array(xy, dtype=float)
        self.L = float(L)
        self.eps = float(eps)
        self.faces: dict[int, list[int]] = {i: list(f) for i, f in enumerate(faces)}
        nv = len(self.xy)
        self.vfaces: list[set] = [set() for _ in range(nv)]
        self.nbr: list[set] = [set() for _ in range(nv)]
        count: dict[tuple[int, int], int] = {}
        for fid, f in self.faces.items():
            for i, v in enumerate(f):
                w = f[(i + 1) % len(f)]
                self.vfaces[v].add(fid)
                self.nbr[v].add(w)
                self.nbr[w].add(v)
                e = (v, w) if v < w else (w, v)
                count[e] = count.get(e, 0) + 1
        if any(c > 2 for c in count.values()):
            raise RuntimeError("non-manifold linework: an edge borders more than two faces")
        keys = sorted(count)
        E = np.array(keys, dtype=np.int64).reshape(-1, 2)
        kind = np.where(np.array([count[e] for e in keys]) == 1, BOUNDARY, FLAW)
        jidx = np.full(len(keys), -1, dtype=np.int64)
        A, B = self.xy[E[:, 0]], self.xy[E[:, 1]]
        for j, js in enumerate(joints):
            a, b = np.array(js.start), np.array(js.end)
            on = (kind == FLAW) & (jidx < 0)
            if not on.any():
                continue
            ii = np.flatnonzero(on)
            hit = (dist_to_segment(A[ii], a, b) < eps) & (dist_to_segment(B[ii], a, b) < eps)
            jidx[ii[hit]] = j
        kind = np.where(jidx >= 0, JOINT, kind)
        self.ekind = {e: (int(k), int(j)) for e, k, j in zip(keys, kind, jidx, strict=True)}
        # --- constraint lines: region edges 0..nr-1, then joints nr..nr+nj-1
        region = np.asarray(region, dtype=float)
        nr = len(region)
        p0 = [region[i] for i in range(nr)] + [np.array(js.start) for js in joints]
        p1 = [region[(i + 1) % nr] for i in range(nr)] + [np.array(js.end) for js in joints]
        self.lp0 = np.array(p0).reshape(-1, 2)
        dirs = np.array(p1).reshape(-1, 2) - self.lp0
        self.ldir = dirs / np.hypot(dirs[:, 0], dirs[:, 1])[:, None]
        self.ctype = np.zeros(nv, dtype=np.int8)
        self.cline = np.full(nv, -1, dtype=np.int64)
        vl: list[set] = [set() for _ in range(nv)]  # constraint lines through each vertex
        vb = np.zeros(nv, dtype=bool)
        for (v, w), (k, j) in self.ekind.items():
            if k == JOINT:
                vl[v].add(nr + j)
                vl[w].add(nr + j)
            elif k == BOUNDARY:
                vb[v] = vb[w] = True
        bv = np.flatnonzero(vb)
        if len(bv):
            D = np.stack([dist_to_segment(self.xy[bv], region[i], region[(i + 1) % nr])
                          for i in range(nr)], axis=1)
            for row, v in enumerate(bv):
                vl[v].update(np.flatnonzero(D[row] < eps).tolist())
        special = np.concatenate([region] + [np.array([js.start, js.end]) for js in joints])
        for v in range(nv):
            lines = sorted(vl[v])
            if len(lines) == 1:
                self.ctype[v] = LINE
                self.cline[v] = lines[0]
                self.xy[v] = self._project(self.xy[v], lines[0])
            elif len(lines) >= 2:
                self.ctype[v] = FIXED
                x = self._intersect(lines[0], lines[1])
                if x is not None and np.hypot(*(x - self.xy[v])) < eps:
                    self.xy[v] = x
        # corners of the outline and joint ends: exact coordinates, never moved
        for p in special:
            near = np.flatnonzero(np.hypot(*(self.xy - p).T) < eps)
            self.ctype[near] = FIXED
            self.xy[near] = p

    def _intersect(self, l1, l2):
        d1, d2 = self.ldir[l1], self.ldir[l2]
        den = float(_cross(d1, d2))
        if abs(den) < 1e-12:
            return None
        t = float(_cross(self.lp0[l2] - self.lp0[l1], d2)) / den
        return self.lp0[l1] + t * d1

    # ------------------------------------------------------------------ helpers
    def _edge(self, v, w):
        return (v, w) if v < w else (w, v)

    def _merge_position(self, a, b):
        """Target position and constraint when merging ``b`` into ``a``; None if impossible."""
        pa, pb = self.xy[a], self.xy[b]
        ta, tb = self.ctype[a], self.ctype[b]
        if float(np.hypot(*(pa - pb))) < self.eps:
            if ta >= tb:
                return pa.copy(), ta, self.cline[a]
            return pb.copy(), tb, self.cline[b]
        if ta == FIXED or tb == FIXED:
            if ta == FIXED and tb == FIXED:
                return None
            f, o = (a, b) if ta == FIXED else (b, a)
            if self.ctype[o] == LINE and not self._on_line(self.xy[f], self.cline[o]):
                return None
            return self.xy[f].copy(), FIXED, -1
        if ta == LINE and tb == LINE:
            if self.cline[a] != self.cline[b]:
                return None
            m = 0.5 * (pa + pb)
            return self._project(m, self.cline[a]), LINE, self.cline[a]
        if ta == LINE:
            return pa.copy(), LINE, self.cline[a]
        if tb == LINE:
            return pb.copy(), LINE, self.cline[b]
        return 0.5 * (pa + pb), FREE, -1

    def _on_line(self, p, line):
        d = p - self.lp0[line]
        return abs(float(_cross(self.ldir[line], d))) < self.eps

    def _project(self, p, line):
        d = self.ldir[line]
        return self.lp0[line] + d * float((p - self.lp0[line]) @ d)

    def _cycle_ok(self, cyc, moved, pos):
        """Is the cycle (with vertex ``moved`` at ``pos``) a simple, positive polygon?

        Zero-length edges elsewhere in the cycle (numerical duplicates awaiting their own
        collapse) are ignored; the moved vertex must not coincide with a neighbour.
        """
        P = self.xy[cyc].copy()
        i = cyc.index(moved)
        P[i] = pos
        tol = 1e-12 * self.L
        k = len(P)
        if min(np.hypot(*(P[i] - P[i - 1])), np.hypot(*(P[i] - P[(i + 1) % k]))) <= tol:
            return False
        gap = np.hypot(*(P - np.roll(P, 1, axis=0)).T)
        keep = gap > tol
        keep[i] = True
        i = int(np.count_nonzero(keep[:i]))
        P = P[keep]
        k = len(P)
        if k < 3 or cycle_area(P) <= 1e-9 * self.L * self.L:
            return False
        # spikes (angle 0) at the moved vertex and its neighbours
        for j in (i - 1, i, (i + 1) % k):
            u, w = P[j - 1] - P[j], P[(j + 1) % k] - P[j]
            nu, nw = np.hypot(*u), np.hypot(*w)
            if abs(float(_cross(u, w))) <= 1e-12 * nu * nw and float(u @ w) > 0:
                return False
        if k <= 3:
            return True
        # the two edges at the moved vertex against every non-adjacent edge
        e0 = np.arange(k)
        e1 = (e0 + 1) % k
        for s in ((i - 1) % k, i):
            other = np.array([e for e in range(k) if e not in ((s - 1) % k, s, (s + 1) % k)])
            if len(other) == 0:
                continue
            p1, p2 = P[e0[s]], P[e1[s]]
            hit = _segments_touch(p1[None], p2[None], P[e0[other]], P[e1[other]], tol)
            if np.any(hit):
                return False
        return True

    # ------------------------------------------------------------------ collapse
    def collapse(self, a, b) -> bool:
        """Merge vertex ``b`` into ``a`` (edge a-b disappears) if that keeps everything valid."""
        res = self._merge_position(a, b)
        if res is None:
            return False
        pos, ctype, cline = res
        both = sorted(self.vfaces[a] & self.vfaces[b])
        tri_third = set()
        vanish = set()
        relabel = {}
        for fid in both:
            f = self.faces[fid]
            i, j = f.index(a), f.index(b)
            if (j - i) % len(f) not in (1, len(f) - 1):
                return False
            if len(f) == 3:
                c = next(v for v in f if v != a and v != b)
                ka, kb = self.ekind[self._edge(a, c)], self.ekind[self._edge(b, c)]
                if ka != kb:
                    # only a numerically degenerate triangle may merge edges of two kinds;
                    # the surviving edge keeps the kind of the longer one
                    la = float(np.hypot(*(self.xy[a] - self.xy[c])))
                    lb = float(np.hypot(*(self.xy[b] - self.xy[c])))
                    if min(la, lb) >= self.eps:
                        return False
                    if lb > la:
                        relabel[self._edge(a, c)] = kb
                tri_third.add(c)
                vanish.add(fid)
        if (self.nbr[a] & self.nbr[b]) != tri_third:
            return False
        new_cycles = {}
        for fid in sorted(self.vfaces[a] | self.vfaces[b]):
            if fid in vanish:
                continue
            cyc = [a if v == b else v for v in self.faces[fid]]
            cyc = [v for i, v in enumerate(cyc) if v != cyc[i - 1]]
            if not self._cycle_ok(cyc, a, pos):
                return False
            new_cycles[fid] = cyc
        # --- apply
        for fid in vanish:
            for v in self.faces[fid]:
                self.vfaces[v].discard(fid)
            del self.faces[fid]
        for fid, cyc in new_cycles.items():
            self.faces[fid] = cyc
        self.vfaces[a] |= self.vfaces[b] - vanish
        self.vfaces[a] -= vanish
        del self.ekind[self._edge(a, b)]
        for x in sorted(self.nbr[b]):
            if x == a:
                continue
            kb = self.ekind.pop(self._edge(b, x))
            self.ekind.setdefault(self._edge(a, x), kb)
            self.nbr[x].discard(b)
            self.nbr[x].add(a)
            self.nbr[a].add(x)
        self.nbr[a].discard(b)
        self.nbr[b] = set()
        self.vfaces[b] = set()
        self.ekind.update(relabel)
        self.xy[a] = pos
        self.ctype[a], self.cline[a] = ctype, cline
        return True

    def collapse_short(self, tol, passes=8):
        """Collapse edges shorter than ``tol``, shortest first, until none can be collapsed."""
        for _ in range(passes):
            keys = np.array(sorted(self.ekind), dtype=np.int64).reshape(-1, 2)
            if not len(keys):
                return
            ln = np.hypot(*(self.xy[keys[:, 0]] - self.xy[keys[:, 1]]).T)
            cand = np.flatnonzero(ln < tol)
            cand = cand[np.lexsort((cand, ln[cand]))]
            done = 0
            for e in cand:
                a, b = int(keys[e, 0]), int(keys[e, 1])
                if (a, b) not in self.ekind:
                    continue
                if float(np.hypot(*(self.xy[a] - self.xy[b]))) >= tol:
                    continue
                # keep the more constrained vertex as the survivor
                if self.ctype[b] > self.ctype[a]:
                    a, b = b, a
                done += self.collapse(a, b)
            if not done:
                return

    # ------------------------------------------------------------------ slivers
    def _merge_faces(self, s, n) -> bool:
        A, B = self.faces[s], self.faces[n]
        dA = {(A[i], A[(i + 1) % len(A)]) for i in range(len(A))}
        dB = {(B[i], B[(i + 1) % len(B)]) for i in range(len(B))}
        shared = {(u, v) for (u, v) in dA if (v, u) in dB}
        if not shared:
            return False
        if any(self.ekind[self._edge(u, v)][0] != FLAW for u, v in shared):
            return False
        rest = (dA - shared) | (dB - {(v, u) for u, v in shared})
        succ: dict[int, int] = {}
        for u, v in rest:
            if u in succ:
                return False  # a vertex would be visited twice: not a simple polygon
            succ[u] = v
        start = min(succ)
        cyc = [start]
        while True:
            nxt = succ[cyc[-1]]
            if nxt == start:
                break
            cyc.append(nxt)
            if len(cyc) > len(succ):
                return False
        if len(cyc) != len(succ):
            return False  # shared boundary not contiguous: the union would have a hole
        keep = set(cyc)
        for u, v in shared:
            del self.ekind[self._edge(u, v)]
            self.nbr[u].discard(v)
            self.nbr[v].discard(u)
        for v in set(A) | set(B):
            self.vfaces[v].discard(n)
            if v in keep:
                self.vfaces[v].add(s)
            else:
                self.vfaces[v] = set()
        self.faces[s] = cyc
        del self.faces[n]
        return True

    def merge_slivers(self, min_area, min_width, passes=6):
        """Merge faces with area < ``min_area`` or mean width 2A/P < ``min_width``
        into a neighbour across a FLAW edge (largest shared flaw length first)."""
        for _ in range(passes):
            changed = False
            stats = []
            for fid in sorted(self.faces):
                P = self.xy[self.faces[fid]]
                area = cycle_area(P)
                per = float(np.sum(np.hypot(*(np.roll(P, -1, axis=0) - P).T)))
                if area < min_area or 2.0 * area / per < min_width:
                    stats.append((area, fid))
            for _, fid in sorted(stats):
                if fid not in self.faces:
                    continue
                f = self.faces[fid]
                shared: dict[int, float] = {}
                for i, v in enumerate(f):
                    w = f[(i + 1) % len(f)]
                    if self.ekind[self._edge(v, w)][0] != FLAW:
                        continue
                    other = (self.vfaces[v] & self.vfaces[w]) - {fid}
                    for o in other:
                        shared[o] = shared.get(o, 0.0) + float(np.hypot(*(self.xy[v] - self.xy[w])))
                for o in sorted(shared, key=lambda o: (-shared[o], o)):
                    # merge into the neighbour (keep the neighbour's id, deterministic)
                    if self._merge_faces(o, fid):
                        changed = True
                        break
            if not changed:
                return

    def merge_outside(self, outside, groups: dict | None = None) -> None:
        """Merge the faces in ``outside`` with each other across FLAW edges, as far as the
        unions stay simple polygons (never across a joint or the outline). Deterministic:
        faces in id order, each absorbing its outside neighbours in id order.

        ``groups`` (face id -> label): only faces with the same label merge (the band
        model's coarse outer blocks); None merges every connected outside piece."""
        outside = set(outside)
        changed = True
        while changed:
            changed = False
            for fid in sorted(outside):
                if fid not in self.faces:
                    continue
                merged = True
                while merged:
                    merged = False
                    f = self.faces[fid]
                    nbrs: set[int] = set()
                    for i, v in enumerate(f):
                        w = f[(i + 1) % len(f)]
                        if self.ekind[self._edge(v, w)][0] == FLAW:
                            nbrs |= (self.vfaces[v] & self.vfaces[w]) - {fid}
                    for o in sorted(nbrs & outside):
                        if groups is not None and groups[o] != groups[fid]:
                            continue
                        if self._merge_faces(fid, o):
                            outside.discard(o)
                            merged = changed = True
                            break

    # ------------------------------------------------------------------ export
    def to_tessellation(self, region, joints, seed, L) -> Tessellation:
        fids = sorted(self.faces)
        used = np.unique(np.concatenate([self.faces[f] for f in fids]))
        xy = self.xy[used]
        order = np.lexsort((xy[:, 1], xy[:, 0]))
        new_id = np.full(len(self.xy), -1, dtype=np.int64)
        new_id[used[order]] = np.arange(len(used))
        verts = xy[order]
        blocks = [new_id[np.array(self.faces[f])] for f in fids]
        cent = np.array([verts[b].mean(axis=0) for b in blocks])
        border = np.lexsort((cent[:, 1], cent[:, 0]))
        blocks = [blocks[i] for i in border]
        blocks = [np.roll(b, -int(np.argmin(b))) for b in blocks]
        emap: dict[tuple[int, int], list[int]] = {}
        for bi, b in enumerate(blocks):
            for i in range(len(b)):
                v, w = int(b[i]), int(b[(i + 1) % len(b)])
                emap.setdefault((v, w) if v < w else (w, v), []).append(bi)
        keys = sorted(emap)
        edges = np.array(keys, dtype=np.int64).reshape(-1, 2)
        eb = np.full((len(keys), 2), -1, dtype=np.int64)
        ek = np.empty(len(keys), dtype=np.int8)
        ej = np.empty(len(keys), dtype=np.int64)
        old = used[order]  # new vertex id -> old vertex id
        for i, e in enumerate(keys):
            fb = sorted(emap[e])
            eb[i, : len(fb)] = fb
            k, j = self.ekind[self._edge(int(old[e[0]]), int(old[e[1]]))]
            ek[i], ej[i] = k, j
        return Tessellation(
            vertices=verts, blocks=blocks, edges=edges, edge_blocks=eb, edge_kind=ek,
            edge_joint=ej, region=np.asarray(region, dtype=float), joints=list(joints),
            seed=seed, edge_length=L,
        )
