"""Shared test set-up: every test gets its own empty run cache (dfem.studies.runcache), so
no test reads runs another test (or the user's own ``dfem paper``) filed, whatever the
order or the process the tests run in."""

import os

import pytest

# Threads waiting at the end of a numba OpenMP region sleep instead of spinning. The suite
# runs on two workers, and either may start a two-thread kernel (test_reliability_hard.py,
# test_contact_kernels.py, ...): with libgomp's default wait, which spins first, a waiting
# thread burns the core that the other worker or its own partner thread needs. Six files
# with two-thread tests took 52-101 s on two workers with the default, 12.8 s passive
# (`pytest -n 2 tests/test_reliability_hard.py tests/test_contact_kernels.py
# tests/test_sweep_threads.py tests/test_contact_interface.py tests/test_reliability_fuzz.py
# tests/test_recommended_setup.py`). Set before numba loads its OpenMP layer; the xdist
# workers and the CLI subprocesses inherit it. Only the waiting changes, not the arithmetic.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")


@pytest.fixture(autouse=True)
def _own_run_cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("DFEM_RUN_CACHE", str(tmp_path_factory.mktemp("run_cache")))


def pytest_configure(config):
    """With pytest-xdist (``-n 2``): the controller compiles the kernels once (or loads
    them) before the workers start, so they do not compile the same kernels side by side
    on both cores, and numba's cache (one folder, dfem.jit_cache) is filled by one process."""
    workers = getattr(config.option, "numprocesses", None)
    if workers and not hasattr(config, "workerinput"):
        from dfem.labtests.warmup import compile_kernels

        compile_kernels()
