"""Planar sliding in a slope, the SRM against Hoek & Bray's limit equilibrium.

A slope of ``height`` H and face angle beta (:mod:`dfem.geometry.slope`) with one
persistent joint of dip psi < beta that daylights in the face at ``daylight`` x H above
the toe and reaches the crest surface (or, with ``crack``, a dry vertical tension crack at
that fraction of the way from the crest to where the plane would reach the crest surface).
No flaws (``tessellation.kind = "none"``): the sliding block and the rest of the slope are
single stiff deformable blocks. The joint is Coulomb with c and phi; with ``c > 0`` it is
the linear softening law with fracture energies so large that the cohesion is still
99.9 % of c after the 5 cm of slip that count as failure: a perfectly plastic joint, as
limit equilibrium assumes (the brittle law, which loses c at once where the slip starts,
fails progressively below the limit-equilibrium load). The crack has no strength.

The daylight point is above the toe because a plane through the toe itself is blocked by
the toe bench in front of it: the block's tip would have to move into the bench. The limit
equilibrium is then that of a slope of height ``H (1 - daylight)`` above the daylight
point.
"""

from __future__ import annotations

import math

from dfem.geometry.slope import crest_x, slope_outline
from dfem.labtests import srm
from dfem.labtests.limit_equilibrium import planar_factor_of_safety
from dfem.labtests.slope_model import build_gravity, elastic_stage
from dfem.scene import scene_from_dict

#: G_I, G_II [J/m^2] of the "plastic" joint: the cohesion falls by c dus / (2 G_II) per
#: metre of slip, 1e-3 of 20-40 kPa over 5 cm needs G_II >= 0.5-1 MJ/m^2; 1e7 keeps it
#: below 1e-4
PLASTIC_G = 1.0e7


def planar_scene(*, height=10.0, face_angle=60.0, dip=35.0, cohesion=0.0,
                 friction_angle=35.0, density=2500.0, daylight=0.2, crack=None,
                 zone_size=1.0, young_modulus=10e9) -> tuple[dict, dict]:
    """(scene dict, geometry) of the planar case; geometry holds the limit-equilibrium
    inputs: ``height`` above the daylight point, ``crack_depth``, the crest point."""
    H, beta, psi = float(height), float(face_angle), float(dip)
    yd = daylight * H
    xa = yd / math.tan(math.radians(beta))
    xd = xa + (H - yd) / math.tan(math.radians(psi))
    xc = crest_x(H, beta)
    out = slope_outline(H, beta, max(0.6 * H, xd - xc + 0.4 * H), 0.6 * H, 0.5 * H)
    joint = {"normal_stiffness": "auto", "cohesion": cohesion, "friction_angle": friction_angle,
             "tensile_strength": 0.0}
    if cohesion > 0:
        # tension below the Coulomb apex (the linear law's rule); the joint is in
        # compression everywhere, so T takes no part
        joint.update(tensile_strength=0.1 * cohesion / max(
            1.0, math.tan(math.radians(friction_angle))), softening="linear",
            fracture_energy_tension=PLASTIC_G, fracture_energy_shear=PLASTIC_G)
    z = 0.0
    if crack is None:
        joints = [{"kind": "segment", "start": [xa, yd], "end": [xd, H]}]
    else:
        xk = xc + crack * (xd - xc)
        yk = yd + (xk - xa) * math.tan(math.radians(psi))
        z = H - yk
        joints = [{"kind": "segment", "start": [xa, yd], "end": [xk, yk]},
                  {"kind": "segment", "start": [xk, yk], "end": [xk, H], "material": "crack"}]
    scene = {
        "title": "planar sliding",
        "specimen": {"shape": "polygon", "vertices": out.tolist()},
        "tessellation": {"kind": "none", "edge_length": H},
        "joints": joints,
        "mesh": {"zone_size": zone_size},
        "materials": {
            "rock": {"young_modulus": young_modulus, "poisson_ratio": 0.25, "density": density},
            "joint": joint,
            "crack": {"normal_stiffness": "auto", "cohesion": 0.0, "friction_angle": 0.0},
        },
        "solver": {"threads": 1},
    }
    geo = {"height": H - yd, "crack_depth": z, "crest": (xc, H), "face_angle": beta,
           "dip": psi}
    return scene, geo


def planar_check(*, gravity=9.81, tolerance=0.01, criteria: srm.Criteria | None = None,
                 **kw) -> dict:
    """The SRM factor of safety of :func:`planar_scene` and Hoek & Bray's."""
    scene_d, geo = planar_scene(**kw)
    scene = scene_from_dict(scene_d)
    gm = build_gravity(scene, gravity, {"crest": geo["crest"]})
    # 1e-6: the elastic stage's residual force is then 100 x below the SRM trials' 1e-5
    strengths = elastic_stage(gm, ratio=1e-6, max_steps=200_000)
    crit = criteria or srm.Criteria(ratio=1e-5, displacement=0.05, max_steps=60_000)
    res = srm.factor_of_safety(gm, strengths, crit, tolerance=tolerance)
    rho = scene.rock.density
    le = planar_factor_of_safety(height=geo["height"], face_angle=geo["face_angle"],
                                 dip=geo["dip"], cohesion=kw.get("cohesion", 0.0),
                                 friction_angle=kw.get("friction_angle", 35.0),
                                 unit_weight=rho * gravity, crack_depth=geo["crack_depth"])
    res.update({"limit_equilibrium": le["F"], "zones": gm.model.zone_count,
                "elastic_settled": gm.elastic_settled, "geometry": geo})
    return res
