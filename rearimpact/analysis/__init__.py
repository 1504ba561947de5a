"""Functions of a :class:`~rearimpact.results.result.Result`.

Injury criteria and their definitions, CFC filters, and the sagittal-plane channels.
"""

from rearimpact._submodules import submodule_getattr

__getattr__ = submodule_getattr(__name__)
