"""The paper's section 5 (Figs. 10-11): direct shear envelopes with open and closed joints.

Run it: ``.venv/bin/python examples/jointed_shear.py``
(full size, as ``dfem paper --only open_joints,closed_joints``
runs it: 7 mm blocks, normal stresses 0.3 to 2.4 MPa; minutes on two cores). With
``DFEM_EXAMPLE_SMALL=1`` (as the test suite runs it) it shrinks to the quick mode of
``dfem paper`` (coarse blocks, short runs) to show the workflow in seconds. Writes
``report.md``, the figures and ``results.json`` into ``out/examples/jointed_shear`` (or
``$DFEM_EXAMPLE_OUT``).
"""

import os
from pathlib import Path

from dfem.studies.paper import run_paper

SMALL = bool(os.environ.get("DFEM_EXAMPLE_SMALL"))
OUT = Path(os.environ.get("DFEM_EXAMPLE_OUT", "out/examples/jointed_shear"))

# computed at import, except in the worker processes of the sweep, which re-import this
# file as "__mp_main__"
if __name__ != "__mp_main__":
    results = run_paper(
        OUT, quick=SMALL, workers=2, progress=False, only=["open_joints", "closed_joints"]
    )

if __name__ == "__main__":
    for name, study in results["studies"].items():
        for case in study:
            t = case["table"]
            print(
                f"{name} {case['label']}: peak [MPa] at sigma_n "
                + ", ".join(
                    f"{s * 1e-6:.2f}: {p * 1e-6:.3f}"
                    for s, p in zip(t["normal_stress"], t["peak_mean"], strict=True)
                )
            )
    print("report:", OUT / "report.md")
