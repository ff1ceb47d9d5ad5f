"""What ``Contacts.build(joints=...)`` needs to know of each joint: its material and aperture.

A joint interface of a BlockMesh carries the index of its joint (``mesh.iface_joint``);
entry ``j`` of ``joints`` says which contact material that joint has and how far it is open.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from dfem.errors import DfemInputError


@dataclass(frozen=True)
class JointSpec:
    """The contact properties of one joint.

    Parameters
    ----------
    material : str
        Name of the contact material (a key of the ``laws`` given to ``Contacts.build``).
    aperture : float
        Opening of the joint [m]: 0 a closed joint; > 0 an open joint whose sides carry
        nothing until they have closed by this much.
    """

    material: str = "joint"
    aperture: float = 0.0


def joint_specs(joints) -> list[JointSpec]:
    """``joints`` as a list of :class:`JointSpec` (entry ``j``: joint index ``j``).

    ``joints`` is a sequence indexed by joint index, or a mapping ``{joint index: entry}``
    (handy for :func:`dfem.io.meshfiles.read_gmsh_blocks`, whose joint index is the
    physical tag of the joint's curve); indices without an entry get ``JointSpec()``, the
    same as a joint without an entry. Each entry may be a JointSpec, a material name
    (aperture 0), a mapping with the keys ``material`` and/or ``aperture``, or any object
    with those attributes (a :class:`dfem.geometry.JointSegment`, a scene's joint entry);
    missing values take the defaults (material "joint", aperture 0).
    """
    if isinstance(joints, Mapping):
        bad = [j for j in joints if isinstance(j, bool) or not isinstance(j, int) or j < 0]
        if bad:
            raise DfemInputError("joints", bad[0], "joint indices: integers >= 0")
        size = max(joints, default=-1) + 1
        joints = [joints.get(j, JointSpec()) for j in range(size)]
    out = []
    for j, jt in enumerate(joints or ()):
        if isinstance(jt, str):
            material, aperture = jt, 0.0
        elif isinstance(jt, Mapping):
            unknown = set(jt) - {"material", "aperture"}
            if unknown:
                raise DfemInputError(f"joints.{j}", sorted(unknown),
                                     "only the keys 'material' and 'aperture'")
            material, aperture = jt.get("material", "joint"), jt.get("aperture", 0.0)
        elif hasattr(jt, "material") or hasattr(jt, "aperture"):
            material = getattr(jt, "material", "joint")
            aperture = getattr(jt, "aperture", 0.0)
        else:
            raise DfemInputError(f"joints.{j}", jt, "a JointSpec, a material name, a mapping "
                                 "{'material', 'aperture'} or an object with those attributes")
        if not isinstance(material, str):
            raise DfemInputError(f"joints.{j}.material", material, "a contact material name")
        try:
            aperture = float(aperture)
        except (TypeError, ValueError):
            aperture = math.nan
        if not (math.isfinite(aperture) and aperture >= 0.0):
            raise DfemInputError(f"joints.{j}.aperture", aperture, "must be a number >= 0 [m]")
        out.append(JointSpec(material, aperture))
    return out
