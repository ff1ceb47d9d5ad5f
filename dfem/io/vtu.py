"""VTU frames and the PVD time series of a run (meshio), written atomically.

Layout of a run folder (see docs/output.md)::

    run.pvd                      ParaView collection: per frame, part 0 = zones, part 1 =
                                 contacts, each DataSet with its real time [s]
    vtu/zones_<step>.vtu         blocks: deformable zones (triangles) + rigid blocks (polygons)
    vtu/contacts_<step>.vtu      contact points as line cells

``<step>`` is the solver step, zero-padded to 6 digits. Every file is written to a temporary
name beside it and renamed into place, so a reader never sees half a file; ``run.pvd`` is
rewritten (atomically) after each frame and lists only complete frames.

Model after meshio's ``TimeSeriesWriter``: :class:`PvdSeries` is the collection,
:class:`FrameWriter` the cadence (``output.vtu_every``) plus the final state.
"""

from __future__ import annotations

import time as _time
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dfem.io.fields import (
    STATE_NAMES,
    ContactArrays,
    contact_arrays,
    zone_block,
    zone_material_id,
    zone_stress_fields,
)
from dfem.io.results import atomic_target

ZONES_PART, CONTACTS_PART = 0, 1


def _xyz(a) -> np.ndarray:
    a = np.asarray(a, float).reshape(-1, 2)
    return np.column_stack([a, np.zeros(len(a))])


# ---------------------------------------------------------------------------- meshes
def zones_mesh(model, state, *, plane: str = "strain"):
    """The blocks of ``state`` as a meshio Mesh (points at the current positions).

    Cells: the m deformable zones first (``triangle``, cell i = zone i), then one
    ``polygon`` per rigid block (grouped by vertex count). Point data: ``displacement``,
    ``velocity`` (n, 3) [m, m/s], z = 0. Cell data: ``stress`` (6 components xx, yy, zz,
    xy, yz, xz) [Pa] tension positive, ``principal_max``, ``principal_min``, ``von_mises``
    [Pa], ``principal_max_dir``, ``principal_min_dir`` (unit vectors), ``block_id``,
    ``material_id`` (-1 rigid), ``body_id`` (-1 deformable); rigid cells carry zero stress.
    """
    import meshio

    m = model.zone_count
    f = zone_stress_fields(model, state.node_x, plane=plane)
    blk = zone_block(model)
    cells = [meshio.CellBlock("triangle", np.asarray(model.zone_nodes, np.int64))]
    data = {k: [v] for k, v in f.items()}
    data["block_id"] = [blk]
    data["material_id"] = [zone_material_id(model)]
    data["body_id"] = [np.full(m, -1, np.int64)]
    rigid = np.flatnonzero(np.asarray(model.block_body) >= 0)
    by_size: dict[int, list[int]] = {}
    for b in rigid:
        by_size.setdefault(len(model.block_loops[b]), []).append(int(b))
    for size, blocks in sorted(by_size.items()):
        k = len(blocks)
        cells.append(meshio.CellBlock(
            "polygon", np.array([model.block_loops[b] for b in blocks], np.int64).reshape(k, size)))
        for name, v in f.items():
            data[name].append(np.zeros((k, *v.shape[1:])))
        data["block_id"].append(np.array(blocks, np.int64))
        data["material_id"].append(np.full(k, -1, np.int64))
        data["body_id"].append(np.asarray(model.block_body, np.int64)[blocks])
    point_data = {"displacement": _xyz(state.node_x - model.node_x0),
                  "velocity": _xyz(state.node_v)}
    return meshio.Mesh(_xyz(state.node_x), cells, point_data=point_data, cell_data=data)


#: contact cell-data names -> ContactArrays attribute
CONTACT_FIELDS = {"normal_stress": "sigma_n", "shear_stress": "tau",
                  "normal_displacement": "un", "shear_displacement": "us", "state": "state",
                  "failure_mode": "fail", "failure_time": "fail_time", "mode": "mode",
                  "bonded": "bonded", "material_id": "material", "node_id": "node",
                  "active": "active", "damage": "damage"}


def contacts_mesh(arrays: ContactArrays):
    """Contact points as meshio ``line`` cells (one per half-edge a contact carries).

    Cell data, per line cell, from the cell's contact row: :data:`CONTACT_FIELDS` plus
    ``contact_id`` (the row) and ``position`` (3 components) [m] of the contact point.
    """
    import meshio

    q = len(arrays.cell_row)
    pts = _xyz(np.asarray(arrays.seg, float).reshape(-1, 2))
    cells = [meshio.CellBlock("line", np.arange(2 * q, dtype=np.int64).reshape(q, 2))]
    r = arrays.cell_row
    data = {name: [np.asarray(getattr(arrays, attr))[r]] for name, attr in
            CONTACT_FIELDS.items()}
    data["contact_id"] = [np.asarray(r, np.int64)]
    data["position"] = [_xyz(np.asarray(arrays.position).reshape(-1, 2)[r])]
    return meshio.Mesh(pts, cells, cell_data=data)


def contact_field_data(arrays: ContactArrays) -> dict:
    """Field data naming the codes: ``state_<name>`` and ``material_<name>`` -> code."""
    fd = {f"state_{name}": np.array([code], np.int32) for code, name in STATE_NAMES.items()}
    for k, name in enumerate(arrays.material_names):
        fd[f"material_{name}"] = np.array([k], np.int32)
    return fd


# ---------------------------------------------------------------------------- files
def _field_data_xml(field_data: dict) -> bytes:
    parts = []
    for name, v in field_data.items():
        v = np.atleast_1d(np.asarray(v))
        if v.dtype.kind == "f":
            typ, txt = "Float64", " ".join(repr(float(x)) for x in v)
        else:
            typ, txt = "Int64", " ".join(str(int(x)) for x in v)
        parts.append(f'<DataArray type="{typ}" Name="{name}" NumberOfTuples="{len(v)}" '
                     f'format="ascii">{txt}</DataArray>')
    return ("<FieldData>" + "".join(parts) + "</FieldData>").encode()


def write_vtu(path: str | Path, mesh, *, field_data: dict | None = None,
              compression: str | None = "zlib") -> None:
    """Write a meshio Mesh as VTU atomically; ``field_data`` (name -> numbers) is added as
    VTK FieldData (meshio 5.3 does not write it), e.g. ``TimeValue``, which ParaView reads."""
    import meshio

    with atomic_target(path) as tmp:
        meshio.vtu.write(tmp, mesh, binary=True, compression=compression)
        if field_data:
            raw = Path(tmp).read_bytes()
            tag = b"<UnstructuredGrid>"
            i = raw.index(tag) + len(tag)
            Path(tmp).write_bytes(raw[:i] + _field_data_xml(field_data) + raw[i:])


@dataclass(frozen=True)
class PvdEntry:
    """One DataSet of a PVD collection: time [s], part, file (relative to the .pvd)."""

    time: float
    part: int
    file: str
    name: str = ""


class PvdSeries:
    """A ParaView collection (.pvd), rewritten atomically by :meth:`write`."""

    def __init__(self, path: str | Path, entries=()):
        self.path = Path(path)
        self.entries: list[PvdEntry] = list(entries)

    @classmethod
    def read(cls, path: str | Path) -> PvdSeries:
        """Parse an existing collection."""
        root = ET.parse(path).getroot()
        out = []
        for ds in root.iter("DataSet"):
            a = ds.attrib
            out.append(PvdEntry(float(a.get("timestep", 0.0)), int(a.get("part", 0)),
                                a["file"], a.get("name", "")))
        return cls(path, out)

    def add(self, time: float, file: str, *, part: int = 0, name: str = "") -> None:
        self.entries.append(PvdEntry(float(time), int(part), str(file), name))

    def times(self) -> list[float]:
        """Distinct times [s] in order."""
        return sorted({e.time for e in self.entries})

    def files(self, part: int = 0) -> list[tuple[float, str]]:
        """(time, file) of one part, in time order."""
        return sorted((e.time, e.file) for e in self.entries if e.part == part)

    def write(self) -> None:
        lines = ['<?xml version="1.0"?>',
                 '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
                 "  <Collection>"]
        for e in self.entries:
            name = f' name="{e.name}"' if e.name else ""
            lines.append(f'    <DataSet timestep="{e.time!r}" group="" part="{e.part}"'
                         f' file="{e.file}"{name}/>')
        lines += ["  </Collection>", "</VTKFile>", ""]
        with atomic_target(self.path) as tmp:
            Path(tmp).write_text("\n".join(lines))


# ---------------------------------------------------------------------------- frames
class FrameWriter:
    """Writes ``vtu/zones_<step>.vtu`` (+ ``contacts_<step>.vtu``) and ``run.pvd``.

    Parameters
    ----------
    folder : run output folder.
    every : int
        ``output.vtu_every``: a frame whenever the step reaches the next multiple of
        ``every`` (0 = final state only, via :meth:`write_final`).
    plane : {"strain", "stress"}, the blocks' plane assumption (out-of-plane stress).
    resume : bool, keep the frames listed in an existing ``run.pvd``.

    background : bool
        (``dfem run`` sets it.) Compress and write the files on a thread of their own while
        the solver goes on
        (its compiled loop releases the GIL, and zlib does too): the caller's thread only
        builds the frame's arrays, which share no memory with the state or the contacts
        (a ``ContactArrays`` passed in is the caller's to leave alone until the next
        :meth:`flush`). At most one frame is in flight;
        :meth:`flush` waits for it, and :meth:`write_final` and :meth:`close` end with one.
        ``run.pvd`` lists a frame once both of its files are in place, as without it.

    Call :meth:`maybe_write` after every chunk of steps (it is cheap when no frame is due)
    and :meth:`write_final` at the end (writes the final state unless it is already the last
    frame). :attr:`seconds` is the wall time the caller's thread spent on frames [s] (with
    ``background``, building them and waiting for the one before), :attr:`write_seconds`
    the time spent compressing and writing them, on whichever thread.
    """

    def __init__(self, folder: str | Path, *, every: int = 2000, plane: str = "strain",
                 compression: str | None = "zlib", resume: bool = False,
                 pvd_name: str = "run.pvd", subdir: str = "vtu", background: bool = False):
        if int(every) < 0:
            raise ValueError(f"output.vtu_every must be >= 0, not {every}")
        self.folder = Path(folder)
        self.every = int(every)
        self.plane = plane
        self.compression = compression
        self.subdir = subdir
        pvd = self.folder / pvd_name
        self.series = PvdSeries.read(pvd) if resume and pvd.exists() else PvdSeries(pvd)
        self.last_step: int | None = None
        self._next = 0
        self.seconds = 0.0
        self.write_seconds = 0.0
        self.frames_written = 0
        self.background = bool(background)
        self._pool = None  # the writer thread, started with the first frame
        self._pending = None  # the Future of the frame in flight

    def due(self, step: int) -> bool:
        """True when ``step`` has reached the next frame of the cadence."""
        return self.every > 0 and step >= self._next

    def maybe_write(self, model, state, contacts=None) -> bool:
        """Write a frame if one is due; returns whether it did."""
        if self.due(state.step) and state.step != self.last_step:
            self.write(model, state, contacts)
            return True
        return False

    def write_final(self, model, state, contacts=None) -> None:
        """Write the final state (always, unless it is already the last frame) and wait
        until every frame is on disk."""
        if state.step != self.last_step:
            self.write(model, state, contacts)
        self.flush()

    close = write_final

    def flush(self) -> None:
        """Wait for the frame in flight (re-raising what went wrong in writing it) and stop
        the writer thread; the next frame starts it again. ``run.pvd`` then lists every
        frame written (a checkpoint records it)."""
        t0 = _time.perf_counter()
        try:
            self._wait()
        finally:
            if self._pool is not None:
                self._pool.shutdown(wait=True)
                self._pool = None
            self.seconds += _time.perf_counter() - t0

    def _wait(self) -> None:
        if self._pending is not None:
            fut, self._pending = self._pending, None
            fut.result()

    def write(self, model, state, contacts=None) -> None:
        """Write the frame of ``state`` (``contacts``: Contacts, ContactArrays or None); with
        ``background`` the files follow on the writer thread."""
        t0 = _time.perf_counter()
        step, t = int(state.step), float(state.time)
        tag = f"{step:06d}"
        fd = {"TimeValue": np.array([t]), "step": np.array([step])}
        rel = f"{self.subdir}/zones_{tag}.vtu"
        files = [(rel, ZONES_PART, "zones", zones_mesh(model, state, plane=self.plane), fd)]
        if contacts is not None:
            arr = contacts if isinstance(contacts, ContactArrays) else contact_arrays(
                contacts, state.node_x)
            files.append((f"{self.subdir}/contacts_{tag}.vtu", CONTACTS_PART, "contacts",
                          contacts_mesh(arr), {**fd, **contact_field_data(arr)}))
        if self.background:
            # the solver goes on changing the state in place while the thread writes: the
            # meshes hold no array of the state or the contacts (zones_mesh and
            # contact_arrays build their own; tests/test_output_vtu.py checks it)
            self._wait()  # one frame in flight at most
            if self._pool is None:
                from concurrent.futures import ThreadPoolExecutor

                self._pool = ThreadPoolExecutor(max_workers=1,
                                                thread_name_prefix="dfem-vtu")
            self._pending = self._pool.submit(self._write_files, t, files)
        else:
            self._write_files(t, files)
        self.last_step = step
        if self.every > 0:
            self._next = (step // self.every + 1) * self.every
        self.frames_written += 1
        self.seconds += _time.perf_counter() - t0

    def _write_files(self, t: float, files: list) -> None:
        """Compress and write a frame's files, then list them in ``run.pvd``."""
        t0 = _time.perf_counter()
        for r, _, _, mesh, fdata in files:
            write_vtu(self.folder / r, mesh, field_data=fdata, compression=self.compression)
        names = {r for r, _, _, _, _ in files}
        self.series.entries = [e for e in self.series.entries if e.file not in names]
        for r, part, name, _, _ in files:
            self.series.add(t, r, part=part, name=name)
        self.series.write()
        self.write_seconds += _time.perf_counter() - t0


#: the name ``dfem.labtests.run`` looks for
RunFrames = FrameWriter

__all__ = ["CONTACT_FIELDS", "FrameWriter", "PvdEntry", "PvdSeries", "RunFrames",
           "contact_field_data", "contacts_mesh", "write_vtu", "zones_mesh"]
