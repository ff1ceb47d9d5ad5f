"""Sphinx configuration of the dfem documentation site (``make docs``).

The narrative pages are the Markdown files beside this one (read by myst-parser); the API
reference is generated from ``dfem.__all__`` (``api.rst`` is written here at every build,
so a name added to the front door appears without editing the docs); the gallery is the
``plot_*.py`` scripts of ``examples/gallery/``, run by sphinx-gallery.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path.insert(0, str(ROOT))

# one thread for the gallery's runs: the build shares the machine with other work
os.environ.setdefault("NUMBA_NUM_THREADS", "1")
os.environ.setdefault("MPLBACKEND", "Agg")

import dfem  # noqa: E402

project = "dfem"
copyright = "the dfem authors"  # noqa: A001  (Sphinx's name for the setting)
release = dfem.__version__
version = release

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx.ext.intersphinx",
    "numpydoc",
    "myst_parser",
    "sphinx_gallery.gen_gallery",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build"]
templates_path = ["_templates"]

# Markdown: GitHub-style heading anchors, so the pages' `file.md#heading` links resolve
myst_heading_anchors = 6


# API reference
autosummary_generate = True
autodoc_typehints = "none"  # numpydoc's Parameters section carries the types and units
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

intersphinx_mapping = {}

# gallery
sphinx_gallery_conf = {
    "examples_dirs": str(ROOT / "examples" / "gallery"),
    "gallery_dirs": "gallery",
    "filename_pattern": r"/plot_",
    "download_all_examples": False,
    "remove_config_comments": True,
    "within_subsection_order": "FileNameSortKey",
    "reset_modules": ("matplotlib",),
    "abort_on_example_error": True,
}

html_theme = "pydata_sphinx_theme"
html_title = f"dfem {release}"
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
}
html_static_path: list[str] = []


def _public_names() -> list[str]:
    return [n for n in dfem.__all__ if n != "__version__"]


def write_api_page() -> None:
    """Write ``api.rst``: one autosummary of every name in ``dfem.__all__``."""
    import inspect

    groups: dict[str, list[str]] = {"Classes": [], "Functions": [], "Modules": []}
    for name in _public_names():
        obj = getattr(dfem, name)
        if inspect.ismodule(obj):
            groups["Modules"].append(name)
        elif inspect.isclass(obj):
            groups["Classes"].append(name)
        else:
            groups["Functions"].append(name)
    lines = [
        "API reference",
        "=============",
        "",
        "Every name below is ``dfem.NAME`` after ``import dfem`` (the front door,",
        "``dfem.__all__``); this page is generated from that list.",
        "",
        ".. currentmodule:: dfem",
        "",
    ]
    for title, names in groups.items():
        if not names:
            continue
        lines += [title, "-" * len(title), "", ".. autosummary::", "   :toctree: generated",
                  "   :nosignatures:", ""]
        lines += [f"   {n}" for n in names]
        lines.append("")
    lines += [
        "Version",
        "-------",
        "",
        ".. data:: __version__",
        "",
        f"   The installed dfem version, a string (here ``{dfem.__version__}``).",
        "",
    ]
    text = "\n".join(lines)
    page = DOCS / "api.rst"
    if not page.exists() or page.read_text() != text:
        page.write_text(text)


write_api_page()
