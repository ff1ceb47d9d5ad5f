"""The sweeps' worker processes (dfem envelope, dfem paper ...) run one numba thread each:
their parallelism is across runs, two runs at once on two cores."""

import os
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context

from dfem.studies.sweep import one_thread


def _numba_threads():
    import numba

    return numba.config.NUMBA_NUM_THREADS, numba.get_num_threads()


def _pool_threads(initializer):
    env = os.environ.pop("NUMBA_NUM_THREADS", None)  # the worker's own default, not ours
    try:
        with ProcessPoolExecutor(max_workers=1, mp_context=get_context("spawn"),
                                 initializer=initializer) as pool:
            return pool.submit(_numba_threads).result()
    finally:
        if env is not None:
            os.environ["NUMBA_NUM_THREADS"] = env


def test_sweep_workers_start_numba_with_one_thread():
    assert _pool_threads(one_thread) == (1, 1)
    # without the initializer numba starts a thread per core: the test can tell them apart
    # on a machine with more than one core
    if (os.cpu_count() or 1) > 1:
        assert _pool_threads(None)[0] > 1


def test_paper_and_sweeps_default_to_a_run_per_core(monkeypatch):
    """No --workers: as many runs at once as cores (two on a 2-core machine)."""
    import dfem.studies.sweep as sweep

    seen = {}

    class Pool:
        def __init__(self, max_workers, mp_context, initializer):
            seen["workers"], seen["init"] = max_workers, initializer

        def __enter__(self):
            raise RuntimeError("stop")  # only the pool's set-up is under test

        def __exit__(self, *a):
            return False

    monkeypatch.setattr(sweep, "ProcessPoolExecutor", Pool)
    monkeypatch.setattr(os, "cpu_count", lambda: 2)
    try:
        sweep.run_tasks([{"sets": {}}] * 5)
    except RuntimeError:
        pass
    assert seen == {"workers": 2, "init": one_thread}
