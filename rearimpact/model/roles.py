"""Occupant roles: the links and joints that posing, contacts, channels and criteria name.

A *role* is what a part of the occupant is (its pelvis, its lower neck joint), whatever the
URDF calls it. The code names roles only; an :class:`Occupant`'s :class:`Roles` map each
role to the file's link or joint. A URDF declares the mapping once, in a ``<roles>``
element of its ``<robot>`` (``urdf/README.md``)::

    <roles>
      <role name="pelvis" link="my_pelvis"/>
      <role name="lumbar" joint="my_l3_l4"/>
    </roles>

A role the file does not map keeps its default, the link or joint of the same name (the
shipped occupants need no ``<roles>``). :func:`build <rearimpact.engine.simulation.build>`
requires every role (:meth:`Roles.check`); channels and criteria are named after roles,
so they keep their names whatever the links are called.

Link roles (:data:`LINK_ROLES`) and who uses them: ``pelvis`` (the root; seat pan and
seatback contacts, pelvis channels, ``pelvis_ramp_mm``), ``mid_torso`` and ``chest``
(seatback contact; ``chest`` channels and head-to-chest rotation), ``neck``
(``neck_rotation_deg``), ``head`` (headrest contact, head channels, HIC, NIC, rebound,
playback path), ``upper_arm_left``/``_right`` (laid on the seatback at posing),
``thigh_*`` (seat pan contact), ``shank_*`` and ``foot_*`` (floor contact, stature).

Joint roles (:data:`JOINT_ROLES`) are the keys of a joints TOML
(:data:`~rearimpact.model.joint_laws.JOINT_AXES`): each law acts on its role's
joint. Posing flexes ``hip_*``, ``knee_*``, ``elbow_*``, ``lower_neck`` and
``upper_neck`` and swings ``shoulder_*``; ``lower_neck`` is T1 for NIC; ``upper_neck``,
``lower_neck`` and ``lumbar`` are the load-cell sections.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

from rearimpact.exceptions import ModelError, ResultError
from rearimpact.model.joint_laws import JOINT_AXES

LINK_ROLES = (
    "pelvis",
    "mid_torso",
    "chest",
    "neck",
    "head",
    "upper_arm_left",
    "upper_arm_right",
    "thigh_left",
    "thigh_right",
    "shank_left",
    "shank_right",
    "foot_left",
    "foot_right",
)
"""The link roles, in the order :meth:`Roles.check` checks them."""
JOINT_ROLES = tuple(JOINT_AXES)
"""The joint roles: the joints a joints TOML gives laws for."""
KINDS = {"link": LINK_ROLES, "joint": JOINT_ROLES}
"""Role names by the kind of URDF element they name."""


@dataclass(frozen=True)
class Roles:
    """Which link or joint plays each role (see the module docstring).

    Attributes:
        links: link name by link role, for every role of :data:`LINK_ROLES`.
        joints: joint name by joint role, for every role of :data:`JOINT_ROLES`.
    """

    links: Mapping[str, str]
    joints: Mapping[str, str]

    def __post_init__(self) -> None:
        for kind, given in (("link", self.links), ("joint", self.joints)):
            if set(given) != set(KINDS[kind]):
                raise ModelError(
                    f"{kind} roles {sorted(given)}; expected exactly {', '.join(KINDS[kind])}"
                )
        object.__setattr__(self, "links", dict(self.links))
        object.__setattr__(self, "joints", dict(self.joints))

    @classmethod
    def mapped(cls, declared: Mapping[str, str] | None = None) -> Roles:
        """Return the default roles with ``declared`` (name by role) put in their place."""
        declared = declared or {}
        return cls(
            {r: declared.get(r, r) for r in LINK_ROLES},
            {r: declared.get(r, r) for r in JOINT_ROLES},
        )

    def link(self, name: str) -> str:
        """Return the link a scenario means by ``name``: a link role's link, else ``name``."""
        return self.links.get(name, name)

    def joint(self, name: str) -> str:
        """Return the joint meant by ``name``: a joint role's joint, else ``name``."""
        return self.joints.get(name, name)

    def check(self, path: Path, links: Iterable[str], joints: Iterable[str]) -> None:
        """Refuse an occupant that lacks a role's link or joint, naming the first one.

        Args:
            path: the URDF, named in the message.
            links: the file's link names.
            joints: the file's joint names (moving and fixed).

        Raises:
            ModelError: naming the file, the role, the name expected and those available.
        """
        for kind, mapping, names in (
            ("link", self.links, sorted(links)),
            ("joint", self.joints, sorted(joints)),
        ):
            for role, name in mapping.items():
                if name not in names:
                    how = (
                        "as <roles> maps it"
                        if name != role
                        else "its default; map another in <roles>"
                    )
                    raise ModelError(
                        f"{path}: {kind} role '{role}' needs a {kind} named '{name}' ({how}); "
                        f"the file has {kind}s {names}"
                    )

    def to_json(self) -> dict:
        """Return the mapping as JSON-ready data (a result keeps it in its metadata)."""
        return {"links": dict(self.links), "joints": dict(self.joints)}

    @classmethod
    def from_metadata(cls, metadata: Mapping) -> Roles:
        """Return the roles a result recorded (the defaults for results written before).

        Raises:
            ResultError: the recorded roles are not a mapping of every role to a name.
        """
        data = metadata.get("roles")
        if data is None:
            return cls.mapped()
        try:
            links, joints = dict(data["links"]), dict(data["joints"])
            if not all(isinstance(v, str) for v in (*links.values(), *joints.values())):
                raise TypeError("names must be text")
            return cls(links, joints)
        except (KeyError, TypeError, ValueError, ModelError) as exc:
            raise ResultError(
                f"the result's metadata 'roles' is unusable ({exc}); allowed: "
                "{'links': {role: link}, 'joints': {role: joint}}"
            ) from None


DEFAULT_ROLES = Roles.mapped()
"""Every role played by the link or joint of its own name (the shipped occupants)."""


def declared_roles(
    path: Path, entries: Iterable[tuple[str, str, str]], links: Iterable[str], joints: Iterable[str]
) -> Roles:
    """Return the roles of a file from its ``<roles>`` entries, each checked.

    Args:
        path: the URDF, named in messages.
        entries: ``(role, kind, name)`` per ``<role>``, ``kind`` ``"link"`` or ``"joint"``.
        links: the file's link names.
        joints: the file's joint names.

    Raises:
        ModelError: an unknown role, a role given twice or as the wrong kind, or a name
            the file does not have.
    """
    available = {"link": sorted(links), "joint": sorted(joints)}
    declared: dict[str, str] = {}
    for role, kind, name in entries:
        where = f'{path}: <roles> <role name="{role}" {kind}="{name}">'
        if role not in KINDS[kind]:
            other = next(k for k in KINDS if k != kind)
            hint = (
                f"'{role}' is a {other} role; write {other}=\"...\""
                if role in KINDS[other]
                else f"allowed {kind} roles: {', '.join(KINDS[kind])}"
            )
            raise ModelError(f"{where}: unknown {kind} role; {hint}")
        if role in declared:
            raise ModelError(f"{where}: role '{role}' is mapped twice; map each role once")
        if name not in available[kind]:
            raise ModelError(
                f"{where}: the file has no {kind} '{name}'; its {kind}s: {available[kind]}"
            )
        declared[role] = name
    return Roles.mapped(declared)
