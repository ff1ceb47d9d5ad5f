"""Two envelopes compared seed by seed: ``dfem compare A B``.

A Voronoi tessellation moves a specimen's peak by several per cent (docs/labtests.md, "How
many seeds"), so two scenes whose strengths differ by less than that can come out in the
wrong order on one seed. Run on the same seeds (``dfem envelope ... --seeds N`` numbers them
1..N, or from the scene's ``tessellation.seed``, the same way for both), two scenes share
their tessellations, and the difference of their peaks on one seed is free of most of the
seed scatter. For each normal stress present in both, :func:`compare` gives the seeds run
in both, each envelope's mean and standard deviation over them, the mean paired difference
A - B with its standard error (standard deviation of the differences / sqrt(seeds)) and on
how many seeds A's peak is the larger.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from dfem.errors import DfemInputError

COLUMNS = ("normal_stress", "seed", "peak_shear_stress")


def envelope_csv(path: str | Path, name: str) -> Path:
    """The ``envelope.csv`` of ``path`` (a ``dfem envelope`` output folder or the file)."""
    p = Path(path)
    if p.is_dir():
        p = p / "envelope.csv"
    if not p.is_file():
        raise DfemInputError(name, str(path), "a dfem envelope output folder (with its"
                             " envelope.csv) or an envelope.csv file")
    return p


def read_peaks(path: str | Path, name: str = "A") -> dict[tuple[float, int], float]:
    """(normal stress [Pa], seed) -> peak shear stress [Pa] of one envelope."""
    p = envelope_csv(path, name)
    with open(p, newline="") as fh:
        reader = csv.DictReader(fh)
        missing = [c for c in COLUMNS if c not in (reader.fieldnames or [])]
        if missing:
            raise DfemInputError(name, str(p), "an envelope.csv with the columns "
                                 + ", ".join(COLUMNS) + f" (missing: {', '.join(missing)})")
        out = {}
        for i, r in enumerate(reader, start=2):
            try:
                key = (float(r["normal_stress"]), int(r["seed"]))
                out[key] = float(r["peak_shear_stress"])
            except (TypeError, ValueError):
                raise DfemInputError(name, f"{p}, line {i}", "numbers in normal_stress,"
                                     " seed and peak_shear_stress") from None
    return out


def paired(va, vb) -> dict:
    """Paired statistics of two samples on the same seeds (``va[i]`` and ``vb[i]`` share
    seed i): the mean difference A - B, its standard error (standard deviation of the
    differences / sqrt(n); None for one pair) and on how many pairs A is the larger."""
    d = np.asarray(va, float) - np.asarray(vb, float)
    n = len(d)
    return {"difference_mean": float(d.mean()),
            "difference_standard_error": float(d.std(ddof=1) / math.sqrt(n)) if n > 1
            else None,
            "a_larger": int((d > 0).sum())}


def compare(a: str | Path, b: str | Path) -> dict:
    """Per normal stress, envelope ``a`` against ``b`` on the seeds run in both."""
    pa, pb = read_peaks(a, "A"), read_peaks(b, "B")
    shared = sorted(set(pa) & set(pb))
    if not shared:
        raise DfemInputError("B", str(b), "an envelope sharing at least one (normal stress,"
                             " seed) run with A; A has normal stresses "
                             + _stresses(pa) + ", B " + _stresses(pb))
    rows = []
    for sn in sorted({s for s, _ in shared}):
        seeds = [seed for s, seed in shared if s == sn]
        va = np.array([pa[sn, s] for s in seeds])
        vb = np.array([pb[sn, s] for s in seeds])
        n = len(seeds)
        rows.append({
            "normal_stress": sn, "seeds": seeds,
            "a_mean": float(va.mean()), "a_std": float(va.std(ddof=1)) if n > 1 else None,
            "b_mean": float(vb.mean()), "b_std": float(vb.std(ddof=1)) if n > 1 else None,
            **paired(va, vb),
        })
    return {"a": str(a), "b": str(b), "rows": rows}


def _stresses(peaks: dict) -> str:
    return ", ".join(f"{s * 1e-6:g}" for s in sorted({s for s, _ in peaks})) + " MPa"


def _mpa(x: float | None, fmt: str = ".3f") -> str:
    return "-" if x is None else format(x * 1e-6, fmt)


def table(result: dict) -> str:
    """The comparison as a markdown table [MPa]."""
    out = [f"A = {result['a']}, B = {result['b']}", "",
           "| normal stress [MPa] | seeds | A mean ± sd | B mean ± sd | A - B, paired mean "
           "| standard error | mean / standard error | seeds with A > B |",
           "|---:|---:|---|---|---:|---:|---:|---:|"]
    for r in result["rows"]:
        se = r["difference_standard_error"]
        ratio = "-" if not se else f"{r['difference_mean'] / se:+.1f}"
        out.append(f"| {r['normal_stress'] * 1e-6:.2f} | {len(r['seeds'])} | "
                   f"{_mpa(r['a_mean'])} ± {_mpa(r['a_std'])} | "
                   f"{_mpa(r['b_mean'])} ± {_mpa(r['b_std'])} | "
                   f"{_mpa(r['difference_mean'], '+.3f')} | {_mpa(se)} | {ratio} | "
                   f"{r['a_larger']} of {len(r['seeds'])} |")
    return "\n".join(out)
