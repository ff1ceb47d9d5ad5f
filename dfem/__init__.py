"""dfem: deformable-block discrete element modelling of rock.

``import dfem`` stays light: gmsh, meshio and pyvista are imported only by the functions
that need them.
"""

__version__ = "0.2.0"

from dfem import jit_cache as _jit_cache  # noqa: E402

# numba's cache keyed by the kernels' source, set before any kernel module is imported
_jit_cache.configure()

from dfem.errors import DfemInputError  # noqa: E402

__all__ = ["DfemInputError", "__version__"]
