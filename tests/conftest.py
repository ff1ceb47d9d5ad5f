"""Shared test set-up: every test gets its own empty run cache (dfem.studies.runcache), so
no test reads runs another test (or the user's own ``dfem paper``) filed, whatever the
order or the process the tests run in."""

import pytest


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
