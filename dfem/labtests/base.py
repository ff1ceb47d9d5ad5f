"""What every laboratory test template shares: the model from a scene, the run loop, results.

A template (``ucs``, ``direct_shear``, ``brazilian``) builds a :class:`LabTest`: the meshed
specimen, rigid platens or box halves, the solver and the contacts, plus three functions:
``measure(state) -> dict`` (one history row), ``stop(rows) -> bool`` and
``result(rows) -> dict``. :func:`run_lab` then runs it in chunks of
``output.history_every`` steps inside the compiled loop, writes each history row as it
comes (flushed), writes VTU frames, shows progress and returns ``result.json``'s content.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from dfem.errors import require
from dfem.meshing.scene_mesh import MeshedScene, mesh_scene
from dfem.scene import ContactMaterial, Scene

#: solver.contact_integration = "coarse": consistent on the boundary segments longer than
#: this multiple of mesh.zone_size. gmsh keeps the segments of a uniform mesh at about
#: zone_size at most (measured: at most 1.0013 x on the specimen edges of the direct
#: shear, UCS and Brazilian examples), so 1.25 picks only the segments that
#: outer_zone_size or grading made longer.
COARSE_SEGMENT = 1.25


def set_threads(n: int) -> int:
    import numba

    avail = numba.config.NUMBA_NUM_THREADS
    use = avail if n in (0, None) else max(1, min(int(n), avail))
    numba.set_num_threads(use)
    return use


def elastic(scene: Scene):
    from dfem.mechanics.materials import ElasticMaterial

    r = scene.rock
    return ElasticMaterial(r.young_modulus, r.poisson_ratio, r.density, r.plane, name="rock")


def contact_laws(scene: Scene) -> dict:
    from dfem.mechanics.contact import ContactLaw

    return {
        name: ContactLaw.from_scene(m, name)
        for name, m in scene.materials.items()
        if isinstance(m, ContactMaterial)
    }


def rect(x0, y0, x1, y1) -> np.ndarray:
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=np.float64)


@dataclass
class LabTest:
    """A ready-to-run laboratory test, built by a template (:func:`dfem.build_test`).

    Run it with :func:`dfem.run_test`.

    Attributes
    ----------
    scene : Scene
        The scene it was built from.
    meshed : MeshedScene
        The specimen's blocks and zones.
    model : Model
        The model: the specimen and the test's rigid platens, walls or box.
    solver : Solver
        Its solver.
    contacts : Contacts
        Its contacts.
    state : State
        The current state (advanced by :func:`dfem.run_test`).
    measure : callable
        ``measure(state) -> dict``: one history row (the ``columns``).
    stop : callable
        ``stop(rows) -> bool``: the stop rule, checked after every history row.
    result : callable
        ``result(rows) -> dict``: the test's results (peak [Pa], displacements [m], ...).
    columns : list of str
        The history columns.
    max_steps : int
        Steps after which the run stops whatever the stop rule says.
    loading_velocity : float
        [m/s] of the loading platen or box.
    info : dict
        Build facts (warnings, timings [s], the mass scaling).
    setup_time_s : float
        [s] of the build.
    prepare : callable or None
        ``prepare(state)``, run before loading starts (e.g. consolidation); returns the
        texts of warnings to record (or None).
    control : callable or None
        ``control(state)``, run before every loading chunk, also after a resume (e.g. the
        constant normal stiffness servo target, which follows the dilation).
    rows : list of dict
        The history rows, after the run.
    stage : dict
        The template's own stage variables (JSON-able; saved in checkpoints).
    """

    scene: Scene
    meshed: MeshedScene
    model: object
    solver: object
    contacts: object
    state: object
    measure: Callable
    stop: Callable
    result: Callable
    columns: list
    max_steps: int
    loading_velocity: float
    info: dict = field(default_factory=dict)
    setup_time_s: float = 0.0
    #: run before loading starts (e.g. consolidation); returns the texts of warnings to
    #: record (or None)
    prepare: Callable | None = None
    #: run before every loading chunk, also after a resume (e.g. the constant normal
    #: stiffness servo target, which follows the dilation)
    control: Callable | None = None
    rows: list = field(default_factory=list)  #: the history rows, after run_lab
    #: the template's own stage variables (JSON-able; saved in checkpoints), e.g. the
    #: direct shear reference platen height after consolidation
    stage: dict = field(default_factory=dict)

    def summary_head(self) -> dict:
        from dfem import __version__
        from dfem.environment import environment
        from dfem.scene import scene_fingerprint

        return {
            "dfem_version": __version__,
            # the input that ran (sweeps' --reuse compares it): dfem.scene.scene_fingerprint
            "scene_sha256": scene_fingerprint(self.scene),
            # the libraries and machine it ran on (dfem.environment: why)
            "environment": environment(),
            "title": self.scene.title,
            "test": self.scene.test.kind,
            "blocks": self.meshed.mesh.block_count,
            # the deformable ones (tessellation.outer = "rigid" makes outer blocks rigid)
            "zones": int(len(self.model.zone_nodes)),
            "nodes": int(self.model.deformable_node_count),
            "contacts": int(self.info.get("contacts_at_start", self.contacts.count)),
            "time_step": float(self.solver.dt),
            "loading_velocity": float(self.loading_velocity),
            "setup_time_s": float(self.setup_time_s),
            # step and mass ratios when solver.mass_scaling is on, else None
            "mass_scaling": self.solver.info.get("mass_scaling"),
        }


def body_contacts(scene: Scene, bodies, friction_angle: float, name: str) -> dict:
    """``build_common`` arguments giving the rigid ``bodies`` (names of ``add_rigid``'s ids)
    their own contact law ``name``: the flaw material's stiffness, no cohesion or tension,
    ``friction_angle`` [deg]."""
    from dfem.mechanics.contact import ContactLaw

    f = scene.flaw
    law = ContactLaw(
        normal_stiffness=f.normal_stiffness,
        shear_stiffness=f.shear_stiffness,
        stiffness_factor=f.stiffness_factor,
        friction_angle=friction_angle,
        name=name,
    )
    return {
        "extra_laws": {name: law},
        "body_material": lambda ids: {ids[k]: name for k in bodies},
    }


def platen_contacts(scene: Scene, platens=("bottom", "top")) -> dict:
    """``build_common`` arguments giving the platens the scene's platen friction angle."""
    return body_contacts(scene, platens, scene.test.platen_friction_angle, "platen")


def add_specimen(b, scene: Scene, meshed):
    """Add the meshed specimen to the builder ``b``: deformable blocks, and with
    ``tessellation.outer = "rigid"`` the blocks outside the band as rigid bodies (added
    first, so their slaved nodes come first).

    Returns the ``meshes`` entry for :meth:`dfem.mechanics.contact.Contacts.build`: ``(mesh, first
    node)``; with rigid blocks ``(mesh, node map, rigid segments)``, the model node of each
    mesh node and the map of the rigid blocks' boundary segments to the rigid edges they
    lie on (see ``interface_sides``). A rigid
    block's polygon is its corners only: the mesh nodes along its straight edges would each
    make a contact against the neighbour and count its interface twice."""
    from dfem.meshing.scene_mesh import outer_blocks

    mesh = meshed.mesh
    if scene.tessellation.outer != "rigid":
        return mesh, b.add_blocks(mesh, elastic(scene)).start
    outer = outer_blocks(scene, meshed.tessellation)
    tag = np.arange(mesh.block_count) if mesh.block_tag is None else mesh.block_tag
    rigid = np.asarray(outer)[tag]
    sub, sub_map = mesh.subset(~rigid)
    slaves = np.full(mesh.node_count, -1, np.int64)
    seg_corner = {}  # (mesh node, mesh node) of a rigid boundary segment -> slaved corner
    first = 0
    for blk in np.flatnonzero(rigid):
        loop = np.asarray(mesh.block_loops[blk], np.int64)
        p = mesh.node_x[loop]
        d_in = p - np.roll(p, 1, axis=0)
        d_out = np.roll(p, -1, axis=0) - p
        cross = d_in[:, 0] * d_out[:, 1] - d_in[:, 1] * d_out[:, 0]
        scale = np.linalg.norm(d_in, axis=1) * np.linalg.norm(d_out, axis=1)
        # a corner turns by more than 1e-6 rad (the straight edges' nodes are gmsh's
        # points on a line: collinear to round-off)
        corner = np.abs(cross) > 1e-6 * scale
        require(int(corner.sum()) >= 3, "tessellation.outer", "rigid",
                f"block {int(blk)} has fewer than 3 corners")
        ci = np.flatnonzero(corner)
        b.add_rigid(p[ci], density=scene.rock.density)
        slaves[loop[ci]] = first + np.arange(len(ci))
        # the corner that starts the rigid edge of each loop segment (i, i + 1)
        k = np.searchsorted(ci, np.arange(len(loop)), side="right") - 1  # -1: before ci[0]
        k = np.where(k < 0, len(ci) - 1, k)
        for i in range(len(loop)):
            a, c = int(loop[i]), int(loop[(i + 1) % len(loop)])
            seg_corner[(min(a, c), max(a, c))] = first + int(k[i])
        first += len(ci)
    nodes = b.add_blocks(sub, elastic(scene))
    n_def = nodes.stop  # the specimen is the only deformable mesh of a template
    node_map = np.where(sub_map >= 0, sub_map + nodes.start, -1)
    node_map = np.where(slaves >= 0, n_def + slaves, node_map)
    rigid_segments = {key: n_def + v for key, v in seg_corner.items()}
    return mesh, node_map, rigid_segments


def build_common(
    scene: Scene,
    add_rigid: Callable,
    *,
    extra_laws: dict | None = None,
    body_material: Callable | None = None,
):
    """Mesh the specimen, add it as deformable blocks, let ``add_rigid(builder, meshed)``
    add platens (returns a dict of body ids), then build model, solver and contacts."""
    from dfem.mechanics.builder import ModelBuilder
    from dfem.mechanics.contact import Contacts
    from dfem.mechanics.solver import Solver

    t0 = time.perf_counter()
    set_threads(scene.solver.threads)
    meshed = mesh_scene(scene)
    b = ModelBuilder()
    specimen = add_specimen(b, scene, meshed)
    bodies = add_rigid(b, meshed)
    model = b.finalize()
    contacts = Contacts.build(
        model,
        [specimen],
        {**contact_laws(scene), **(extra_laws or {})},
        joints=meshed.tessellation.joints,
        default_material="flaw",
        body_material=body_material(bodies) if body_material else None,
    )
    s = scene.solver
    contacts.gradual_gain = s.contact_gain == "gradual"
    if s.contact_integration == "coarse":
        contacts.set_integration("consistent", COARSE_SEGMENT * scene.mesh.zone_size)
    else:
        contacts.set_integration(s.contact_integration)
    solver = Solver(
        model,
        damping=s.damping,
        damping_coefficient=s.damping_coefficient,
        time_step_safety=s.time_step_safety,
        mass_scaling=s.mass_scaling,
        mass_scaling_quantile=s.mass_scaling_quantile,
    )
    from dfem.mechanics.contact.driver import attach

    attach(solver, contacts)  # contact stiffness enters the critical time step
    state = model.state()
    return meshed, model, solver, contacts, state, bodies, time.perf_counter() - t0


def _snapshot(obj) -> dict:
    import copy

    return {k: copy.deepcopy(v) for k, v in vars(obj).items()
            if isinstance(v, np.ndarray | int | float | bool | type(None) | dict | list)}


def _say_if_compiling() -> None:
    """One line on stderr when numba's cache lacks the kernels (the first run of a dfem
    source compiles them for a minute or more: say so rather than sit silent)."""
    import sys

    from dfem import jit_cache

    if not jit_cache.kernels_cached():
        print("dfem: compiling the numba kernels (the first run of this dfem source; about a"
              " minute, cached for later runs; `dfem compile` does it ahead)", file=sys.stderr,
              flush=True)


def _warm_up(lab) -> None:
    """Compile every kernel of the loop (or load it from numba's cache) before the timed
    loop, so that ``wall_time_s`` excludes JIT compilation as result.json promises.

    Two steps and a broad-phase refresh on the test's own solver, state and contacts (a
    deep copy would hand numba writeable arrays where the run passes read-only ones: other
    types, another compilation), then every array and scalar of the three is put back: the
    run itself starts from exactly where it was (its history is bit-identical)."""
    from dfem.mechanics.contact.driver import run_with_contacts

    t0 = time.perf_counter()
    objs = (lab.solver, lab.state, lab.contacts)
    saved = [_snapshot(o) for o in objs]
    try:
        run_with_contacts(lab.solver, lab.state, lab.contacts, 1, chunk=1)
        lab.contacts.refresh(lab.state)  # compaction and detection of later rebuilds
        run_with_contacts(lab.solver, lab.state, lab.contacts, 1, chunk=1)
    finally:
        for o, snap in zip(objs, saved, strict=True):
            for k, v in snap.items():
                setattr(o, k, v)
    lab.info["warm_up_time_s"] = time.perf_counter() - t0


def run_lab(
    lab: LabTest,
    outdir: str | Path | None = None,
    *,
    progress: bool | None = None,
    frames=None,
    checkpoint_every: int = 0,
    resume: tuple | None = None,
) -> dict:
    """Run ``lab`` to its stop rule; write ``history.csv`` (and frames) into ``outdir``.

    ``checkpoint_every`` > 0 writes a checkpoint (:mod:`dfem.io.checkpoint`) into
    ``outdir`` at the first chunk boundary at or after every multiple of that many steps;
    ``resume`` = ``(header, arrays)`` of a loaded checkpoint continues from it (the history
    file is cut back to the checkpoint's rows and continued).

    Returns the result dictionary (also what ``result.json`` holds).
    """
    from dfem.mechanics.contact.driver import run_with_contacts

    scene = lab.scene
    every = scene.output.history_every
    restored = None
    if resume is not None:
        from dfem.io.checkpoint import restore_checkpoint

        restored = restore_checkpoint(lab, *resume, frames=frames)
    hist = _open_history(lab, outdir, restored)
    rows: list[dict] = []
    lab.info.setdefault("contacts_at_start", int(lab.contacts.count))
    bar = _progress(progress, lab.max_steps, scene.title or scene.test.kind)
    loop = 0.0
    ckpt = int(checkpoint_every or 0) if outdir is not None else 0
    _say_if_compiling()
    _warm_up(lab)  # JIT compilation (or loading the on-disk cache) out of the timed loop
    try:
        if restored is None:
            rows, end, loop = _prepare(lab, hist)
        else:
            rows = restored["rows"]
            end = restored["loop_end"]
            loop = restored["wall_time_s"]
        next_ckpt = (lab.state.step // ckpt + 1) * ckpt if ckpt else 0
        while lab.state.step < end:
            n = min(every, end - lab.state.step)
            if lab.control is not None:
                lab.control(lab.state)
            t0 = time.perf_counter()
            run_with_contacts(lab.solver, lab.state, lab.contacts, n, chunk=n)
            loop += time.perf_counter() - t0
            row = lab.measure(lab.state)
            rows.append(row)
            if hist:
                hist.write(row)
            if frames is not None:
                frames.maybe_write(lab.model, lab.state, lab.contacts)
            if bar is not None:
                bar.update(n)
            if lab.stop(rows):
                break
            if ckpt and lab.state.step >= next_ckpt and lab.state.step < end:
                from dfem.io.checkpoint import save_checkpoint

                save_checkpoint(outdir, lab, rows=rows, loop_end=end, wall_time=loop, frames=frames)
                next_ckpt = (lab.state.step // ckpt + 1) * ckpt
    finally:
        if bar is not None:
            bar.close()
        if hist:
            hist.close()
        if frames is not None:
            frames.flush()  # a frame still being written on its thread is finished
    if frames is not None:
        frames.write_final(lab.model, lab.state, lab.contacts)
    return _result(lab, rows, loop)


def _prepare(lab: LabTest, hist) -> tuple[list[dict], int, float]:
    """The template's ``prepare`` (consolidation, isotropic stage) and the first history
    row; returns (rows, the last step of the loading, the time prepare took [s])."""
    t0 = time.perf_counter()
    if lab.prepare is not None:
        _record_warnings(lab, lab.prepare(lab.state))
    loop = 0.0 + (time.perf_counter() - t0)
    lab.info["prepare_steps"] = int(lab.state.step)
    end = lab.state.step + lab.max_steps
    row = lab.measure(lab.state)
    if hist:
        hist.write(row)
    return [row], end, loop


def _open_history(lab: LabTest, outdir, restored):
    """The ``history.csv`` writer of ``outdir`` (None without one); after a resume the
    file is cut back to the checkpoint's rows and continued."""
    if outdir is None:
        return None
    from dfem.io.history import HistoryWriter

    path = Path(outdir) / "history.csv"
    if restored is not None:  # the rows up to the checkpoint, then continue the file
        from dfem.io.results import atomic_target

        with atomic_target(path) as tmp, HistoryWriter(tmp, lab.columns) as w:
            for r in restored["rows"]:
                w.write(r)
    return HistoryWriter(path, lab.columns, append=restored is not None)


def _result(lab: LabTest, rows: list[dict], loop: float) -> dict:
    """The result dictionary: the summary head, the cycles and loop time, the cracks, the
    energy balance, the template's result and the lab's info."""
    res = lab.summary_head()
    en = lab.solver.energy()
    res.update(
        {
            "cycles": int(lab.state.step),
            "wall_time_s": loop,
            "cracks": {k: int(v) for k, v in lab.contacts.crack_counts().items()},
            "energy_balance_error": float(en["balance_error"]),
        }
    )
    out = dict(lab.result(rows))
    _record_warnings(lab, out.pop("warnings", None))  # a result may warn too
    res.update(out)
    res.update(lab.info)
    lab.rows = rows
    return res


def _record_warnings(lab, msgs) -> None:
    """A ``prepare`` returns, and a ``result`` may hold under ``"warnings"``, the texts of
    what went wrong but let the run go on (a consolidation that reached its step cap, a
    Brazilian disc that jammed after it split): each goes into ``result.json``'s
    ``warnings`` and is issued as a :class:`dfem.mechanics.guards.DfemWarning`."""
    if not msgs:
        return
    import warnings

    from dfem.mechanics.guards import DfemWarning

    for m in msgs:
        lab.info.setdefault("warnings", []).append(m)
        warnings.warn(m, DfemWarning, stacklevel=3)


def _progress(progress, total, desc):
    import sys

    if progress is None:
        progress = sys.stderr.isatty()
    if not progress:
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc=desc[:40], unit="step", leave=False, file=sys.stderr)


#: steps over which the platen slows from the approach velocity to the loading velocity
#: once the first flaw has failed: a step change of a rigid platen's velocity sends a stress
#: wave of rho c_p dv into the specimen (37 kPa for 0.015 m/s in Table 1's rock, c_p =
#: 2,041 m/s). 2,000 steps of the UCS example (0.56 us) are 1.1 ms, about 20 P-wave
#: transits of its 100 mm height (49 us), so the ramp is slow against the specimen's
#: response. The length was chosen by this estimate; it was not compared with a step change
APPROACH_RAMP_STEPS = 2000


def approach_control(solver, contacts, body: int, dof: int, v_approach: float,
                     v_load: float, stage: dict) -> Callable:
    """The ``control`` of a platen test with an approach stage: ``body`` moves along
    ``dof`` at ``v_approach`` (signed, as the builder was given it) until the first flaw
    fails, then slows linearly to ``v_load`` over :data:`APPROACH_RAMP_STEPS` steps and
    stays there. With the linear softening law the stage ends already when the first bond
    starts to soften (damage > 0): from then on the answer depends on the rate, as after a
    brittle failure. The stage is kept in ``stage`` (saved in checkpoints):
    ``approach_end_step`` is the step of the first failure or damage (None before it)."""
    stage.setdefault("approach_end_step", None)

    def control(st):
        start = stage["approach_end_step"]
        if start is None:
            c = contacts.crack_counts()
            if c["tension"] + c["shear"] == 0 and not contacts.damaged():
                return
            stage["approach_end_step"] = start = int(st.step)
        s = min(1.0, (st.step - start) / APPROACH_RAMP_STEPS)
        v = v_approach + (v_load - v_approach) * s
        m = solver.model
        if m.body_vpres[body, dof] != v:
            vp = np.array(m.body_vpres)
            vp[body, dof] = v
            solver.model = m.with_controls(body_vpres=vp)

    return control


def history_columns(specific: list[str]) -> list[str]:
    return ["step", "time", *specific, "cracks_tension", "cracks_shear", "kinetic_energy"]


def common_row(lab_state, solver, contacts) -> dict:
    c = contacts.crack_counts()
    return {
        "step": int(lab_state.step),
        "time": float(lab_state.time),
        "cracks_tension": int(c.get("tension", 0)),
        "cracks_shear": int(c.get("shear", 0)),
        "kinetic_energy": float(solver.energy()["kinetic"]),
    }


def peak_index(values: np.ndarray) -> int:
    return int(np.argmax(values)) if len(values) else 0


def flaw_failed(row: dict) -> bool:
    """Whether a history row counts a failed flaw (in tension or in shear)."""
    return row["cracks_tension"] + row["cracks_shear"] > 0


def post_peak_stop(column: str, fraction: float, *, after_failure: bool = False) -> Callable:
    """Stop rule: the last row's ``column`` fell below ``fraction`` x its peak, after it;
    with ``after_failure`` only once a flaw has failed (the Brazilian: before the first
    failure a dip is elastic ripple of the platens seating on the disc's polygonal
    outline, not failure, and with a fraction near 1 it could end a test at a tiny load;
    a UCS specimen whose peak is a joint sliding has no failed flaw at all)."""

    def stop(rows):
        if after_failure and not flaw_failed(rows[-1]):
            return False
        s = np.array([r[column] for r in rows])
        ip = peak_index(s)
        return ip < len(s) - 1 and s[ip] > 0 and s[-1] < fraction * s[ip]

    return stop


def secant_modulus(strain, stress, peak, lo=0.25, hi=0.5) -> float:
    """Slope of stress-strain between ``lo`` and ``hi`` times the peak (pre-peak branch)."""
    strain = np.asarray(strain)
    stress = np.asarray(stress)
    ip = peak_index(stress)
    s, e = stress[: ip + 1], strain[: ip + 1]
    if ip < 2 or peak <= 0:
        return math.nan
    e_lo = _first_cross(s, e, lo * peak)
    e_hi = _first_cross(s, e, hi * peak)
    return float((hi - lo) * peak / (e_hi - e_lo)) if e_hi > e_lo else math.nan


def _first_cross(s, e, level):
    """Strain where the stress first reaches ``level`` (linear between rows)."""
    k = int(np.argmax(s >= level))
    if k == 0:
        return float(e[0])
    f = (level - s[k - 1]) / (s[k] - s[k - 1])
    return float(e[k - 1] + f * (e[k] - e[k - 1]))
