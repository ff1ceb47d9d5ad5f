"""Scene stage: the scene file's contract (``docs/scene-format.md``), loading, ``--set``
overrides and validation.

:mod:`dfem.scene.spec` holds the pydantic schema and the loaders; this package re-exports
them, so ``from dfem.scene import load_scene, Scene`` is the usual import.
"""

from dfem.scene.spec import (
    UNSET,
    ContactMaterial,
    ElasticMaterial,
    JointSet,
    MeshSpec,
    NonPersistentJoint,
    OutputSpec,
    Scene,
    SegmentJoint,
    SolverSpec,
    Specimen,
    TessellationSpec,
    TestSpec,
    apply_overrides,
    load_scene,
    parse_value,
    scene_fingerprint,
    scene_from_dict,
)

__all__ = [
    "UNSET",
    "ContactMaterial",
    "ElasticMaterial",
    "JointSet",
    "MeshSpec",
    "NonPersistentJoint",
    "OutputSpec",
    "Scene",
    "SegmentJoint",
    "SolverSpec",
    "Specimen",
    "TessellationSpec",
    "TestSpec",
    "apply_overrides",
    "load_scene",
    "parse_value",
    "scene_fingerprint",
    "scene_from_dict",
]
