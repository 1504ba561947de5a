"""The occupant and the seat: URDF reading, anthropometry, scaling, seat geometry and posing."""

from rearimpact._submodules import submodule_getattr

__getattr__ = submodule_getattr(__name__)
