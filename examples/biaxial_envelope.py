"""The synthetic rock's own envelope: examples/biaxial.toml at sigma_3 = 0 (the UCS) to 2 MPa.

Run it: ``.venv/bin/python examples/biaxial_envelope.py`` (full size, as
``dfem biaxial-envelope examples/biaxial.toml --brazilian examples/brazilian.toml -o
out/examples/biaxial_envelope`` runs it; minutes on two cores). With
``DFEM_EXAMPLE_SMALL=1`` (as the test suite runs it) the specimen is coarse (12 mm blocks,
6 mm zones), the platen fast (0.02 m/s) and the confinements 0 and 1 MPa, to show the
workflow in seconds; its numbers are not the rock's. Writes ``biaxial_envelope.csv``,
``.json``, ``.png`` and the run folders into ``out/examples/biaxial_envelope`` (or
``$DFEM_EXAMPLE_OUT``).
"""

import os
from pathlib import Path

from dfem.scene import load_scene
from dfem.studies.biaxial_envelope import biaxial_envelope, shear_strength

SMALL = bool(os.environ.get("DFEM_EXAMPLE_SMALL"))
OUT = Path(os.environ.get("DFEM_EXAMPLE_OUT", "out/examples/biaxial_envelope"))
HERE = Path(__file__).resolve().parent

COARSE = ["tessellation.edge_length=0.012", "mesh.zone_size=0.006",
          "test.platen_velocity=0.02", "output.vtu_every=0", "output.history_every=200"]
sets = COARSE if SMALL else []
confinement = [0.0, 1.0e6] if SMALL else [0.0, 0.5e6, 1.0e6, 2.0e6]

# computed at import, except in the worker processes of the sweep, which re-import this
# file as "__mp_main__"
if __name__ != "__mp_main__":
    scene = load_scene(HERE / "biaxial.toml", sets)
    # the small disc jams between the platens instead of splitting (tests/test_run_cli.py):
    # no Brazilian run in the small mode
    disc = None if SMALL else load_scene(HERE / "brazilian.toml")
    res = biaxial_envelope(scene, confinement, OUT, brazilian=disc, workers=2,
                           progress=False)

if __name__ == "__main__":
    for s3, p in zip(res["mean"]["confining_stress"], res["mean"]["peak_axial_stress_mean"],
                     strict=True):
        print(f"sigma_3 = {s3 * 1e-6:.2f} MPa: peak sigma_1 = {p * 1e-6:.3f} MPa")
    f = res["fit"]
    print(f"Mohr-Coulomb fit: UCS' = {f['ucs'] * 1e-6:.3f} MPa, q = {f['q']:.3f}, "
          f"c = {f['cohesion'] * 1e-6:.3f} MPa, phi = {f['friction_angle']:.1f} deg")
    if f["valid"]:
        print(f"its shear strength at 1 MPa normal stress: "
              f"{shear_strength(f, 1e6) * 1e-6:.3f} MPa")
    if res["brazilian"]:
        print(f"Brazilian tensile strength {res['brazilian']['tensile_strength_mean'] * 1e-6:.3f}"
              " MPa")
    print("results:", OUT / "biaxial_envelope.json")
