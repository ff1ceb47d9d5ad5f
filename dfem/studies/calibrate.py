"""Back-calculate a scene parameter (the flaw cohesion by default) to a target UCS.

As the paper's section 5 does by trial and error, but automatic: UCS rises monotonically
with the flaw cohesion, so a bracketing secant (regula falsi with the Illinois correction)
on ``UCS(p) - target`` converges in a handful of UCS runs. Each evaluation is a full UCS
run; the first two (at 0.5 x and 1.5 x the scene's value) run in parallel. The result is
accepted when the UCS is within ``tol`` (default 0.5 %, half the 1 % the issue asks, so
the reported UCS keeps a margin) of the target.

Writes ``calibration.json`` (every evaluation and the answer) and ``calibration.png`` (the
parameter-UCS curve, the paper's Fig. 8).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from dfem.errors import DfemInputError
from dfem.scene import Scene, apply_overrides, scene_from_dict
from dfem.studies.sweep import run_tasks, task


def _get(scene: Scene, key: str) -> float:
    node = scene.model_dump(mode="python")
    for p in key.split("."):
        if isinstance(node, list) and p.isdigit() and int(p) < len(node):
            node = node[int(p)]
        elif isinstance(node, dict) and p in node:
            node = node[p]
        else:
            raise DfemInputError("--param", key, "must name a numeric scene key")
    if not isinstance(node, int | float) or isinstance(node, bool):
        raise DfemInputError("--param", key, f"must name a numeric scene key (it is {node!r})")
    return float(node)


def _valid(scene: Scene, param: str, value: float) -> bool:
    """Whether the scene with ``param`` = ``value`` passes validation."""
    try:
        scene_from_dict(apply_overrides(scene.model_dump(mode="python"), {param: value}))
    except DfemInputError:
        return False
    return True


def _lowest_valid(scene: Scene, param: str, value: float, valid: float) -> float:
    """``value`` if the scene allows it, else the lowest value in (value, valid] that it
    allows (to 1e-4 relative; ``valid`` must be allowed). A scene can bound the parameter
    from below through another key: the linear softening law needs T <= c / tan(phi), so a
    cohesion below T tan(phi) is an input error and is not tried."""
    if _valid(scene, param, value):
        return value
    bad, good = value, valid
    while good - bad > 1e-4 * good:
        mid = 0.5 * (bad + good)
        bad, good = (bad, mid) if _valid(scene, param, mid) else (mid, good)
    return good


def calibrate(
    scene: Scene,
    target_ucs: float,
    outdir: str | Path,
    *,
    param: str = "materials.flaw.cohesion",
    tol: float = 0.005,
    max_runs: int = 10,
    workers: int | None = None,
    progress: bool | None = None,
    cache=None,
) -> dict:
    """Find the value of a scene key that gives a target UCS.

    Runs the UCS test of the scene at trial values of ``param`` (a bracket, then the
    Illinois variant of the secant method) until the UCS is within ``tol`` of the target;
    writes ``calibration.json`` and ``calibration.png`` into ``outdir``.

    Parameters
    ----------
    scene : Scene
        A scene with ``test.kind = "ucs"``; its value of ``param`` is the starting point.
    target_ucs : float
        The UCS to reach [Pa], > 0.
    outdir : str or Path
        The calibration's folder (one run folder per trial).
    param : str
        The scene key varied (a dotted path, as ``--set``), default the flaw cohesion
        ``materials.flaw.cohesion`` [Pa]; its starting value must be > 0.
    tol : float
        Relative tolerance on the UCS [-].
    max_runs : int
        At most this many UCS runs.
    workers : int or None
        Local processes for the bracketing runs.
    progress : bool or None
        Show a progress bar; None: only on a terminal.
    cache : RunCache or None
        A :class:`dfem.studies.runcache.RunCache`: the UCS runs it holds are read back
        (``runs_cached`` counts them), the others filed in it.

    Returns
    -------
    dict
        ``param``, ``target_ucs`` [Pa], ``value`` (the best value of ``param``), ``ucs``
        [Pa] (its UCS), ``relative_error``, ``converged`` and ``evaluations`` (every trial);
        ``error`` when no trial bracketed the target.
    """
    if scene.test.kind != "ucs":
        raise DfemInputError("test.kind", scene.test.kind, 'calibration runs the "ucs" test')
    if not np.isfinite(target_ucs) or target_ucs <= 0:
        raise DfemInputError("--target-ucs", target_ucs, "must be a stress > 0 [Pa]")
    p0 = _get(scene, param)
    if p0 <= 0:
        raise DfemInputError(param, p0, "calibration needs a positive starting value")
    apply_overrides(scene.model_dump(mode="python"), {param: p0})  # key path is valid
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    evals: list[tuple[float, float]] = []
    cached = []

    def run(values):
        tasks = [
            task(scene, {param: float(v)}, out / f"run_{len(evals) + i:02d}")
            for i, v in enumerate(values)
        ]
        res = run_tasks(tasks, workers=workers, progress=progress, cache=cache)
        for v, r in zip(values, res, strict=True):
            evals.append((float(v), float(r["ucs"])))
            cached.append(bool(r.get("cached")))
        return [r["ucs"] for r in res]

    lo, hi, f_lo, f_hi = _bracket(
        run, p0, target_ucs, lambda v, valid: _lowest_valid(scene, param, v, valid))
    # a target outside every UCS the parameter reached is a result, not an input error:
    # the runs so far are reported (calibration.json / .png) with converged = false
    bracketed = not (f_lo > 0 or f_hi < 0)
    side = 0
    best = min(evals, key=lambda e: abs(e[1] - target_ucs))
    while bracketed and abs(best[1] - target_ucs) > tol * target_ucs and len(evals) < max_runs:
        p = hi - f_hi * (hi - lo) / (f_hi - f_lo)
        f = run([p])[0] - target_ucs
        if f > 0:
            hi, f_hi = p, f
            if side == 1:
                f_lo *= 0.5  # Illinois: keep the stale end from stalling the secant
            side = 1
        else:
            lo, f_lo = p, f
            if side == -1:
                f_hi *= 0.5
            side = -1
        best = min(evals, key=lambda e: abs(e[1] - target_ucs))
    result = {
        "param": param,
        "target_ucs": float(target_ucs),
        "value": best[0],
        "ucs": best[1],
        "relative_error": abs(best[1] - target_ucs) / target_ucs,
        "converged": abs(best[1] - target_ucs) <= tol * target_ucs,
        "evaluations": [{"value": v, "ucs": u} for v, u in sorted(evals)],
        "runs_cached": sum(cached),
    }
    if not bracketed:
        u = [e[1] for e in evals]
        result["error"] = (
            f"target UCS {target_ucs * 1e-6:.4g} MPa not reached by {param} in"
            f" [{min(e[0] for e in evals):g}, {max(e[0] for e in evals):g}]: the UCS runs gave"
            f" {min(u) * 1e-6:.4g} to {max(u) * 1e-6:.4g} MPa"
        )
    from dfem.io.results import write_json

    write_json(out / "calibration.json", result)
    _plot(result, out / "calibration.png")
    return result


def _bracket(run, p0: float, target_ucs: float, lowest) -> tuple[float, float, float, float]:
    """(lo, hi, UCS(lo) - target, UCS(hi) - target): 0.5 and 1.5 x ``p0``, widened up to
    four times (halving lo, doubling hi) until the target lies between. ``lowest(v,
    valid)``: v, or the lowest value above it that the scene allows (:func:`_lowest_valid`);
    lo never goes below it."""
    lo, hi = lowest(0.5 * p0, p0), 1.5 * p0
    f_lo, f_hi = (u - target_ucs for u in run([lo, hi]))
    grow = 0
    while f_lo > 0 and grow < 4:  # target below the bracket
        lower = lowest(0.5 * lo, lo)
        if lower >= lo:  # the scene allows no lower value (e.g. a softening law's apex)
            break
        hi, f_hi = lo, f_lo
        lo = lower
        f_lo = run([lo])[0] - target_ucs
        grow += 1
    while f_hi < 0 and grow < 4:
        lo, f_lo = hi, f_hi
        hi = 2.0 * hi
        f_hi = run([hi])[0] - target_ucs
        grow += 1
    return lo, hi, f_lo, f_hi


def _plot(result: dict, path: Path) -> None:
    from dfem.io.plot import _plt
    from dfem.io.results import atomic_target

    plt = _plt()
    ev = result["evaluations"]
    v = np.array([e["value"] for e in ev])
    u = np.array([e["ucs"] for e in ev])
    fig, ax = plt.subplots(figsize=(6, 4.5), dpi=150)
    # stress-like parameters in MPa; anything else (an angle, a factor) as it is
    stressy = result["param"].rsplit(".", 1)[-1] in (
        "cohesion",
        "tensile_strength",
        "young_modulus",
    )
    f, unit = (1e-6, "MPa") if stressy else (1.0, "scene units")
    ax.plot(v * f, u * 1e-6, "o-", color="k", label="dfem UCS runs")
    ax.axhline(result["target_ucs"] * 1e-6, color="tab:red", ls="--", lw=1, label="target UCS")
    ax.plot(
        [result["value"] * f],
        [result["ucs"] * 1e-6],
        "*",
        ms=14,
        color="tab:red",
        label=f"calibrated: {result['value'] * f:.4g} {unit}",
    )
    ax.set_xlabel(f"{result['param']} [{unit}]")
    ax.set_ylabel("UCS [MPa]")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    with atomic_target(path) as tmp:
        fig.savefig(tmp)
    plt.close(fig)
