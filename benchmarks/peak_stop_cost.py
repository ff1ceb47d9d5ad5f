"""What running a direct shear test to its confirmed peak costs, against a run to 2 mm.

Run: ``.venv/bin/python benchmarks/peak_stop_cost.py`` (a few minutes, one thread, the
cases one after the other in this process; not part of ``make bench``). ``--json PATH``;
``--markdown PATH`` prints the table of a written JSON.

The cases, each at the example's 1 MPa and k = 0.5: the paper's set-up
(examples/direct_shear.toml) stopped at 2 mm of shear (the fixed length of dfem 0.1) and
run to its confirmed peak (dfem.labtests.peak), Trigon blocks at Table 1's stiffness
(examples/direct_shear_trigon.toml) and the recommended set-up
(examples/direct_shear_recommended.toml) the same two ways. The ratios are to the first case's
loop time, measured in this one process, so the machine's load is shared by all.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from _report import cli, header, save  # noqa: E402

from dfem.labtests.run import run_scene  # noqa: E402
from dfem.scene import load_scene  # noqa: E402

OUT = ROOT / "benchmarks" / "results" / "peak_stop_cost.json"
CASES = [
    ("voronoi (paper's set-up), to 2 mm", "direct_shear.toml",
     ["test.max_shear_displacement=2e-3"]),
    ("voronoi (paper's set-up), to its peak", "direct_shear.toml", []),
    ("trigon, Table 1, to 2 mm", "direct_shear_trigon.toml",
     ["test.max_shear_displacement=2e-3"]),
    ("trigon, Table 1, to its peak", "direct_shear_trigon.toml", []),
    ("recommended, to 2 mm", "direct_shear_recommended.toml",
     ["test.max_shear_displacement=2e-3"]),
    ("recommended, to its peak", "direct_shear_recommended.toml", []),
]


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--json", default=str(OUT))
    a = ap.parse_args(argv)
    rows = []
    for label, scene, sets in CASES:
        sc = load_scene(ROOT / "examples" / scene,
                        [*sets, "output.vtu_every=0", "solver.threads=1"])
        res = run_scene(sc, None, progress=False, pictures=False)
        rows.append({"case": label, **{k: res[k] for k in (
            "blocks", "zones", "contacts", "cycles", "wall_time_s", "peak_shear_stress",
            "shear_displacement_at_peak", "peak_reached", "stop_reason")},
            "stopped_at": res.get("shear_displacement_at_confirmation")})
        print(label, rows[-1]["cycles"], f"{rows[-1]['wall_time_s']:.1f} s", flush=True)
    report = {**header(__file__, argv), "rows": rows}
    save(report, a.json, markdown(report))
    return report


def markdown(report: dict) -> str:
    rows = report["rows"]
    t0 = rows[0]["wall_time_s"]
    out = ["| case | blocks | zones | contacts | cycles | loop time [s] | x the first | us per "
           "cycle | peak [MPa] at [mm] | stop |",
           "|---|---:|---:|---:|---:|---:|---:|---:|---|---|"]
    for r in rows:
        out.append(
            f"| {r['case']} | {r['blocks']} | {r['zones']:,} | {r['contacts']:,} |"
            f" {r['cycles']:,} | {r['wall_time_s']:.1f} | {r['wall_time_s'] / t0:.2f} |"
            f" {1e6 * r['wall_time_s'] / r['cycles']:.0f} |"
            f" {r['peak_shear_stress'] * 1e-6:.3f} at {r['shear_displacement_at_peak'] * 1e3:.2f}"
            f" | {r['stop_reason']} |")
    return "\n".join(out)


if __name__ == "__main__":
    cli(main, markdown)
