"""dfem: deformable-block discrete element modelling of rock.

The front door: every name in ``__all__`` is reachable as ``dfem.NAME`` without importing
a submodule. ``import dfem`` stays light (a few milliseconds): each name is imported on
first use (PEP 562 module ``__getattr__``), so gmsh, meshio, pyvista, matplotlib and the
numba kernels load only when a function that needs them is called.

Scene files to results::

    scene = dfem.load_scene("examples/ucs.toml", ["solver.threads=1"])
    result = dfem.run_scene(scene, "out/ucs")      # the run folder
    run = dfem.load_run("out/ucs")                  # history table and VTU frames

A model of one's own::

    mesh = dfem.read_gmsh_blocks("slope.msh")       # physical surfaces = blocks
    b = dfem.ModelBuilder()
    nodes = b.add_blocks(mesh, dfem.ElasticMaterial(10e9, 0.25, 2600.0))
    b.fix(b.nodes_where(lambda x, y: y < 1e-9), "xy")
    b.set_gravity((0.0, -9.81))
    model = b.finalize()
    contacts = dfem.Contacts.build(model, [(mesh, nodes.start)],
                                   {"joint": dfem.ContactLaw(name="joint")},
                                   joints=[dfem.JointSpec("joint")])
    dfem.run_with_contacts(dfem.Solver(model), model.state(), contacts, 1000)

The laboratory tests are the template modules ``dfem.ucs``, ``dfem.direct_shear``,
``dfem.brazilian`` and ``dfem.biaxial``: each has ``build(scene) -> LabTest``.
``dfem.build_test(scene)`` picks the template of ``scene.test.kind``;
``dfem.run_test(lab, outdir)`` runs a built :class:`LabTest` (``run_scene`` is the two
together). The studies over many runs are ``dfem.envelope``, ``dfem.biaxial_envelope`` and
``dfem.calibrate``.
"""

from __future__ import annotations

import importlib

__version__ = "0.6.0"

from dfem import jit_cache as _jit_cache  # noqa: E402

# numba's cache keyed by the kernels' source, set before any kernel module is imported
_jit_cache.configure()

from dfem import _moved  # noqa: E402
from dfem.errors import DfemInputError  # noqa: E402, F401 (public: in __all__)

# the paths of the modules that moved into the stage subpackages, for one release
_moved.install()

#: public name -> (module, attribute); attribute None: the module itself
_LAZY = {
    # scene
    "Scene": ("dfem.scene", "Scene"),
    "load_scene": ("dfem.scene", "load_scene"),
    "scene_from_dict": ("dfem.scene", "scene_from_dict"),
    # meshing
    "mesh_scene": ("dfem.meshing.scene_mesh", "mesh_scene"),
    "MeshedScene": ("dfem.meshing.scene_mesh", "MeshedScene"),
    "BlockMesh": ("dfem.meshing.blockmesh", "BlockMesh"),
    "read_gmsh_blocks": ("dfem.io.meshfiles", "read_gmsh_blocks"),
    # mechanics
    "ElasticMaterial": ("dfem.mechanics.materials", "ElasticMaterial"),
    "ModelBuilder": ("dfem.mechanics.builder", "ModelBuilder"),
    "Model": ("dfem.mechanics.model", "Model"),
    "State": ("dfem.mechanics.model", "State"),
    "ContactLaw": ("dfem.mechanics.contact", "ContactLaw"),
    "Contacts": ("dfem.mechanics.contact", "Contacts"),
    "JointSpec": ("dfem.mechanics.contact", "JointSpec"),
    "Solver": ("dfem.mechanics.solver", "Solver"),
    "run_with_contacts": ("dfem.mechanics.contact", "run_with_contacts"),
    # laboratory tests
    "LabTest": ("dfem.labtests.base", "LabTest"),
    "ucs": ("dfem.labtests.ucs", None),
    "direct_shear": ("dfem.labtests.direct_shear", None),
    "brazilian": ("dfem.labtests.brazilian", None),
    "biaxial": ("dfem.labtests.biaxial", None),
    "build_test": ("dfem.labtests.run", "build_test"),
    "run_test": ("dfem.labtests.run", "run_test"),
    "run_scene": ("dfem.labtests.run", "run_scene"),
    # studies
    "envelope": ("dfem.studies.envelope", "envelope"),
    "biaxial_envelope": ("dfem.studies.biaxial_envelope", "biaxial_envelope"),
    "calibrate": ("dfem.studies.calibrate", "calibrate"),
    # reading a run folder
    "load_run": ("dfem.io.load", "load_run"),
    "Run": ("dfem.io.load", "Run"),
}

__all__ = sorted([*_LAZY, "DfemInputError", "__version__"])


def __getattr__(name: str):
    try:
        module, attr = _LAZY[name]
    except KeyError:
        raise AttributeError(f"module 'dfem' has no attribute {name!r}") from None
    mod = importlib.import_module(module)
    value = mod if attr is None else getattr(mod, attr)
    globals()[name] = value  # the next access skips __getattr__
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
