"""Shared test set-up: every test gets its own empty run cache (dfem.labtests.runcache), so
no test reads runs another test (or the user's own ``dfem paper``) filed, whatever the
order or the process the tests run in."""

import pytest


@pytest.fixture(autouse=True)
def _own_run_cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("DFEM_RUN_CACHE", str(tmp_path_factory.mktemp("run_cache")))
