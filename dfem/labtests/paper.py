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

from dfem.errors import DfemInputError
from dfem.labtests.calibrate import calibrate
from dfem.labtests.direct_shear import max_shear_displacement
from dfem.labtests.envelope import check_seeds, envelope_finish, envelope_tasks
from dfem.scene import load_scene, scene_from_dict

PAPER = {
    "ucs": "Figure 8: at cohesion of 1.2 MPa the unconfined compressive strength was"
    " approximately equal to the UCS of the laboratory sample (4.1 MPa).",
    "open_joints": "Figure 10: the UDEC-DM results agree with Lajtai's direct shear tests on"
    " plaster with open joints; the approach captures the nonlinear failure envelope.",
    "closed_joints": "Figure 11: close agreement with the tests on closed joints; more data"
    " points are needed to explain a small discrepancy, the trend agrees.",
    "persistence": "Figures 13-14: as the joints get longer the rock becomes weaker in shear;"
    " at k = 1.0 the strength is controlled by the basic friction angle (30 degrees); at high"
    " normal stress the normalised strength of partially jointed rock approaches the"
    " frictional strength.",
    "tensile_strength": "Figure 15: nonlinear envelopes; the model captures the tensile strength"
    " effect (the 1.0 MPa envelope above the 0.5 MPa one at low normal stress).",
    "block_size": "Figure 16: within 5 to 11 mm edge lengths the scale effect was minimal; the"
    " envelopes of the four models were reasonably close.",
}

FULL_STRESSES = (0.3e6, 0.9e6, 1.5e6, 2.1e6, 2.4e6)
QUICK_STRESSES = (0.6e6, 2.0e6)


#: the scene files the studies start from (the source checkout's examples/)
EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _base(quick: bool) -> list[str]:
    if not (EXAMPLES / "direct_shear.toml").exists():  # pragma: no cover - installed package
        raise FileNotFoundError("dfem paper needs the examples/ scene files of the checkout")
    sets = ["output.vtu_every=0"]
    if quick:
        sets += [
            "tessellation.edge_length=0.012",
            "mesh.zone_size=0.006",
            "test.max_shear_displacement=3e-4",
            "output.history_every=500",
        ]
    return sets


def _ds(sets: list[str]):
    return load_scene(EXAMPLES / "direct_shear.toml", sets)


def _ucs_scene(sets: list[str]):
    return load_scene(EXAMPLES / "ucs.toml", sets)


SERIES_30 = [  # section 6-8 properties: flaws and joints at 30 degrees, flaw T = 1.0 MPa
    "materials.flaw.friction_angle=30.0",
    "materials.flaw.tensile_strength=1.0e6",
    "materials.joint.friction_angle=30.0",
    "materials.joint.cohesion=0.0",
    "materials.joint.tensile_strength=0.0",
]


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

    ``cache`` (a :class:`dfem.labtests.runcache.RunCache`): every run it holds is read
    back, every run made is filed in it. With a cache, ``only`` reruns the named studies
    (their runs are made again and refiled) and takes the others from the cache (running
    what it lacks), so the report stays complete; without one, ``only`` runs and reports
    the named studies alone."""
    check_seeds(seeds)
    if only is not None:
        bad = sorted(set(only) - {"ucs", *DS_STUDIES})
        if bad:
            raise DfemInputError("--only", ",".join(only),
                                 "comma-separated studies out of ucs, " + ", ".join(DS_STUDIES))
    user = list(sets or [])
    user_ucs = [x for x in user if not x.strip().startswith("test.")]
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    base = _base(quick)
    stresses = QUICK_STRESSES if quick else FULL_STRESSES
    results: dict = {"quick": quick,
                     "settings": {**settings(), "normal_loading": normal_loading,
                                  "seeds": seeds, "sets": user},
                     "studies": {}}
    t_all = time.perf_counter()

    def want(name):
        return only is None or name in only or cache is not None

    def cache_for(name):  # the named studies of --only are made again
        if cache is None:
            return None
        return cache.refreshing() if only is not None and name in only else cache

    pending: list = []  # (study, label, scene, folder, tasks), run together below

    def env(name, sets, label):
        sc = _ds(base + [f'test.normal_loading="{normal_loading}"'] + sets + user)
        sub = out / name / label
        entry = {"label": label}
        tasks = envelope_tasks(sc, stresses, sub, seeds=seeds, reuse=reuse)
        if cache is not None:
            for t in tasks:
                t["cache"] = cache_for(name).spec()
        pending.append((entry, sc, sub, tasks))
        return entry

    for name, aperture in (("open_joints", 1e-4), ("closed_joints", 0.0)):
        if want(name):
            results["studies"][name] = [
                env(name, [f"joints.0.aperture={aperture}"], f"k0.5_aperture{aperture:g}")
            ]
    if want("persistence"):
        results["studies"]["persistence"] = [
            env("persistence", SERIES_30 + [f"joints.0.persistence={k}"], f"k{k:g}")
            for k in ((0.0, 0.5, 1.0) if quick else (0.0, 0.25, 0.5, 0.7, 1.0))
        ]
    if want("tensile_strength"):
        results["studies"]["tensile_strength"] = [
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
        results["studies"]["block_size"] = [
            env(
                "block_size",
                SERIES_30
                + [
                    "joints.0.persistence=0.0",
                    f"tessellation.edge_length={L}",
                    # Eq. (7)'s kn ~ 1 / dZ_min with the zones scaled with the blocks,
                    # anchored at Table 1's 40 / 20 GPa/m for the 7 mm blocks
                    f"materials.flaw.normal_stiffness={40e9 * 0.007 / L:.6g}",
                    f"materials.flaw.shear_stiffness={20e9 * 0.007 / L:.6g}",
                    f"mesh.zone_size={min(L * zone_per_edge, 0.006) if not quick else L / 2}",
                ],
                f"L{L * 1e3:g}mm",
            )
            for L in sizes
        ]

    def run_ucs():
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
                cache=cache_for("ucs"),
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


    cal = _run_all(pending, workers, progress, run_ucs if want("ucs") else None)
    if cal is not None:
        results["studies"] = {"ucs": cal, **results["studies"]}
    results["wall_time_s"] = time.perf_counter() - t_all
    rows = [r for v in results["studies"].values() if isinstance(v, list) for e in v
            for r in e["rows"] if not e.get("same_runs_as")]
    results["runs_reused"] = sum(bool(r.get("reused")) for r in rows)
    results["runs"] = len(rows)
    # read from the run cache: the direct shear runs and the calibration's UCS runs
    results["runs_cached"] = sum(bool(r.get("cached")) for r in rows)
    if cal is not None:
        results["ucs_runs"] = len(cal["evaluations"])
        results["ucs_runs_cached"] = int(cal.get("runs_cached", 0))
    results["run_cache"] = None if cache is None else str(cache.root)
    results["only"] = only
    results["checks"] = checks(results)
    figures(results, out)
    (out / "results.json").write_text(json.dumps(results, indent=2, default=float) + "\n")
    (out / "report.md").write_text(report(results))
    return results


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

    from dfem.labtests.sweep import _bar, one_thread, run_task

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


DS_STUDIES = ("open_joints", "closed_joints", "persistence", "tensile_strength", "block_size")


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


def figures(results: dict, out: Path) -> None:
    from dfem.io.plot import _plt

    plt = _plt()
    for name, study in results["studies"].items():
        if name == "ucs":
            continue  # calibrate() wrote ucs/calibration.png
        fig, ax = plt.subplots(figsize=(6, 4.5), dpi=150)
        for s in study:
            sn = np.array(s["table"]["normal_stress"]) * 1e-6
            mean = np.array(s["table"]["peak_mean"]) * 1e-6
            line, = ax.plot(sn, mean, "o-", label=s["label"])
            if max(s["table"]["runs"]) > 1:  # the spread over seeds (one standard deviation)
                ax.errorbar(sn, mean, yerr=np.array(s["table"]["peak_std"]) * 1e-6, fmt="none",
                            ecolor=line.get_color(), capsize=3, lw=1)
        if name == "persistence":
            g = np.linspace(0, max(FULL_STRESSES) * 1.05, 50)
            ax.plot(g * 1e-6, g * math.tan(math.radians(30)) * 1e-6, "k--", lw=1, label="σ tan 30°")
        ax.set_xlabel("normal stress [MPa]")
        ax.set_ylabel("peak shear stress [MPa]")
        ax.set_title(name.replace("_", " "))
        ax.grid(alpha=0.3)
        ax.legend()
        fig.tight_layout()
        fig.savefig(out / f"{name}.png")
        plt.close(fig)


def settings() -> dict:
    """The example scenes' numerical settings that the studies run with (recorded in
    results.json when the run starts, so the report states what ran, not what the example
    scenes say when the report is written)."""
    ds, ucs = _ds([]), _ucs_scene([])
    return {
        "direct_shear_zone_size": ds.mesh.zone_size,
        "direct_shear_velocity": ds.test.shear_velocity,
        "direct_shear_velocity_reference_stress": ds.test.shear_velocity_reference_stress,
        "direct_shear_velocity_exponent": ds.test.shear_velocity_exponent,
        "direct_shear_max_shear_displacement": max_shear_displacement(ds),
        "ucs_zone_size": ucs.mesh.zone_size,
        "ucs_platen_velocity": ucs.test.platen_velocity,
        "ucs_approach_velocity": ucs.test.approach_velocity,
        "lloyd_iterations": ds.tessellation.iterations,
        "mass_scaling": ds.solver.mass_scaling,
    }


def _velocity_text(s: dict) -> str:
    v, ref = s["direct_shear_velocity"], s.get("direct_shear_velocity_reference_stress")
    if ref is None:
        return f"{v:g} m/s"
    p = s.get("direct_shear_velocity_exponent")
    if p is None or p == 0.5:
        return f"{v:g} m/s x sqrt(normal stress / {ref / 1e6:g} MPa)"
    return f"{v:g} m/s x (normal stress / {ref / 1e6:g} MPa)^{p:g}"


def _approach_text(va, v) -> str:
    if va is None or va <= v:
        return ""
    return f" after a {va:g} m/s approach to the first flaw failure"


def _loading_flag(loading: str) -> str:
    return "" if loading == "platen" else f" --normal-loading {loading}"


def _loading_text(loading: str) -> str:
    if loading == "traction":
        return ("the direct shear normal stress as a traction on the specimen's top (a"
                " stress boundary, `--normal-loading traction`)")
    if loading == "tilting_platen":
        return ("the direct shear normal stress held by the template's servo platen, free"
                " to rotate (`--normal-loading tilting_platen`)")
    return "the direct shear normal stress held by the template's servo platen"


def report(results: dict) -> str:
    st, ck = results["studies"], results["checks"]
    s = results.get("settings") or settings()
    n_seeds = s.get("seeds", 1)
    lines = ["# dfem reproduction of the seed paper's studies", ""]
    lines.append(
        f"Made by `dfem paper{' --quick' if results['quick'] else ''}"
        + _loading_flag(s.get("normal_loading", "platen"))
        + "".join(f" --set {x}" for x in s.get("sets", [])) +
        f"{f' --seeds {n_seeds}' if n_seeds > 1 else ''}` in"
        f" {results['wall_time_s']:.0f} s. Table 1 properties (E = 4.5 GPa, flaw friction 37°,"
        " tensile strength 1.1 MPa, kn = 40 GPa/m, ks = 20 GPa/m, aperture 0.1 mm, 7 mm"
        " blocks); 30° for sections 6-8. dfem's choices where the paper is silent: Poisson's"
        " ratio 0.2, density 1200 kg/m³, direct shear specimen 100 x 50 mm, UCS specimen"
        " 50 x 100 mm, the shear box and platens of the templates, "
        + _loading_text(s.get("normal_loading", "platen"))
        + ("." if results["quick"] else
           "; numerical settings of the example scenes: direct shear"
           f" {s['direct_shear_zone_size'] * 1e3:g} mm zones at {_velocity_text(s)} to"
           f" {s['direct_shear_max_shear_displacement'] * 1e3:g} mm, UCS"
           f" {s['ucs_zone_size'] * 1e3:g} mm zones at {s['ucs_platen_velocity']:g} m/s"
           + _approach_text(s.get("ucs_approach_velocity"), s["ucs_platen_velocity"])
           + ","
           f" {s['lloyd_iterations']} Lloyd steps, mass scaling"
           f" {'on' if s['mass_scaling'] else 'off'}.")
    )
    if results.get("run_cache") is not None:
        from dfem.labtests.runcache import report_text

        lines += ["", report_text(results)]
    if results.get("runs_reused"):
        lines += [
            "",
            f"{results['runs_reused']} of the {results['runs']} direct shear runs were read"
            " back from an earlier run into this folder (`--reuse`: the same scene and dfem"
            " version), so the time above is not the cost of the whole reproduction.",
        ]
    if n_seeds > 1:
        lines += [
            "",
            f"Every direct shear point ran on {n_seeds} tessellations (the example's"
            f" seed and the next {n_seeds - 1}); the tables and figures give the mean and the"
            " standard deviation over them, and the checks use the mean. The UCS calibration"
            " ran on the example's seed.",
        ]
    if results["quick"]:
        lines += [
            "",
            "**Quick mode**: coarse blocks and short runs; the numbers only show the"
            " pipeline works, they are not the study's results.",
        ]
    if "ucs" in st:
        u, c = st["ucs"], ck["ucs"]
        lines += [
            "",
            "## UCS calibration of the flaw cohesion (section 5, Figs. 7-8)",
            "",
            f"> Paper: {PAPER['ucs']}",
            "",
            "![cohesion-UCS](ucs/calibration.png)",
            "",
            *([f"Not calibrated: {u['error']}", ""] if "error" in u else []),
            "| flaw cohesion [MPa] | UCS [MPa] |",
            "|---|---|",
        ]
        lines += [f"| {e['value'] * 1e-6:.3f} | {e['ucs'] * 1e-6:.3f} |" for e in u["evaluations"]]
        if u.get("converged"):
            lines += [
                "",
                f"dfem: the cohesion for UCS = 4.1 MPa is {c['calibrated_cohesion'] * 1e-6:.3f}"
                f" MPa (UCS {c['ucs'] * 1e-6:.3f} MPa, {100 * c['ucs_error']:.2f} % from the"
                f" target); the paper found 1.2 MPa."
                + (
                    ""
                    if abs(c["calibrated_cohesion"] - 1.2e6) < 0.1e6
                    else f" dfem disagrees with the paper by"
                    f" {100 * (c['calibrated_cohesion'] / 1.2e6 - 1):+.0f} %."
                ),
            ]
        else:
            ev = u["evaluations"]
            at12 = [e for e in ev if abs(e["value"] - 1.2e6) < 1.0]
            lines += [
                "",
                "dfem disagrees with the paper: no flaw cohesion gives UCS = 4.1 MPa in dfem."
                + (f" At the paper's 1.2 MPa dfem's UCS is {at12[0]['ucs'] * 1e-6:.3f} MPa."
                   if at12 else "")
                + (f" Lowering the cohesion towards 0 leaves the UCS at"
                   f" {min(e['ucs'] for e in ev) * 1e-6:.3f} MPa or more: the broken Voronoi"
                   " assembly carries that load by friction and interlocking alone"
                   " (docs/verification.md, UCS of a broken Voronoi assembly)."
                   if ev else ""),
            ]
    if "peaks" in ck:
        pc = ck["peaks"]
        lines += [
            "",
            f"**{pc['peaked']} of the {pc['entries']} direct shear runs reach a peak**"
            " (a lasting post-peak drop of 5 % or a residual plateau within 2 % over 1 mm,"
            " docs/labtests.md \"The peak\"). In the tables a value marked * is from a run"
            " (or, with several seeds, a mean that includes a run) with no peak: its maximum"
            " up to `max_shear_displacement`, not a strength; the runs are listed under"
            " each table.",
        ]
    for name in DS_STUDIES:
        if name not in st:
            continue
        study = st[name]
        lines += [
            "",
            f"## {name.replace('_', ' ').capitalize()}",
            "",
            f"> Paper: {PAPER[name]}",
            "",
            f"![{name}]({name}.png)",
            "",
        ]
        sn = study[0]["table"]["normal_stress"]
        many = max(study[0]["table"]["runs"]) > 1
        lines.append("| case | " + " | ".join(f"{s * 1e-6:.2f} MPa" for s in sn) + " |")
        lines.append("|---|" + "---|" * len(sn))
        for s in study:
            t = s["table"]
            nopeak = {r["normal_stress"] for r in s["rows"] if not r.get("peak_reached", True)}
            lines.append(
                f"| {s['label']} | "
                + " | ".join(f"{p * 1e-6:.3f}" + (f" ± {d * 1e-6:.3f}" if many else "")
                             + ("*" if x in nopeak else "")
                             for x, p, d in zip(t["normal_stress"], t["peak_mean"],
                                                t["peak_std"], strict=True))
                + " |"
            )
        lines.append("")
        lines.append(
            "Peak shear stress [MPa] at each normal stress"
            + (f": mean ± standard deviation over {max(study[0]['table']['runs'])}"
               " seeds." if many else ".")
        )
        for s in study:
            if s.get("same_runs_as"):
                # study/label: the run folder relative to the report (it lies beside it)
                rel = "/".join(Path(s["same_runs_as"]).parts[-2:])
                lines.append(f"{s['label']}: the same scene as `{rel}`, run once.")
            # the entries whose result carries a caveat, by the row flag that marks it
            for flag, what in (
                ("peak_reached", "no peak (no lasting drop or residual plateau up to"
                                 " `max_shear_displacement`; its maximum is reported)"),
                ("consolidation_settled", "**the consolidation did not settle** (its step"
                                          " cap was reached; the run's result.json has the"
                                          " warning)"),
            ):
                bad = [r for r in s["rows"] if not r.get(flag, True)]
                if bad:
                    lines.append(
                        f"{s['label']}: {what} at "
                        + ", ".join(f"{r['normal_stress'] * 1e-6:.2f}"
                                    + (f" (seed {r['seed']})" if many else "") for r in bad)
                        + " MPa."
                    )
        if name in ck:
            lines += ["", "dfem's checks: `" + json.dumps(ck[name], default=float) + "`"]
        if name == "persistence":
            lines += _k_order_text(study, n_seeds, ck.get(name, {}))
    return "\n".join(lines) + "\n"


def _k_order_text(study: list[dict], n_seeds: int, check: dict) -> list[str]:
    """The persistence check in words: at which normal stresses a higher k carries more
    than a lower one, with the two values, what a single tessellation can tell, and (with
    several) which tessellations are not ordered on their own."""
    order = sorted(study, key=lambda s: float(s["label"][1:]))
    sn = order[0]["table"]["normal_stress"]
    bad = []
    for j, stress in enumerate(sn):
        for lo, hi in zip(order[:-1], order[1:], strict=True):
            a, b = lo["table"]["peak_mean"][j], hi["table"]["peak_mean"][j]
            if b > a:
                bad.append(f"at {stress * 1e-6:.2f} MPa {hi['label']} carries {b * 1e-6:.3f}"
                           f" MPa, more than {lo['label']} ({a * 1e-6:.3f} MPa)")
    each = [f"seed {seed} at " + ", ".join(f"{x * 1e-6:.2f}" for x, ok
                                         in zip(sn, flags, strict=True) if not ok) + " MPa"
            for seed, flags in check.get("strength_falls_with_k_each_seed", {}).items()
            if not all(flags)]
    alone = (f" On its own, not every tessellation is ordered: {'; '.join(each)}."
             if each else "")
    if not bad:
        return ["", "The strength falls as k rises at every normal stress"
                + (" (the means over the tessellations)." if n_seeds > 1 else ".") + alone]
    what = "the means over the tessellations" if n_seeds > 1 else "this tessellation"
    out = ["", f"The strength does not fall with k everywhere on {what}: "
           + "; ".join(bad) + "." + alone]
    if n_seeds == 1:
        out[-1] += (" This run used one tessellation, and a gap between two k that"
                    " is smaller than the spread between tessellations can invert on one of"
                    " them: `dfem paper --seeds N --only persistence` gives the mean over N"
                    " (docs/labtests.md, \"The persistence order over tessellations\").")
    return out
