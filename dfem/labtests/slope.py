"""A rock slope under gravity, weakened to failure (``test.kind = "slope"``, ``[slope]``).

The profile (:mod:`dfem.geometry.slope`: height, face angle, crest and toe lengths, base
depth, the toe at the origin; or ``slope.profile``, the ground surface as a polyline) is
cut by the scene's ``[[joints]]`` and Voronoi flaws of ``tessellation.edge_length``, only
within ``slope.detail_width`` of the free surface when that is set (the far field: whole
blocks zoned by ``mesh.outer_zone_size``). The base is fixed, the sides are rollers,
gravity acts downwards.

1. Elastic stage: gravity equilibrium (unbalanced force ratio below
   ``slope.elastic_ratio``) with no contact able to fail or slip: the initial stresses.
2. The strengths are switched on, and the procedure:

   * ``"srm"``: the factor of safety by strength reduction (:mod:`dfem.labtests.srm`):
     every trial from the elastic state, c, tan(phi), tan(phi_r) (and T with
     ``srm_reduce_tension``) of all contacts divided by F, bisection to
     ``srm_tolerance``;
   * ``"tension_degradation"``: the flaws' tensile strength lowered step by step
     (``tension_factors`` x ``materials.flaw.tensile_strength``), each step continuing
     from the last until it is in equilibrium or has failed: the tensile strength at
     failure;
   * ``"equilibrium"``: one run with the real strengths (stable or failed).

The failure criterion of a trial or step: :mod:`dfem.labtests.srm` (any node moved more
than ``failure_displacement`` since the trial or step began; equilibrium = unbalanced
ratio below ``equilibrium_ratio``; undecided after ``max_trial_steps`` = failed). The
crest, face and toe points are recorded in ``history.csv``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from dfem.errors import DfemInputError
from dfem.geometry.slope import (
    monitored_points,
    near_face_region,
    near_surface_region,
    profile_monitored_points,
    profile_outline,
    slope_outline,
)
from dfem.labtests import srm
from dfem.labtests.slope_model import GravityModel, build_gravity, elastic_stage
from dfem.scene import JointSet, Scene
from dfem.scene.slope_keys import SlopeSpec

#: a slope scene is refused above this many zones (estimated before meshing from the
#: area and mesh.zone_size): far beyond what this machine runs, and a lab-scale zone size
#: left in a slope scene would ask gmsh for billions
MAX_ZONES = 2_000_000
MONITORS = ("crest", "face", "toe")


def spec(scene: Scene) -> SlopeSpec:
    return scene.slope if scene.slope is not None else SlopeSpec()


def check_slope(scene: Scene, outline: np.ndarray) -> None:
    """Input errors a slope scene can have beyond its keys' own ranges."""
    sp = spec(scene)
    t = scene.tessellation
    if t.kind != "none":
        lim = sp.relief if sp.detail_width is None else min(sp.relief, sp.detail_width)
        if t.edge_length > lim:
            what = "slope.detail_width" if lim != sp.relief else (
                "slope.height" if sp.profile is None else "the relief of slope.profile")
            raise DfemInputError(
                "tessellation.edge_length", t.edge_length,
                f"must be <= {what} = {lim:g} m: blocks larger than the slope leave it "
                "without flaws to fail (or set tessellation.kind = \"none\")")
    if t.region is not None and sp.detail_width is not None:
        raise DfemInputError("tessellation.region", "given",
                             "cannot be combined with slope.detail_width; give one")
    for i, j in enumerate(scene.joints):
        if isinstance(j, JointSet):
            if j.spacing < scene.mesh.zone_size:
                raise DfemInputError(
                    f"joints.{i}.spacing", j.spacing,
                    f"must be >= mesh.zone_size = {scene.mesh.zone_size:g} m: closer joints "
                    "leave no rock between them to zone")
            if j.aperture >= j.spacing:
                raise DfemInputError(
                    f"joints.{i}.aperture", j.aperture,
                    f"must be < joints.{i}.spacing = {j.spacing:g} m: wider openings leave "
                    "no rock between the joints")
    x, y = outline.T
    area = 0.5 * abs(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
    zs = scene.mesh.zone_size
    est = area / (0.433 * zs**2)  # equilateral triangles of side zone_size everywhere
    if est > MAX_ZONES:
        raise DfemInputError("mesh.zone_size", zs,
                             f"gives about {est:.3g} zones in this slope; at most "
                             f"{MAX_ZONES:g}: set a zone size of the slope's scale [m]")


def model_scene(scene: Scene) -> Scene:
    """The scene the model is built from: the slope outline as the specimen polygon, the
    near-face zone as tessellation.region (with detail_width)."""
    sp = spec(scene)
    if sp.profile is None:
        outline = slope_outline(sp.height, sp.face_angle, sp.crest_length, sp.toe_length,
                                sp.base_depth)
    else:
        outline = profile_outline(sp.profile, sp.base_depth)
    check_slope(scene, outline)
    sets = {"specimen.shape": "polygon", "specimen.vertices": outline.tolist()}
    if sp.detail_width is not None:
        if sp.profile is None:
            region = near_face_region(outline, sp.height, sp.face_angle, sp.detail_width)
        else:
            region = near_surface_region(outline, sp.profile, sp.detail_width)
        sets["tessellation.region"] = region.tolist()
    return scene.with_overrides(sets)


@dataclass
class SlopeTest:
    """A built slope: :meth:`run_procedure` runs it (``dfem.run.run_test`` calls it)."""

    scene: Scene
    gm: GravityModel
    rows: list = field(default_factory=list)
    info: dict = field(default_factory=dict)
    #: node positions at the gravity equilibrium (set by run_procedure): the pictures'
    #: displacement is measured from there
    x_elastic: np.ndarray | None = None

    # the names dfem.run's pictures and guards read
    meshed = property(lambda s: s.gm.meshed)
    model = property(lambda s: s.gm.model)
    solver = property(lambda s: s.gm.solver)
    contacts = property(lambda s: s.gm.contacts)
    state = property(lambda s: s.gm.state)

    def columns(self) -> list[str]:
        cols = ["step", "time", "trial", "factor", "tension_factor"]
        for k in MONITORS:
            cols += [f"{k}_ux", f"{k}_uy"]
        return cols + ["displacement", "unbalanced_ratio", "cracks_tension", "cracks_shear",
                       "kinetic_energy"]

    def row(self, trial: int, factor: float, tension_factor: float, x_start) -> dict:
        """One history row; ``trial`` 0 = the elastic stage, k = the k-th SRM trial or
        degradation step."""
        st, m = self.state, self.model
        r = {"step": int(st.step), "time": float(st.time), "trial": int(trial),
             "factor": float(factor), "tension_factor": float(tension_factor)}
        nodes = [self.gm.monitors[k] for k in MONITORS]
        for k, n in zip(MONITORS, nodes, strict=True):
            r[f"{k}_ux"] = float(st.node_x[n, 0] - m.node_x0[n, 0])
            r[f"{k}_uy"] = float(st.node_x[n, 1] - m.node_x0[n, 1])
        r["displacement"] = srm.displacement(st, nodes, x_start)
        r["unbalanced_ratio"] = float(self.solver.unbalanced_ratio())
        c = self.contacts.crack_counts()
        r.update(cracks_tension=c["tension"], cracks_shear=c["shear"],
                 kinetic_energy=float(self.solver.energy()["kinetic"]))
        return r

    def run_procedure(self, outdir=None, *, frames=None, progress=None) -> dict:
        from dfem.labtests.base import _warm_up

        sp = spec(self.scene)
        hist = None
        if outdir is not None:
            from dfem.io.history import HistoryWriter

            hist = HistoryWriter(Path(outdir) / "history.csv", self.columns())
        nodes = [self.gm.monitors[k] for k in MONITORS]
        cur = {"trial": 0, "factor": 1.0, "tension_factor": 1.0,
               "x0": np.array(self.state.node_x[nodes])}

        def record(_state=None):
            r = self.row(cur["trial"], cur["factor"], cur["tension_factor"], cur["x0"])
            self.rows.append(r)
            if hist:
                hist.write(r)

        def frame():
            if frames is not None:
                frames.write(self.model, self.state, self.contacts)

        _warm_up(self)
        t0 = time.perf_counter()
        out: dict = {"procedure": sp.procedure}
        try:
            record()
            frame()
            strengths = elastic_stage(self.gm, ratio=sp.elastic_ratio,
                                      max_steps=sp.max_elastic_steps,
                                      check_every=sp.check_every, callback=record)
            self.x_elastic = np.array(self.state.node_x)
            out["elastic_steps"] = self.gm.elastic_steps
            out["elastic_settled"] = self.gm.elastic_settled
            frame()
            crit = srm.Criteria(ratio=sp.equilibrium_ratio, displacement=sp.failure_limit(),
                                max_steps=sp.trial_steps(self.gm.elastic_steps),
                                check_every=sp.check_every)
            out["failure_criterion"] = {
                "equilibrium_ratio": crit.ratio, "failure_displacement": crit.displacement,
                "max_trial_steps": crit.max_steps, "check_every": crit.check_every}
            if sp.procedure == "srm":
                out.update(self._srm(strengths, crit, cur, record, frame, sp))
            else:
                out.update(self._degrade(strengths, crit, cur, record, frame, sp))
        finally:
            if hist:
                hist.close()
            if frames is not None:
                frames.flush()
        wall = time.perf_counter() - t0
        if frames is not None:
            frames.write_final(self.model, self.state, self.contacts)
        return self._result(out, wall)

    def _srm(self, strengths, crit, cur, record, frame, sp) -> dict:
        nodes = [self.gm.monitors[k] for k in MONITORS]

        def before(F):
            cur.update(trial=cur["trial"] + 1, factor=F, tension_factor=1.0,
                       x0=np.array(self.state.node_x[nodes]))

        def after(t):
            frame()

        res = srm.factor_of_safety(self.gm, strengths, crit, tolerance=sp.srm_tolerance,
                                   tension=sp.srm_reduce_tension, start=sp.srm_start,
                                   on_trial=after, before_trial=before, callback=record)
        if res["factor_of_safety"] is None:
            stop = "srm_not_bracketed"
        else:
            stop = "srm_converged" if res["srm_converged"] else "srm_max_trials"
        res["stop_reason"] = stop
        res["srm_reduce_tension"] = sp.srm_reduce_tension
        return res

    def _degrade(self, strengths, crit, cur, record, frame, sp) -> dict:
        c = self.contacts
        nodes = [self.gm.monitors[k] for k in MONITORS]
        srm.set_strengths(c, strengths, 1.0)  # the real strengths of every contact
        flaw = c.law_index["flaw"]
        T0 = float(strengths[flaw, 2])
        factors = [1.0] if sp.procedure == "equilibrium" else list(sp.tension_factors)
        steps, fail = [], None
        for f in factors:
            srm.set_strengths(c, strengths, 1.0, tension_factor=f, materials=[flaw])
            cur.update(trial=cur["trial"] + 1, factor=1.0, tension_factor=f,
                       x0=np.array(self.state.node_x[nodes]))
            t = srm.run_trial(self.solver, self.state, c, self.gm.watch, crit,
                              callback=record)
            row = t.row()
            row["tension_factor"] = f
            row["tensile_strength"] = f * T0
            steps.append(row)
            frame()
            if not t.stable:
                fail = f
                break
        stable = [s["tension_factor"] for s in steps if s["stable"]]
        out = {"steps": steps, "flaw_tensile_strength": T0}
        if sp.procedure == "equilibrium":
            out["stable"] = fail is None
            out["stop_reason"] = "equilibrium" if fail is None else steps[-1]["reason"]
            return out
        out.update({
            "tension_factor_at_failure": fail,
            "tensile_strength_at_failure": None if fail is None else fail * T0,
            "last_stable_tension_factor": stable[-1] if stable else None,
            "stop_reason": "no_failure" if fail is None else f"failed_{steps[-1]['reason']}",
        })
        return out

    def _result(self, out: dict, wall: float) -> dict:
        from dfem import __version__
        from dfem.environment import environment
        from dfem.scene import scene_fingerprint

        en = self.solver.energy()
        res = {
            "dfem_version": __version__,
            "scene_sha256": scene_fingerprint(self.scene),
            "environment": environment(),
            "title": self.scene.title,
            "test": "slope",
            "blocks": self.meshed.mesh.block_count,
            "zones": int(self.model.zone_count),
            "nodes": int(self.model.deformable_node_count),
            "contacts": int(self.info.get("contacts_at_start", self.contacts.count)),
            "cycles": int(self.state.step),
            "time_step": float(self.solver.dt),
            # step and mass ratios when solver.mass_scaling is on, else None (as every test)
            "mass_scaling": self.solver.info.get("mass_scaling"),
            "setup_time_s": float(self.gm.setup_time_s),
            "wall_time_s": wall,
            "cracks": {k: int(v) for k, v in self.contacts.crack_counts().items()},
            "energy_balance_error": float(en["balance_error"]),
            "monitored_points": {k: [float(v) for v in self.model.node_x0[n]]
                                 for k, n in self.gm.monitors.items()},
        }
        res.update(out)
        res.update(self.info)
        return res


def build(scene: Scene) -> SlopeTest:
    sp = spec(scene)
    ms = model_scene(scene)
    points = monitored_points(sp.height, sp.face_angle) if sp.profile is None else \
        profile_monitored_points(sp.profile)
    gm = build_gravity(ms, sp.gravity, points)
    lab = SlopeTest(scene, gm)
    lab.info["contacts_at_start"] = int(gm.contacts.count)
    lab.info["far_field_blocks"] = int(_far_blocks(ms, gm))
    return lab


def _far_blocks(ms: Scene, gm) -> int:
    from dfem.meshing.scene_mesh import outer_blocks

    o = outer_blocks(ms, gm.meshed.tessellation)
    return 0 if o is None else int(np.count_nonzero(o))


def write_slope_picture(path, lab: SlopeTest, title: str = "") -> Path:
    """The failed slope: zones coloured by the magnitude of the displacement since the
    gravity equilibrium, the cracks on top (tension red, shear blue), in the deformed
    shape (matplotlib)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection, PolyCollection

    from dfem.io.fields import STATE_FAILED_SHEAR, STATE_FAILED_TENSION, contact_arrays

    m, st = lab.model, lab.state
    x = np.asarray(st.node_x)
    n = m.deformable_node_count
    ref = m.node_x0 if lab.x_elastic is None else lab.x_elastic
    u = np.hypot(*(x[:n] - ref[:n]).T)
    zn = np.asarray(m.zone_nodes)
    span = np.ptp(x, axis=0)
    fig, ax = plt.subplots(figsize=(9, 9 * span[1] / max(span[0], 1e-30) + 1.2), dpi=150)
    pc = PolyCollection(x[zn], array=u[zn].mean(axis=1), cmap="viridis", edgecolors="none")
    ax.add_collection(pc)
    fig.colorbar(pc, ax=ax, label="displacement since gravity equilibrium [m]", shrink=0.8)
    arr = contact_arrays(lab.contacts, x)
    if len(arr.cell_row):
        s = arr.state[arr.cell_row]
        for sel, color, label in ((s == STATE_FAILED_TENSION, "#d62728", "tension crack"),
                                  (s == STATE_FAILED_SHEAR, "#1f77b4", "shear crack")):
            if sel.any():
                ax.add_collection(LineCollection(arr.seg[sel], colors=color, linewidths=1.2,
                                                 label=label))
        if (s == STATE_FAILED_TENSION).any() or (s == STATE_FAILED_SHEAR).any():
            ax.legend(fontsize=8, loc="upper left")
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(title or "Slope: cracks and displacement", wrap=True)
    path = Path(path)
    fig.savefig(path, bbox_inches="tight")
    plt.close(fig)
    return path


def run_summary_lines(res: dict) -> list[str]:
    """The lines ``dfem run`` prints for a slope."""
    lines = [f"  procedure {res.get('procedure')}: stop reason {res.get('stop_reason')}"]
    if res.get("factor_of_safety") is not None:
        lines.append(f"  factor of safety         {res['factor_of_safety']:10.4g}"
                     f" +- {res['factor_of_safety_tolerance']:.3g}"
                     f" ({len(res.get('trials', []))} trials)")
    if res.get("tensile_strength_at_failure") is not None:
        lines.append(f"  tensile strength at failure {res['tensile_strength_at_failure']:.4g} Pa"
                     f" ({res['tension_factor_at_failure']:g} x the flaws')")
    if res.get("procedure") == "equilibrium":
        lines.append("  the slope stands with its real strengths" if res.get("stable") else
                     "  the slope FAILS with its real strengths")
    if not res.get("elastic_settled", True):
        lines.append("  WARNING: the elastic stage did not reach slope.elastic_ratio")
    return lines
