"""Where numba keeps dfem's compiled kernels: a folder keyed by the kernels' source.

numba's ``cache=True`` checks only the source file of the function it compiled, not the
files of the functions inlined into it: the contact pass in
``dfem/mechanics/kernels/contacts.py`` inlines the contact laws of ``kernels/coulomb.py`` and
``kernels/softening.py`` and the edge tracking of ``kernels/contact_track.py``, so after an
edit of one of those (or a ``git pull`` that changes one) the cached kernel would keep
running the old code, silently. dfem therefore
points numba's cache at a folder named after a hash of every dfem source file that holds
compiled code: any change to any of them starts a fresh cache, and switching back finds the
old one again.

The folder is ``$XDG_CACHE_HOME/dfem/numba/<hash>`` (``~/.cache/...`` by default). A
``NUMBA_CACHE_DIR`` the user set is left alone (then the caveat above is theirs).
``import dfem`` calls :func:`configure` (it reads files only; numba is not imported).
"""

from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent
#: the markers of a source file with compiled code
MARKERS = (b"@njit", b"@overload", b"@numba.")


def source_key(root: Path = PACKAGE) -> str:
    """A hash (16 hex digits) of the source files under ``root`` (dfem's package folder)
    that hold compiled code."""
    h = hashlib.sha256()
    for p in sorted(Path(root).rglob("*.py")):
        data = p.read_bytes()
        if any(m in data for m in MARKERS):
            h.update(p.relative_to(root).as_posix().encode())
            h.update(b"\0")
            h.update(data)
    return h.hexdigest()[:16]


def cache_dir() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "dfem" / "numba" / source_key()


def configure() -> str | None:
    """Point numba's cache at :func:`cache_dir` unless ``NUMBA_CACHE_DIR`` is set; returns
    the folder used (None when the user's setting stands or the folder cannot be made)."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return None
    path = str(cache_dir())
    try:
        os.makedirs(path, exist_ok=True)
    except OSError:  # no writable cache home: numba's own __pycache__ folders, as before
        return None
    os.environ["NUMBA_CACHE_DIR"] = path  # worker processes inherit it
    cfg = sys.modules.get("numba.core.config")
    if cfg is not None:  # numba imported before dfem: its config has read the environment
        cfg.CACHE_DIR = path
    return path


def numba_cache_dir() -> Path | None:
    """The folder numba caches into now (None: the ``__pycache__`` folders beside the
    source files)."""
    path = os.environ.get("NUMBA_CACHE_DIR")
    cfg = sys.modules.get("numba.core.config")
    if cfg is not None and getattr(cfg, "CACHE_DIR", None):
        path = cfg.CACHE_DIR
    return Path(path) if path else None


def kernels_cached(root: Path = PACKAGE) -> bool:
    """True if numba's cache holds the step loop
    (``dfem.mechanics.kernels.step.run_steps``) of this source: a run then loads its
    kernels instead of compiling them. numba files a function under a sub-folder named
    after the absolute folder of its source file, so each checkout has its own entries."""
    step = (Path(root) / "mechanics" / "kernels" / "step.py").resolve()
    base = numba_cache_dir()
    if base is None:
        where = step.parent / "__pycache__"
    else:  # as numba.core.caching._CacheLocator.get_suitable_cache_subpath names it
        sub = str(step.parent)
        where = base / f"{step.parent.name}_{hashlib.sha1(sub.encode()).hexdigest()}"
    return any(where.glob("step.run_steps-*.nbi"))
