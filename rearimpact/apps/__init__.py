"""What a user runs on top of the engine.

The paper reproduction and the Huang (1998) values it compares with, the calibration of
the joint laws, parameter sweeps, ISO-MME export, playback, convergence checks, the run
summary, and their helpers (process pool, output directory lock, progress display).
"""

from rearimpact._submodules import submodule_getattr

__getattr__ = submodule_getattr(__name__)
