"""Two ``dfem paper`` runs compared entry by entry (docs/labtests.md, "The paper's studies,
measured").

Run: ``.venv/bin/python benchmarks/paper_compare.py OLD/results.json NEW/results.json``
(``--within 0.006``: the relative change counted as unchanged; ``--top 5``: how many of the
largest changes to list). Every direct shear table entry (study, case, normal stress: the
mean over the run's seeds) of NEW is set against OLD's; prints the number of entries, how
many moved by at most ``--within``, the mean change, the largest changes, and for each run
how many of its rows peaked within the run, the calibrated cohesion and the checks.
"""

from __future__ import annotations

import argparse
import json
import statistics
from pathlib import Path


def entries(results: dict) -> dict:
    """(study, case label, normal stress [Pa]) -> the table's mean peak [Pa]."""
    out = {}
    for study, cases in results["studies"].items():
        if not isinstance(cases, list):  # the UCS calibration
            continue
        for case in cases:
            t = case["table"]
            for sn, peak in zip(t["normal_stress"], t["peak_mean"], strict=True):
                out[(study, case["label"], sn)] = peak
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("old")
    ap.add_argument("new")
    ap.add_argument("--within", type=float, default=0.006)
    ap.add_argument("--top", type=int, default=5)
    a = ap.parse_args(argv)
    old, new = (json.loads(Path(p).read_text()) for p in (a.old, a.new))
    eo, en = entries(old), entries(new)
    common = [k for k in en if k in eo]
    change = {k: en[k] / eo[k] - 1 for k in common}
    within = sum(abs(c) <= a.within for c in change.values())
    print(f"{len(common)} entries in both ({len(en)} in new, {len(eo)} in old); "
          f"{within} within {100 * a.within:g} %; mean change "
          f"{100 * statistics.fmean(change.values()):+.2f} %")
    for k in sorted(change, key=lambda k: -abs(change[k]))[: a.top]:
        study, label, sn = k
        print(f"  {study} {label} at {sn / 1e6:g} MPa: {eo[k] / 1e6:.3f} -> {en[k] / 1e6:.3f} "
              f"MPa ({100 * change[k]:+.2f} %)")
    for name, r in (("old", old), ("new", new)):
        runs = [row for cases in r["studies"].values() if isinstance(cases, list)
                for case in cases for row in case["rows"]]
        print(f"{name}: {sum(bool(row['peak_reached']) for row in runs)} of {len(runs)} "
              "direct shear rows peak within the run (`peak_reached`)")
        u = r["studies"].get("ucs")
        if u:
            print(f"{name} calibration: cohesion {u['value'] / 1e6:.4f} MPa, UCS "
                  f"{u['ucs'] / 1e6:.4f} MPa")
        print(f"{name} checks: {json.dumps(r.get('checks', {}))}")


if __name__ == "__main__":
    main()
