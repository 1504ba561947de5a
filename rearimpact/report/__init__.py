"""What a run reports.

The one list of a run's figures (:mod:`rearimpact.report.figures`) and what reads it: the
summary ``rearimpact run`` prints, its step-size convergence check and ``criteria.json``;
and the standard-channel plot.
"""

from rearimpact._submodules import submodule_getattr

__getattr__ = submodule_getattr(__name__)
