"""Laboratory test templates (ucs, direct_shear, brazilian, biaxial), their shared
building blocks (:mod:`~dfem.labtests.base`), the peak rule (:mod:`~dfem.labtests.peak`)
and the dispatch from a scene to its test (:mod:`~dfem.labtests.run`)."""
