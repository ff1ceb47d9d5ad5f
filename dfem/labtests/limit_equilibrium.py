"""Closed-form limit equilibrium of rock slopes, to verify the strength reduction method.

Planar sliding (Hoek & Bray, Rock Slope Engineering, ch. 6): a block on one persistent
plane of dip ``psi`` that daylights in a face of angle ``beta > psi``, per unit thickness,

    F = (c A + W cos(psi) tan(phi)) / (W sin(psi))

with ``A`` the length of the sliding plane and ``W`` the weight of the block. The plane
passes through the toe. Without a tension crack it reaches the crest surface:
``A = H / sin(psi)``, ``W = gamma H^2 (cot psi - cot beta) / 2``. With a dry vertical tension
crack of depth ``z`` in the crest surface: ``A = (H - z) / sin(psi)``,
``W = gamma H^2 ((1 - (z / H)^2) cot psi - cot beta) / 2`` (no water: U = V = 0).
"""

from __future__ import annotations

import math


def planar_factor_of_safety(*, height: float, face_angle: float, dip: float, cohesion: float,
                            friction_angle: float, unit_weight: float,
                            crack_depth: float = 0.0) -> dict:
    """Hoek & Bray's planar factor of safety (dry); returns ``F``, ``A`` [m], ``W`` [N/m].

    ``unit_weight`` gamma = rho g [N/m^3]; ``crack_depth`` z [m] of a dry vertical tension
    crack in the crest surface (0: none)."""
    H, z = float(height), float(crack_depth)
    psi, beta = math.radians(dip), math.radians(face_angle)
    if not 0.0 < psi < beta < 0.5 * math.pi:
        raise ValueError("planar sliding needs 0 < dip < face_angle < 90 degrees")
    if not 0.0 <= z < H:
        raise ValueError("the crack depth must lie in [0, height)")
    A = (H - z) / math.sin(psi)
    W = 0.5 * unit_weight * H**2 * ((1.0 - (z / H) ** 2) / math.tan(psi) - 1.0 / math.tan(beta))
    if W <= 0:
        raise ValueError("the crack lies in front of the crest: no block")
    F = (cohesion * A + W * math.cos(psi) * math.tan(math.radians(friction_angle))) / (
        W * math.sin(psi))
    return {"F": F, "A": A, "W": W}


def crack_depth_at(height: float, dip: float, crack_x: float) -> float:
    """Depth [m] below the crest surface where a vertical crack at ``crack_x`` (toe at the
    origin) meets the plane of ``dip`` through the toe."""
    return float(height) - float(crack_x) * math.tan(math.radians(dip))
