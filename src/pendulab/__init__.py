"""pendulab: the dual-purpose acrobot/pendubot double pendulum platform.

Subpackages: :mod:`~pendulab.params` (model parameters), :mod:`~pendulab.dynamics`
(equations of motion), :mod:`~pendulab.sim` (simulation), :mod:`~pendulab.filters`,
:mod:`~pendulab.control`, :mod:`~pendulab.trajopt`, :mod:`~pendulab.roa`,
:mod:`~pendulab.sysid`, :mod:`~pendulab.design`, :mod:`~pendulab.benchmark`,
:mod:`~pendulab.hardware`, :mod:`~pendulab.io`, :mod:`~pendulab.viz`.
"""

from .errors import PendulabError
from .params import ModelParams, load

__version__ = "0.1.0"
__all__ = ["ModelParams", "PendulabError", "load", "__version__"]
