"""Brazilian (indirect tension) test of a disc between flat rigid platens.

The disc (``specimen.shape = "disc"``, diameter D) rests on a fixed flat platen; a flat top
platen moves down at ``test.platen_velocity``. The platens touch the disc through contacts
created by detection (the flaw material's residual friction, no cohesion or tension).
Tensile strength = 2 P / (pi D t) with P the peak platen load [N] (force per unit thickness
times ``specimen.thickness``). The run stops once the load has fallen below
``test.stop_post_peak`` x peak after the peak, or at 10 % diametral strain.
"""

from __future__ import annotations

import math

import numpy as np

from dfem.errors import DfemInputError
from dfem.labtests.base import (
    LabTest,
    build_common,
    common_row,
    flaw_failed,
    history_columns,
    peak_index,
    platen_contacts,
    post_peak_stop,
    rect,
)
from dfem.labtests.peak import stop_fraction
from dfem.scene import Scene

MAX_DIAMETRAL_STRAIN = 0.10  #: safety stop [-], far past the peak of a rock-like disc


#: a fall of the load below this fraction of its running maximum is a split of the disc
#: (examples/brazilian.toml stops there): on the example's seeds 1-8 the dips before a
#: peak were at most 4.1 %, the splits 24-29 % (docs/labtests.md, "Brazilian")
SPLIT_DROP = 0.9


def jam_warning(P, strain, cracked, ip: int, D: float, thick: float) -> str | None:
    """The warning text when the peak load ``P[ip]`` came after a split (the load fell
    below :data:`SPLIT_DROP` x its running maximum before it, with a flaw failed:
    ``cracked`` per row), else None: the split halves then jammed between the platens,
    and the peak is not the disc's tensile strength."""
    run = np.maximum.accumulate(P[: ip + 1])
    below = np.flatnonzero(np.asarray(cracked[: ip + 1], bool) & (run > 0)
                           & (P[: ip + 1] < SPLIT_DROP * run))
    if not len(below):
        return None
    i = int(below[0])
    j = int(np.argmax(P[: i + 1]))  # the load at the split
    low = float(P[j : ip + 1].min())  # how far it fell before the halves jammed
    sig = 2.0 * P[j] / (math.pi * D * thick)
    return (f"test.stop_post_peak: the disc split at {sig / 1e6:.4g} MPa (diametral strain "
            f"{strain[j]:.3g}; the load then fell by {100 * (1 - low / P[j]):.0f} %) and "
            f"then carried more, up to {2 * P[ip] / (math.pi * D * thick) / 1e6:.4g} MPa, as "
            "its halves jammed between the platens; tensile_strength is that later peak. "
            f"Set test.stop_post_peak = {SPLIT_DROP:g} to end the test at the split")


def build(scene: Scene) -> LabTest:
    """Build the Brazilian disc test of a scene, ready to run.

    Parameters
    ----------
    scene : Scene
        A validated scene with ``test.kind = "brazilian"`` and ``specimen.shape = "disc"``.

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
    if sp.shape != "disc":
        raise DfemInputError("specimen.shape", sp.shape, 'the Brazilian test needs a "disc"')
    D, thick = sp.diameter, sp.thickness
    v = scene.test.platen_velocity
    pt = 0.1 * D

    def add_platens(b, meshed):
        y = meshed.tessellation.region[:, 1]
        y0, y1 = float(y.min()), float(y.max())
        xc = float(meshed.tessellation.region[:, 0].mean())
        rho = scene.rock.density
        bottom = b.add_rigid(rect(xc - 0.6 * D, y0 - pt, xc + 0.6 * D, y0), density=rho)
        top = b.add_rigid(rect(xc - 0.6 * D, y1, xc + 0.6 * D, y1 + pt), density=rho)
        b.fix_body(bottom)
        b.set_body_velocity(top, x=0.0, y=-v, r=0.0)
        return {"bottom": bottom, "top": top}

    meshed, model, solver, contacts, state, bodies, t_setup = build_common(
        scene, add_platens, **platen_contacts(scene)
    )
    top = bodies["top"]
    y_top0 = float(state.body_q[top, 1])

    def measure(st):
        row = common_row(st, solver, contacts)
        F = float(st.body_f[top, 1])  # [N/m]
        d = y_top0 - float(st.body_q[top, 1])
        row.update(
            {
                "platen_displacement": d,
                "diametral_strain": d / D,  # platen displacement / diameter [-]
                "load": F * thick,
                "tensile_stress": 2.0 * F / (math.pi * D),
            }
        )
        return row

    frac = stop_fraction(scene.test)

    stop = post_peak_stop("load", frac, after_failure=True)

    def result(rows):
        P = np.array([r["load"] for r in rows])
        ip = peak_index(P)
        cracked = [flaw_failed(r) for r in rows]
        warn = jam_warning(P, np.array([r["diametral_strain"] for r in rows]), cracked, ip,
                           D, thick)
        return {
            **({"warnings": [warn]} if warn else {}),
            "peak_load": float(P[ip]),
            "tensile_strength": float(2.0 * P[ip] / (math.pi * D * thick)),
            "platen_displacement_at_peak": float(rows[ip]["platen_displacement"]),
            "peak_reached": bool(ip < len(P) - 1),
        }

    max_steps = int(np.ceil(MAX_DIAMETRAL_STRAIN * D / v / solver.dt))
    return LabTest(
        scene=scene,
        meshed=meshed,
        model=model,
        solver=solver,
        contacts=contacts,
        state=state,
        measure=measure,
        stop=stop,
        result=result,
        columns=history_columns(["platen_displacement", "diametral_strain", "load",
                                 "tensile_stress"]),
        max_steps=max_steps,
        loading_velocity=v,
        setup_time_s=t_setup,
    )
