"""Sweeps of laboratory runs: on local processes or on a dask distributed cluster.

Every run of a sweep is one scene with ``--set``-style overrides; a worker loads nothing
but the scene's plain data, so the same task runs in a local process pool or on a remote
dask worker. Each run is single-threaded (the sweep's parallelism is across runs).
"""

from __future__ import annotations

import os
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path


def run_task(task: dict) -> dict:
    """Run one scene (plain data + overrides); returns its result dictionary.

    ``task = {"scene": dict, "sets": dict, "outdir": str | None, "pictures": bool}``.
    Module level, so process pools and dask can pickle it by reference.
    """
    import time

    from dfem.labtests.run import run_scene
    from dfem.scene import apply_overrides, scene_from_dict

    data = apply_overrides(task["scene"], {**task["sets"], "solver.threads": 1})
    scene = scene_from_dict(data)
    if task.get("reuse") and task.get("outdir"):
        done = finished_run(task["outdir"], scene)
        if done is not None:
            done["overrides"] = task["sets"]
            return done
    cache, key = _cache_of(task, scene)
    if cache is not None:
        hit = cache.get(key, task["outdir"])
        if hit is not None:
            hit["overrides"] = task["sets"]
            return hit
    cpu0 = time.process_time()
    res = run_scene(scene, task.get("outdir"), progress=False, pictures=task.get("pictures", False))
    # CPU seconds of the whole run in this process (set-up, loop, outputs): unlike the loop's
    # wall time it does not grow when other work shares the cores
    res["process_cpu_s"] = time.process_time() - cpu0
    res["overrides"] = task["sets"]
    if cache is not None:  # finished: filed whole (dfem.studies.runcache)
        cache.put(key, task["outdir"])
    return res


def _cache_of(task: dict, scene):
    """(RunCache, key) of a task with a run cache and an output folder, else (None, None)."""
    from dfem.studies.runcache import RunCache, run_key

    cache = RunCache.from_spec(task.get("cache"))
    if cache is None or not task.get("outdir"):
        return None, None
    return cache, run_key(scene, pictures=task.get("pictures", False))


def finished_run(outdir, scene) -> dict | None:
    """The ``result.json`` of ``outdir`` if it is a finished run of exactly this scene by
    this dfem version (its ``scene_sha256`` and ``dfem_version``), else None. The result
    comes back with ``"reused": True`` and no ``process_cpu_s`` (nothing ran)."""
    import json
    from pathlib import Path

    from dfem import __version__
    from dfem.scene import scene_fingerprint

    path = Path(outdir) / "result.json"
    try:
        res = json.loads(path.read_text())
    except (OSError, ValueError):  # not there, or cut short: run it
        return None
    if not isinstance(res, dict) or res.get("dfem_version") != __version__ \
            or res.get("scene_sha256") != scene_fingerprint(scene):
        return None
    res["reused"] = True
    res["process_cpu_s"] = None
    return res


def run_task_or_error(task: dict) -> dict:
    """:func:`run_task`, but a run that fails (bad input, instability) returns
    ``{"error": message, "error_type": name, "overrides": ...}`` instead of raising, so one
    failed run of a sweep does not discard the others."""
    from dfem.errors import DfemInputError, InstabilityError

    try:
        return run_task(task)
    except (DfemInputError, InstabilityError) as exc:
        return {"error": str(exc), "error_type": type(exc).__name__, "overrides": task["sets"]}


def run_tasks(
    tasks: list[dict],
    *,
    workers: int | None = None,
    dask: str | None = None,
    progress: bool | None = None,
    keep_going: bool = False,
    cache=None,
) -> list[dict]:
    """Run every task; results in task order.

    ``workers``: local processes (default: the number of cores, at most the task count);
    ``dask``: the address of a dask distributed scheduler (e.g. ``tcp://127.0.0.1:8786``),
    which takes precedence. ``keep_going``: a failed run gives an ``{"error": ...}`` result
    (:func:`run_task_or_error`) instead of raising. ``cache``: a
    :class:`dfem.studies.runcache.RunCache` for the tasks that name none.
    """
    fn = run_task_or_error if keep_going else run_task
    if cache is not None:
        tasks = [t if t.get("cache") else {**t, "cache": cache.spec()} for t in tasks]
    if dask:
        from distributed import Client

        with Client(dask, timeout="30s") as client:
            futures = client.map(fn, tasks, pure=False)
            return _gather(futures, client, progress)
    n = workers or min(len(tasks), os.cpu_count() or 1)
    if n <= 1:
        return [fn(t) for t in _bar(tasks, progress)]
    # spawn: a forked child would inherit the parent's OpenMP/TBB thread pool state
    with ProcessPoolExecutor(max_workers=n, mp_context=get_context("spawn"),
                             initializer=one_thread) as pool:
        futs = [pool.submit(fn, t) for t in tasks]
        out = []
        for f in _bar(futs, progress):
            out.append(f.result())
        return out


def one_thread() -> None:
    """Process pool initializer: one numba thread in each worker process. The sweep's
    parallelism is across runs, so a worker with numba's default pool (a thread per core)
    would start threads that only compete with the other workers for the same cores. Set
    before numba is imported in the worker (a spawned process imports it with the first
    run); ``solver.threads = 1`` of every task keeps it at one if numba came first."""
    os.environ["NUMBA_NUM_THREADS"] = "1"


def _gather(futures, client, progress):
    from distributed import wait

    wait(futures)
    return client.gather(futures)


def _bar(items, progress):
    import sys

    if progress is None:
        progress = sys.stderr.isatty()
    if not progress:
        return items
    from tqdm import tqdm

    return tqdm(items, desc="runs", unit="run", leave=False, file=sys.stderr)


def task(scene, sets: dict, outdir: str | Path | None, *, pictures: bool = False,
         reuse: bool = False) -> dict:
    """A task for :func:`run_tasks` from a Scene (or plain dict) and overrides.

    ``reuse``: if ``outdir`` already holds a finished run of the same scene by the same dfem
    version (:func:`finished_run`), return its result instead of running again."""
    data = scene if isinstance(scene, dict) else scene.model_dump(mode="python", exclude_none=True)
    return {
        "scene": data,
        "sets": dict(sets),
        "outdir": None if outdir is None else str(outdir),
        "pictures": pictures,
        "reuse": bool(reuse),
    }
