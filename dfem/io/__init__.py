"""Input and output: run folders (JSON, CSV, VTU/PVD frames, checkpoints), mesh files,
pictures (pyvista, matplotlib; imported lazily), and the files of the source checkout
(standard meshes, example scenes)."""
