"""What a force-element type a scenario file can name declares: its table, spec and build.

A type is one module (:mod:`rearimpact.forces.belt`, :mod:`rearimpact.forces.spring`) with
a subclass of :class:`ElementType` listed in :mod:`rearimpact.forces.registry`. It says

- which TOML table holds its elements (:attr:`ElementType.table`: ``[belts.NAME]``);
- how one ``[table.NAME]`` sub-table is read into a frozen spec record
  (:meth:`ElementType.read`, strict: one line naming the file, key and what is allowed);
- how the element is built from that spec and the posed occupant (:meth:`ElementType.build`
  gets a :class:`BuildContext`: the body of each link and the kinematics of the posed
  configuration, so an element measures its initial geometry in its own constructor).

The element itself (a :class:`~rearimpact.forces.base.ForceElement`) declares its channels,
its stored energy and its drawing entry (:meth:`~rearimpact.forces.base.ForceElement.drawing`,
one of :data:`DRAWING_KINDS`).

A type may also add rigid bodies to the multibody model (:meth:`ElementType.mounted_bodies`:
:class:`~rearimpact.model.mounted.MountedBody` records, each on a revolute joint on the
vehicle, such as the seatback of :mod:`rearimpact.forces.recliner`), and may live in a
sub-table of one of the scenario's own tables (:attr:`ElementType.parent`:
``[seat.recliner]``) instead of ``[table.NAME]`` tables.

Body points of a spec are :class:`PointSpec` records (``{anchor = [x, y, z]}`` in B1 or
``{link = "...", point = [x, y, z]}`` in the link frame), read by :func:`read_point` and
placed on their body as :class:`BodyPoint` by :meth:`BuildContext.attach`;
:func:`positions_at` gives their B1 positions in a state. A type's reader ends with
:func:`finish`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar, TypeVar

import numpy as np

from rearimpact.checks import NAME_RULE, FieldError, bad_value, is_name, is_number
from rearimpact.exceptions import ScenarioError
from rearimpact.forces.base import BodyKinematics, ForceElement
from rearimpact.model.mounted import MountedBody
from rearimpact.toml_reader import Table

_Spec = TypeVar("_Spec")

DRAWING_KINDS: dict[str, frozenset[str]] = {
    "path": frozenset({"kind", "group", "name", "points", "force_channel"}),
    "plane_contact": frozenset({"kind", "name", "spheres"}),
    "contact_pairs": frozenset({"kind", "name", "pairs"}),
}
"""The keys of each kind of drawing entry (:meth:`ForceElement.drawing`):

- ``path``: a line through ``points`` (each ``{"position": [x, y, z], "body": id or
  None}``, B1 coordinates when ``body`` is None, else the body's joint frame [m]), drawn
  under ``<group>/<name>/<segment>`` and thickened by the channel ``force_channel`` [N];
- ``plane_contact``: force arrows of the contact ``name`` (the plane of that name) at each
  of its ``spheres``, from the channels ``<name>_<sphere>_force_N``;
- ``contact_pairs``: force arrows of the contact ``name`` for each of its ``pairs`` (the
  law per segment), at the recorded contact point ``<name>_<pair>_point_{x,y,z}_m`` along
  the recorded force ``<name>_<pair>_force_{x,y,z}_N``.
"""


@dataclass(frozen=True, eq=False)
class BodyPoint:
    """A point of a built element (a belt path point, a spring end).

    Attributes:
        position: B1 coordinates if vehicle-fixed, else coordinates in the body's joint
            frame [m].
        body: Pinocchio joint id of the body the point is fixed to, ``None`` for a
            vehicle-fixed point (anchor, D-ring, buckle).
    """

    position: np.ndarray
    body: int | None = None

    def __post_init__(self) -> None:
        pos = np.array(self.position, dtype=float)
        if pos.shape != (3,) or not np.all(np.isfinite(pos)):
            raise ScenarioError(
                f"body point: {bad_value('position', self.position, '3 finite numbers [m]')}"
            )
        body = self.body
        if body is not None and (
            isinstance(body, bool) or not isinstance(body, int | np.integer) or body < 1
        ):
            raise ScenarioError(
                f"body point: body = {self.body!r}; allowed: None "
                "(vehicle-fixed) or a Pinocchio joint id >= 1"
            )
        pos.flags.writeable = False
        object.__setattr__(self, "position", pos)

    def to_json(self) -> dict:
        """Return ``{"position": [x, y, z], "body": id or None}`` (a drawing entry's point)."""
        return {
            "position": self.position.tolist(),
            "body": None if self.body is None else int(self.body),
        }


def positions_at(points: Sequence[BodyPoint], kin: BodyKinematics) -> np.ndarray:
    """Return the (k, 3) B1 positions [m] of ``points`` in ``kin`` (slots by joint id)."""
    slot = {int(j): s for s, j in enumerate(kin.joint_ids)}
    out = np.array([p.position for p in points])
    on_body = [i for i, p in enumerate(points) if p.body is not None]
    if on_body:
        out[on_body] = kin.points(np.array([slot[points[i].body] for i in on_body]), out[on_body])
    return out


@dataclass(frozen=True)
class PointSpec:
    """A point of an element: vehicle-fixed (``link is None``, B1 coordinates) or on a link.

    Attributes:
        position: B1 coordinates of an anchor, or coordinates in the link frame [m].
        link: the link the point is fixed to, ``None`` for an anchor.
    """

    position: tuple[float, float, float]
    link: str | None = None

    def __post_init__(self) -> None:
        pos = self.position
        if not (isinstance(pos, tuple | list) and len(pos) == 3 and all(map(is_number, pos))):
            raise FieldError("point", "position", pos, "a list of 3 numbers [m]")
        if self.link is not None and not is_name(self.link):
            raise FieldError("point", "link", self.link, f"a link name or role of {NAME_RULE}")
        object.__setattr__(self, "position", tuple(float(x) for x in pos))


def read_point(table: Table) -> PointSpec:
    """Read ``{anchor = [x, y, z]}`` or ``{link = "name", point = [x, y, z]}`` (strictly)."""
    if "anchor" in table.data:
        anchor = table.vector("anchor")
        return finish(table, lambda: PointSpec(anchor))
    link, point = table.raw("link"), table.vector("point")
    return finish(table, lambda: PointSpec(point, link))


def finish(table: Table, make_spec: Callable[[], _Spec]) -> _Spec:
    """Refuse the keys of ``table`` nobody read, then return ``make_spec()``.

    The spec record's own error (a range its ``__post_init__`` checks) names the file and
    the dotted key (:meth:`~rearimpact.toml_reader.Table.fields`).
    """
    table.done()
    with table.fields():
        return make_spec()


@dataclass(frozen=True)
class BuildContext:
    """What an element's build hook gets of the occupant, posed in the seat.

    Attributes:
        scenario: the scenario file, for messages.
        kinematics: every joint's B1 kinematics at the posed configuration (zero velocity;
            slot = Pinocchio joint id), the one the simulation starts settling from.
        joint_id: returns the joint carrying a link, or raises naming the purpose
            (``joint_id(link, purpose)``).
        link_placement: each link's 4x4 placement in its joint's frame.
        link_of: the link a scenario means by a name (a link role's link, else the name).
        back_angle_deg: the seatback's design angle from vertical [deg].
    """

    scenario: Path
    kinematics: BodyKinematics
    joint_id: Callable[[str, str], int]
    link_placement: Mapping[str, np.ndarray]
    link_of: Callable[[str], str] = str
    back_angle_deg: float = 0.0

    def attach(self, point: PointSpec, key: str) -> BodyPoint:
        """Return ``point`` on its body: an anchor in B1, a link point in its joint frame.

        Args:
            point: the point as the scenario gives it.
            key: where the scenario gives it, e.g. ``[springs.tether] to``, for messages.

        Raises:
            ScenarioError: the occupant has no such link (naming the scenario and ``key``).
        """
        position = np.array(point.position, dtype=float)
        if point.link is None:
            return BodyPoint(position)
        link = self.link_of(point.link)
        if link not in self.link_placement:
            raise ScenarioError(
                f"{self.scenario}: {key}.link = {point.link!r}; allowed: a link of the "
                f"occupant ({', '.join(sorted(self.link_placement))}) or a link role"
            )
        body = self.joint_id(link, key)
        pose = self.link_placement[link]
        return BodyPoint(pose[:3, :3] @ position + pose[:3, 3], body)


class ElementType(ABC):
    """A kind of force element that scenario files name in the table :attr:`table`.

    Subclasses set :attr:`table` and implement :meth:`read` and :meth:`build`; the spec
    records they read are frozen dataclasses with a ``name`` field, so that a scenario
    can be compared, hashed for the settled-state cache and written to the result.
    """

    table: ClassVar[str]
    """The TOML table of the elements (``belts`` for ``[belts.lap]``); a plain name."""
    parent: ClassVar[str | None] = None
    """``None``: the elements are the sub-tables ``[table.NAME]``. A scenario table (``seat``):
    the one element of the type is the sub-table ``[parent.table]``, named ``table``."""

    @classmethod
    def mounted_bodies(cls, spec, seat) -> tuple[MountedBody, ...]:
        """Return the bodies the element of ``spec`` adds to the model (default: none).

        Args:
            spec: what :meth:`read` returned.
            seat: the scenario's :class:`~rearimpact.model.seat.SeatSpec`.
        """
        return ()

    @classmethod
    @abstractmethod
    def read(cls, name: str, table: Table):
        """Return the spec of ``[<table>.<name>]`` (``table`` is that sub-table).

        Raises:
            ScenarioError: naming the file, the key, the value and what is allowed.
        """

    @classmethod
    @abstractmethod
    def build(cls, spec, context: BuildContext) -> ForceElement:
        """Return the element of ``spec`` on the occupant of ``context``, ready to run.

        Raises:
            RearImpactError: naming the scenario file and the element.
        """
