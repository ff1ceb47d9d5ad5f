"""Mechanics stage: materials, the model builder, the explicit solver and its kernels.

- :mod:`~dfem.mechanics.materials`: the elastic material of the zones;
- :mod:`~dfem.mechanics.builder` (ModelBuilder), :mod:`~dfem.mechanics.model` (Model,
  State), :mod:`~dfem.mechanics.assemble` and :mod:`~dfem.mechanics.loading`;
- :mod:`~dfem.mechanics.solver`: the explicit time stepping; :mod:`~dfem.mechanics.guards`:
  warnings for slow or inaccurate parameter choices;
- :mod:`dfem.mechanics.kernels`: every compiled (numba) step kernel;
- :mod:`dfem.mechanics.contact`: contact laws, detection and state.

This package's ``__init__`` imports nothing: ``import dfem`` stays light.
"""
