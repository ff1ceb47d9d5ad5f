"""The block-size effect with the cohesion calibrated at each block size: the recommended
set-up's intact box at 0.3-2.4 MPa for several Trigon edge lengths, each with the flaw
cohesion that gives the plaster's UCS of 4.1 MPa on blocks of that size.

Run: ``.venv/bin/python benchmarks/block_size_calibrated.py [--sizes 5e-3,7e-3,9e-3,11e-3]
[--seed 1] [--json PATH]`` (about 25 min on one core; the runs go through the run cache,
so a second call reads them back); ``--markdown PATH`` prints the table of a written JSON.

Per edge length L, with the recommended keys (``table1_softening.SETUPS["recommended"]``),
``tessellation.edge_length = L`` and ``mesh.zone_size = 2 L / 7`` (the paper's 2 mm zones
on 7 mm blocks):

1. ``dfem calibrate examples/ucs.toml --target-ucs 4.1e6`` with those keys;
2. ``dfem envelope examples/direct_shear_trigon.toml`` at the five normal stresses, with
   the calibrated cohesion, the sections 6-8 flaws (30 deg, T = 1.0 MPa), persistence 0 and
   the recommended example's solver (no mass scaling, ``table1_softening.BOX_ONLY``).

It prints the peaks and their spread (max - min) / mean at each normal stress.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from _report import cli, header, save  # noqa: E402
from table1_softening import (  # noqa: E402
    BOX_ONLY,
    NORMAL,
    RUN,
    SECTIONS_6_8,
    SETUPS,
    TARGET_UCS,
    _sets,
)

from dfem.scene import load_scene  # noqa: E402
from dfem.studies.calibrate import calibrate  # noqa: E402
from dfem.studies.envelope import envelope  # noqa: E402
from dfem.studies.runcache import RunCache  # noqa: E402

OUT = ROOT / "benchmarks" / "results" / "block_size_calibrated.json"


def measure(size: float, seed: int, tmp: Path, cache) -> dict:
    keys = {**SETUPS["recommended"], **RUN, "tessellation.edge_length": size,
            "mesh.zone_size": 2.0 * size / 7.0, "tessellation.seed": seed}
    cal = calibrate(load_scene(ROOT / "examples" / "ucs.toml", _sets(keys)), TARGET_UCS,
                    tmp / f"cal_{size}", workers=1, progress=False, cache=cache)
    keys = {**keys, "materials.flaw.cohesion": cal["value"], **SECTIONS_6_8,
            **BOX_ONLY["recommended"], "joints.0.persistence": 0.0}
    box = envelope(load_scene(ROOT / "examples" / "direct_shear_trigon.toml", _sets(keys)),
                   NORMAL, tmp / f"box_{size}", workers=1, progress=False, cache=cache)
    rows = sorted(box["rows"], key=lambda r: float(r["normal_stress"]))
    return {"edge_length": size, "cohesion": cal["value"], "ucs": cal["ucs"],
            "converged": cal["converged"], "error": cal.get("error"),
            "evaluations": cal["evaluations"],
            "normal_stress": [float(r["normal_stress"]) for r in rows],
            "peak": [float(r["peak_shear_stress"]) for r in rows],
            "peak_reached": [bool(r["peak_reached"]) for r in rows],
            "wall_time_s": sum(float(r["wall_time_s"]) for r in rows)}


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", default="5e-3,7e-3,9e-3,11e-3")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--json", default=str(OUT))
    a = ap.parse_args(argv)
    try:
        sizes = [float(s) for s in a.sizes.split(",") if s]
    except ValueError:
        ap.error(f"--sizes: {a.sizes!r} is not a comma-separated list of lengths in m")
    if not sizes or min(sizes) <= 0:
        ap.error(f"--sizes: {a.sizes!r}: every edge length must be positive")
    tmp = Path(tempfile.mkdtemp(prefix="dfem_block_sizes_"))
    cache = RunCache()
    rows = [measure(s, a.seed, tmp, cache) for s in sizes]
    report = {**header(__file__, argv), "seed": a.seed, "rows": rows}
    save(report, a.json, markdown(report))
    return report


def markdown(report: dict) -> str:
    sns = report["rows"][0]["normal_stress"]
    out = ["| L [mm] | cohesion [MPa] (UCS [MPa]) | "
           + " | ".join(f"{s * 1e-6:g}" for s in sns) + " MPa |",
           "|---:|---|" + "---:|" * len(sns)]
    for r in report["rows"]:
        cells = [f"{p * 1e-6:.3f}" + ("" if ok else " (no peak)")
                 for p, ok in zip(r["peak"], r["peak_reached"], strict=True)]
        note = "" if r["converged"] else f"; not calibrated: {r['error']}"
        out.append(f"| {r['edge_length'] * 1e3:g} | {r['cohesion'] * 1e-6:.3f}"
                   f" ({r['ucs'] * 1e-6:.3f}{note}) | " + " | ".join(cells) + " |")
    spread = []
    for i in range(len(sns)):
        p = [r["peak"][i] for r in report["rows"]]
        spread.append(f"{100 * (max(p) - min(p)) / (sum(p) / len(p)):.0f} %")
    out.append("| spread (max - min) / mean | | " + " | ".join(spread) + " |")
    return "\n".join(out)


if __name__ == "__main__":
    cli(main, markdown)
