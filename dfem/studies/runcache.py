"""A cache of finished runs for the studies (``dfem paper``, ``envelope``, ``calibrate``,
``biaxial-envelope``): an unchanged run is read back, not run again.

An entry is the whole run folder of one finished run (``result.json``, ``history.csv``,
pictures when asked for), filed under a key that hashes

- the scene's canonical content (every key with its default filled in, after every
  override: the tessellation seed, the normal stress, ``solver.threads`` ...),
- whether the run draws pictures (its folder holds them or not),
- dfem's version (``dfem.__version__``) and a hash of dfem's source: every ``.py`` file of
  the package except the modules that only arrange runs and report them
  (:data:`NOT_IN_KEY`). An edited kernel, contact law or template therefore misses the
  cache, as switching back to the old source finds the old entries again.

An entry is written only when its run has finished: the run folder is copied into a
temporary folder beside the entries and renamed into place (``os.replace``, atomic on one
file system), so a ``kill -9`` at any moment leaves whole entries or none, and a rerun of
the study runs only what is missing. A hit copies the entry into the run's output folder,
so the study's folders look as if the run had just been made.

The cache lives in ``$DFEM_RUN_CACHE`` if set, else ``$XDG_CACHE_HOME/dfem/runs``
(``~/.cache/dfem/runs``). Deleting the folder (or any entry) is always safe.

``--reuse`` (dfem.studies.sweep.finished_run) is older and narrower: it reads back a run
finished in the same output folder with the same scene and version, whatever the source.
Both may be on; ``--reuse`` is asked first.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import shutil
import uuid
from pathlib import Path

ENV = "DFEM_RUN_CACHE"
PACKAGE = Path(__file__).resolve().parents[1]
#: the modules that arrange runs and write reports: a run's result does not depend on them
#: (they read results, they do not make them), so editing a report keeps the cache
NOT_IN_KEY = frozenset({
    "cli.py",
    "studies/paper.py",
    "studies/paper_report.py",
    "studies/paper_figures.py",
    "studies/envelope.py",
    "studies/calibrate.py",
    "studies/biaxial_envelope.py",
    "studies/compare.py",
    "studies/runcache.py",
})


def default_root() -> Path:
    env = os.environ.get(ENV)
    if env:
        return Path(env).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "dfem" / "runs"


def source_key(root: Path = PACKAGE) -> str:
    """A hash (16 hex digits) of every ``.py`` file under ``root`` (dfem's package folder)
    except :data:`NOT_IN_KEY`. The files are read again whenever one's size or modification
    time changed (a stat of each file per call, not a read)."""
    base = Path(root).resolve()
    files = []
    for p in sorted(base.rglob("*.py")):
        rel = p.relative_to(base).as_posix()
        if rel not in NOT_IN_KEY and "__pycache__" not in rel:
            st = p.stat()
            files.append((rel, st.st_size, st.st_mtime_ns))
    return _hash_files(str(base), tuple(files))


@functools.lru_cache(maxsize=8)
def _hash_files(base: str, files: tuple) -> str:
    h = hashlib.sha256()
    for rel, _, _ in files:
        h.update(rel.encode())
        h.update(b"\0")
        h.update((Path(base) / rel).read_bytes())
    return h.hexdigest()[:16]


def run_key(scene, *, pictures: bool) -> str:
    """The cache key (SHA-256 hex) of a run of ``scene`` (a validated Scene)."""
    from dfem import __version__

    text = json.dumps(
        {"scene": scene.model_dump(mode="json"), "pictures": bool(pictures),
         "dfem_version": __version__, "source": source_key()},
        sort_keys=True, separators=(",", ":"),
    )
    return hashlib.sha256(text.encode()).hexdigest()


class RunCache:
    """The cache folder ``root``. ``refresh``: never read, still write (a run that must be
    made again, ``dfem paper --only``). Plain data (a dict) travels in the sweep's tasks:
    :meth:`spec` / :meth:`from_spec`."""

    def __init__(self, root: str | Path | None = None, *, refresh: bool = False):
        self.root = Path(root) if root is not None else default_root()
        self.refresh = bool(refresh)

    def spec(self) -> dict:
        return {"root": str(self.root), "refresh": self.refresh}

    @classmethod
    def from_spec(cls, spec: dict | None) -> RunCache | None:
        return None if not spec else cls(spec["root"], refresh=spec.get("refresh", False))

    def refreshing(self) -> RunCache:
        return RunCache(self.root, refresh=True)

    def entry(self, key: str) -> Path:
        return self.root / key[:2] / key

    def get(self, key: str, outdir: str | Path) -> dict | None:
        """The finished run's result (``"cached": True``) with its folder copied into
        ``outdir``; None when there is no entry (or ``refresh``)."""
        if self.refresh:
            return None
        src = self.entry(key)
        try:
            res = json.loads((src / "result.json").read_text())
        except (OSError, ValueError):
            return None
        shutil.copytree(src, outdir, dirs_exist_ok=True)
        res["cached"] = True
        res["process_cpu_s"] = None  # nothing ran
        return res

    def put(self, key: str, outdir: str | Path) -> None:
        """File the finished run folder ``outdir`` under ``key``: copied into a temporary
        folder, then renamed into place (whole or not at all). An entry already there (a
        parallel run of the same scene) is kept. A cache that cannot be written costs the
        reuse, not the run."""
        final = self.entry(key)
        if final.exists():
            return
        self._clear_orphans()
        tmp = self.root / ".tmp" / f"{key}.{os.getpid()}.{uuid.uuid4().hex[:8]}"
        try:
            final.parent.mkdir(parents=True, exist_ok=True)
            tmp.parent.mkdir(parents=True, exist_ok=True)
            shutil.copytree(outdir, tmp, ignore=shutil.ignore_patterns("checkpoints"))
            os.replace(tmp, final)
        except OSError:  # not writable, disk full, or the same entry renamed in first
            shutil.rmtree(tmp, ignore_errors=True)

    def _clear_orphans(self) -> None:
        """Remove the temporary folders of processes that died before their rename."""
        for t in (self.root / ".tmp").glob("*.*.*"):
            try:
                os.kill(int(t.name.split(".")[1]), 0)
            except ProcessLookupError:
                shutil.rmtree(t, ignore_errors=True)
            except (ValueError, OSError):  # not ours to judge (another user's pid)
                pass

    def entries(self) -> int:
        """The number of finished runs in the cache."""
        return sum(1 for _ in self.root.glob("??/*/result.json"))


def report_text(results: dict) -> str:
    """``dfem paper``'s statement of what the run cache supplied (its results dict)."""
    n, k = results["runs"], results.get("runs_cached", 0)
    text = f"{k} of the {n} direct shear runs"
    if "ucs_runs" in results:
        text += (f" and {results['ucs_runs_cached']} of the {results['ucs_runs']} UCS runs"
                 " of the calibration")
    text += (" were read from the run cache (the same scene, dfem version and source;"
             " docs/labtests.md, \"The run cache\")")
    if results.get("only"):
        text += f"; `--only {','.join(results['only'])}` made its runs again"
    if k or results.get("ucs_runs_cached"):
        text += ", so the time above is not the cost of the whole reproduction"
    return text + "."


def from_cli(no_cache: bool) -> RunCache | None:
    """The CLI's cache: the default folder unless ``--no-cache``."""
    return None if no_cache else RunCache()
