"""numba kernels: every ``@njit(cache=True)`` function of dfem lives here.

Kernels take flat numpy arrays and scalars (or tuples of them) only; the thin Python
launchers in :mod:`dfem.mechanics.solver` unpack the Model and State into them.
"""

from numba import config as _numba_config

# the serial variants of the step are compiled with parallel=True like the kernels around
# them; numba then warns "no transformation for parallel execution was possible" on their
# first compilation, which tells a dfem user nothing (numba reads this flag when it warns)
_numba_config.DISABLE_PERFORMANCE_WARNINGS = 1
