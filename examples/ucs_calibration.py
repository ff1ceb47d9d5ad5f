"""The paper's section 5: back-calculate the flaw cohesion to the plaster's UCS (4.1 MPa).

Run it: ``.venv/bin/python examples/ucs_calibration.py``
(full size, as ``dfem paper --only ucs``
runs it: 7 mm blocks, normal stresses 0.3 to 2.4 MPa; minutes on two cores). With
``DFEM_EXAMPLE_SMALL=1`` (as the test suite runs it) it shrinks to the quick mode of
``dfem paper`` (coarse blocks, short runs) to show the workflow in seconds. Writes
``report.md``, the figures and ``results.json`` into ``out/examples/ucs_calibration`` (or
``$DFEM_EXAMPLE_OUT``).
"""

import os
from pathlib import Path

from dfem.studies.paper import run_paper

SMALL = bool(os.environ.get("DFEM_EXAMPLE_SMALL"))
OUT = Path(os.environ.get("DFEM_EXAMPLE_OUT", "out/examples/ucs_calibration"))

# computed at import, except in the worker processes of the sweep, which re-import this
# file as "__mp_main__"
if __name__ != "__mp_main__":
    results = run_paper(OUT, quick=SMALL, workers=2, progress=False, only=["ucs"])

if __name__ == "__main__":
    u = results["studies"]["ucs"]
    for e in u["evaluations"]:
        print(
            f"cohesion {e['value'] * 1e-6:.3f} MPa -> peak axial stress (UCS)"
            f" {e['ucs'] * 1e-6:.3f} MPa"
        )
    print(
        "calibrated:" if u.get("converged") else "not calibrated:",
        u.get("error", f"cohesion {u['value'] * 1e-6:.3f} MPa"),
    )
    print("report:", OUT / "report.md")
