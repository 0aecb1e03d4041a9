"""Design optimisation: link lengths that maximise the LQR region of attraction (SPEC.md 7).

:class:`DesignStudy` scores one design; :func:`volume_map` builds the heat map over a grid,
:func:`optimize` runs CMA-ES in a box; both parallelise over worker processes.
"""

from .maps import DesignMap, length_grid, volume_map
from .optimize import DesignOptimum, optimize
from .parallel import BLAS_THREAD_VARIABLES, WorkerPool
from .study import DesignPoint, DesignStudy

__all__ = ["BLAS_THREAD_VARIABLES", "DesignMap", "DesignOptimum", "DesignPoint", "DesignStudy",
           "WorkerPool", "length_grid", "optimize", "volume_map"]
