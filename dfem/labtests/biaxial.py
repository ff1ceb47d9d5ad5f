"""Biaxial (confined) compression: the 2D triaxial test a grain-based model is calibrated on.

The specimen and the axial loading are the UCS's (:mod:`dfem.labtests.ucs`): a rectangle
on a fixed rigid platen, a rigid top platen moving down at ``test.platen_velocity`` (with
the UCS's approach stage, ``test.approach_velocity``), smooth platens unless
``test.platen_friction_angle`` says otherwise, and the same post-peak stop rule
(``test.stop_post_peak``), applied to the deviatoric stress sigma_1 - sigma_3 once a flaw
or a joint has failed (as the Brazilian's: before, a dip is the isotropic stage's
settling ripple). A confined
specimen may harden without a peak: ``test.max_axial_strain`` (default 0.10, the UCS's
cap) then ends the run at that strain, and ``peak_reached`` is false.

Confinement ``test.confining_stress`` = sigma_3 [Pa] is a follower pressure on the
specimen's left and right boundary segments
(:meth:`dfem.mechanics.builder.ModelBuilder.apply_pressure`:
it acts along each segment's current normal, as a flexible membrane in a triaxial cell),
so the sides stay free to bulge and to localise. Two stages:

1. isotropic: the side pressure and the top platen's force (a PI servo on the platen,
   target sigma_3 x width) rise together over :data:`RAMP_STEPS` steps, in equal
   increments every :data:`CHUNK` steps, then are held until the platen and the sides
   have settled (each moves by at most 1 % of its settlement so far over a 200-step
   chunk, and the platen holds sigma_3 within 1 %: the direct shear consolidation's
   rule), at most 200,000 steps;
2. axial: the platen's servo is replaced by the prescribed velocity and the test runs
   as the UCS.

With ``confining_stress = 0`` there is nothing to bring on: no pressure, no isotropic
stage, and the run is the UCS's step for step (the same axial stress, strain and peak).

Measured (history.csv): ``axial_strain`` (platen displacement since the start of the axial
stage / height, shortening positive), ``axial_stress`` = sigma_1 (top platen force /
width, compression positive), ``deviatoric_stress`` = sigma_1 - sigma_3,
``lateral_strain`` (the UCS's: change of the mean distance between the left and right
boundary nodes since the start of the axial stage / width, expansion positive),
``volumetric_strain`` = axial - lateral strain (the areal strain of the 2D specimen to
first order, compression positive; it includes the opening of cracks), and
``lateral_stress``, the zones' area-weighted mean of -sigma_xx (what the confinement puts
into the specimen, measured inside it rather than set).
"""

from __future__ import annotations

import numpy as np

from dfem.errors import DfemInputError
from dfem.labtests.base import (
    LabTest,
    approach_control,
    build_common,
    common_row,
    history_columns,
    peak_index,
    platen_contacts,
    post_peak_stop,
    rect,
    secant_modulus,
)
from dfem.labtests.direct_shear import CONSOLIDATION_MAX_STEPS, CONSOLIDATION_TOL
from dfem.labtests.peak import stop_fraction
from dfem.labtests.ucs import MAX_AXIAL_STRAIN, _strain_at_step
from dfem.scene import Scene

#: steps over which the confining pressure and the platen's target rise from 0 to
#: sigma_3, in RAMP_STEPS / CHUNK = 10 equal increments: a pressure switched on at once is
#: a step load that overshoots dynamically (up to twice the static strain of an undamped
#: body) and could break flaws that the static sigma_3 leaves intact; an increment of
#: sigma_3 / 10 overshoots by sigma_3 / 10 at most. 2,000 steps are the UCS approach's
#: ramp (base.APPROACH_RAMP_STEPS), about 20 P-wave transits of the example's specimen
RAMP_STEPS = 2000
CHUNK = 200  #: steps between the isotropic stage's checks


def _side_segments(b, W: float, H: float, side: str) -> np.ndarray:
    """The boundary segments on the specimen's left or right side (both nodes on it), and
    an input error when deformable blocks do not cover the whole side."""
    tol = 1e-9 * max(W, H)

    def on_side(x, y):
        return np.abs(x - (0.0 if side == "left" else W)) < tol

    x = b.deformable_x()
    covered = 0.0
    segs = np.zeros((0, 2), np.int64)
    if len(x) and np.any(on_side(x[:, 0], x[:, 1])):
        segs = b.segments_where(on_side)
        covered = float(np.abs(x[segs[:, 1], 1] - x[segs[:, 0], 1]).sum())
    if abs(covered - H) > 1e-6 * H:
        raise DfemInputError(
            "tessellation.outer", "rigid",
            f"the biaxial test's confining pressure acts on deformable blocks, but they "
            f"cover {covered:.4g} m of the {H:.4g} m {side} side: keep the blocks along the "
            f"sides deformable (no tessellation.outer = \"rigid\" there)",
        )
    return segs


def build(scene: Scene) -> LabTest:
    """Build the biaxial (confined compression) test of a scene, ready to run.

    Built in named steps (:class:`Biaxial`): the specimen, the platens and confinement,
    the contacts (with the model), the isotropic stage, the histories and the stop rule.

    Parameters
    ----------
    scene : Scene
        A validated scene with ``test.kind = "biaxial"`` and a rectangular specimen.

    Returns
    -------
    LabTest
        The meshed model, solver, contacts and state, with the template's measure and stop
        rules; run it with :func:`dfem.run_test`.

    Raises
    ------
    DfemInputError
        For a scene this template cannot run (wrong ``test.kind``, a specimen shape it does
        not take, inconsistent test keys).
    """
    bx = Biaxial(scene)
    bx.build_model()
    return bx.lab_test()


class Biaxial:
    """A biaxial test being built: read the scene (``__init__``), :meth:`build_model`,
    then :meth:`lab_test`."""

    def __init__(self, scene: Scene):
        """The specimen and the loading."""
        self.scene = scene
        sp, t = scene.specimen, scene.test
        self.t = t
        if sp.shape != "rectangle":
            raise DfemInputError("specimen.shape", sp.shape,
                                 'the biaxial test needs a "rectangle"')
        self.W, self.H = sp.width, sp.height
        self.v = t.platen_velocity
        self.va = max(t.approach_velocity or self.v, self.v)  # as the UCS (ucs.build)
        self.s3 = float(t.confining_stress)
        self.confined = self.s3 > 0.0
        self.pt = 0.1 * self.H

    # ------------------------------------------------------------------ platens
    def add_platens(self, b, meshed) -> dict:
        """Rigid end platens (the bottom fixed) and, confined, the side pressure and the
        top platen's servo: ``build_common``'s ``add_bodies``."""
        W, H, pt, s3 = self.W, self.H, self.pt, self.s3
        x0, x1 = -0.25 * W, 1.25 * W
        rho = self.scene.rock.density
        bottom = b.add_rigid(rect(x0, -pt, x1, 0.0), density=rho)
        top = b.add_rigid(rect(x0, H, x1, H + pt), density=rho)
        b.fix_body(bottom)
        if self.confined:
            # isotropic stage first: the platen holds sigma_3 on the ends (prepare ramps
            # its target with the side pressure), then moves at the approach velocity
            b.set_body_velocity(top, x=0.0, r=0.0)
            b.servo_body(top, "y", s3, W, push=-1)
            for side in ("left", "right"):
                b.apply_pressure(_side_segments(b, W, H, side), s3)
        else:
            b.set_body_velocity(top, x=0.0, y=-self.va, r=0.0)
        return {"bottom": bottom, "top": top}

    # ------------------------------------------------------------------ contacts
    def build_model(self) -> None:
        """Specimen and platens into a model, its solver and contacts."""
        scene = self.scene
        (self.meshed, self.model, self.solver, self.contacts, self.state, self.bodies,
         self.t_setup) = build_common(scene, self.add_platens, **platen_contacts(scene))
        model = self.model
        self.top = self.bodies["top"]
        self.right = np.unique(model.boundary_segments(1))
        self.left = np.unique(model.boundary_segments(3))
        self.x0 = model.node_x0
        self.y_top0 = float(self.state.body_q[self.top, 1])
        self.zarea = np.asarray(model.zone_area)
        # the zero of the axial stage's strains (reset by prepare); iso_* are the isotropic
        # stage's strains from the reference configuration
        self.ref = {"y0": self.y_top0, "dw0": 0.0, "iso_axial_strain": 0.0,
                    "iso_lateral_strain": 0.0}
        # only after a failure (a failed flaw or a slipped joint): the deviator starts from
        # the isotropic stage's state, and its settling ripple (46 kPa, then 32 kPa on Trigon
        # blocks with Table 1's flaws at sigma_3 = 1 MPa) is no post-peak fall
        self.post_peak = post_peak_stop("deviatoric_stress", stop_fraction(self.t),
                                        after_failure=True)
        t = self.t
        self.e_max = MAX_AXIAL_STRAIN if t.max_axial_strain is None else float(
            t.max_axial_strain)

    # ------------------------------------------------------------------ histories
    def width_change(self, st) -> float:
        ux = st.node_x[:, 0] - self.x0[:, 0]
        return float(ux[self.right].mean() - ux[self.left].mean())

    def lateral_stress(self, st) -> float:
        from dfem.meshing.fem import zone_stress

        model, zarea = self.model, self.zarea
        s = zone_stress(st.node_x, model.zone_nodes, model.zone_dndx, model.zone_lam,
                        model.zone_mu)
        return float(-(s[:, 0] * zarea).sum() / zarea.sum())

    def measure(self, st) -> dict:
        row = common_row(st, self.solver, self.contacts)
        W, H, top, ref = self.W, self.H, self.top, self.ref
        sa = float(st.body_f[top, 1]) / W
        ea = (ref["y0"] - float(st.body_q[top, 1])) / H
        el = (self.width_change(st) - ref["dw0"]) / W
        row.update(
            {
                "axial_strain": ea,
                "axial_stress": sa,
                "lateral_strain": el,
                "deviatoric_stress": sa - self.s3,
                "volumetric_strain": ea - el,
                "lateral_stress": self.lateral_stress(st),
            }
        )
        return row

    # ------------------------------------------------------------------ isotropic stage
    def prepare(self, st) -> list[str]:
        """The isotropic stage: sigma_3 on the sides and the ends, ramped, then settled;
        then the platen is switched from its servo to the approach velocity."""
        n_ramp = self.ramp(st)
        done, moves, y_last, w_last = self.settle(st, n_ramp)
        ref, solver, top, H, W = self.ref, self.solver, self.top, self.H, self.W
        ref["isotropic_settled"] = bool(done)
        ref["y0"] = y_last
        ref["dw0"] = w_last
        ref["iso_axial_strain"] = (self.y_top0 - y_last) / H
        ref["iso_lateral_strain"] = w_last / W
        m = solver.model
        mode = np.array(m.body_mode)
        vp = np.array(m.body_vpres)
        mode[top, 1] = 1
        vp[top, 1] = -self.va
        solver.model = m.with_controls(body_mode=mode, body_vpres=vp)
        if done:
            return []
        s3 = self.s3
        return [
            f"test.confining_stress = {s3:g} Pa: the isotropic stage did not settle within"
            f" {CONSOLIDATION_MAX_STEPS} steps (platen stress"
            f" {float(st.body_f[top, 1]) / W:.4g} Pa; over the last {CHUNK} steps the platen"
            f" moved {moves[0]:.3g} m and the width changed {moves[1]:.3g} m, against"
            f" {abs(y_last - self.y_top0):.3g} m and {abs(w_last):.3g} m so far; settled:"
            f" under {100 * CONSOLIDATION_TOL:g} % of them); the axial loading started"
            " anyway, so its strains include the isotropic stage's motion. The specimen may"
            " be failing under the confinement alone: check its strength"
        ]

    def ramp(self, st) -> int:
        """sigma_3 on the sides and the ends in RAMP_STEPS / CHUNK equal increments;
        returns the number of increments."""
        from dfem.mechanics.contact.driver import run_with_contacts

        solver = self.solver
        m0 = solver.model
        target = -self.s3 * self.W  # signed as servo_body makes it: push x stress x area
        n_ramp = int(np.ceil(RAMP_STEPS / CHUNK))
        for i in range(n_ramp):
            f = (i + 1) / n_ramp
            solver.model = solver.model.with_controls(seg_pressure=f * m0.seg_pressure)
            solver.set_servo_target(self.top, f * target)
            run_with_contacts(solver, st, self.contacts, CHUNK, chunk=CHUNK)
        return n_ramp

    def settle(self, st, n_ramp: int) -> tuple[bool, tuple, float, float]:
        """Run until the platen and the width stop moving and the platen holds sigma_3;
        returns (settled, the last chunk's movements, platen height, width change)."""
        from dfem.mechanics.contact.driver import run_with_contacts

        top, W, s3 = self.top, self.W, self.s3
        y_start, w_start = self.y_top0, 0.0
        y_last, w_last = float(st.body_q[top, 1]), self.width_change(st)
        done = False
        moves = (0.0, 0.0)
        for _ in range((CONSOLIDATION_MAX_STEPS - n_ramp * CHUNK) // CHUNK):
            run_with_contacts(self.solver, st, self.contacts, CHUNK, chunk=CHUNK)
            y, w = float(st.body_q[top, 1]), self.width_change(st)
            moves = (abs(y - y_last), abs(w - w_last))
            done = (moves[0] <= CONSOLIDATION_TOL * abs(y - y_start)
                    and moves[1] <= CONSOLIDATION_TOL * abs(w - w_start)
                    and abs(float(st.body_f[top, 1]) / W - s3) <= CONSOLIDATION_TOL * s3)
            y_last, w_last = y, w
            if done:
                break
        return done, moves, y_last, w_last

    # ------------------------------------------------------------------ stop and result
    def stop(self, rows) -> bool:
        # the strain cap holds whether or not the scene set it: the step bound below
        # assumes the loading velocity throughout, and an approach stage runs further
        return self.post_peak(rows) or rows[-1]["axial_strain"] >= self.e_max

    def result(self, rows) -> dict:
        s3, ref = self.s3, self.ref
        e = np.array([r["axial_strain"] for r in rows])
        s = np.array([r["axial_stress"] for r in rows])
        q = s - s3
        lat = np.array([r["lateral_strain"] for r in rows])
        ip = peak_index(q)
        qpeak = float(q[ip])
        E = secant_modulus(e, q, qpeak)
        sel = (q >= 0.25 * qpeak) & (q <= 0.5 * qpeak) & (np.arange(len(q)) <= ip)
        nu = float(np.polyfit(e[sel], lat[sel], 1)[0]) if np.count_nonzero(sel) >= 2 \
            else float("nan")
        return {
            "confining_stress": s3,
            "peak_axial_stress": float(s[ip]),
            "peak_deviatoric_stress": qpeak,
            "axial_strain_at_peak": float(e[ip]),
            "lateral_stress_at_peak": float(rows[ip]["lateral_stress"]),
            "young_modulus": E,
            "poisson_ratio": nu,
            "peak_reached": bool(ip < len(q) - 1),
            # where the run ended: after a post-peak stop, the first row below
            # stop_post_peak x the peak deviator (+ sigma_3); a lower stop_post_peak lets
            # the curve go on towards the residual strength
            "residual_axial_stress": float(s[-1]),
            "approach_end_strain": _strain_at_step(rows, ref.get("approach_end_step")),
            "isotropic_axial_strain": float(ref["iso_axial_strain"]),
            "isotropic_lateral_strain": float(ref["iso_lateral_strain"]),
            "isotropic_settled": bool(ref.get("isotropic_settled", True)),
        }

    def lab_test(self) -> LabTest:
        t, v, va, solver = self.t, self.v, self.va, self.solver
        stage: dict = self.ref
        control = None
        if va != v:
            control = approach_control(solver, self.contacts, self.top, 1, -va, -v, stage)
        # at v all the way: a bound (an approach stage ends sooner); with max_axial_strain
        # the stop rule ends the run there
        max_steps = int(np.ceil(self.e_max * self.H / v / solver.dt))
        return LabTest(
            scene=self.scene,
            meshed=self.meshed,
            model=self.model,
            solver=solver,
            contacts=self.contacts,
            state=self.state,
            measure=self.measure,
            stop=self.stop,
            result=self.result,
            columns=history_columns(["axial_strain", "axial_stress", "lateral_strain",
                                     "deviatoric_stress", "volumetric_strain",
                                     "lateral_stress"]),
            max_steps=max_steps,
            loading_velocity=v,
            setup_time_s=self.t_setup,
            info={"platen_friction_angle": t.platen_friction_angle, "approach_velocity": va},
            prepare=self.prepare if self.confined else None,
            control=control,
            stage=stage,
        )
