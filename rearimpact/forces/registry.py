"""The force-element types a scenario file can name, by their TOML table.

The scenario reader reads every table of :data:`ELEMENT_TYPES` (``[belts.NAME]``,
``[springs.NAME]``, ``[seat.recliner]``) with the type's
:meth:`~rearimpact.forces.element_type.ElementType.read`, and
:func:`~rearimpact.engine.simulation.build` builds each spec with its
:meth:`~rearimpact.forces.element_type.ElementType.build`, in this order. A type shipped with
rearimpact is listed here; one of your own is added with :func:`register` before the
scenario is loaded.
"""

from __future__ import annotations

from rearimpact.forces.belt import BeltType
from rearimpact.forces.element_type import ElementType
from rearimpact.forces.recliner import ReclinerType
from rearimpact.forces.spring import SpringType
from rearimpact.toml_reader import is_name

RESERVED_TABLES = (
    "name",
    "description",
    "occupant",
    "simulation",
    "integrator",
    "pulse",
    "seat",
    "posture",
    "contact",
)
"""The scenario file's own tables and keys, which no element type may take."""

ELEMENT_TYPES: dict[str, type[ElementType]] = {}
"""Element type by TOML table name, in reading and building order."""


def register(element_type: type[ElementType]) -> type[ElementType]:
    """Add ``element_type`` under its table name; return it (usable as a class decorator).

    Raises:
        ValueError: the table name is not a plain name or is taken by another type, or it
            is a table of the scenario layout itself; or the type's ``parent`` is not one.
    """
    table = getattr(element_type, "table", None)
    parent = getattr(element_type, "parent", None)
    if not is_name(table) or table in RESERVED_TABLES:
        raise ValueError(
            f"element type {element_type.__name__}: table = {table!r}; allowed: "
            f"a plain name other than {', '.join(RESERVED_TABLES)}"
        )
    if parent is not None and parent not in RESERVED_TABLES:
        raise ValueError(
            f"element type {element_type.__name__}: parent = {parent!r}; "
            f"allowed: None or one of {', '.join(RESERVED_TABLES)}"
        )
    known = ELEMENT_TYPES.get(table)
    if known is not None and known is not element_type:
        raise ValueError(
            f"element type {element_type.__name__}: table '{table}' is already "
            f"that of {known.__name__}"
        )
    ELEMENT_TYPES[table] = element_type
    return element_type


for _shipped in (BeltType, SpringType, ReclinerType):
    register(_shipped)
