"""Contacts between blocks: the Coulomb slip law with tension cutoff, geometry, history.

``ContactLaw`` (parameters, validation), ``coulomb_update`` / ``update`` (the pure law),
``softening_update`` (the linear softening law of ``softening = "linear"``),
``JointSpec`` (material and aperture of a joint for ``Contacts.build``),
``Contacts`` (contact points, buffers, broad phase, cracks), ``run_with_contacts`` (drive a
:class:`dfem.mechanics.solver.Solver` with contacts).
"""

from dfem.mechanics.contact.driver import attach, run_with_contacts
from dfem.mechanics.contact.jointspec import JointSpec, joint_specs
from dfem.mechanics.contact.laws import (
    FAIL_NONE,
    FAIL_SHEAR,
    FAIL_TENSION,
    MODE_OPEN,
    MODE_SLIP,
    MODE_STICK,
    ContactLaw,
    coulomb_update,
    update,
)
from dfem.mechanics.contact.state import Contacts
from dfem.mechanics.kernels.softening import softening_update

__all__ = [
    "FAIL_NONE",
    "FAIL_SHEAR",
    "FAIL_TENSION",
    "MODE_OPEN",
    "MODE_SLIP",
    "MODE_STICK",
    "ContactLaw",
    "Contacts",
    "JointSpec",
    "attach",
    "coulomb_update",
    "joint_specs",
    "run_with_contacts",
    "softening_update",
    "update",
]
