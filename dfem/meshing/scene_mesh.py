"""Scene -> specimen outline -> Tessellation -> BlockMesh, with timings and a summary."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from dfem.geometry.tessellation import JOINT, JointSegment, Tessellation
from dfem.meshing.blockmesh import BlockMesh
from dfem.scene import JointSet, NonPersistentJoint, Scene, SegmentJoint


@dataclass
class MeshedScene:
    """What ``dfem mesh`` produces for a scene: its blocks and their zones.

    Returned by :func:`dfem.mesh_scene`; :meth:`summary` gives the ``summary.json`` keys.

    Parameters
    ----------
    scene : Scene
        The scene that was meshed.
    tessellation : Tessellation
        The blocks as polygons [m] with their flaw and joint edges.
    mesh : BlockMesh
        The triangular zones of every block and the interfaces between blocks.
    timings : dict of str to float
        Wall time of each meshing stage [s].
    """

    scene: Scene
    tessellation: Tessellation
    mesh: BlockMesh
    timings: dict = field(default_factory=dict)

    def summary(self) -> dict:
        """The ``summary.json`` keys of the scene contract, plus quality and timings."""
        from dfem import __version__
        from dfem.environment import environment
        from dfem.meshing.zoning import interface_counts, quality

        q = quality(self.mesh)
        return {
            "dfem_version": __version__,
            "environment": environment(),  # libraries and machine (dfem.environment)
            "title": self.scene.title,
            "blocks": self.mesh.block_count,
            "zones": self.mesh.zone_count,
            "nodes": self.mesh.node_count,
            "area": float(self.mesh.zone_area().sum()),
            "mean_edge_length": mean_edge_length(self.tessellation),
            "min_zone_altitude": q.min_altitude,
            "min_zone_angle_deg": q.min_angle_deg,
            "min_dzmin": q.min_dzmin,
            "interfaces": interface_counts(self.mesh),
            "joint_length": joint_length(self.tessellation),
            "seed": self.scene.tessellation.seed,
            "timings_s": dict(self.timings),
        }


def mean_edge_length(tess: Tessellation) -> float:
    """Mean length [m] of the unique edges of the tessellation (boundary edges included)."""
    d = tess.vertices[tess.edges[:, 1]] - tess.vertices[tess.edges[:, 0]]
    return float(np.mean(np.hypot(d[:, 0], d[:, 1])))


def joint_length(tess: Tessellation) -> float:
    """Total length [m] of the joint edges inside the specimen."""
    sel = tess.edge_kind == JOINT
    d = tess.vertices[tess.edges[sel, 1]] - tess.vertices[tess.edges[sel, 0]]
    return float(np.sum(np.hypot(d[:, 0], d[:, 1])))


def specimen_outline(scene: Scene) -> np.ndarray:
    """The specimen outline (CCW vertices [m]) of a scene."""
    from dfem import geometry

    sp = scene.specimen
    if sp.shape == "rectangle":
        return geometry.rectangle(sp.width, sp.height)
    if sp.shape == "disc":
        return geometry.disc(sp.diameter, scene.tessellation.edge_length)
    return geometry.polygon(sp.vertices)


def joint_segments(scene: Scene, region: np.ndarray) -> list[JointSegment]:
    """The joint segments of every ``[[joints]]`` entry, in order."""
    from dfem import geometry

    out: list[JointSegment] = []
    ymid = 0.5 * (region[:, 1].min() + region[:, 1].max())
    for i, j in enumerate(scene.joints):
        key = f"joints.{i}"
        if isinstance(j, NonPersistentJoint):
            out += geometry.nonpersistent(
                region,
                y=ymid if j.y is None else j.y,
                persistence=j.persistence,
                bridges=j.bridges,
                angle=j.angle,
                aperture=j.aperture,
                material=j.material,
                bridge_material=j.bridge_material,
                key=key,
            )
        elif isinstance(j, SegmentJoint):
            out += geometry.segment(
                region, j.start, j.end, aperture=j.aperture, material=j.material, key=key
            )
        elif isinstance(j, JointSet):
            out += geometry.joint_set(
                region,
                dip=j.dip,
                spacing=j.spacing,
                trace_length=j.trace_length,
                bridge_length=j.bridge_length,
                aperture=j.aperture,
                material=j.material,
                offset=j.offset,
                key=key,
            )
    return out


#: the direct shear box's gap between its halves / specimen height unless the scene gives
#: ``test.box_gap`` (:func:`box_gap`): the band model's width and the zone grading are
#: measured in the gap here, and the direct shear template builds its box with it
BOX_GAP_FRACTION = 0.10


def box_gap(scene: Scene, height: float) -> float:
    """The direct shear box's gap [m]: ``test.box_gap``, or BOX_GAP_FRACTION x ``height``."""
    g = scene.test.box_gap
    return BOX_GAP_FRACTION * height if g is None else float(g)


#: the Voronoi band must be at least this many box gaps wide (docs/labtests.md, band model)
BAND_MIN_GAPS = 2.0


def shear_plane(scene: Scene, outline: np.ndarray) -> tuple[float, float, float]:
    """(y0, y1, ys): the bottom and the top of ``outline`` and the height of the shear
    plane, ``test.shear_plane_y`` or mid-height."""
    y0, y1 = float(np.min(outline[:, 1])), float(np.max(outline[:, 1]))
    ys = y0 + (y1 - y0) / 2 if scene.test.shear_plane_y is None else scene.test.shear_plane_y
    return y0, y1, ys


def band_region(scene: Scene, outline: np.ndarray | None = None) -> np.ndarray | None:
    """The strip of ``tessellation.band_width`` (None when the key is not set).

    A horizontal strip over the specimen's bounding box, centred on ``test.shear_plane_y``
    (default mid-height), inside the specimen and at least ``BAND_MIN_GAPS`` box gaps wide
    (the direct shear gap is 10 % of H): the cracks start at the box gap corners,
    ``ys +- gap/2``, and run out of the gap into both halves, so the band reaches at least
    half a gap beyond each corner. The blocks with at least half of their area in the band
    keep their flaws (:func:`dfem.geometry.voronoi.reaches_into`), the others are merged.
    """
    from dfem.errors import DfemInputError

    t = scene.tessellation
    bw = t.band_width
    if bw is None:
        if t.outer is not None:
            raise DfemInputError(
                "tessellation.outer", t.outer, "needs tessellation.band_width (the band model)"
            )
        return None
    key = "tessellation.band_width"
    if t.region is not None:
        raise DfemInputError(key, bw, "cannot be combined with tessellation.region; give one")
    if t.kind == "none":
        raise DfemInputError(key, bw, 'needs tessellation.kind = "voronoi" or "trigon"')
    outline = specimen_outline(scene) if outline is None else outline
    x0, x1 = outline[:, 0].min(), outline[:, 0].max()
    y0, y1, ys = shear_plane(scene, outline)
    H = y1 - y0
    gap = box_gap(scene, H)
    wmin = BAND_MIN_GAPS * gap
    if bw < wmin * (1.0 - 1e-9):  # (0.2 * 0.05 is 0.010000000000000002)
        raise DfemInputError(
            key, bw, f"must be >= {wmin:g} m ({BAND_MIN_GAPS:g} box gaps of {gap:g} m)",
        )
    lo, hi = ys - bw / 2, ys + bw / 2
    if lo < y0 - 1e-12 * H or hi > y1 + 1e-12 * H:
        raise DfemInputError(
            key,
            bw,
            f"the band [{lo:g}, {hi:g}] m around the shear plane y = {ys:g} m must lie "
            f"inside the specimen [{y0:g}, {y1:g}] m (omit the key for Voronoi everywhere)",
        )
    return np.array([[x0, lo], [x1, lo], [x1, hi], [x0, hi]], dtype=np.float64)


def outer_blocks(scene: Scene, tess: Tessellation) -> np.ndarray | None:
    """Boolean mask of the blocks outside the detailed zone (None: no band, no region).

    With ``tessellation.band_width``: the blocks with less than half of their area in the
    band (the whole blocks the band model merged). With ``tessellation.region``: the blocks
    outside it.
    """
    from dfem import geometry
    from dfem.geometry.voronoi import reaches_into

    t = scene.tessellation
    if t.kind == "none":
        return None
    polys = [tess.block_polygon(b) for b in range(tess.block_count)]
    if t.region is not None:
        return ~reaches_into(polys, geometry.polygon(t.region, key="tessellation.region"))
    band = band_region(scene, tess.region)
    if band is None:
        return None
    return ~reaches_into(polys, band)


def tessellate_scene(scene: Scene) -> Tessellation:
    """Cut the scene's specimen into blocks (Voronoi flaws and joints)."""
    from dfem import geometry

    region = specimen_outline(scene)
    t = scene.tessellation
    tess_region = (
        None if t.region is None else geometry.polygon(t.region, key="tessellation.region")
    )
    band = band_region(scene, region)  # validates tessellation.band_width / outer
    return geometry.tessellate(
        region,
        t.edge_length,
        iterations=t.iterations,
        seed=t.seed,
        joints=joint_segments(scene, region),
        kind=t.kind,
        tess_region=tess_region,
        detail_region=band if t.outer in ("whole", "coarse") else None,  # None = "voronoi"
        outer_edge_length=outer_edge_length(scene),
    )


#: tessellation.outer_edge_length / tessellation.edge_length when not given (outer = "coarse")
OUTER_EDGE_FACTOR = 2.0


def outer_edge_length(scene: Scene) -> float | None:
    """Edge length [m] of the band model's coarse outer blocks (None unless outer = "coarse")."""
    from dfem.errors import DfemInputError

    t = scene.tessellation
    if t.outer != "coarse":
        if t.outer_edge_length is not None:
            raise DfemInputError("tessellation.outer_edge_length", t.outer_edge_length,
                                 'needs tessellation.outer = "coarse"')
        return None
    return OUTER_EDGE_FACTOR * t.edge_length if t.outer_edge_length is None \
        else t.outer_edge_length


#: mesh.outer_zone_size / mesh.zone_size of the band model when outer_zone_size is not given
OUTER_ZONE_FACTOR = 4.0


def block_zone_sizes(scene: Scene, tess: Tessellation) -> np.ndarray | None:
    """Per-block zone sizes from ``mesh.outer_zone_size`` (None: zone_size everywhere)."""
    from dfem.errors import DfemInputError

    m = scene.mesh
    t = scene.tessellation
    outer_size = m.outer_zone_size
    if outer_size is None:
        if t.outer == "whole" or t.band_width is None:
            return None
        # the Voronoi blocks kept outside the band: only coarser zones there reduce the
        # model; 4 x is the measured setting (docs/performance.md, "Band model")
        outer_size = OUTER_ZONE_FACTOR * m.zone_size
    key = "mesh.outer_zone_size"
    if outer_size < m.zone_size:
        raise DfemInputError(
            key, m.outer_zone_size, f"must be >= mesh.zone_size = {m.zone_size:g} m"
        )
    outer = outer_blocks(scene, tess)
    if outer is None:
        raise DfemInputError(
            key,
            m.outer_zone_size,
            "needs tessellation.band_width (or tessellation.region): without it there are "
            "no blocks outside the Voronoi zone",
        )
    sizes = np.full(tess.block_count, m.zone_size)
    sizes[outer] = outer_size
    return sizes


def vertex_zone_floor(scene: Scene, tess: Tessellation, sizes) -> np.ndarray | None:
    """Per-vertex zone sizes [m] of ``mesh.grading`` (None when it is 0 or not set).

    zone_size + grading x d at each tessellation vertex, d = its distance from the box gap
    (|y - ys| - gap / 2, not below 0), capped at the outer zone size: the band's blocks
    keep the finest zones along the gap, where the cracks start and run, and coarsen
    towards the band's outline. ``sizes``: the per-block sizes of :func:`block_zone_sizes`.
    """
    from dfem.errors import DfemInputError

    g = scene.mesh.grading
    if not g:
        return None
    t = scene.tessellation
    if t.band_width is None or sizes is None:
        raise DfemInputError(
            "mesh.grading", g,
            "needs the band model (tessellation.band_width, with zones coarser outside it)",
        )
    y0, y1, ys = shear_plane(scene, np.asarray(tess.region, dtype=np.float64))
    H = y1 - y0
    d = np.maximum(np.abs(np.asarray(tess.vertices)[:, 1] - ys) - box_gap(scene, H) / 2, 0.0)
    return np.minimum(scene.mesh.zone_size + g * d, float(np.max(sizes)))


def mesh_scene(scene: Scene) -> MeshedScene:
    """Tessellate a scene's specimen into blocks and zone each block with gmsh.

    What ``dfem mesh`` does, without writing files.

    Parameters
    ----------
    scene : Scene
        The scene; its ``specimen``, ``tessellation``, ``joints`` and ``mesh`` tables are
        read.

    Returns
    -------
    MeshedScene
        The tessellation and the zoned block mesh (:class:`dfem.BlockMesh`) with their
        timings [s].

    Raises
    ------
    DfemInputError
        For a specimen, tessellation, joint or mesh that cannot be built; the message names
        the key.
    """
    from dfem.meshing.zoning import mesh_tessellation

    t0 = time.perf_counter()
    tess = tessellate_scene(scene)
    t1 = time.perf_counter()
    algo = {"frontal-delaunay": 6, "delaunay": 5}[scene.mesh.algorithm]
    sizes = block_zone_sizes(scene, tess)
    mesh = mesh_tessellation(
        tess, scene.mesh.zone_size, algorithm=algo, block_zone_size=sizes,
        vertex_zone_floor=vertex_zone_floor(scene, tess, sizes),
    )
    t2 = time.perf_counter()
    return MeshedScene(scene, tess, mesh, {"tessellation": t1 - t0, "mesh": t2 - t1})
