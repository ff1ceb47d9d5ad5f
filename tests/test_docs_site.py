"""The documentation site builds with no warning, and its API reference has every public name.

The build is Sphinx's own (``python -m sphinx -W --keep-going``, as ``make docs``), into a
temporary folder; the gallery's scripts are not executed here (``plot_gallery=0``): each
one runs in tests/test_gallery.py.
"""

from __future__ import annotations

import html
import inspect
import re
import subprocess
import sys
from pathlib import Path

import pytest

import dfem

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    out = tmp_path_factory.mktemp("site")
    r = subprocess.run(
        [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html",
         "-d", str(out / "doctrees"), "-D", "plot_gallery=0",
         str(ROOT / "docs"), str(out / "html")],
        cwd=ROOT, capture_output=True, text=True, timeout=900,
    )
    assert r.returncode == 0, f"sphinx failed or warned:\n{r.stdout[-4000:]}\n{r.stderr[-8000:]}"
    return out / "html"


def test_site_builds_without_warnings(site):
    for page in ["index", "user-guide", "scene-format", "labtests", "theory", "performance",
                 "api", "gallery/index"]:
        assert (site / f"{page}.html").is_file(), page


def test_every_public_name_has_a_reference_page(site):
    api = (site / "api.html").read_text()
    for name in dfem.__all__:
        if name == "__version__":
            assert "dfem.__version__" in api
            continue
        page = site / "generated" / f"dfem.{name}.html"
        assert page.is_file(), f"no reference page for dfem.{name}"
        assert f"generated/dfem.{name}.html" in api, f"dfem.{name} not listed on api.html"
        # the docstring is on the page: its first line up to any role (``:func:`x``` renders
        # as ``x()``), inline code as plain text, as the HTML text shows it
        first = (inspect.getdoc(getattr(dfem, name)) or "").splitlines()[0]
        plain = re.split(r":\w+:`", first)[0].replace("``", "").replace("'", "\u2019").split()
        assert len(plain) >= 3, f"dfem.{name}: docstring starts with markup: {first!r}"
        text = " ".join(html.unescape(re.sub(r"<[^>]+>", "", page.read_text())).split())
        assert " ".join(plain) in text, f"dfem.{name}: {first!r} not on its page"
