"""Studies over many laboratory tests: envelopes, calibration, parameter sweeps, comparison
of two envelopes, and the seed paper's studies (:mod:`dfem.studies.paper`)."""
