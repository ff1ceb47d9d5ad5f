"""Load a run folder in one call (notebooks, scripts): ``run = load_run("out/ds")``.

>>> run = load_run("out/ds")                            # doctest: +SKIP
>>> run.result["peak_shear_stress"]                     # doctest: +SKIP
>>> run.history["shear_stress"]                         # doctest: +SKIP
>>> t, zones = run.frames[-1]                           # doctest: +SKIP  (pyvista grid)
>>> t, lines = run.contact_frames[-1]                   # doctest: +SKIP
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from dfem.io.history import read_history_csv
from dfem.io.vtu import CONTACTS_PART, ZONES_PART, PvdSeries


class LazyFrames(Sequence):
    """Sequence of ``(time [s], pyvista.UnstructuredGrid)``; each file is read on access
    (and cached)."""

    def __init__(self, folder: Path, entries: list[tuple[float, str]]):
        self._folder = folder
        self._entries = entries
        self._cache: dict[int, object] = {}

    def __len__(self) -> int:
        return len(self._entries)

    def __getitem__(self, i):
        if isinstance(i, slice):
            return [self[k] for k in range(*i.indices(len(self)))]
        i = range(len(self))[i]
        if i not in self._cache:
            import pyvista

            self._cache[i] = pyvista.read(self._folder / self._entries[i][1])
        return self._entries[i][0], self._cache[i]

    @property
    def files(self) -> list[Path]:
        return [self._folder / f for _, f in self._entries]


@dataclass
class Run:
    """A finished (or partly finished) run folder, read by :func:`dfem.load_run`.

    Attributes
    ----------
    folder : Path
        The run folder.
    result : dict
        The content of ``result.json`` ({} if absent).
    history : dict of str to ndarray
        The columns of ``history.csv`` by name, one value per history row, in SI units
        ([Pa], [m], [s]; docs/labtests.md lists each test's columns); {} if absent.
    frames : LazyFrames
        The zones' VTU frames: ``frames[i]`` is ``(time [s], pyvista.UnstructuredGrid)``,
        read on first use.
    contact_frames : LazyFrames
        The contacts' VTU frames, the same way.
    times : list of float
        The frame times [s].
    """

    folder: Path
    result: dict = field(default_factory=dict)
    history: dict = field(default_factory=dict)
    frames: LazyFrames | None = None
    contact_frames: LazyFrames | None = None
    times: list = field(default_factory=list)


def load_run(folder: str | Path, *, pvd: str = "run.pvd") -> Run:
    """Read a run folder: its result, history and the list of its VTU frames.

    Parameters
    ----------
    folder : str or Path
        The run folder ``dfem run -o`` (or :func:`dfem.run_scene`) wrote.
    pvd : str
        The frame list's file name in ``folder``.

    Returns
    -------
    Run
        ``result`` (``result.json``), ``history`` (``history.csv`` as arrays), ``frames`` and
        ``contact_frames`` (``(time [s], pyvista.UnstructuredGrid)``, each read from disk on
        first use) and the frame ``times`` [s]. Missing files give empty fields.

    Raises
    ------
    FileNotFoundError
        If ``folder`` is not a directory.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise FileNotFoundError(f"no run folder {folder}")
    res = folder / "result.json"
    hist = folder / "history.csv"
    series = PvdSeries.read(folder / pvd) if (folder / pvd).exists() else PvdSeries(pvd)
    zones = series.files(ZONES_PART)
    return Run(folder=folder,
               result=json.loads(res.read_text()) if res.exists() else {},
               history=read_history_csv(hist) if hist.exists() else {},
               frames=LazyFrames(folder, zones),
               contact_frames=LazyFrames(folder, series.files(CONTACTS_PART)),
               times=[t for t, _ in zones])


__all__ = ["LazyFrames", "Run", "load_run"]
