"""The import paths of the modules that moved into the stage subpackages keep working for
one release, with a DeprecationWarning.

A finder on ``sys.meta_path`` answers an old name (``dfem.solver``, ``dfem.contact.driver``,
``dfem.labtests.envelope`` ...) with a module that forwards every attribute to the new one.
No file is left at an old path, so a version-control merge of an edit to an old file follows
the file to its new place.
"""

from __future__ import annotations

import importlib
import sys
import types
import warnings
from importlib.machinery import ModuleSpec

#: old module path -> new module path (a package's submodules follow it)
MOVED = {
    "dfem.softening_keys": "dfem.scene.softening_keys",
    "dfem.blockmesh": "dfem.meshing.blockmesh",
    "dfem.mesh": "dfem.meshing.zoning",
    "dfem.build": "dfem.meshing.scene_mesh",
    "dfem.fem": "dfem.meshing.fem",
    "dfem.materials": "dfem.mechanics.materials",
    "dfem.builder": "dfem.mechanics.builder",
    "dfem.model": "dfem.mechanics.model",
    "dfem.assemble": "dfem.mechanics.assemble",
    "dfem.loading": "dfem.mechanics.loading",
    "dfem.solver": "dfem.mechanics.solver",
    "dfem.guards": "dfem.mechanics.guards",
    "dfem.kernels": "dfem.mechanics.kernels",
    "dfem.contact": "dfem.mechanics.contact",
    "dfem.contact.softening": "dfem.mechanics.kernels.softening",
    "dfem.run": "dfem.labtests.run",
    "dfem.labtests.envelope": "dfem.studies.envelope",
    "dfem.labtests.biaxial_envelope": "dfem.studies.biaxial_envelope",
    "dfem.labtests.calibrate": "dfem.studies.calibrate",
    "dfem.labtests.sweep": "dfem.studies.sweep",
    "dfem.labtests.compare": "dfem.studies.compare",
    "dfem.labtests.paper": "dfem.studies.paper",
    "dfem.standard_meshes": "dfem.io.standard_meshes",
    "dfem.examples_data": "dfem.io.examples_data",
}

#: names an old module gave that now live in another module: old path -> {name: module}
EXTRA = {
    "dfem.model": {"ModelBuilder": "dfem.mechanics.builder",
                   "RigidPoint": "dfem.mechanics.builder"},
}


_LONGEST_FIRST = sorted(MOVED, key=len, reverse=True)


def new_name(name: str) -> str | None:
    """The new path of old module ``name`` (None if it did not move)."""
    if not name.startswith("dfem."):  # every other import passes at once
        return None
    for old in _LONGEST_FIRST:
        if name == old or name.startswith(old + "."):
            return MOVED[old] + name[len(old):]
    return None


class _Forward(types.ModuleType):
    """An old module path: every attribute is the new module's."""

    def __getattr__(self, attr):
        target = self.__dict__["_dfem_target"]
        extra = EXTRA.get(self.__name__, {})
        if attr in extra:
            return getattr(importlib.import_module(extra[attr]), attr)
        return getattr(target, attr)

    def __dir__(self):
        target = self.__dict__["_dfem_target"]
        return sorted(set(dir(target)) | set(EXTRA.get(self.__name__, {})))


class _Loader:
    """Makes the forwarding module of an old path (importlib.abc is not imported: it costs
    tens of milliseconds at ``import dfem``)."""

    def __init__(self, new: str):
        self.new = new

    def create_module(self, spec):
        warnings.warn(f"{spec.name} moved to {self.new}; the old path goes in the next release",
                      DeprecationWarning, stacklevel=2)
        target = importlib.import_module(self.new)
        mod = _Forward(spec.name, target.__doc__)
        mod.__dict__["_dfem_target"] = target
        if hasattr(target, "__path__"):
            mod.__path__ = []  # a package: its submodules are found by this finder too
        return mod

    def exec_module(self, module):
        pass


class MovedFinder:
    """The ``sys.meta_path`` finder of the old module paths."""

    def find_spec(self, fullname, path=None, target=None):
        new = new_name(fullname)
        if new is None:
            return None
        return ModuleSpec(fullname, _Loader(new))


def install() -> None:
    if not any(isinstance(f, MovedFinder) for f in sys.meta_path):
        sys.meta_path.insert(0, MovedFinder())
