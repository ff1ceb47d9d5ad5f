"""Geometry stage: specimen outlines, joints and the tessellation into blocks (Voronoi
polygons or Trigon triangles)."""

from dfem.geometry.joints import joint_set, nonpersistent, segment
from dfem.geometry.polygons import disc, polygon, rectangle
from dfem.geometry.quality import tessellation_quality
from dfem.geometry.tessellation import (
    BOUNDARY,
    FLAW,
    JOINT,
    KIND_NAMES,
    JointSegment,
    Tessellation,
)
from dfem.geometry.voronoi import tessellate

__all__ = [
    "BOUNDARY",
    "FLAW",
    "JOINT",
    "KIND_NAMES",
    "JointSegment",
    "Tessellation",
    "disc",
    "joint_set",
    "nonpersistent",
    "polygon",
    "rectangle",
    "segment",
    "tessellate",
    "tessellation_quality",
]
