"""What to simulate: scenario and study records, read from TOML and checked."""

from rearimpact._submodules import submodule_getattr

__getattr__ = submodule_getattr(__name__)
