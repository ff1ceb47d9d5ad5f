"""``dfem paper -o DIR``: every study of the seed paper, with Table 1's properties.

Studies (the paper's sections and figures):

1. ``ucs``: calibration of the flaw cohesion to the plaster's UCS of 4.1 MPa (section 5,
   Figs. 7-8; the paper found 1.2 MPa).
2. ``open_joints`` and ``closed_joints``: direct shear envelopes of the jointed plaster
   (Figs. 10-11). The paper does not give the joint layout; dfem uses k = 0.5 with one rock
   bridge along the shear plane, apertures 0.1 mm (open, Table 1) and 0 (closed), joint
   friction 30 degrees, c = T = 0.
3. ``persistence``: k = 0, 0.25, 0.5, 0.7 and 1.0 (section 6, Figs. 13-14), flaws and
   joints at 30 degrees, flaw tensile strength 1.0 MPa, joints c = T = 0.
4. ``tensile_strength``: intact specimens (k = 0) with flaw tensile strength 0.5 and
   1.0 MPa at 30 degrees (section 7, Fig. 15).
5. ``block_size``: intact specimens with 5, 7, 9 and 11 mm blocks (Fig. 16). The paper
   varies the flaw stiffness "according to Equation 7"; dfem reads that as Eq. (7)'s
   proportionality kn ~ 1 / dZ_min with the zones scaled with the blocks (zone size / L as in
   the example scene),
   anchored at Table 1's 40 / 20 GPa/m for the 7 mm blocks: kn = 40 GPa/m x 7 mm / L. The
   absolute Eq. (7) value ((K + 4G/3) / dZ_min, about 6e12 Pa/m here, 150 x Table 1) would
   make the 7 mm case another material than the rest of the paper's studies; measured with
   it the envelopes were 3-13 MPa and 25-62 % apart.

What the paper leaves open and dfem chooses (written into the report): Poisson's ratio 0.2,
density 1200 kg/m^3, direct shear specimen 100 mm x 50 mm, UCS specimen 50 mm x 100 mm,
the example scenes' zone sizes and loading velocities, the box and platen set-up of the
templates.

Writes ``report.md`` (one figure and one table per study, beside the paper's statement of
what it found, and dfem's own checks with numbers), the figures, ``results.json`` and one
folder per run. ``quick=True`` shrinks every study (coarse blocks, two normal stresses,
short shear) so the suite can run the whole pipeline in about a minute.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np

import dfem
from dfem.errors import DfemInputError
from dfem.labtests.direct_shear import max_shear_displacement
from dfem.scene import scene_from_dict
from dfem.studies.calibrate import calibrate
from dfem.studies.envelope import check_seeds, envelope_finish, envelope_tasks
from dfem.studies.paper_figures import strength
from dfem.studies.paper_report import report, write_outputs  # noqa: F401 (report: paper.report)
from dfem.studies.paper_scenes import (  # noqa: F401 (PAPER: paper.PAPER, as before)
    DS_STUDIES,
    FULL_STRESSES,
    PAPER,
    QUICK_STRESSES,
    SERIES_30,
    _base,
    _ds,
    _ucs_scene,
    settings,
    ucs_sets,
)


def run_paper(
    outdir: str | Path,
    *,
    quick: bool = False,
    workers: int | None = None,
    progress: bool | None = None,
    only: list[str] | None = None,
    normal_loading: str = "platen",
    seeds: int = 1,
    reuse: bool = False,
    sets: list[str] | None = None,
    against: str | Path | None = None,
    names: tuple[str, str] = ("this run", "against"),
    cache=None,
) -> dict:
    """Run the studies into ``outdir``; ``normal_loading`` is the direct shear studies'
    ``test.normal_loading``: "platen" (the default, the template's servo platen),
    "tilting_platen" (the same platen free to rotate) or "traction" (a stress boundary
    on the specimen's top, as UDEC's BOUNDARY STRESS applies one; the paper does not say
    how its Fig. 12 model applies the normal stress). They are compared in
    docs/labtests.md, "The paper's studies, measured". Any other value is the scene's
    input error on ``test.normal_loading``.

    ``seeds``: every direct shear point runs on that many tessellations (the
    example's seed and the next ones); tables, figures and checks use the mean over them
    (with the standard deviation), and the persistence check also says whether each
    tessellation on its own is ordered. The UCS calibration stays on the example's seed.

    ``reuse``: direct shear runs already finished in ``outdir`` with the same scene and dfem
    version are read back, not run again (the report counts them); the UCS calibration
    always runs.

    ``sets`` (``KEY=VALUE``, as ``dfem run --set``): a set-up applied to every scene of the
    studies after the study's own settings, e.g. ``test.shear_box="rising"`` or
    ``tessellation.kind="trigon"``; keys under ``test.`` go to the direct shear scenes
    only, the others to the UCS calibration as well (the same synthetic rock).

    ``against``: the folder of another finished ``dfem paper`` run (its results.json);
    every figure draws its entries beside this run's (dashed, same colour per case), named
    ``names`` = (this run's, the other's) in the legends.

    ``cache`` (a :class:`dfem.studies.runcache.RunCache`): every run it holds is read
    back, every run made is filed in it. With a cache, ``only`` reruns the named studies
    (their runs are made again and refiled) and takes the others from the cache (running
    what it lacks), so the report stays complete; without one, ``only`` runs and reports
    the named studies alone."""
    check_seeds(seeds)
    _check_only(only)
    other = _against(against, names)
    user = list(sets or [])
    user_ucs = ucs_sets(user)
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    base = _base(quick)
    stresses = QUICK_STRESSES if quick else FULL_STRESSES
    results: dict = {"quick": quick,
                     "settings": {**settings(user), "normal_loading": normal_loading,
                                  "seeds": seeds, "sets": user},
                     "studies": {}}
    t_all = time.perf_counter()

    def want(name):
        return only is None or name in only or cache is not None

    cache_for = _cache_for(cache, only)

    pending: list = []  # (study, label, scene, folder, tasks), run together below

    def env(name, sets, label):
        sc = _ds(base + [f'test.normal_loading="{normal_loading}"'] + sets + user)
        sub = out / name / label
        entry = {"label": label, "strength": strength(sc)}
        tasks = envelope_tasks(sc, stresses, sub, seeds=seeds, reuse=reuse)
        if cache is not None:
            for t in tasks:
                t["cache"] = cache_for(name).spec()
        pending.append((entry, sc, sub, tasks))
        return entry

    results["studies"].update(_studies(env, want, quick))

    def run_ucs():
        return _calibrate_ucs(base, user_ucs, quick, out, progress, cache_for("ucs"))

    cal = _run_all(pending, workers, progress, run_ucs if want("ucs") else None)
    if cal is not None:
        results["studies"] = {"ucs": cal, **results["studies"]}
    results["run_cache"] = None if cache is None else str(cache.root)
    results["only"] = only
    return _finish(results, out, t_all, other, against, names)


def _studies(env, want, quick: bool) -> dict:
    """The direct shear studies asked for: name -> list of entries, each made by
    ``env(name, sets, label)`` (which queues the entry's envelope runs)."""
    studies: dict = {}
    for name, aperture in (("open_joints", 1e-4), ("closed_joints", 0.0)):
        if want(name):
            studies[name] = [
                env(name, [f"joints.0.aperture={aperture}"], f"k0.5_aperture{aperture:g}")
            ]
    if want("persistence"):
        studies["persistence"] = [
            env("persistence", SERIES_30 + [f"joints.0.persistence={k}"], f"k{k:g}")
            for k in ((0.0, 0.5, 1.0) if quick else (0.0, 0.25, 0.5, 0.7, 1.0))
        ]
    if want("tensile_strength"):
        studies["tensile_strength"] = [
            env(
                "tensile_strength",
                SERIES_30 + ["joints.0.persistence=0.0", f"materials.flaw.tensile_strength={T}"],
                f"T{T / 1e6:g}MPa",
            )
            for T in (0.5e6, 1.0e6)
        ]
    if want("block_size"):
        sizes = (0.010, 0.014) if quick else (0.005, 0.007, 0.009, 0.011)
        # the zones scale with the blocks: the example's zone size / edge length
        ex = _ds([])
        zone_per_edge = ex.mesh.zone_size / ex.tessellation.edge_length
        studies["block_size"] = [
            env("block_size", _block_size_sets(L, zone_per_edge, quick), f"L{L * 1e3:g}mm")
            for L in sizes
        ]
    return studies


def _check_only(only) -> None:
    """``--only``: names out of the paper's studies (an input error naming it otherwise)."""
    if only is not None:
        bad = sorted(set(only) - {"ucs", *DS_STUDIES})
        if bad:
            raise DfemInputError("--only", ",".join(only),
                                 "comma-separated studies out of ucs, " + ", ".join(DS_STUDIES))


def _cache_for(cache, only):
    """study name -> the run cache its runs use: None without a cache; the studies named by
    ``--only`` are made again (a refreshing cache: never read, still filed)."""
    def cache_for(name):
        if cache is None:
            return None
        return cache.refreshing() if only is not None and name in only else cache
    return cache_for


def _calibrate_ucs(base: list[str], user_ucs: list[str], quick: bool, out: Path,
                   progress, cache=None) -> dict:
    """The UCS calibration of the flaw cohesion (section 5): 4.1 MPa."""
    sc = _ucs_scene(
        base
        + (
            [
                "tessellation.edge_length=0.009",
                "mesh.zone_size=0.0045",
                "test.platen_velocity=0.2",
            ]
            if quick
            else []
        )
        + user_ucs
    )
    t0 = time.perf_counter()
    try:
        cal = calibrate(
            sc,
            4.1e6,
            out / "ucs",
            workers=1,  # beside the direct shear pool (run_paper runs both at once)
            progress=progress,
            max_runs=4 if quick else 10,
            cache=cache,
        )
    except DfemInputError as exc:  # the target is outside what the cohesion can reach
        cal = {
            "converged": False,
            "error": str(exc),
            "evaluations": [],
            "value": math.nan,
            "ucs": math.nan,
            "relative_error": math.nan,
        }
    cal["wall_s"] = time.perf_counter() - t0
    return cal


def _finish(results: dict, out: Path, t_all: float, other: dict | None = None,
            against=None, names: tuple[str, str] = ("this run", "against")) -> dict:
    """Time, run counts, checks, figures (with ``other``, the ``--against`` run's
    results, beside), results.json and report.md of a paper run."""
    results["wall_time_s"] = time.perf_counter() - t_all
    rows = [r for v in results["studies"].values() if isinstance(v, list) for e in v
            for r in e["rows"] if not e.get("same_runs_as")]
    results["runs_reused"] = sum(bool(r.get("reused")) for r in rows)
    results["runs"] = len(rows)
    # read from the run cache: the direct shear runs and the calibration's UCS runs
    results["runs_cached"] = sum(bool(r.get("cached")) for r in rows)
    cal = results["studies"].get("ucs")
    if isinstance(cal, dict):
        results["ucs_runs"] = len(cal["evaluations"])
        results["ucs_runs_cached"] = int(cal.get("runs_cached", 0))
    results["checks"] = checks(results)
    _set_against(results, other, against, names)
    figures(results, out, other, names)
    return write_outputs(results, out)


def _set_against(results: dict, other: dict | None, against, names) -> None:
    """Record the ``--against`` run (its folder, names, set-up and checks) in ``results``."""
    results.pop("against", None)
    if other is not None:
        results["against"] = {"folder": str(against), "names": list(names),
                              "sets": other.get("settings", {}).get("sets", []),
                              "checks": other.get("checks", {})}


def rereport(outdir: str | Path, *, against: str | Path | None = None,
             names: tuple[str, str] = ("this run", "against")) -> dict:
    """Redraw the report and figures of the finished ``dfem paper`` run in ``outdir`` from
    its results.json, with no run made: to draw it beside another run (``against``) that
    finished after it. The report keeps the version and commit its runs were made with,
    so it must be redrawn by that version of dfem."""
    out = Path(outdir)
    path = out / "results.json"
    if not path.is_file():
        raise DfemInputError("--out", str(outdir),
                             "a folder holding a finished `dfem paper` run's results.json")
    results = json.loads(path.read_text())
    made = results.get("dfem_version")
    if made != dfem.__version__:
        raise DfemInputError("--out", str(outdir),
                             f"a run made with this dfem ({dfem.__version__}); it was made"
                             f" with {made}: run `dfem paper` again")
    other = _against(against, names)
    results["checks"] = checks(results)
    _set_against(results, other, against, names)
    figures(results, out, other, names)
    return write_outputs(results, out, commit=results.get("commit"))


def _against(against, names) -> dict | None:
    """The ``--against`` run's results (None without one), after checking it and
    ``--names`` (input errors before anything is written)."""
    if len(names) != 2 or not all(isinstance(n, str) and n.strip() for n in names):
        raise DfemInputError("--names", ",".join(map(str, names)),
                             "two non-empty names, THIS,OTHER")
    if against is None:
        return None
    path = Path(against) / "results.json"
    if not path.is_file():
        raise DfemInputError("--against", str(against),
                             "a folder holding a finished `dfem paper` run's results.json")
    return json.loads(path.read_text())


def _block_size_sets(L: float, zone_per_edge: float, quick: bool) -> list[str]:
    """The block size study's scene at edge length ``L`` [m]."""
    return SERIES_30 + [
        "joints.0.persistence=0.0",
        f"tessellation.edge_length={L}",
        # Eq. (7)'s kn ~ 1 / dZ_min with the zones scaled with the blocks,
        # anchored at Table 1's 40 / 20 GPa/m for the 7 mm blocks
        f"materials.flaw.normal_stiffness={40e9 * 0.007 / L:.6g}",
        f"materials.flaw.shear_stiffness={20e9 * 0.007 / L:.6g}",
        f"mesh.zone_size={min(L * zone_per_edge, 0.006) if not quick else L / 2}",
    ]


def _cost(t: dict) -> float:
    """Relative cost of a direct shear run: zones x cycles ~ shear / zone_size^3."""
    from dfem.scene import apply_overrides

    d = apply_overrides(t["scene"], t["sets"])
    return max_shear_displacement(scene_from_dict(d)) / d["mesh"]["zone_size"] ** 3


def _run_all(pending, workers, progress, side_job=None):
    """Run every direct shear task of every study in one pool, longest first.

    Identical runs (the same scene after overrides, e.g. the tensile-strength series'
    1.0 MPa case and the persistence series' k = 0) run once. ``side_job`` (the UCS
    calibration, sequential by nature) runs in this process while the pool works, so both
    cores stay busy. Fills each pending study entry with its table; returns side_job().
    """
    import os
    from concurrent.futures import ProcessPoolExecutor
    from multiprocessing import get_context

    from dfem.studies.sweep import _bar, one_thread, run_task

    def key(t):
        return json.dumps([t["scene"], t["sets"]], sort_keys=True, default=str)

    unique: dict = {}  # scene key -> the first task with it (the one that runs)
    for _, _, _, tasks in pending:
        for t in tasks:
            first = unique.setdefault(key(t), t)
            if (t.get("cache") or {}).get("refresh"):  # --only names a study that has it
                first["cache"] = t["cache"]
    todo = sorted(unique, key=lambda k: _cost(unique[k]), reverse=True)
    n = workers or os.cpu_count() or 1
    side = None
    if n <= 1 or not todo:
        done = {k: run_task(unique[k]) for k in _bar(todo, progress)}
        side = side_job() if side_job else None
    else:
        with ProcessPoolExecutor(max_workers=min(n, len(todo)), initializer=one_thread,
                                 mp_context=get_context("spawn")) as pool:
            futs = [pool.submit(run_task, unique[k]) for k in todo]
            side = side_job() if side_job else None
            done = {k: f.result() for k, f in zip(todo, _bar(futs, progress), strict=True)}
    for entry, sc, sub, tasks in pending:
        r = envelope_finish(sc, [done[key(t)] for t in tasks], sub)
        entry.update({"table": r["mean"], "rows": r["rows"],
                      # the runs' loop times added up (they ran side by side)
                      "loop_time_s": float(sum(row["wall_time_s"] for row in r["rows"]))})
        first = unique[key(tasks[0])]
        if first is not tasks[0]:  # this study's runs were another study's
            entry["same_runs_as"] = str(Path(first["outdir"]).parent)
    return side


def _peaks(study) -> dict:
    return {s["label"]: np.array(s["table"]["peak_mean"]) for s in study}




def peak_count(studies: dict) -> dict:
    """How many of the direct shear entries (runs; a series that repeats another's scene,
    ``same_runs_as``, counted once) reached a peak by dfem.labtests.peak, per study and in
    all."""
    out: dict = {"entries": 0, "peaked": 0, "by_study": {}}
    for name in DS_STUDIES:
        rows = [r for s in studies.get(name, []) if not s.get("same_runs_as")
                for r in s["rows"]]
        if not rows:
            continue
        n, m = len(rows), sum(bool(r.get("peak_reached", True)) for r in rows)
        out["by_study"][name] = {"entries": n, "peaked": m}
        out["entries"] += n
        out["peaked"] += m
    return out


def checks(results: dict) -> dict:
    """dfem's own measured statements about each study (numbers, no verdict tuning)."""
    st = results["studies"]
    c: dict = {}
    pc = peak_count(st)
    if pc["entries"]:
        c["peaks"] = pc
    if "ucs" in st:
        u = st["ucs"]
        c["ucs"] = {
            "calibrated_cohesion": u["value"],
            "paper_cohesion": 1.2e6,
            "ucs": u["ucs"],
            "ucs_error": u["relative_error"],
        }
    if "persistence" in st:
        p = st["persistence"]
        sn = np.array(p[0]["table"]["normal_stress"])
        peaks = _peaks(p)
        ks = [float(s["label"][1:]) for s in p]
        k1 = [s for s in p if s["label"] == "k1"]
        out = {}
        if k1:
            ratio = np.array(k1[0]["table"]["peak_mean"]) / sn
            out["k1_peak_over_normal"] = ratio.tolist()
            out["k1_error_vs_tan30"] = (np.abs(ratio / math.tan(math.radians(30)) - 1)).tolist()
            # signed: above (> 0) or below the friction line
            out["k1_signed_error_vs_tan30"] = (ratio / math.tan(math.radians(30)) - 1).tolist()
        order = np.argsort(ks)
        mat = np.array([peaks[p[i]["label"]] for i in order])
        out["strength_falls_with_k"] = bool(np.all(np.diff(mat, axis=0) <= 0))
        out["strength_falls_with_k_per_stress"] = np.all(np.diff(mat, axis=0) <= 0, axis=0).tolist()
        seeds = sorted({r["seed"] for r in p[0]["rows"]})
        if len(seeds) > 1:
            # the same check on each tessellation alone: the mean can be ordered where a
            # single specimen is not (seed scatter larger than the gap between two k)
            each = {}
            for seed in seeds:
                m = np.array([[r["peak_shear_stress"]
                               for r in sorted(p[i]["rows"], key=lambda r: r["normal_stress"])
                               if r["seed"] == seed] for i in order])
                each[str(seed)] = np.all(np.diff(m, axis=0) <= 0, axis=0).tolist()
            out["strength_falls_with_k_each_seed"] = each
            if k1:
                out["k1_largest_error_of_a_seed"] = float(max(
                    abs(r["peak_shear_stress"] / (r["normal_stress"] * math.tan(math.radians(30)))
                        - 1) for r in k1[0]["rows"]))
        c["persistence"] = out
    if "tensile_strength" in st:
        t = _peaks(st["tensile_strength"])
        lo, hi = t["T0.5MPa"], t["T1MPa"]
        gap = hi - lo
        c["tensile_strength"] = {
            "gap_MPa": (gap * 1e-6).tolist(),
            "above_at_low_stress": bool(gap[0] > 0),
            "closing_with_stress": bool(gap[-1] < gap[0]),
        }
    if "block_size" in st:
        b = np.array(list(_peaks(st["block_size"]).values()))
        spread = (b.max(axis=0) - b.min(axis=0)) / b.mean(axis=0)
        c["block_size"] = {"relative_spread": spread.tolist(), "max_spread": float(spread.max())}
    return c


def figures(results: dict, out: Path, against: dict | None = None,
            names: tuple[str, str] = ("this run", "against")) -> None:
    """The study figures (dfem.studies.paper_figures.figures)."""
    from dfem.studies.paper_figures import figures as draw

    draw(results, out, against=against, names=names)


