"""The figures of ``dfem paper``: one per direct shear study, with the seed spread, a
second set-up beside the first (``against``), and Lajtai's analytic regimes on the joint
figures.

Lajtai's regimes. Lajtai (1969, plaster of Paris with non-persistent joints in direct
shear) found the bridge between the joints failing in tension at low normal stress and in
shear as the normal stress grows; the paper cites the tension regime as its Eq. 6,
tau = sqrt(T (T + sigma)). For a shear plane of persistence k, the joint part carries
k (c_j + sigma tan(phi_j)) and the bridge the other (1 - k), so each joint case gets two
analytic curves, drawn with the flaws' own strengths:

    tension regime: k (c_j + sigma tan(phi_j)) + (1 - k) sqrt(T (T + sigma))
    shear regime:   k (c_j + sigma tan(phi_j)) + (1 - k) (c + sigma tan(phi))   (Jennings)

At k = 1 both are the joint's friction line. They are the bridge's strength by its contact
laws, not the synthetic rock's (whose blocks add their own geometry), so they are drawn as
references for where each regime lies, not as targets.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

#: the direct shear studies that have a joint (Lajtai's regimes are drawn on them)
JOINT_STUDIES = ("open_joints", "closed_joints", "persistence")


def strength(scene) -> dict:
    """The strengths of a direct shear scene that Lajtai's regimes need: the flaws' c [Pa],
    phi [deg], T [Pa], the first joint's c_j [Pa] and phi_j [deg], and its persistence k."""
    from dfem.scene import ContactMaterial
    from dfem.studies.envelope import persistence

    f = scene.flaw
    out = {"c": f.cohesion, "phi": f.friction_angle, "T": f.tensile_strength,
           "k": persistence(scene)}
    if scene.joints:
        jm = scene.materials.get(scene.joints[0].material)
        if isinstance(jm, ContactMaterial):
            out.update({"c_j": jm.cohesion, "phi_j": jm.friction_angle})
    return out


def lajtai(s: dict, sigma) -> dict:
    """Lajtai's two regimes [Pa] at the normal stresses ``sigma`` [Pa] of a plane with the
    strengths ``s`` (:func:`strength`): ``{"tension": ..., "shear": ...}`` arrays."""
    sigma = np.asarray(sigma, float)
    k = float(s["k"])
    joint = s.get("c_j", 0.0) + sigma * math.tan(math.radians(s.get("phi_j", s["phi"])))
    tension = np.sqrt(np.maximum(s["T"] * (s["T"] + sigma), 0.0))
    shear = s["c"] + sigma * math.tan(math.radians(s["phi"]))
    return {"tension": k * joint + (1.0 - k) * tension, "shear": k * joint + (1.0 - k) * shear}


def _series(ax, entry: dict, *, colour=None, dashed: bool = False, label: str = ""):
    """One entry's mean peak with its seed spread (one standard deviation when it ran on
    more than one tessellation); points without a peak are drawn open."""
    t = entry["table"]
    sn = np.array(t["normal_stress"]) * 1e-6
    mean = np.array(t["peak_mean"]) * 1e-6
    line, = ax.plot(sn, mean, "--" if dashed else "-", color=colour, lw=1.2,
                    label=label or entry["label"])
    c = line.get_color()
    peaked = np.array(t.get("peaked", [True] * len(sn)), bool)
    marker = "s" if dashed else "o"
    ax.plot(sn[peaked], mean[peaked], marker, color=c, ls="none", ms=5)
    ax.plot(sn[~peaked], mean[~peaked], marker, color=c, ls="none", ms=5, mfc="none")
    if max(t.get("runs", [1])) > 1:
        ax.errorbar(sn, mean, yerr=np.array(t["peak_std"]) * 1e-6, fmt="none", ecolor=c,
                    capsize=3, lw=1)
    return c


def figures(results: dict, out: Path, *, against: dict | None = None,
            names: tuple[str, str] = ("this run", "against")) -> list[str]:
    """Write one ``<study>.png`` per direct shear study of ``results`` into ``out``.

    ``against``: another ``dfem paper`` run's results (e.g. the paper's own set-up beside
    dfem's recommended one); its entries of the same label are drawn dashed with square
    markers in the same colour. ``names`` label the two set-ups in the legend. Returns the
    file names written."""
    from dfem.io.plot import _plt

    plt = _plt()
    written = []
    other = (against or {}).get("studies", {})
    for name, study in results["studies"].items():
        if name == "ucs" or not isinstance(study, list):
            continue  # calibrate() wrote ucs/calibration.png
        fig, ax = plt.subplots(figsize=(6.4, 4.8), dpi=150)
        by_label = {e["label"]: e for e in other.get(name, []) if "table" in e}
        top = 0.0
        for entry in study:
            c = _series(ax, entry, label=f"{entry['label']} ({names[0]})" if against else "")
            top = max(top, max(entry["table"]["normal_stress"]))
            if entry["label"] in by_label:
                _series(ax, by_label[entry["label"]], colour=c, dashed=True,
                        label=f"{entry['label']} ({names[1]})")
            if name in JOINT_STUDIES and "strength" in entry:
                g = np.linspace(0.0, top * 1.05, 60)
                regimes = lajtai(entry["strength"], g)
                ax.plot(g * 1e-6, regimes["tension"] * 1e-6, ":", color=c, lw=0.9)
                ax.plot(g * 1e-6, regimes["shear"] * 1e-6, "-.", color=c, lw=0.6)
        if name in JOINT_STUDIES:
            ax.plot([], [], "k:", lw=0.9, label="Lajtai tension regime (Eq. 6)")
            ax.plot([], [], "k-.", lw=0.6, label="Lajtai shear regime (Jennings)")
        if name == "persistence":
            g = np.linspace(0.0, top * 1.05, 50)
            ax.plot(g * 1e-6, g * math.tan(math.radians(30)) * 1e-6, "k--", lw=1,
                    label="σ tan 30°")
        ax.set_xlabel("normal stress [MPa]")
        ax.set_ylabel("peak shear stress [MPa]")
        ax.set_title(name.replace("_", " ") + ("" if against is None else
                                               f": {names[0]} (solid) and {names[1]} (dashed)"),
                     fontsize=9 if against else None)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6 if against else 8, ncol=2 if against else 1)
        fig.tight_layout()
        fig.savefig(out / f"{name}.png")
        plt.close(fig)
        written.append(f"{name}.png")
    return written
