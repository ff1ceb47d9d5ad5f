"""Unconfined compression (UCS) of a specimen between rigid platens (the paper's section 5).

The specimen (2:1 by default) stands on a fixed rigid platen; a rigid top platen moves down
at ``test.platen_velocity``. Platens are wider than the specimen (1.5 x) and touch it through
ordinary contacts created by detection, with the flaw material's stiffness, no cohesion or
tension, and the friction ``test.platen_friction_angle`` (default 0: smooth platens, the
specimen ends free to expand as with a velocity applied to the end gridpoints in UDEC;
rough platens confine the ends and, with Table 1's flaws, make the broken specimen harden).

Measured: axial stress = force on the top platen / width (compression positive); axial
strain = platen displacement / height (shortening positive); lateral strain = change of
the mean distance between the specimen's left and right boundary nodes / width (expansion
positive), so Poisson's ratio is lateral / axial strain on the 25-50 % pre-peak window.
The run stops once the stress has fallen below ``test.stop_post_peak`` x peak after the
peak, or at 10 % axial strain.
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
from dfem.labtests.peak import stop_fraction
from dfem.scene import Scene

#: safety stop [-]: with Table 1's joint stiffness (40 GPa/m on 7 mm blocks) the specimen's
#: modulus is ~0.3 GPa and the peak came at 4.2 % strain (smooth platens); 10 % is past it
MAX_AXIAL_STRAIN = 0.10


def build(scene: Scene) -> LabTest:
    """Build the unconfined compression test (UCS) of a scene, ready to run.

    Parameters
    ----------
    scene : Scene
        A validated scene with ``test.kind = "ucs"`` and a rectangular specimen.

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
    sp = scene.specimen
    if sp.shape != "rectangle":
        raise DfemInputError("specimen.shape", sp.shape, 'the UCS test needs a "rectangle"')
    W, H = sp.width, sp.height
    v = scene.test.platen_velocity
    # the elastic stage before the first flaw fails may run faster (docs/labtests.md,
    # "Approach stage"); the peak comes after it, at v. An approach at or below v is no
    # approach: v throughout (dfem.mechanics.guards warns when it is below)
    va = max(scene.test.approach_velocity or v, v)
    pt = 0.1 * H

    def add_platens(b, meshed):
        x0, x1 = -0.25 * W, 1.25 * W
        rho = scene.rock.density
        bottom = b.add_rigid(rect(x0, -pt, x1, 0.0), density=rho)
        top = b.add_rigid(rect(x0, H, x1, H + pt), density=rho)
        b.fix_body(bottom)
        b.set_body_velocity(top, x=0.0, y=-va, r=0.0)
        return {"bottom": bottom, "top": top}

    meshed, model, solver, contacts, state, bodies, t_setup = build_common(
        scene, add_platens, **platen_contacts(scene)
    )
    top = bodies["top"]
    y0 = float(state.body_q[top, 1])
    right = np.unique(model.boundary_segments(1))
    left = np.unique(model.boundary_segments(3))
    x0 = model.node_x0

    def measure(st):
        row = common_row(st, solver, contacts)
        ux = st.node_x[:, 0] - x0[:, 0]
        row.update(
            {
                "axial_strain": (y0 - float(st.body_q[top, 1])) / H,
                "axial_stress": float(st.body_f[top, 1]) / W,
                "lateral_strain": float(ux[right].mean() - ux[left].mean()) / W,
            }
        )
        return row

    frac = stop_fraction(scene.test)

    stop = post_peak_stop("axial_stress", frac)

    stage: dict = {}
    control = None
    if va != v:
        control = approach_control(solver, contacts, top, 1, -va, -v, stage)
    # at v all the way: a bound (an approach stage ends sooner)
    max_steps = int(np.ceil(MAX_AXIAL_STRAIN * H / v / solver.dt))
    return LabTest(
        scene=scene,
        meshed=meshed,
        model=model,
        solver=solver,
        contacts=contacts,
        state=state,
        measure=measure,
        stop=stop,
        result=lambda rows: _result(rows, stage),
        columns=history_columns(["axial_strain", "axial_stress", "lateral_strain"]),
        max_steps=max_steps,
        loading_velocity=v,
        setup_time_s=t_setup,
        info={"platen_friction_angle": scene.test.platen_friction_angle,
              "approach_velocity": va},
        control=control,
        stage=stage,
    )


def _result(rows, stage: dict) -> dict:
    """The UCS, the moduli and where the approach stage ended, from the history rows."""
    e = np.array([r["axial_strain"] for r in rows])
    s = np.array([r["axial_stress"] for r in rows])
    lat = np.array([r["lateral_strain"] for r in rows])
    ip = peak_index(s)
    peak = float(s[ip])
    E = secant_modulus(e, s, peak)
    # Poisson's ratio: lateral over axial strain on the same 25-50 % pre-peak window
    sel = (s >= 0.25 * peak) & (s <= 0.5 * peak) & (np.arange(len(s)) <= ip)
    if np.count_nonzero(sel) >= 2:
        nu = float(np.polyfit(e[sel], lat[sel], 1)[0])
    else:
        nu = float("nan")
    return {
        "ucs": peak,
        "young_modulus": E,
        "poisson_ratio": nu,
        "axial_strain_at_peak": float(e[ip]),
        "peak_reached": bool(ip < len(s) - 1),
        # where the approach stage ended (the first flaw failed; None without one)
        "approach_end_strain": _strain_at_step(rows, stage.get("approach_end_step")),
    }


def _strain_at_step(rows, step):
    """The axial strain of the first history row at or after ``step`` (None if no step)."""
    if step is None:
        return None
    for r in rows:
        if r["step"] >= step:
            return float(r["axial_strain"])
    return float(rows[-1]["axial_strain"])
