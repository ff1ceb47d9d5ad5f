"""Meshing stage: blocks into triangular zones and the objects the mechanics is built from.

- :mod:`dfem.meshing.scene_mesh`: a Scene to its tessellation and BlockMesh
  (:func:`~dfem.meshing.scene_mesh.mesh_scene`);
- :mod:`dfem.meshing.zoning`: gmsh zoning of a tessellation, splitting a triangle mesh into
  blocks, the interface pairing and dZ_min, mesh quality;
- :mod:`dfem.meshing.blockmesh`: the BlockMesh (zones of every block, interfaces);
- :mod:`dfem.meshing.fem`: scikit-fem element operators on a BlockMesh.
"""
