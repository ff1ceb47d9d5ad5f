"""Checkpoints of a running laboratory test: the complete state, atomically, no pickle.

``dfem run SCENE -o DIR --checkpoint-every N`` writes ``DIR/checkpoints/ckpt_<step>.npz``
at the first chunk boundary of the run loop at or after every multiple of N steps (chunks
are ``output.history_every`` steps). Each file is one ``numpy.savez`` archive of plain
numeric arrays plus ``header``: UTF-8 JSON stored as a uint8 array (scene, history rows so
far, lab-test stage, frame writer position, counters). It is written to a temporary name
beside its target and renamed into place; the last two are kept. Loading uses
``numpy.load(allow_pickle=False)``, so a checkpoint cannot carry code.

``dfem run SCENE -o DIR --resume`` rebuilds the test from the scene, restores every array
(State, solver energy accumulators and scratch, model controls changed by a stage, Contacts
buffers, counters and crack lists, lab stage) and continues: on one thread the result is
bit for bit the uninterrupted run's.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from dfem.errors import DfemInputError

FORMAT = "dfem-checkpoint"
#: 2: the servo table gained the PI state and the constant-stiffness target (8 columns);
#: 3: the contact buffers gained the softening law's columns (cp 10, cs 11) and
#:    Contacts.node_home the home of each node side (9 columns)
VERSION = 3
KEEP = 2  #: checkpoints kept in the folder
SUBDIR = "checkpoints"

_STATE = ("node_x", "node_v", "node_f", "body_q", "body_v", "body_f")
#: model arrays a loading stage may replace (Model.with_controls)
_CONTROLS = ("node_mode", "node_vpres", "node_fe", "body_mode", "body_vpres", "body_fe")
_CONTACT_BUFFERS = ("ci", "cp", "cs", "cm", "cside", "cfo")
_CONTACT_INPLACE = ("ctr", "params", "x_ref", "node_home", "block_mat")
#: scene keys that may differ between the interrupted run and its resume
_FREE_KEYS = {("solver", "threads")}


def checkpoint_dir(outdir) -> Path:
    return Path(outdir) / SUBDIR


def list_checkpoints(outdir) -> list[Path]:
    """Complete checkpoints of a run folder, oldest first."""
    d = checkpoint_dir(outdir)
    if not d.is_dir():
        return []
    return sorted(p for p in d.glob("ckpt_*.npz") if p.name[5:-4].isdigit())


def latest_checkpoint(outdir) -> Path | None:
    c = list_checkpoints(outdir)
    return c[-1] if c else None


def _scene_data(scene) -> dict:
    d = json.loads(json.dumps(scene.to_dict(), default=str))
    for a, b in _FREE_KEYS:
        d.get(a, {}).pop(b, None)
    return d


def save_checkpoint(outdir, lab, *, rows, loop_end, wall_time, frames=None) -> Path:
    """Write the checkpoint of ``lab`` (a LabTest) now; returns its path."""
    if frames is not None:
        frames.flush()  # the frame in flight is in run.pvd before the checkpoint lists it
    st, sv, ct = lab.state, lab.solver, lab.contacts
    arrays = {f"state_{k}": getattr(st, k) for k in _STATE}
    arrays["solver_acc"] = sv.acc
    arrays["solver_node_mass"] = sv.node_mass
    arrays["solver_servo"] = sv._servo
    if hasattr(sv, "_work"):
        arrays["solver_work0"], arrays["solver_work1"] = sv._work
    for k in _CONTROLS:
        arrays[f"model_{k}"] = getattr(sv.model, k)
    for k in _CONTACT_BUFFERS + _CONTACT_INPLACE:
        arrays[f"contacts_{k}"] = getattr(ct, k)
    cr = ct._cracks
    arrays["cracks_f"] = np.array([(r[0], r[1], r[3]) for r in cr], np.float64).reshape(-1, 3)
    arrays["cracks_i"] = np.array([(r[2], r[4], r[5], r[6]) for r in cr], np.int64).reshape(-1, 4)
    ch = ct.crack_history
    arrays["crack_history_f"] = np.array([r[0] for r in ch], np.float64)
    arrays["crack_history_i"] = np.array([r[1:] for r in ch], np.int64).reshape(-1, 3)
    header = {
        "format": FORMAT,
        "version": VERSION,
        "step": int(st.step),
        "time": float(st.time),
        "dt": float(sv.dt),
        "energy0": sv.energy0,
        "scene": _scene_data(lab.scene),
        "columns": list(lab.columns),
        "rows": rows,
        "loop_end": int(loop_end),
        "wall_time_s": float(wall_time),
        "stage": lab.stage,
        "info": lab.info,
        "contacts": {"refresh_count": int(ct.refresh_count),
                     "detect_seconds": float(ct.detect_seconds)},
        "frames": None if frames is None else {
            "last_step": frames.last_step, "next": int(frames._next),
            "frames_written": int(frames.frames_written),
            "entries": [[e.time, e.file, e.part, e.name] for e in frames.series.entries]},
    }
    arrays["header"] = np.frombuffer(json.dumps(header).encode("utf-8"), np.uint8)
    d = checkpoint_dir(outdir)
    d.mkdir(parents=True, exist_ok=True)
    target = d / f"ckpt_{int(st.step):09d}.npz"
    tmp = d / f".{target.name}.tmp"
    with open(tmp, "wb") as fh:
        np.savez(fh, **{k: np.ascontiguousarray(v) for k, v in arrays.items()})
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, target)
    for old in list_checkpoints(outdir)[:-KEEP]:
        old.unlink(missing_ok=True)
    return target


def load_checkpoint(path) -> tuple[dict, dict]:
    """(header, arrays) of a checkpoint file; raises DfemInputError if it is not one."""
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
        header = json.loads(bytes(arrays.pop("header")).decode("utf-8"))
    except (OSError, ValueError, KeyError) as exc:
        raise DfemInputError("--resume", str(path), f"not a readable dfem checkpoint ({exc})") \
            from None
    if not isinstance(header, dict) or header.get("format") != FORMAT:
        raise DfemInputError("--resume", str(path), "not a dfem checkpoint")
    if header.get("version") != VERSION:
        raise DfemInputError("--resume", header.get("version"),
                             f"checkpoint format version {VERSION} (written by another dfem)")
    return header, arrays


def _diff(a, b, prefix=""):
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            r = _diff(a.get(k), b.get(k), f"{prefix}{k}.")
            if r:
                return r
        return None
    return None if a == b else (prefix[:-1], a, b)


def restore_checkpoint(lab, header: dict, arrays: dict, frames=None) -> dict:
    """Put a checkpoint's state into a freshly built ``lab``; returns the loop variables
    (``rows``, ``loop_end``, ``wall_time_s``)."""
    d = _diff(_scene_data(lab.scene), header["scene"])
    if d:
        raise DfemInputError(d[0] or "scene", d[1],
                             f"differs from the checkpoint's value {d[2]!r}: resume with the "
                             "scene and --set overrides of the interrupted run")
    st, sv, ct = lab.state, lab.solver, lab.contacts
    if float(sv.dt) != header["dt"]:
        raise DfemInputError("--resume", sv.dt, f"time step of the checkpoint {header['dt']!r}")
    for k in _STATE:
        a, src = getattr(st, k), arrays[f"state_{k}"]
        if a.shape != src.shape:
            raise DfemInputError("--resume", k, f"shape {src.shape} of the checkpoint")
        a[...] = src
    st.step = int(header["step"])
    st.time = float(header["time"])
    sv.acc[...] = arrays["solver_acc"]
    sv.node_mass = np.array(arrays["solver_node_mass"])
    sv._servo = np.array(arrays["solver_servo"])
    if "solver_work0" in arrays:
        sv._work = (np.array(arrays["solver_work0"]), np.array(arrays["solver_work1"]))
    sv.energy0 = header["energy0"]
    changes = {}
    for k in _CONTROLS:
        new = arrays[f"model_{k}"]
        if not np.array_equal(getattr(sv.model, k), new):
            changes[k] = new
    if changes:
        sv.model = sv.model.with_controls(**changes)
    for k in _CONTACT_BUFFERS:
        setattr(ct, k, np.array(arrays[f"contacts_{k}"]))
    for k in _CONTACT_INPLACE:
        getattr(ct, k)[...] = arrays[f"contacts_{k}"]
    cf, ci = arrays["cracks_f"], arrays["cracks_i"]
    ct._cracks = [(float(f[0]), float(f[1]), int(i[0]), float(f[2]), int(i[1]), int(i[2]),
                   int(i[3])) for f, i in zip(cf, ci, strict=True)]
    ct.crack_history = [(float(t), int(i[0]), int(i[1]), int(i[2]))
                        for t, i in zip(arrays["crack_history_f"], arrays["crack_history_i"],
                                        strict=True)]
    ct.refresh_count = header["contacts"]["refresh_count"]
    ct.detect_seconds = header["contacts"]["detect_seconds"]
    from dfem.mechanics.contact.driver import attach

    attach(sv, ct)  # kernel arguments of the restored buffers
    lab.stage.clear()
    lab.stage.update(header["stage"])
    lab.info.clear()
    lab.info.update(header["info"])
    fr = header.get("frames")
    if frames is not None and fr is not None:
        from dfem.io.vtu import PvdEntry

        frames.series.entries = [PvdEntry(float(t), int(p), f, n) for t, f, p, n in
                                 fr["entries"]]
        frames.last_step = fr["last_step"]
        frames._next = fr["next"]
        frames.frames_written = fr["frames_written"]
        frames.series.write()
    return {"rows": header["rows"], "loop_end": header["loop_end"],
            "wall_time_s": header["wall_time_s"]}


__all__ = ["latest_checkpoint", "list_checkpoints", "load_checkpoint", "restore_checkpoint",
           "save_checkpoint"]
