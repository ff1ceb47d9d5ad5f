"""The synthetic rock's own strength envelope: UCS and biaxial tests at several confinements.

``dfem biaxial-envelope SCENE -o DIR [--confining-stress 0,0.5e6,1e6,2e6] [--seeds N]
[--brazilian SCENE] [--workers N] [--dask ADDR] [--reuse]`` runs the biaxial template
(:mod:`dfem.labtests.biaxial`) at each confining stress sigma_3 and seed (sigma_3 = 0 is
the UCS: that run is the UCS template's step for step), fits Mohr-Coulomb in principal
stresses by least squares over every run,

    sigma_1 = UCS' + q sigma_3,   q = (1 + sin phi) / (1 - sin phi),   c = UCS' / (2 sqrt q),

and writes ``biaxial_envelope.csv`` (one row per run), ``biaxial_envelope.json`` (the fit,
the mean peak per confinement, the Brazilian tensile strength when asked) and
``biaxial_envelope.png`` (sigma_1 against sigma_3 with the fit; the Mohr circles of the mean
peaks with the fitted envelope), plus one sub-folder per run.

``--brazilian SCENE`` also runs that Brazilian scene at the same seeds with the envelope
scene's ``[materials]`` (the same rock; the disc keeps its own specimen, tessellation, mesh
and test keys) and reports its tensile strength beside the fit's tension intercept.

:func:`shear_strength` is the fitted envelope as tau(sigma_n) = c + sigma_n tan phi, for
comparing with direct shear peaks.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from dfem.errors import DfemInputError
from dfem.scene import Scene
from dfem.studies.envelope import check_seeds, write_csv
from dfem.studies.sweep import run_tasks, task

DEFAULT_CONFINING_STRESSES = (0.0, 0.5e6, 1.0e6, 2.0e6)


def parse_confining(text: str) -> list[float]:
    """``--confining-stress``: comma-separated sigma_3 values [Pa], >= 0, two distinct at
    least (a straight line needs two)."""
    try:
        vals = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise DfemInputError(
            "--confining-stress", text,
            "must be comma-separated numbers [Pa], e.g. 0,0.5e6,1e6,2e6") from None
    if not vals or any(not math.isfinite(v) or v < 0 for v in vals):
        raise DfemInputError("--confining-stress", text, "must be numbers >= 0 [Pa]")
    if len(set(vals)) < 2:
        raise DfemInputError("--confining-stress", text,
                             "needs at least two different confining stresses for a fit "
                             "(0 is the UCS)")
    return vals


def mohr_coulomb_fit(sigma3, sigma1) -> dict:
    """Least-squares ``sigma_1 = ucs + q sigma_3`` [Pa] and its Mohr-Coulomb c [Pa], phi [deg].

    ``q <= 1`` (a peak that does not grow with the confinement) has no friction angle:
    ``friction_angle`` and ``cohesion`` are then NaN and ``valid`` is False."""
    s3 = np.asarray(sigma3, float)
    s1 = np.asarray(sigma1, float)
    if len(s3) < 2 or len(np.unique(s3)) < 2:
        raise ValueError("a fit needs points at two confining stresses at least")
    q, ucs = np.polyfit(s3, s1, 1)
    resid = s1 - (ucs + q * s3)
    ss = float(((s1 - s1.mean()) ** 2).sum())
    valid = bool(q > 1.0 and ucs > 0.0)
    phi = math.degrees(math.asin((q - 1.0) / (q + 1.0))) if q > 1.0 else math.nan
    c = ucs / (2.0 * math.sqrt(q)) if valid else math.nan
    return {
        "ucs": float(ucs),
        "q": float(q),
        "friction_angle": phi,
        "cohesion": float(c),
        # where the fitted line meets the sigma_3 axis, -UCS'/q: the uniaxial tension the
        # Mohr-Coulomb envelope implies (no tension cutoff)
        "tension_intercept": float(-ucs / q) if q > 0 else math.nan,
        "r_squared": 1.0 - float((resid**2).sum()) / ss if ss > 0 else math.nan,
        "rms_residual": float(np.sqrt((resid**2).mean())),
        "points": int(len(s3)),
        "valid": valid,
    }


def shear_strength(fit: dict, sigma_n):
    """The fitted envelope's shear strength tau = c + sigma_n tan(phi) [Pa] at normal stress
    ``sigma_n`` [Pa] (a number or an array; compression positive)."""
    if not fit.get("valid", False):
        raise DfemInputError("fit", fit.get("q"), "a valid Mohr-Coulomb fit (q > 1, UCS' > 0)")
    tphi = math.tan(math.radians(fit["friction_angle"]))
    s = np.asarray(sigma_n, float)
    out = fit["cohesion"] + s * tphi
    return float(out) if out.ndim == 0 else out


def biaxial_envelope(
    scene: Scene,
    confining_stresses=DEFAULT_CONFINING_STRESSES,
    outdir: str | Path = "out",
    *,
    seeds: int = 1,
    brazilian: Scene | None = None,
    workers: int | None = None,
    dask: str | None = None,
    progress: bool | None = None,
    pictures: bool = False,
    reuse: bool = False,
    cache=None,
) -> dict:
    """Run biaxial tests at several confining stresses and fit Mohr-Coulomb.

    Writes ``biaxial_envelope.csv`` and the figures into ``outdir``, each run's folder under
    it.

    Parameters
    ----------
    scene : Scene
        A scene with ``test.kind = "biaxial"`` (or ``"ucs"``, run as biaxial); its
        ``test.confining_stress`` is replaced by each of ``confining_stresses``.
    confining_stresses : sequence of float
        Two or more different confining stresses sigma_3 >= 0 [Pa] (default 0, 0.5, 1 and
        2 MPa).
    outdir : str or Path
        The sweep's folder.
    seeds : int
        Tessellations per confining stress (``tessellation.seed`` and the next ones).
    brazilian : Scene or None
        A Brazilian scene run with the same materials and seeds: the rock's tensile strength
        beside the fit.
    workers : int or None
        Local processes; None: the number of cores, at most the number of runs.
    dask : str or None
        The address of a dask distributed scheduler to run on instead.
    progress : bool or None
        Show a progress bar; None: only on a terminal.
    pictures : bool
        Render each run's pictures.
    reuse : bool
        Read back runs already finished in ``outdir`` instead of running them again.
    cache : RunCache or None
        A :class:`dfem.studies.runcache.RunCache`: its finished runs are read back, the
        others filed in it.

    Returns
    -------
    dict
        ``"rows"`` (one per run: ``confining_stress``, ``peak_axial_stress``,
        ``young_modulus`` [Pa], ``poisson_ratio``, ...), ``"mean"`` (per confining stress),
        ``"fit"`` (the Mohr-Coulomb cohesion [Pa] and friction angle [deg] of the peaks) and
        ``"brazilian"`` (the tensile strengths [Pa], or None).
    """
    if scene.test.kind not in ("biaxial", "ucs"):
        raise DfemInputError("test.kind", scene.test.kind,
                             'a biaxial envelope needs a "biaxial" (or "ucs") scene')
    check_seeds(seeds)
    s3s = [float(v) for v in confining_stresses]
    if len(set(s3s)) < 2 or any(not math.isfinite(v) or v < 0 for v in s3s):
        raise DfemInputError("--confining-stress", s3s,
                             "two or more different stresses >= 0 [Pa]")
    if brazilian is not None and brazilian.test.kind != "brazilian":
        raise DfemInputError("--brazilian", brazilian.test.kind,
                             'a scene with test.kind = "brazilian"')
    out = Path(outdir)
    base = scene.tessellation.seed
    tasks = [
        task(scene, {"test.kind": "biaxial", "test.confining_stress": s3,
                     "tessellation.seed": int(base + k)},
             out / f"s3_{s3 / 1e6:.3f}MPa_seed_{base + k}", pictures=pictures, reuse=reuse)
        for s3 in s3s for k in range(seeds)
    ]
    n_bx = len(tasks)
    if brazilian is not None:
        rock = scene.model_dump(mode="python", exclude_none=True)["materials"]
        bbase = brazilian.tessellation.seed
        tasks += [
            task(brazilian, {"materials": rock, "tessellation.seed": int(bbase + k)},
                 out / f"brazilian_seed_{bbase + k}", pictures=pictures, reuse=reuse)
            for k in range(seeds)
        ]
    out.mkdir(parents=True, exist_ok=True)
    results = run_tasks(tasks, workers=workers, dask=dask, progress=progress, cache=cache)
    return finish(scene, results[:n_bx], results[n_bx:], out)


def finish(scene: Scene, runs: list[dict], brazilian_runs: list[dict], out: Path) -> dict:
    """Rows, fit and files from the runs' results."""
    rows = [
        {
            "confining_stress": r["confining_stress"],
            "seed": r["overrides"]["tessellation.seed"],
            "peak_axial_stress": r["peak_axial_stress"],
            "peak_deviatoric_stress": r["peak_deviatoric_stress"],
            "axial_strain_at_peak": r["axial_strain_at_peak"],
            "young_modulus": r["young_modulus"],
            "poisson_ratio": r["poisson_ratio"],
            "residual_axial_stress": r["residual_axial_stress"],
            "peak_reached": bool(r["peak_reached"]),
            "isotropic_settled": bool(r["isotropic_settled"]),
            "cracks_tension": r["cracks"]["tension"],
            "cracks_shear": r["cracks"]["shear"],
            "cycles": r["cycles"],
            "wall_time_s": r["wall_time_s"],
            "reused": bool(r.get("reused", False)),
            "cached": bool(r.get("cached", False)),  # read from the run cache
        }
        for r in runs
    ]
    write_csv(out / "biaxial_envelope.csv", rows)
    s3 = np.array([r["confining_stress"] for r in rows])
    s1 = np.array([r["peak_axial_stress"] for r in rows])
    fit = mohr_coulomb_fit(s3, s1)
    levels = sorted(set(s3.tolist()))
    mean = {
        "confining_stress": levels,
        "peak_axial_stress_mean": [float(s1[s3 == v].mean()) for v in levels],
        "peak_axial_stress_std": [float(s1[s3 == v].std(ddof=1)) if (s3 == v).sum() > 1
                                  else 0.0 for v in levels],
        "runs": [int((s3 == v).sum()) for v in levels],
        # runs whose deviator was still at its maximum when they stopped (hardening to the
        # strain cap): their "peak" is the stress at the end
        "peak_not_reached": [int(sum(1 for r in rows if r["confining_stress"] == v
                                     and not r["peak_reached"])) for v in levels],
    }
    br = None
    if brazilian_runs:
        ts = np.array([r["tensile_strength"] for r in brazilian_runs])
        br = {
            "tensile_strength_mean": float(ts.mean()),
            "tensile_strength_std": float(ts.std(ddof=1)) if len(ts) > 1 else 0.0,
            "tensile_strength": ts.tolist(),
            "seeds": [r["overrides"]["tessellation.seed"] for r in brazilian_runs],
        }
    result = {"fit": fit, "mean": mean, "brazilian": br, "rows": rows,
              "scene_title": scene.title}
    from dfem.io.results import write_json

    write_json(out / "biaxial_envelope.json", result)
    plot(result, out / "biaxial_envelope.png", title=scene.title)
    return result


def plot(result: dict, path: Path, *, title: str = "") -> None:
    """Left: peak sigma_1 against sigma_3 with the fitted line. Right: the Mohr circles of
    the mean peaks with the fitted envelope tau = c + sigma_n tan(phi) (and the Brazilian
    tensile strength as -T on the sigma_n axis when it was run)."""
    from dfem.io.plot import _plt
    from dfem.io.results import atomic_target

    plt = _plt()
    rows, fit, mean = result["rows"], result["fit"], result["mean"]
    s3 = np.array([r["confining_stress"] for r in rows]) * 1e-6
    s1 = np.array([r["peak_axial_stress"] for r in rows]) * 1e-6
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.5), dpi=150)
    ax.plot(s3, s1, "o", color="k", label="dfem peaks")
    x = np.linspace(0.0, max(s3.max(), 1e-30) * 1.1, 50)
    lab = f"fit: UCS' = {fit['ucs'] * 1e-6:.3g} MPa, q = {fit['q']:.3g}"
    if fit["valid"]:
        lab += f" (c = {fit['cohesion'] * 1e-6:.3g} MPa, φ = {fit['friction_angle']:.1f}°)"
    ax.plot(x, fit["ucs"] * 1e-6 + fit["q"] * x, "k--", lw=1.0, label=lab)
    ax.set_xlabel("confining stress σ3 [MPa]")
    ax.set_ylabel("peak axial stress σ1 [MPa]")
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=0)
    t = np.linspace(0.0, np.pi, 90)
    reach = 0.0  # the normal stress where the fitted line touches the largest circle
    sphi = math.sin(math.radians(fit["friction_angle"])) if fit["valid"] else 0.0
    for k, (a3, a1) in enumerate(zip(mean["confining_stress"], mean["peak_axial_stress_mean"],
                                     strict=True)):
        c, r = 0.5 * (a1 + a3) * 1e-6, 0.5 * (a1 - a3) * 1e-6
        bx.plot(c + r * np.cos(t), r * np.sin(t), color=f"C{k}", lw=1.0,
                label=f"σ3 = {a3 * 1e-6:g} MPa")
        reach = max(reach, c - r * sphi)
    if fit["valid"]:
        sn = np.linspace(0.0, 1.2 * reach, 50)
        bx.plot(sn, shear_strength(fit, sn * 1e6) * 1e-6, "k--", lw=1.0,
                label="τ = c + σn tanφ (fit)")
    br = result.get("brazilian")
    if br:
        bx.plot([-br["tensile_strength_mean"] * 1e-6], [0.0], "s", color="k",
                label="Brazilian −T")
    bx.set_xlabel("normal stress σn [MPa]")
    bx.set_ylabel("shear stress τ [MPa]")
    bx.set_aspect("equal", adjustable="box")  # circles drawn round
    bx.set_ylim(bottom=0)
    for a in (ax, bx):
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    if title:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    with atomic_target(path) as tmp:
        fig.savefig(tmp)
    plt.close(fig)
