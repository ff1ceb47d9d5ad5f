"""dfem: deformable-block discrete element modelling of rock.

``import dfem`` stays light: gmsh, meshio and pyvista are imported only by the functions
that need them.
"""

__version__ = "0.2.0"

from dfem.errors import DfemInputError  # noqa: E402

__all__ = ["DfemInputError", "__version__"]
