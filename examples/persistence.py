"""The paper's section 6: direct shear strength against joint persistence k.

Run it: ``.venv/bin/python examples/persistence.py`` (full size: 7 mm blocks, k = 0, 0.25,
0.5, 0.7, 1, normal stresses 0.3 to 2.4 MPa; tens of minutes on two cores). With
``DFEM_EXAMPLE_SMALL=1`` (as the test suite runs it) it shrinks to coarse blocks, three k
values, two normal stresses and 0.3 mm of shear, to show the workflow in seconds.
"""

import os
from pathlib import Path

from dfem.scene import load_scene
from dfem.studies.envelope import envelope

SMALL = bool(os.environ.get("DFEM_EXAMPLE_SMALL"))
HERE = Path(__file__).resolve().parent
OUT = Path(os.environ.get("DFEM_EXAMPLE_OUT", "out/examples/persistence"))

# the paper's section 6 properties: flaws and joints at 30 degrees, flaw T = 1.0 MPa
SETS = [
    "materials.flaw.friction_angle=30.0",
    "materials.flaw.tensile_strength=1.0e6",
    "materials.joint.friction_angle=30.0",
    "output.vtu_every=0",
    "output.history_every=500",
]
if SMALL:
    SETS += [
        "tessellation.edge_length=0.012",
        "mesh.zone_size=0.006",
        "test.max_shear_displacement=3e-4",
    ]
KS = (0.0, 0.5, 1.0) if SMALL else (0.0, 0.25, 0.5, 0.7, 1.0)
STRESSES = (0.6e6, 2.0e6) if SMALL else (0.3e6, 0.6e6, 0.9e6, 1.2e6, 1.5e6, 1.8e6, 2.1e6, 2.4e6)


def run() -> dict:
    """Peak shear stress [Pa] at each normal stress, per persistence k."""
    peaks = {}
    for k in KS:
        scene = load_scene(HERE / "direct_shear.toml", SETS + [f"joints.0.persistence={k}"])
        res = envelope(scene, STRESSES, OUT / f"k{k:g}", workers=2, progress=False)
        peaks[k] = res["mean"]["peak_mean"]
    return peaks


# computed at import (a caller may read ``peaks``), except in the worker processes of the
# sweep, which re-import this file as "__mp_main__"
if __name__ != "__mp_main__":
    peaks = run()

if __name__ == "__main__":
    print("normal stress [MPa]: " + "  ".join(f"{s * 1e-6:6.2f}" for s in STRESSES))
    for k, p in peaks.items():
        print(f"k = {k:4.2f}  peak [MPa]: " + "  ".join(f"{v * 1e-6:6.3f}" for v in p))
