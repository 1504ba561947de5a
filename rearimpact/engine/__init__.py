"""Building a simulation from a scenario and running it.

:mod:`~rearimpact.engine.simulation` builds the occupant, seat and force elements and
runs them; :mod:`~rearimpact.engine.dynamics` is the equation of motion,
:mod:`~rearimpact.engine.integrators` integrates it, and
:mod:`~rearimpact.engine.recording` derives the channels of the
:class:`~rearimpact.results.result.Result`.
"""

from rearimpact._submodules import submodule_getattr

__getattr__ = submodule_getattr(__name__)
