"""Speed against error of the direct shear and UCS templates.

For each case (direct shear at 0.3, 1.2 and 2.4 MPa with k = 0 and k = 0.5; the UCS) the
peak of the template's default settings and of a converged reference (finer zones and a
slower loading) are measured over several Voronoi seeds; for one direct shear case and the
UCS each knob is then moved away from its default, one at a time. The error of a setting
is |peak / reference peak - 1| per seed, averaged over the seeds (so seed scatter is not
mistaken for error); its cost is the loop time (wall_time_s, JIT excluded) and the cycles.

Runs are single-threaded, two side by side (both cores); results are cached in
benchmarks/results/speed_error.json (a rerun only runs what is missing; --fresh starts over)
and the tables are written to benchmarks/results/speed_error.md and the figure to
docs/figures/speed_error.png.

    python benchmarks/speed_error.py [--seeds 2] [--only defaults,knobs] [--fresh]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from dfem.errors import DfemInputError  # noqa: E402
from dfem.scene import load_scene  # noqa: E402
from dfem.studies.sweep import run_tasks, task  # noqa: E402

#: the cache's entry that records the ``--set`` keys its runs were made with
SETS_KEY = "_sets"
RESULTS = ROOT / "benchmarks" / "results" / "speed_error.json"
TABLES = ROOT / "benchmarks" / "results" / "speed_error.md"
FIGURE = ROOT / "docs" / "figures" / "speed_error.png"

#: the converged reference: zones 1.6 mm instead of 2.5 mm (2.4x the zones, 0.64x the step)
#: and half the default loading velocity; finer than this did not fit the time available
#: (docs/performance.md says what was and was not run)
REF_ZONE = 1.6e-3
#: The local damping is pinned at 0.8, the value every cached reference run was made with:
#: the direct shear example has had 0.6 and now has 0.4, and
#: a reference that took the example's damping would silently become another reference
#: (the "damping" checks below run the reference with other dampings on purpose).
REF_DAMPING = 0.8
#: The direct shear reference moves at a constant velocity: the example has scaled its
#: velocity with sqrt(normal stress), and a reference that took that
#: scaling would silently become another reference (0.0055 m/s at 0.3 MPa).
REF = {"ds": {"mesh.zone_size": REF_ZONE, "test.shear_velocity": 0.01,
              "test.shear_velocity_reference_stress": None,
              "solver.damping_coefficient": REF_DAMPING},
       # constant 0.005 m/s throughout: no approach stage in the reference
       "ucs": {"mesh.zone_size": REF_ZONE, "test.platen_velocity": 0.005,
               "test.approach_velocity": 0.005, "solver.damping_coefficient": REF_DAMPING}}

DS_CASES = {f"ds_k{k:g}_{sn / 1e6:g}MPa": (k, sn)
            for k in (0.0, 0.5) for sn in (0.3e6, 1.2e6, 2.4e6)}
#: the cases the knobs are swept on: the direct shear case farthest from the reference at
#: the defaults (jointed, low normal stress) and the UCS. The sweep on ds_k0.5_1.2MPa around
#: the earlier example (2.5 mm, 0.02 m/s) is in speed_error_2.5mm_0.02.json / .md
KNOB_CASES = ("ds_k0.5_0.3MPa", "ucs")

#: knob -> (scene key, settings other than the default); the default is the example scene's
KNOBS = {
    # (a setting equal to the case's default is skipped: 2.5 mm is the UCS default)
    "zone size [m]": ("mesh.zone_size", [4.0e-3, 2.5e-3, 1.6e-3]),
    "loading velocity (x default)": ("@velocity", [2.0, 0.5]),
    "damping coefficient": ("solver.damping_coefficient", [0.6, 0.9]),
    "time-step safety": ("solver.time_step_safety", [0.5, 0.95]),
    "mass scaling quantile": ("solver.mass_scaling_quantile", [0.9]),
    "mass scaling off": ("solver.mass_scaling", [False]),
    # the reduced model of the direct shear (Voronoi band 0.5 H around the shear plane, 4x
    # coarser zones outside it; benchmarks/band_model.py): "@band" = direct shear only
    "band model (outer zone x)": ("@band", [4.0]),
}
BAND = {"tessellation.band_width": 0.025, "tessellation.outer": "voronoi"}

#: candidate direct shear defaults (zone size [m], shear velocity [m/s]), run on every direct
#: shear case: the error of the default must hold at every normal stress and k, not only at
#: the case the knobs are swept on. (2.5 mm, 0.02 m/s) is the example scene of commit d1a3a55.
#: A third entry is a local damping coefficient (else the example's).
#: A fourth entry is test.shear_velocity_reference_stress [Pa]: the velocity then scales
#: with sqrt(normal stress / that stress) (the same inertial number at every normal stress),
#: or with a fifth entry, test.shear_velocity_exponent p, with (normal stress / it) ** p.
CANDIDATES = [(2.5e-3, 0.02), (2.5e-3, 0.04), (2.0e-3, 0.04), (2.0e-3, 0.03), (2.0e-3, 0.02),
              (2.0e-3, 0.04, 0.9), (2.0e-3, 0.04, None, 1.0e6), (1.6e-3, 0.04), (2.0e-3, 0.01),
              (2.0e-3, 0.04, 0.6), (2.0e-3, 0.04, 0.4), (2.0e-3, 0.04, None, 1.0e6, 0.75),
              # the scaled example with less local damping
              (2.0e-3, 0.04, 0.4, 1.0e6), (2.0e-3, 0.04, 0.5, 1.0e6),
              # the example (12) at half its velocity: the direct shear's rate error
              (2.0e-3, 0.02, 0.4, 1.0e6)]
CANDIDATE_KNOB = "default candidate"
#: candidate UCS zone sizes [m], run with the UCS example's loading (its approach stage and
#: platen velocity) on every UCS seed by ``--only candidates --cases ucs``
UCS_CANDIDATES = [2.0e-3]


def ucs_candidate_label(zone: float) -> str:
    return f"zone {zone * 1e3:g} mm"

#: the reference run again with another time step (``--only refcheck``): how far the
#: reference itself moves under a perturbation that should not matter, the floor of any
#: per-seed comparison against it
REF_CHECK_KNOB = "reference check"
#: the direct shear example as it is now
_DS_EX = load_scene(ROOT / "examples" / "direct_shear.toml")
#: The damping of the "damping" and "slow_damping" checks, pinned: 0.6 was the direct shear
#: example's before 0.4, and every cached run of those checks was made with it
#: (the example now has 0.4; a label taken from it would silently name
#: another run). The slow one is the converged reference at 0.3 MPa.
SLOW_REF_DAMPING = 0.6
#: name -> (label, overrides on the reference, cases it runs on). "timestep" is a change
#: that should not move a converged answer; "damping" is the reference with the damping of
#: the example before 0.4, to tell how much of the default's bias is the damping's
#: and how much the reference's.
REF_CHECKS = {
    "timestep": ("time-step safety 0.7", {"solver.time_step_safety": 0.7}, ("ds", "ucs")),
    "damping": (f"damping {SLOW_REF_DAMPING:g}",
                {"solver.damping_coefficient": SLOW_REF_DAMPING}, ("ds",)),
    # half the reference's loading velocity, with the reference's damping and with 0.6:
    # is a slower reference settled in the damping?
    "slow": (f"0.005 m/s, damping {REF_DAMPING:g}", {"test.shear_velocity": 0.005}, ("ds",)),
    "slow_damping": (f"0.005 m/s, damping {SLOW_REF_DAMPING:g}",
                     {"test.shear_velocity": 0.005,
                      "solver.damping_coefficient": SLOW_REF_DAMPING},
                     ("ds",)),
    # is the slow reference settled in the damping down to 0.4 too?
    "slow_damping04": ("0.005 m/s, damping 0.4",
                       {"test.shear_velocity": 0.005, "solver.damping_coefficient": 0.4},
                       ("ds",)),
}
#: (check, check it is compared against) rendered in the reference table as well
REF_CHECK_PAIRS = [("slow_damping", "slow"), ("slow_damping04", "slow_damping")]


def candidate_label(zone: float, velocity: float, damping: float | None = None,
                    ref_stress: float | None = None, exponent: float | None = None) -> str:
    d = "" if damping is None else f", damping {damping:g}"
    r = "" if ref_stress is None else (
        f" x sqrt(sn / {ref_stress / 1e6:g} MPa)" if exponent is None else
        f" x (sn / {ref_stress / 1e6:g} MPa)^{exponent:g}")
    return f"zone {zone * 1e3:g} mm, {velocity:g} m/s{r}{d}"


def candidate_sets(zone: float, velocity: float, damping: float | None = None,
                   ref_stress: float | None = None, exponent: float | None = None) -> dict:
    # the reference stress always set (None = a constant velocity): the example scales its
    # velocity, and a candidate labelled "0.04 m/s" must not inherit that
    over = {"mesh.zone_size": zone, "test.shear_velocity": velocity,
            "test.shear_velocity_reference_stress": ref_stress}
    if damping is not None:
        over["solver.damping_coefficient"] = damping
    if exponent is not None:
        over["test.shear_velocity_exponent"] = exponent
    return over


#: ``--set KEY=VALUE`` scene keys applied to every direct shear run, default and
#: reference alike (e.g. ``test.max_shear_displacement=2e-3``: every run read at 2 mm, where
#: a Voronoi run taken to its confirmed peak goes on climbing)
DS_SETS: list[str] = []


def base_scene(case: str):
    if case == "ucs":
        return load_scene(ROOT / "examples" / "ucs.toml", ["output.vtu_every=0"])
    k, sn = DS_CASES[case]
    return load_scene(ROOT / "examples" / "direct_shear.toml", [
        "output.vtu_every=0", f"joints.0.persistence={k}", f"test.normal_stress={sn}",
        *DS_SETS])


def peak_key(case: str) -> str:
    return "ucs" if case == "ucs" else "peak_shear_stress"


def velocity_key(case: str) -> str:
    return "test.platen_velocity" if case == "ucs" else "test.shear_velocity"


def plan(seeds: int, only: set[str], cases: set[str] | None = None,
         ucs_seeds: int | None = None,
         candidates: list | None = None,
         knob_cases=KNOB_CASES, first_seed: int = 1,
         refchecks=("timestep",), reference: bool = True) -> list[tuple[str, str, str, dict, int]]:
    """(case, knob, label, overrides, seed) of every run, seeds ``first_seed`` to ``seeds``;
    the knobs are swept on ``knob_cases`` (full case names); ``refchecks`` names the
    entries of REF_CHECKS run with ``refcheck``; ``reference=False`` leaves out the
    0.01 m/s reference runs (when a slower reference check is the one compared against)."""
    runs = []
    for case in [*DS_CASES, "ucs"]:
        if cases and not any(case.startswith(c) for c in cases):
            continue
        ref = REF["ucs" if case == "ucs" else "ds"]
        last = (ucs_seeds or seeds) if case == "ucs" else seeds
        for s in range(first_seed, last + 1):
            if "defaults" in only or case in knob_cases:
                runs.append((case, "default", "default", {}, s))
                runs.append((case, "reference", "reference", ref, s))
            if "candidates" in only and case == "ucs":
                runs.append((case, "reference", "reference", ref, s))
                for zone in UCS_CANDIDATES:
                    runs.append((case, CANDIDATE_KNOB, ucs_candidate_label(zone),
                                 {"mesh.zone_size": zone}, s))
            if "candidates" in only and case != "ucs":
                runs.append((case, "reference", "reference", ref, s))
                for cand in CANDIDATES if candidates is None else candidates:
                    runs.append((case, CANDIDATE_KNOB, candidate_label(*cand),
                                 candidate_sets(*cand), s))
            if "refcheck" in only:
                for name in refchecks:
                    label, over, kinds = REF_CHECKS[name]
                    if ("ucs" if case == "ucs" else "ds") in kinds:
                        runs.append((case, REF_CHECK_KNOB, label, {**ref, **over}, s))
            if "knobs" in only and case in knob_cases:
                for knob, (key, values) in KNOBS.items():
                    for v in values:
                        if key == "@velocity":
                            vk = velocity_key(case)
                            over = {vk: v * getattr(base_scene(case).test, vk.split(".")[1])}
                        elif key == "@band":
                            if case == "ucs":
                                continue
                            over = {**BAND,
                                    "mesh.outer_zone_size": v * base_scene(case).mesh.zone_size}
                        elif key == "mesh.zone_size" and v == base_scene(case).mesh.zone_size:
                            continue
                        else:
                            over = {key: v}
                        runs.append((case, knob, f"{v}", over, s))
    if not reference:
        runs = [r for r in runs if r[1] != "reference"]
    seen, out = set(), []
    for r in runs:
        k = run_key(r[0], r[1], r[2], r[4])
        if k not in seen:
            seen.add(k)
            out.append(r)
    return out


def run_key(case, knob, label, seed) -> str:
    return f"{case}|{knob}|{label}|{seed}"


def cost_guess(over: dict) -> float:
    z = over.get("mesh.zone_size", 2.5e-3)
    v = over.get("test.shear_velocity", over.get("test.platen_velocity", 0.02))
    return 1.0 / (z**3 * v)  # (the stress-scaled velocity is ignored: a sort key only)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--only", default="defaults,knobs",
                    help="comma list of defaults, knobs, candidates, refcheck")
    ap.add_argument("--first-seed", type=int, default=1,
                    help="run seeds from this one to --seeds (the tables use all cached)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--fresh", action="store_true")
    ap.add_argument("--cases", default="ds,ucs", help="case name prefixes to run")
    ap.add_argument("--ucs-seeds", type=int, default=None, help="seeds of the UCS case")
    ap.add_argument("--candidates", default=None,
                    help="indices into CANDIDATES to run (default all), e.g. 2,3")
    ap.add_argument("--cache", default=str(RESULTS), help="results JSON (read and written)")
    ap.add_argument("--tables", default=str(TABLES), help="markdown tables written")
    ap.add_argument("--figure", default=str(FIGURE), help="figure written")
    ap.add_argument("--knob-cases", default=",".join(KNOB_CASES),
                    help="cases whose knobs are swept and whose knob tables are written")
    ap.add_argument("--tables-only", action="store_true", help="rewrite tables from the cache")
    ap.add_argument("--refchecks", default="timestep",
                    help=f"comma list of reference checks run by --only refcheck, of "
                         f"{', '.join(REF_CHECKS)}")
    ap.add_argument("--knob-reference", default=None, choices=sorted(REF_CHECKS),
                    help="render the knob tables against this reference check instead of"
                         " the 0.01 m/s reference (REF)")
    ap.add_argument("--no-reference", action="store_true",
                    help="do not run the 0.01 m/s reference (REF) where it is not cached")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a scene key of every direct shear run (default and reference); "
                         "the cache records them and refuses to mix runs of other keys")
    a = ap.parse_args(argv)
    results, tables_md = Path(a.cache), Path(a.tables)
    cache = {} if a.fresh or not results.exists() else json.loads(results.read_text())
    DS_SETS[:] = a.set
    try:  # a bad --set is a clear error naming the key, before any run
        base_scene(next(iter(DS_CASES)))
    except DfemInputError as e:
        ap.error(f"--set: {e}")
    if cache.get(SETS_KEY, []) != a.set and not a.tables_only and len(cache) > 0:
        ap.error(f"--set {a.set} differs from the cache's {cache.get(SETS_KEY, [])} "
                 f"({results}): use another --cache")
    if not a.tables_only:
        cache[SETS_KEY] = a.set
    cands = None if a.candidates is None else \
        [CANDIDATES[int(i)] for i in a.candidates.split(",")]
    kcases = tuple(a.knob_cases.split(","))
    checks = tuple(a.refchecks.split(","))
    for name in checks:
        if name not in REF_CHECKS:
            ap.error(f"--refchecks: {name!r} is not one of {', '.join(REF_CHECKS)}")
    runs = plan(a.seeds, set(a.only.split(",")), set(a.cases.split(",")), a.ucs_seeds, cands,
                kcases, a.first_seed, checks, not a.no_reference)
    todo = [r for r in runs if run_key(r[0], r[1], r[2], r[4]) not in cache]
    todo.sort(key=lambda r: -cost_guess(r[3]))
    if todo and not a.tables_only:
        print(f"{len(todo)} runs to do ({len(runs) - len(todo)} cached)", flush=True)
        # in batches of 2 x workers so that the cache grows as runs finish
        step = 2 * a.workers
        for i in range(0, len(todo), step):
            batch = todo[i:i + step]
            tasks = [task(base_scene(c), {**over, "tessellation.seed": s}, None)
                     for c, _, _, over, s in batch]
            for (c, knob, label, _, s), r in zip(batch, run_tasks(tasks, workers=a.workers,
                                                                     progress=False,
                                                                     keep_going=True),
                                                    strict=True):
                if "error" in r:
                    print(f"  {c} {knob} {label} seed {s}: {r['error']}", flush=True)
                    cache[run_key(c, knob, label, s)] = {"error": r["error"]}
                    continue
                cache[run_key(c, knob, label, s)] = {
                    "peak": r[peak_key(c)], "wall_time_s": r["wall_time_s"],
                    "process_cpu_s": r.get("process_cpu_s"),
                    "cycles": r["cycles"], "zones": r["zones"],
                    "peak_reached": r.get("peak_reached"), "time_step": r["time_step"],
                    # the velocity the run loaded at: the `default` keys hold the example
                    # as it was when they ran (constant 0.04 m/s before the scaling)
                    "loading_velocity": r.get("loading_velocity")}
            results.write_text(json.dumps(cache, indent=1) + "\n")
            print(f"  {min(i + step, len(todo))}/{len(todo)} done", flush=True)
    tables_md.write_text(tables(cache, a.seeds, kcases, a.knob_reference))
    figure(cache, a.seeds, Path(a.figure), kcases)
    print(tables_md.read_text())
    return 0


def _stats(cache, case, knob, label, seeds, only=None, ref=("reference", "reference")):
    """mean |error| over the seeds that have both this run and the reference (of those in
    ``only``, if given), mean time; ``ref`` = (knob, label) of the run compared against."""
    errs, times, cyc, peaks, cpus, ids = [], [], [], [], [], []
    for s in range(1, seeds + 1) if only is None else only:
        r = cache.get(run_key(case, knob, label, s))
        rr = cache.get(run_key(case, *ref, s))
        if r is None or rr is None or "error" in r or "error" in rr:
            continue
        errs.append(r["peak"] / rr["peak"] - 1.0)
        times.append(r["wall_time_s"])
        cpus.append(r.get("process_cpu_s") or float("nan"))
        cyc.append(r["cycles"])
        peaks.append(r["peak"])
        ids.append(s)
    if not errs:
        return None
    n = len(errs)
    bias = sum(errs) / n
    # standard error of the bias (the seeds' scatter over sqrt(n)); undefined for one seed
    se = (sum((e - bias) ** 2 for e in errs) / (n - 1) / n) ** 0.5 if n > 1 else float("nan")
    # error: mean of |per-seed error|; bias: mean of the signed per-seed errors (what is
    # left when the run-to-run crack-path scatter of a brittle specimen averages out)
    return {"error": sum(map(abs, errs)) / n, "max_error": max(map(abs, errs)),
            "bias": bias, "bias_se": se, "per_seed": errs, "time": sum(times) / n,
            "cpu": sum(cpus) / n, "cycles": sum(cyc) / n, "peak": sum(peaks) / n, "seeds": n,
            "seed_ids": ids}


def _error_cells(st) -> str:
    """The "error mean (max) | bias (standard error) | per seed" cells of a _stats result."""
    per = ", ".join(f"{100 * e:+.2f}" for e in st["per_seed"])
    return (f"{100 * st['error']:.2f} % ({100 * st['max_error']:.2f} %) | "
            f"{100 * st['bias']:+.2f} % ({100 * st['bias_se']:.2f}) | {per}")


def _against_cells(c, r) -> str:
    """The cells of a setting's ``_stats`` ``c`` against its reference's ``r``: peaks,
    error, bias and per-seed cells, CPU seconds, the speed-up and the seeds."""
    return (f"{c['peak'] * 1e-6:.3f} | {r['peak'] * 1e-6:.3f} | {_error_cells(c)} | "
            f"{c['cpu']:.1f} | {r['cpu']:.1f} | {r['cpu'] / c['cpu']:.1f}x | "
            f"{_seed_text(c['seed_ids'])}")


def _seed_text(ids) -> str:
    """``[5, 6, 7, 8]`` -> ``"4 (5-8)"``; ``[1, ..., n]`` -> ``"n"``."""
    if ids == list(range(1, len(ids) + 1)):
        return f"{len(ids)}"
    if ids == list(range(ids[0], ids[-1] + 1)):
        return f"{len(ids)} ({ids[0]}-{ids[-1]})"
    return f"{len(ids)} ({', '.join(map(str, ids))})"


def _knob_seeds(cache, case, seeds) -> int:
    """Seeds 1..n of the case's knob runs (at most ``seeds``): the default row of a knob
    table is averaged over the same seeds as the knobs, which may be fewer."""
    ks = [int(k.split("|")[3]) for k in cache
          if k.startswith(case + "|") and k.split("|")[1] in KNOBS]
    return min(seeds, max(ks)) if ks else seeds


def tables(cache, seeds, knob_cases=KNOB_CASES, knob_ref: str | None = None) -> str:
    """The markdown tables of the cache. ``knob_ref`` (a name of REF_CHECKS): the knob
    tables' errors against that reference check run as the reference, instead of REF."""
    out = ["# Speed against error (benchmarks/speed_error.py)", "",
           "Error = |peak / reference peak - 1| per Voronoi seed, mean (max) over the seeds; "
           "bias = the mean of the signed per-seed errors; "
           "time = loop time per run (`wall_time_s`, two runs side by side on the 2 cores, "
           "other work on the machine too); CPU = the run's process CPU seconds (set-up, "
           "loop and outputs; what the run costs whatever else shares the cores); the "
           "speed-up is the ratio of CPU seconds.", "",
           "## Template defaults against the converged reference", "",
           "| case | default peak [MPa] | reference peak [MPa] | error mean (max) | "
           "bias (standard error) | "
           "default time / CPU [s] | reference time / CPU [s] | speed-up (CPU) | seeds |",
           "|---|---|---|---|---|---|---|---|---|"]
    for case in [*DS_CASES, "ucs"]:
        d = _stats(cache, case, "default", "default", seeds)
        r = _stats(cache, case, "reference", "reference", seeds)
        if d is None or r is None:
            continue
        out.append(f"| {case} | {d['peak'] * 1e-6:.3f} | {r['peak'] * 1e-6:.3f} | "
                   f"{100 * d['error']:.2f} % ({100 * d['max_error']:.2f} %) | "
                   f"{100 * d['bias']:+.2f} % ({100 * d['bias_se']:.2f}) | "
                   f"{d['time']:.1f} / {d['cpu']:.1f} | {r['time']:.1f} / {r['cpu']:.1f} | "
                   f"{r['cpu'] / d['cpu']:.1f}x | {d['seeds']} |")
    cand = []
    for label, case in [*((candidate_label(*cnd), case) for cnd in CANDIDATES
                          for case in DS_CASES),
                        *((ucs_candidate_label(zone), "ucs") for zone in UCS_CANDIDATES)]:
        c = _stats(cache, case, CANDIDATE_KNOB, label, seeds)
        r = None if c is None else \
            _stats(cache, case, "reference", "reference", seeds, c["seed_ids"])
        if c is None or r is None:
            continue
        cand.append(f"| {label} | {case} | {_against_cells(c, r)} |")
    if cand:
        out += ["", "## Candidate direct shear defaults on every case", "",
                "Zone size and shear velocity together, on every direct shear case (the "
                "reference as above: 1.6 mm zones, 0.01 m/s); the `ucs` rows are UCS zone "
                "sizes with the UCS example's loading (its reference: 1.6 mm zones, "
                "0.005 m/s).", "",
                "| candidate | case | peak [MPa] | reference peak [MPa] | error mean (max) | "
                "bias (standard error) | per seed [%] | CPU [s] | reference CPU [s] | "
                "speed-up (CPU) | seeds |",
                "|---|---|---|---|---|---|---|---|---|---|---|", *cand]
    chk, vs = [], []
    # the example as it is now, against every reference check (the checks run on the
    # reference, so this is the example against a reference made another way)
    example = candidate_label(_DS_EX.mesh.zone_size, _DS_EX.test.shear_velocity,
                              _DS_EX.solver.damping_coefficient,
                              _DS_EX.test.shear_velocity_reference_stress,
                              _DS_EX.test.shear_velocity_exponent)
    for label, _, _ in REF_CHECKS.values():
        for case in [*DS_CASES, "ucs"]:
            c = _stats(cache, case, REF_CHECK_KNOB, label, seeds)
            if c is not None:
                chk.append(f"| {case} | {label} | {_error_cells(c)} | {c['cpu']:.1f} | "
                           f"{_seed_text(c['seed_ids'])} |")
            d = _stats(cache, case, CANDIDATE_KNOB, example, seeds, ref=(REF_CHECK_KNOB, label))
            if d is not None:
                vs.append(f"| {case} | {label} | {_error_cells(d)} | "
                          f"{_seed_text(d['seed_ids'])} |")
    for name, base in REF_CHECK_PAIRS:
        for case in DS_CASES:
            c = _stats(cache, case, REF_CHECK_KNOB, REF_CHECKS[name][0], seeds,
                       ref=(REF_CHECK_KNOB, REF_CHECKS[base][0]))
            if c is not None:
                chk.append(f"| {case} | {REF_CHECKS[name][0]} against "
                           f"{REF_CHECKS[base][0]} | {_error_cells(c)} | {c['cpu']:.1f} | "
                           f"{_seed_text(c['seed_ids'])} |")
    if chk:
        out += ["", "## The reference against itself", "",
                "The reference run repeated with one setting changed (`--only refcheck "
                "--refchecks NAMES`), against the reference: a time step that should not "
                "move a converged answer (the floor of any per-seed error), and other "
                "dampings (0.6, the direct shear example's before 0.4; 0.4, its own).", "",
                "| case | repeat | difference mean (max) | bias (standard error) | "
                "per seed [%] | CPU [s] | seeds |",
                "|---|---|---|---|---|---|---|", *chk]
    # the defaults and every candidate against every reference check run as the reference
    # (a slower reference than REF, when REF itself moves with the rate), with the speed-up
    # against that check's CPU
    agc = []
    runs = [("default", "default", "default")] + [
        (candidate_label(*cnd), CANDIDATE_KNOB, candidate_label(*cnd)) for cnd in CANDIDATES]
    for label, _, _ in REF_CHECKS.values():
        for case in DS_CASES:
            for name, knob, lab in runs:
                d = _stats(cache, case, knob, lab, seeds, ref=(REF_CHECK_KNOB, label))
                if d is None:
                    continue
                r = _stats(cache, case, REF_CHECK_KNOB, label, seeds, d["seed_ids"],
                           ref=(REF_CHECK_KNOB, label))
                agc.append(f"| {case} | {name} | {label} | {_against_cells(d, r)} |")
    if agc:
        out += ["", "## Defaults and candidates against the reference checks", "",
                "Each reference check run as the reference (the same seed's peak); the "
                "speed-up is that check's CPU over the setting's.", "",
                "| case | setting | reference | peak [MPa] | reference peak [MPa] | "
                "error mean (max) | bias (standard error) | per seed [%] | CPU [s] | "
                "reference CPU [s] | speed-up (CPU) | seeds |",
                "|---|---|---|---|---|---|---|---|---|---|---|---|", *agc]
    if vs:
        out += ["", "## The example against the reference checks", "",
                f"The direct shear example as it is now ({example}) against each "
                "reference check run as the reference.", "",
                "| case | reference check | error mean (max) | bias (standard error) | "
                "per seed [%] | seeds |",
                "|---|---|---|---|---|---|", *vs]
    kref = ("reference", "reference") if knob_ref is None else \
        (REF_CHECK_KNOB, REF_CHECKS[knob_ref][0])
    for case in knob_cases:
        out += ["", f"## Knobs, one at a time: {case}", "",
                *([] if knob_ref is None else
                  [f"Errors against the reference check {REF_CHECKS[knob_ref][0]!r} "
                   "(the same seed's peak).", ""]),
                "| knob | setting | peak [MPa] | error mean (max) | time / CPU [s] | cycles |",
                "|---|---|---|---|---|---|"]
        d = _stats(cache, case, "default", "default", _knob_seeds(cache, case, seeds),
                   ref=kref)
        if d:
            out.append(f"| (template default) | - | {d['peak'] * 1e-6:.3f} | "
                       f"{100 * d['error']:.2f} % ({100 * d['max_error']:.2f} %) | "
                       f"{d['time']:.1f} / {d['cpu']:.1f} | {d['cycles']:.0f} |")
        for knob, (_, values) in KNOBS.items():
            for v in values:
                st = _stats(cache, case, knob, f"{v}", seeds, ref=kref)
                if st:
                    out.append(f"| {knob} | {v} | {st['peak'] * 1e-6:.3f} | "
                               f"{100 * st['error']:.2f} % ({100 * st['max_error']:.2f} %) | "
                               f"{st['time']:.1f} / {st['cpu']:.1f} | {st['cycles']:.0f} |")
                elif any("error" in cache.get(run_key(case, knob, f"{v}", s), {})
                         for s in range(1, seeds + 1)):
                    out.append(f"| {knob} | {v} | unstable (the run stopped with an "
                               f"instability error) | | | |")
    return "\n".join(out) + "\n"


def figure(cache, seeds, path: Path = FIGURE, knob_cases=KNOB_CASES) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ncol = min(4, len(knob_cases))
    nrow = -(-len(knob_cases) // ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(11 if ncol <= 2 else 4.2 * ncol, 4.5 * nrow),
                             dpi=130 if ncol <= 2 else 100, squeeze=False)
    for ax in axes.ravel()[len(knob_cases):]:
        ax.set_visible(False)
    for ax, case in zip(axes.ravel(), knob_cases, strict=False):
        d = _stats(cache, case, "default", "default", _knob_seeds(cache, case, seeds))
        if d:
            ax.plot(d["cpu"], max(100 * d["error"], 1e-3), "k*", ms=14, label="default")
        for knob, (_, values) in KNOBS.items():
            pts = [(s["cpu"], max(100 * s["error"], 1e-3), v) for v in values
                   if (s := _stats(cache, case, knob, f"{v}", seeds))]
            if pts:
                ax.plot([p[0] for p in pts], [p[1] for p in pts], "o", label=knob)
                for t, e, v in pts:
                    ax.annotate(f"{v}", (t, e), fontsize=7, xytext=(3, 3),
                                textcoords="offset points")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("CPU time per run [s]")
        ax.set_ylabel("peak error vs reference [%]")
        ax.set_title(case)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)


if __name__ == "__main__":
    raise SystemExit(main())
