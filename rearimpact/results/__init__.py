"""The :class:`~rearimpact.results.result.Result` of a run, and its files."""

from rearimpact._submodules import submodule_getattr

__getattr__ = submodule_getattr(__name__)
