"""A fresh, quiet, single-threaded gmsh session (shared by the trigon generator and the
mesh stage; gmsh is imported only when called, so ``import dfem`` stays light)."""

from __future__ import annotations


def gmsh_session():
    """A fresh, quiet, single-threaded (deterministic) gmsh session."""
    import gmsh

    if gmsh.isInitialized():
        gmsh.finalize()
    import threading

    # gmsh installs a SIGINT handler, which only the main thread may do (dask workers run
    # tasks in other threads)
    main = threading.current_thread() is threading.main_thread()
    gmsh.initialize(readConfigFiles=False, interruptible=main)
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.option.setNumber("General.NumThreads", 1)  # deterministic
    gmsh.option.setNumber("Mesh.RandomSeed", 1)
    return gmsh
