"""Direct shear of intact or jointed rock in a shear box (the paper's sections 5-8, Fig. 12).

The box is made of rigid blocks around the specimen (width W, height H, shear plane at
``test.shear_plane_y``, default H/2):

- lower box: a fixed base plate under the specimen and fixed left and right walls up to
  the shear plane less half the box gap;
- upper box: left and right walls from the shear plane plus half the gap to above the
  specimen, moved from left to right at ``test.shear_velocity``, fixed vertically and in
  rotation (the specimen is free to dilate: it slides up along the walls);
- a top platen, narrower than the specimen by a small clearance so it never touches the
  walls, moving with the upper box horizontally and servo-controlled vertically to hold
  ``test.normal_stress`` on the specimen (or, with ``test.normal_stiffness`` k_n given,
  constant normal stiffness: sigma_n = sigma_n0 + k_n * dilation).

With ``test.normal_loading = "tilting_platen"`` the platen is free to rotate (a seated
platen, as on a spherical seat): it then carries no moment, so the resultant normal force
stays at its centre, and the history gets ``platen_rotation`` [rad, counter-clockwise
positive]. With the default ``"platen"`` it is kept from rotating and takes up the
overturning moment of the shear load.

With ``test.normal_loading = "traction"`` there is no platen: ``test.normal_stress`` is a
dead load on the specimen's top edge, which may deform and tilt (a stress boundary); the
shear load then enters through the upper walls only, the normal displacement is the mean
rise of the top edge's nodes, and constant normal stiffness is not available.

The box gap is `test.box_gap` (default 10 % of H). Box and platen contacts are created
by detection. The walls are frictionless (wall friction adds to the normal load on the
shear plane whenever the specimen halves tilt or dilate along them, and biases the
strength: measured +3 % on a persistent 30 degree joint); the base and the platen grip
the specimen with the flaw material's residual friction.

Measured: shear displacement = displacement of the upper box; shear stress = horizontal
force on the moving parts (upper walls + platen) / W, and the platen's part of it alone
(``platen_shear_stress``); normal stress = vertical force on the
platen / W; normal displacement = platen rise (dilation positive). The run stops at the
row that confirms the peak (a lasting drop below ``test.stop_post_peak`` x the peak, or a
residual plateau: dfem.labtests.peak), or at ``test.max_shear_displacement`` (default
10 % of W) if none comes.
"""

from __future__ import annotations

import numpy as np

from dfem.errors import DfemInputError
from dfem.labtests.base import (
    LabTest,
    body_contacts,
    build_common,
    common_row,
    history_columns,
    rect,
)
from dfem.labtests.peak import confirmed, read_peak, stop_fraction
from dfem.meshing.scene_mesh import box_gap
from dfem.scene import Scene
from dfem.scene.rates import shear_velocity

WALL_FRACTION = 0.2  #: wall thickness / specimen height
PLATEN_CLEARANCE_FRACTION = 0.02  #: platen clearance to each wall / specimen width
#: consolidation ends when the top moved by at most this fraction of its settlement over
#: a chunk and (platen) the normal stress is within this fraction of the target
CONSOLIDATION_TOL = 0.01
CONSOLIDATION_MAX_STEPS = 200_000
#: test.max_shear_displacement unset: 10 % of the specimen width, far past where a brittle
#: specimen peaks, so that a run stops at its confirmed peak, not at an arbitrary length
MAX_SHEAR_FRACTION = 0.10
#: the platen servo's gain factor (ModelBuilder.servo_body), 0.5 where the servo default is
#: 0.2: the gain is sized against the stiff platen contact, but the platen holds the upper
#: half on the joint's far softer springs, and at a persistent joint's slip onset that half
#: bounces on them. At 0.2 the normal stress swung -1.8 / +2.8 % about its target and the
#: shear stress followed (the paper's persistence specimen, recommended set-up, k = 1, 0.9
#: MPa, mass-scaled: 1.0208 sigma_n tan 30); at 0.5 the swing is -0.3 / +0.6 % and the peak
#: 1.0021 (tests/test_direct_shear_k1_sweep.py, "platen_holds"; -0.14 / +0.15 % and 1.0005
#: without mass scaling), 0.9994-1.0123 in the recommended paper run at
#: 0.3-2.4 MPa (docs/setups.md); the PI's integral time follows the factor (8 / a steps,
#: docs/theory.md, "Servo")
NORMAL_SERVO_GAIN = 0.5


def max_shear_displacement(scene) -> float:
    """``test.max_shear_displacement`` [m] of a direct shear scene, or 10 % of the
    specimen width when unset (:data:`MAX_SHEAR_FRACTION`)."""
    d = scene.test.max_shear_displacement
    return MAX_SHEAR_FRACTION * scene.specimen.width if d is None else float(d)


def build(scene: Scene) -> LabTest:
    """Build the direct shear test in its shear box of a scene, ready to run.

    Built in named steps: the specimen's geometry and loading (:class:`DirectShear`), the
    box, the platen and its servo, the contacts (with the model), and the histories and
    stop rule (:meth:`DirectShear.lab_test`).

    Parameters
    ----------
    scene : Scene
        A validated scene with ``test.kind = "direct_shear"`` and a rectangular specimen.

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
    ds = DirectShear(scene)
    ds.build_model()
    return ds.lab_test()


class DirectShear:
    """A direct shear test being built: read the scene (``__init__``: the specimen), then
    :meth:`build_model` (the box, the platen and servo, the contacts), then
    :meth:`lab_test` (histories, consolidation, stop rule and result)."""

    WALLS = ("lower_left", "lower_right", "upper_left", "upper_right")

    def __init__(self, scene: Scene):
        """The specimen: its size, the shear plane, the loading, and the box dimensions."""
        self.scene = scene
        sp, t = scene.specimen, scene.test
        self.t = t
        if sp.shape != "rectangle":
            raise DfemInputError(
                "specimen.shape", sp.shape, 'the direct shear test needs a "rectangle"'
            )
        W, H = sp.width, sp.height
        self.W, self.H = W, H
        ys = H / 2 if t.shear_plane_y is None else t.shear_plane_y
        if not 0.1 * H < ys < 0.9 * H:
            raise DfemInputError(
                "test.shear_plane_y",
                ys,
                f"must lie inside the specimen, in ({0.1 * H:g}, {0.9 * H:g}) m",
            )
        self.ys = ys
        self.v = shear_velocity(t)
        self.traction = t.normal_loading == "traction"
        self.tilting = t.normal_loading == "tilting_platen"
        if self.traction and t.normal_stiffness is not None:
            raise DfemInputError(
                "test.normal_loading", t.normal_loading,
                'constant normal stiffness (test.normal_stiffness) needs the servo platen: '
                'normal_loading = "platen"',
            )
        self.gap = box_gap(scene, H)
        if not (ys - self.gap / 2 > 0.0 and ys + self.gap / 2 < H):
            raise DfemInputError(
                "test.box_gap", self.gap,
                f"must leave both boxes a wall: under {2 * min(ys, H - ys):g} m (twice the "
                f"shear plane's distance {min(ys, H - ys):g} m from the nearer end)",
            )
        self.tw = WALL_FRACTION * H
        self.clear = PLATEN_CLEARANCE_FRACTION * W
        self.pt = 0.2 * H
        self.kcns = t.normal_stiffness
        self.top_nodes: list[int] = []  # filled by add_platen with normal_loading = "traction"

    # ------------------------------------------------------------------ the box
    def add_box(self, b, meshed) -> dict:
        """The shear box (fixed lower half, upper walls held still until the shear starts)
        and the platen: ``build_common``'s ``add_bodies``; returns the body ids."""
        W, H, ys, gap, tw, pt = self.W, self.H, self.ys, self.gap, self.tw, self.pt
        rho = self.scene.rock.density
        ids = {
            "base": b.add_rigid(rect(-tw, -pt, W + tw, 0.0), density=rho),
            "lower_left": b.add_rigid(rect(-tw, 0.0, 0.0, ys - gap / 2), density=rho),
            "lower_right": b.add_rigid(rect(W, 0.0, W + tw, ys - gap / 2), density=rho),
            "upper_left": b.add_rigid(rect(-tw, ys + gap / 2, 0.0, 1.5 * H), density=rho),
            "upper_right": b.add_rigid(rect(W, ys + gap / 2, W + tw, 1.5 * H), density=rho),
        }
        self.add_platen(b, ids)
        for k in ("base", "lower_left", "lower_right"):
            b.fix_body(ids[k])
        # consolidation first: the upper box stands still until the servo holds the normal
        # stress; prepare() below then sets the shear velocity
        for k in ("upper_left", "upper_right"):
            b.set_body_velocity(ids[k], x=0.0, y=0.0, r=0.0)
        if not self.traction:
            self.platen_servo(b, ids["platen"])
        return ids

    # ------------------------------------------------------------------ platen and servo
    def add_platen(self, b, ids: dict) -> None:
        """The top platen (``ids["platen"]``), or under ``normal_loading = "traction"`` the
        normal stress as a dead load on the specimen's top boundary."""
        t, W, H = self.t, self.W, self.H
        if self.traction:
            # the normal stress as a dead load on the specimen's top boundary, the top free
            # to deform and tilt (UDEC's stress boundary): no platen
            def on_top(x, y):
                return y > H * (1 - 1e-9)

            self.top_nodes.extend(np.flatnonzero(on_top(*b.deformable_x().T)).tolist())
            if not self.top_nodes:
                raise DfemInputError(
                    "test.normal_loading", t.normal_loading,
                    'a traction needs deformable blocks along the specimen\'s top (not '
                    'tessellation.outer = "rigid" there): use normal_loading = "platen"',
                )
            b.apply_traction(b.segments_where(on_top), (0.0, -float(t.normal_stress)))
        else:
            ids["platen"] = b.add_rigid(rect(self.clear, H, W - self.clear, H + self.pt),
                                        density=self.scene.rock.density)

    def platen_servo(self, b, platen: int) -> None:
        """The platen moves with the upper box horizontally; a servo holds the normal
        stress vertically. Its rotation is prescribed (zero) for "platen", free for
        "tilting_platen"."""
        b.set_body_velocity(platen, x=0.0, r=None if self.tilting else 0.0)
        b.servo_body(platen, "y", self.t.normal_stress, self.W, push=-1,
                     gain_factor=NORMAL_SERVO_GAIN)

    # ------------------------------------------------------------------ contacts
    def build_model(self) -> None:
        """Specimen, box and platen into a model, its solver and contacts (the walls
        frictionless: their own contact law "box_wall")."""
        scene = self.scene
        (self.meshed, self.model, self.solver, self.contacts, self.state, self.bodies,
         self.t_setup) = build_common(
            scene, self.add_box, **body_contacts(scene, self.WALLS, 0.0, "box_wall")
        )
        bodies, state = self.bodies, self.state
        self.moving = [bodies["upper_left"], bodies["upper_right"]] + (
            [] if self.traction else [bodies["platen"]])
        self.p = None if self.traction else bodies["platen"]
        self.top = np.asarray(self.top_nodes, dtype=np.int64)
        self.x_ul0 = float(state.body_q[bodies["upper_left"], 0])
        # reset after consolidation (LabTest.stage); r_p0 only for the tilting platen
        self.ref = {"y_p0": self.top_y(state), "r_p0": 0.0}
        self.walls_up = [bodies["upper_left"], bodies["upper_right"]]
        self.dmax = max_shear_displacement(scene)
        self.drop = stop_fraction(self.t)
        self.plateau = self.t.plateau_length
        # the curve so far, kept in step with the rows the stop rule sees (a resumed run
        # hands it the restored rows at once)
        self.curve_d: list[float] = []
        self.curve_tau: list[float] = []

    # ------------------------------------------------------------------ histories
    def top_y(self, st) -> float:
        """The top's height: the platen's, or the mean of the top nodes under a traction."""
        if self.traction:
            return float(st.node_x[self.top, 1].mean())
        return float(st.body_q[self.p, 1])

    def normal_stress(self, st) -> float:
        if self.traction:
            return float(self.t.normal_stress)
        return float(st.body_f[self.p, 1]) / self.W

    def cns_target(self, st) -> float:
        """Constant normal stiffness: sigma_n0 + k_n * dilation once shearing has begun."""
        t = self.t
        if not self.ref.get("shearing"):
            return float(t.normal_stress)
        return max(t.normal_stress + self.kcns * (self.top_y(st) - self.ref["y_p0"]), 0.0)

    def measure(self, st) -> dict:
        row = common_row(st, self.solver, self.contacts)
        dil = self.top_y(st) - self.ref["y_p0"]
        row.update(
            {
                "shear_displacement": float(st.body_q[self.bodies["upper_left"], 0])
                - self.x_ul0,
                "shear_stress": -float(st.body_f[self.moving, 0].sum()) / self.W,
                "normal_stress": self.normal_stress(st),
                "normal_displacement": dil,
            }
        )
        p = self.p
        if p is not None:
            # the part of shear_stress that enters through the platen's friction (the rest
            # through the upper box walls): where the shear load goes into the specimen
            row["platen_shear_stress"] = -float(st.body_f[p, 0]) / self.W
        if self.tilting:
            row["platen_rotation"] = float(st.body_q[p, 2] - self.ref["r_p0"])
        if self.kcns is not None:
            row["normal_stress_target"] = self.cns_target(st)
        return row

    def columns(self) -> list[str]:
        return history_columns(
            ["shear_displacement", "shear_stress", "normal_stress", "normal_displacement"]
            + ([] if self.traction else ["platen_shear_stress"])
            + (["platen_rotation"] if self.tilting else [])
            + ([] if self.kcns is None else ["normal_stress_target"])
        )

    def follow_top(self, st) -> None:
        """``test.shear_box = "rising"``: before each chunk, the upper walls' vertical
        velocity is the top's rise rate over the last chunk plus the offset between their
        rise and the top's since shearing began, closed over one chunk, so the walls keep
        their height on the specimen to within the top's movement in a chunk."""
        ref, solver = self.ref, self.solver
        y_top = self.top_y(st)
        rise = y_top - ref["y_p0"]
        last = ref.get("y_top_last", y_top)
        ref["y_top_last"] = y_top
        y_w = float(st.body_q[self.walls_up[0], 1])
        span = self.scene.output.history_every * solver.dt
        vy = (y_top - last) / span + (rise - (y_w - ref["y_w0"])) / span
        m = solver.model
        vp = np.array(m.body_vpres)
        vp[self.walls_up, 1] = vy
        solver.model = m.with_controls(body_vpres=vp)

    # ------------------------------------------------------------------ consolidation
    def prepare(self, st) -> list[str]:
        """Consolidate under the normal stress, then start shearing; returns the warning
        of an unsettled consolidation (or nothing)."""
        y_start, prev, y, done = self.consolidate(st)
        self.start_shearing(st, done)
        if done:
            return []
        return [self.unsettled_warning(st, y_start, prev, y)]

    CHUNK = 200  #: steps between the consolidation's checks

    def consolidate(self, st) -> tuple[float, float, float, bool]:
        """Run until the top settles (and a platen holds the normal stress), at most
        CONSOLIDATION_MAX_STEPS; returns (start, last-but-one and last top heights, settled)."""
        from dfem.mechanics.contact.driver import run_with_contacts

        target = self.t.normal_stress
        chunk = self.CHUNK
        y_start = last = prev = y = self.top_y(st)
        done = False
        for i in range(CONSOLIDATION_MAX_STEPS // chunk):
            run_with_contacts(self.solver, st, self.contacts, chunk, chunk=chunk)
            # settled: the top's movement over a chunk is below 1 % of its settlement so far.
            # A platen must also hold the normal stress; the stress alone is not enough, since
            # it is reached while the specimen still moves, and what the platen then moves is
            # booked as dilation (docs/labtests.md, "The zero of the normal displacement")
            y = self.top_y(st)
            done = i >= 2 and abs(y - last) <= CONSOLIDATION_TOL * abs(y - y_start)
            prev, last = last, y
            if not self.traction:
                done = done and (abs(self.normal_stress(st) - target)
                                 <= CONSOLIDATION_TOL * max(target, 1.0))
            if done:
                break
        return y_start, prev, y, done

    def start_shearing(self, st, settled: bool) -> None:
        """The zero of the histories, then the upper box (and what moves with it) at the
        shear velocity."""
        ref, v, ys, solver = self.ref, self.v, self.ys, self.solver
        ref["consolidation_settled"] = bool(settled)
        ref["y_p0"] = self.top_y(st)
        ref["y_w0"] = float(st.body_q[self.bodies["upper_left"], 1])
        if self.tilting:
            ref["r_p0"] = float(st.body_q[self.p, 2])
        ref["shearing"] = True
        m = solver.model
        vp = np.array(m.body_vpres)
        for bid in self.moving:
            vp[bid, 0] = v
        # free rigid blocks above the plane (tessellation.outer = "rigid") are damped
        # relative to the upper box too
        free_body = np.all(m.body_mode == 0, axis=1) & (m.body_q0[:, 1] > ys)
        vp[free_body, 0] = v
        # local damping of the specimen above the shear plane acts on its velocity relative
        # to the upper box (free DOFs read node_vpres as their damping reference): a steadily
        # translating half must not be dragged by -alpha |F| sign(v) (docs/theory.md 10.4)
        nv = np.array(m.node_vpres)
        free_x = m.node_mode[:, 0] == 0
        upper = m.node_x0[: m.deformable_node_count, 1] > ys
        nv[free_x & upper, 0] = v
        solver.model = m.with_controls(body_vpres=vp, node_vpres=nv)
        if self.kcns is not None:
            # constant normal stiffness: the servo's target follows the platen every step,
            # sigma_n0 + k_n (y - y0) (push = -1: the platen pushes down)
            solver.set_servo_stiffness(self.p, -self.kcns * self.W, ref["y_p0"])

    def unsettled_warning(self, st, y_start: float, prev: float, y: float) -> str:
        # shearing starts anyway, so that the run ends and its history can be read, but
        # the user must know that the dilation's zero and maybe the peak carry the
        # consolidation's motion
        target = self.t.normal_stress
        sn_now = self.normal_stress(st)
        moved = abs(y - y_start)
        return (
            f"test.normal_stress = {target:g} Pa: the consolidation did not settle within"
            f" {CONSOLIDATION_MAX_STEPS} steps (normal stress {sn_now:.4g} Pa, the top moved"
            f" {abs(y - prev):.3g} m over the last {self.CHUNK} steps against {moved:.3g} m of"
            f" settlement; settled: under {100 * CONSOLIDATION_TOL:g} % of it"
            + ("" if self.traction else
               f", with the normal stress within {100 * CONSOLIDATION_TOL:g} % of the target")
            + ");"
            " shearing started anyway, so the normal displacement and the peak may include"
            " the consolidation's motion. The specimen may be failing under the normal"
            " stress alone: check its strength and the flaw and joint properties"
        )

    # ------------------------------------------------------------------ stop and result
    def stop(self, rows) -> bool:
        """At the row that confirms the peak (a lasting post-peak drop or a residual
        plateau, dfem.labtests.peak), or at the maximum shear displacement."""
        curve_d, curve_tau = self.curve_d, self.curve_tau
        for r in rows[len(curve_d):]:
            curve_d.append(r["shear_displacement"])
            curve_tau.append(r["shear_stress"])
        if curve_d[-1] >= self.dmax:
            return True
        return confirmed(np.asarray(curve_d), np.asarray(curve_tau), len(curve_d) - 1,
                         self.drop, plateau_length=self.plateau) is not None

    def result(self, rows) -> dict:
        t, kcns = self.t, self.kcns
        d = np.array([r["shear_displacement"] for r in rows])
        tau = np.array([r["shear_stress"] for r in rows])
        dil = np.array([r["normal_displacement"] for r in rows])
        sn = np.array([r["normal_stress"] for r in rows])
        pk = read_peak(d, tau, self.drop, plateau_length=self.plateau)
        ip = pk.index
        last = d >= 0.9 * d[-1]
        fi = pk.first_index
        return {
            "normal_stress": float(t.normal_stress),
            "normal_stress_measured_at_peak": float(sn[ip]),
            "peak_shear_stress": float(tau[ip]),
            "shear_displacement_at_peak": float(d[ip]),
            "residual_shear_stress": float(tau[last].mean()),
            "dilation_at_peak": float(dil[ip]),
            # by dfem.labtests.peak: a lasting post-peak drop of 1 - stop_post_peak or a
            # residual plateau confirmed the peak; False: the curve was still rising (or
            # wandering) at max_shear_displacement, and peak_shear_stress is only its
            # maximum up to where the run was told to stop
            "peak_reached": bool(pk.reached),
            "peak_confirmed_by": pk.by,
            "shear_displacement_at_confirmation": (
                None if pk.confirmed_index is None else float(d[pk.confirmed_index])),
            # the first local maximum the curve then fell from (a rock bridge failing)
            "first_peak_shear_stress": None if fi is None else float(tau[fi]),
            "shear_displacement_at_first_peak": None if fi is None else float(d[fi]),
            "residual_plateau_shear_stress": (
                None if pk.plateau is None
                else float(tau[pk.plateau[0]: pk.plateau[1] + 1].mean())),
            "stop_reason": ("max_shear_displacement" if pk.by is None
                            else "post_peak_drop" if pk.by == "drop" else "residual_plateau"),
            "max_shear_displacement": float(self.dmax),
            "normal_stiffness": None if kcns is None else float(kcns),
            # False when the consolidation reached its step cap unsettled (a warning says so)
            "consolidation_settled": bool(self.ref.get("consolidation_settled", True)),
        }

    def lab_test(self) -> LabTest:
        t = self.t
        # the shear stage; consolidation steps come on top
        max_steps = int(np.ceil(1.02 * self.dmax / self.v / self.solver.dt))
        return LabTest(
            scene=self.scene,
            meshed=self.meshed,
            model=self.model,
            solver=self.solver,
            contacts=self.contacts,
            state=self.state,
            measure=self.measure,
            stop=self.stop,
            result=self.result,
            columns=self.columns(),
            max_steps=max_steps,
            loading_velocity=self.v,
            setup_time_s=self.t_setup,
            prepare=self.prepare,
            control=self.follow_top if t.shear_box == "rising" else None,
            info={"box_gap": self.gap, "shear_plane_y": self.ys,
                  "normal_loading": t.normal_loading, "shear_box": t.shear_box},
            stage=self.ref,
        )


def outline_wall_sides(lab) -> tuple[int, list]:
    """The side faces' outline sides clear of the box gap (half-edges of boundary nodes
    that face a shear box wall) of a direct shear ``lab``, and those among them that no
    contact with a rigid body carries: ``(count, [(node, side bit), ...])``. Nothing holds
    such a half-edge off the wall (docs/theory.md, "Junction nodes on the outline")."""
    c, m, sc = lab.contacts, lab.model, lab.scene
    et = c.et
    en = et["edge_nodes"]
    rigid = np.asarray(m.block_body)[et["edge_block"]] >= 0  # per edge: a rigid body's
    x0 = np.asarray(m.node_x0)
    W = sc.specimen.width
    ys, half_gap = lab.info["shear_plane_y"], lab.info["box_gap"] / 2  # as build() set them
    n = c.count
    total, bare = 0, []
    for i in et["bnodes"]:
        if i >= m.deformable_node_count:
            continue
        carried = 0
        for k in np.flatnonzero(c.ci[:n, 0] == i):
            if rigid[c.ci[k, 1]]:
                carried |= int(c.cside[k])
        for bit, e in ((1, et["node_bwd"][i]), (2, et["node_fwd"][i])):
            p, q = x0[en[e]]
            for xw in (0.0, W):
                if (abs(p[0] - xw) < 1e-12 and abs(q[0] - xw) < 1e-12
                        and min(abs(p[1] - ys), abs(q[1] - ys)) > half_gap):
                    total += 1
                    if not carried & bit:
                        bare.append((int(i), bit))
    return total, bare
