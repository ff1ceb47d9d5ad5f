"""Strength envelopes: a direct shear (or any) test at a list of normal stresses and seeds.

``dfem envelope SCENE --normal-stress 0.3e6,0.6e6,... -o DIR [--workers N] [--dask ADDR]
[--seeds N]`` writes ``envelope.csv`` (one row per run), ``envelope.png`` (the points, mean
and spread over seeds, a Mohr-Coulomb least-squares fit and the analytic branches) and one
sub-folder per run.

Analytic branches drawn (stresses compression positive, as the contract):

- tension branch of the flaws, Eq. (6) with compression positive: tau = sqrt(T (T + sigma_n));
- Coulomb: c + sigma_n tan(phi) (flaw cohesion and friction);
- residual: sigma_n tan(phi_r);
- jointed specimens: the persistence-weighted average
  k (c_j + sigma_n tan phi_j) + (1 - k)(c + sigma_n tan phi).
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from dfem.errors import DfemInputError
from dfem.scene import ContactMaterial, NonPersistentJoint, Scene
from dfem.studies.sweep import run_tasks, task

DEFAULT_NORMAL_STRESSES = (0.3e6, 0.6e6, 0.9e6, 1.2e6, 1.5e6, 1.8e6, 2.1e6, 2.4e6)


def parse_stresses(text: str) -> list[float]:
    try:
        vals = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise DfemInputError(
            "--normal-stress", text, "must be comma-separated numbers [Pa], e.g. 0.3e6,1.2e6"
        ) from None
    if not vals or any(not math.isfinite(v) or v < 0 for v in vals):
        raise DfemInputError("--normal-stress", text, "must be numbers >= 0 [Pa]")
    return vals


def analytic_branches(scene: Scene) -> dict:
    """The analytic strength curves tau(sigma_n) [Pa] of a scene's materials."""
    f = scene.flaw
    c, T = f.cohesion, f.tensile_strength
    tphi = math.tan(math.radians(f.friction_angle))
    tres = math.tan(math.radians(f.residual_friction_angle or f.friction_angle))
    out = {
        "tension (Eq. 6)": lambda s: math.sqrt(max(T * (T + s), 0.0)),
        "Coulomb c + σ tanφ": lambda s: c + s * tphi,
        "residual σ tanφr": lambda s: s * tres,
    }
    k = persistence(scene)
    if k > 0:
        jm = scene.materials[scene.joints[0].material]
        if isinstance(jm, ContactMaterial):
            cj, tj = jm.cohesion, math.tan(math.radians(jm.friction_angle))
            out[f"k-weighted (k = {k:g})"] = lambda s: k * (cj + s * tj) + (1 - k) * (c + s * tphi)
    return out


def persistence(scene: Scene) -> float:
    for j in scene.joints:
        if isinstance(j, NonPersistentJoint):
            return float(j.persistence)
    return 0.0


def envelope(
    scene: Scene,
    normal_stresses=DEFAULT_NORMAL_STRESSES,
    outdir: str | Path = "out",
    *,
    seeds: int = 1,
    workers: int | None = None,
    dask: str | None = None,
    progress: bool | None = None,
    pictures: bool = False,
    reuse: bool = False,
    cache=None,
) -> dict:
    """Run a direct shear test at several normal stresses: the strength envelope.

    Writes ``envelope.csv`` (one row per run) and ``envelope.png`` (the peaks against the
    normal stress with the scene's analytic branches) into ``outdir``, and each run's folder
    under it.

    Parameters
    ----------
    scene : Scene
        A scene with ``test.kind = "direct_shear"``; its ``test.normal_stress`` is replaced
        by each of ``normal_stresses``.
    normal_stresses : sequence of float
        The normal stresses [Pa] (default 0.3 to 2.4 MPa in steps of 0.3 MPa).
    outdir : str or Path
        The sweep's folder.
    seeds : int
        Tessellations per normal stress: the scene's ``tessellation.seed`` and the next
        ``seeds - 1``; the table gives their mean and standard deviation.
    workers : int or None
        Local processes; None: the number of cores, at most the number of runs.
    dask : str or None
        The address of a dask distributed scheduler to run on instead.
    progress : bool or None
        Show a progress bar; None: only on a terminal.
    pictures : bool
        Render each run's pictures.
    reuse : bool
        Read back runs already finished in ``outdir`` with the same scene and dfem version
        instead of running them again.
    cache : RunCache or None
        A :class:`dfem.studies.runcache.RunCache`: its finished runs are read back (the
        rows say ``cached``), the others filed in it.

    Returns
    -------
    dict
        ``{"rows": [...], "mean": {...}}``: one row per run (``normal_stress``,
        ``peak_shear_stress``, ``residual_shear_stress`` [Pa], ``shear_displacement_at_peak``,
        ``dilation_at_peak`` [m], ``peak_reached``, ...) and the mean over seeds per normal
        stress (``normal_stress``, ``peak_mean``, ``peak_std`` [Pa], ``runs``).
    """
    if scene.test.kind != "direct_shear":
        raise DfemInputError("test.kind", scene.test.kind, 'an envelope needs "direct_shear"')
    check_seeds(seeds)
    out = Path(outdir)
    tasks = envelope_tasks(scene, normal_stresses, out, seeds=seeds, pictures=pictures,
                           reuse=reuse)
    out.mkdir(parents=True, exist_ok=True)
    results = run_tasks(tasks, workers=workers, dask=dask, progress=progress, cache=cache)
    return envelope_finish(scene, results, out)


def check_seeds(seeds) -> int:
    """``--seeds``: an integer >= 1 (DfemInputError naming the option otherwise)."""
    if isinstance(seeds, bool) or not isinstance(seeds, int) or seeds < 1:
        raise DfemInputError("--seeds", seeds, "must be an integer >= 1")
    return seeds


def envelope_tasks(scene: Scene, normal_stresses, out: Path, *, seeds: int = 1,
                   pictures: bool = False, reuse: bool = False) -> list[dict]:
    """The sweep's run tasks (one per normal stress and seed), for :func:`run_tasks`."""
    base_seed = scene.tessellation.seed
    return [
        task(
            scene,
            {"test.normal_stress": float(sn), "tessellation.seed": int(base_seed + k)},
            Path(out) / f"sn_{sn / 1e6:.3f}MPa_seed_{base_seed + k}",
            pictures=pictures,
            reuse=reuse,
        )
        for sn in normal_stresses
        for k in range(seeds)
    ]


def envelope_finish(scene: Scene, results: list[dict], out: Path) -> dict:
    """Rows, envelope.csv, envelope.png and the mean table from the runs' results."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows = [
        {
            "normal_stress": r["normal_stress"],
            "seed": r["overrides"]["tessellation.seed"],
            "peak_shear_stress": r["peak_shear_stress"],
            "residual_shear_stress": r["residual_shear_stress"],
            "shear_displacement_at_peak": r["shear_displacement_at_peak"],
            "dilation_at_peak": r["dilation_at_peak"],
            "peak_reached": bool(r.get("peak_reached", True)),
            # False when the consolidation hit its step cap (result.json's warnings say so);
            # a result.json written before the key existed reads as settled
            "consolidation_settled": bool(r.get("consolidation_settled", True)),
            "cracks_tension": r["cracks"]["tension"],
            "cracks_shear": r["cracks"]["shear"],
            "wall_time_s": r["wall_time_s"],
            # read back from an earlier sweep into the same folder (--reuse), not run again
            "reused": bool(r.get("reused", False)),
            # read from the run cache (dfem.studies.runcache), not run again
            "cached": bool(r.get("cached", False)),
        }
        for r in results
    ]
    write_csv(out / "envelope.csv", rows)
    table = summarise(rows)
    plot(scene, table, out / "envelope.png")
    return {"rows": rows, "mean": table}


def write_csv(path: Path, rows: list[dict]) -> None:
    from dfem.io.results import atomic_target

    with atomic_target(path) as tmp, open(tmp, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def summarise(rows: list[dict]) -> dict:
    """Mean and standard deviation of the peak over seeds, per normal stress."""
    sn = sorted({r["normal_stress"] for r in rows})
    mean, std, n, peaked = [], [], [], []
    for s in sn:
        at = [r for r in rows if r["normal_stress"] == s]
        p = np.array([r["peak_shear_stress"] for r in at])
        mean.append(float(p.mean()))
        std.append(float(p.std(ddof=1)) if len(p) > 1 else 0.0)
        n.append(len(p))
        # the runs whose peak a drop or a plateau confirmed (dfem.labtests.peak); the others'
        # value is their maximum up to max_shear_displacement
        peaked.append(sum(bool(r.get("peak_reached", True)) for r in at))
    return {"normal_stress": sn, "peak_mean": mean, "peak_std": std, "runs": n,
            "peaked": peaked}


def plot(scene: Scene, table: dict, path: Path, *, title: str | None = None) -> None:
    from dfem.io.plot import plot_envelope

    fig = plot_envelope(
        table["normal_stress"],
        table["peak_mean"],
        None,
        branches=analytic_branches(scene),
        title=title or scene.title,
        label="dfem (mean over seeds)" if max(table["runs"]) > 1 else "dfem",
        peaked=[k == n for k, n in zip(table.get("peaked", table["runs"]), table["runs"],
                                       strict=True)],
    )
    ax = fig.axes[0]
    if max(table["runs"]) > 1:
        ax.errorbar(
            np.array(table["normal_stress"]) * 1e-6,
            np.array(table["peak_mean"]) * 1e-6,
            yerr=np.array(table["peak_std"]) * 1e-6,
            fmt="none",
            ecolor="k",
            capsize=3,
        )
    from dfem.io.results import atomic_target

    with atomic_target(path) as tmp:
        fig.savefig(tmp)
    import matplotlib.pyplot as plt

    plt.close(fig)
