"""Two envelopes compared seed by seed (docs/labtests.md, "How many seeds").

Run: ``.venv/bin/python benchmarks/paired_envelopes.py A/envelope.csv B/envelope.csv``
(the ``envelope.csv`` of two ``dfem envelope ... --seeds N`` runs, or copies of them).

Two scenes run on the same seeds share their tessellations, so the difference of their
peaks on one seed is free of most of the seed scatter. For each normal stress present in
both files this prints the seeds run in both, each envelope's mean and standard deviation
over them, the mean paired difference A - B, its standard error (standard deviation of the
differences / sqrt(seeds)), their ratio, and on how many seeds A's peak is the larger.
"""

from __future__ import annotations

import csv
import math
import statistics
import sys
from pathlib import Path


def peaks(path: str | Path) -> dict[tuple[float, int], float]:
    """(normal stress [Pa], seed) -> peak shear stress [Pa] of one envelope.csv."""
    with open(path, newline="") as f:
        return {(float(r["normal_stress"]), int(r["seed"])): float(r["peak_shear_stress"])
                for r in csv.DictReader(f)}


def _sd(v: list[float]) -> float:
    return statistics.stdev(v) if len(v) > 1 else float("nan")


def table(a_path: str, b_path: str) -> str:
    a, b = peaks(a_path), peaks(b_path)
    shared = sorted(set(a) & set(b))
    if not shared:
        raise SystemExit("error: the two envelopes share no (normal stress, seed) run")
    out = [f"A = {a_path}, B = {b_path}", "",
           "| normal stress [MPa] | seeds | A mean ± sd [MPa] | B mean ± sd [MPa] | "
           "A - B, paired mean [MPa] | standard error [MPa] | mean / standard error | "
           "seeds with A > B |",
           "|---:|---:|---|---|---:|---:|---:|---:|"]
    for sn in sorted({s for s, _ in shared}):
        keys = [k for k in shared if k[0] == sn]
        va = [a[k] / 1e6 for k in keys]
        vb = [b[k] / 1e6 for k in keys]
        d = [x - y for x, y in zip(va, vb, strict=True)]
        se = _sd(d) / math.sqrt(len(d))
        out.append(f"| {sn / 1e6:.2f} | {len(keys)} | {statistics.mean(va):.3f} ± "
                   f"{_sd(va):.3f} | {statistics.mean(vb):.3f} ± {_sd(vb):.3f} | "
                   f"{statistics.mean(d):+.3f} | {se:.3f} | "
                   f"{statistics.mean(d) / se:+.1f} | {sum(x > 0 for x in d)} of {len(d)} |")
    return "\n".join(out)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        raise SystemExit("usage: python benchmarks/paired_envelopes.py A/envelope.csv "
                         "B/envelope.csv")
    print(table(sys.argv[1], sys.argv[2]))
