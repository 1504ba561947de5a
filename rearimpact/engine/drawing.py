"""The geometry a saved result carries so that it is drawn without its scenario file.

:func:`drawing_of` takes from the parts of a built
:class:`~rearimpact.engine.simulation.Simulation` what :mod:`rearimpact.io.playback` draws: the
occupant's visual primitives and collision spheres (in their joint frames), the seat
planes as simulated (seatback angle, headrest, floor after any sweep override), and each
force element's drawing entry (:meth:`~rearimpact.forces.base.ForceElement.drawing`: a belt
or spring path, the spheres a plane contact carries; kinds in
:data:`~rearimpact.forces.element_type.DRAWING_KINDS`).
:meth:`Drawing.to_json` is stored in ``Result.metadata["drawing"]``;
:meth:`Drawing.of_result` reads it back. A result saved before results carried it
(rearimpact 0.1.0 without this key) cannot be drawn: re-run its scenario. Version 1 stored
belts and contacts in lists of their own; they are read as the entries they became.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from rearimpact.exceptions import ResultError, ScenarioError
from rearimpact.forces.element_type import DRAWING_KINDS, BodyPoint
from rearimpact.forces.plane_contact import PlaneContact
from rearimpact.model.occupant import ContactSphere, VisualShape
from rearimpact.model.plane import Plane

if TYPE_CHECKING:
    from collections.abc import Mapping, Sequence

    from rearimpact.forces.base import ForceElement
    from rearimpact.model.occupant import Occupant
    from rearimpact.results.result import Result

VERSION = 2


@dataclass(frozen=True)
class Drawing:
    """What is drawn of one run besides the body motion.

    Attributes:
        bodies: number of moving bodies of the occupant (the result's ``body_names``).
        visuals: the occupant's visual primitives.
        spheres: the occupant's collision spheres by name.
        planes: the seat planes by contact name (``seat_pan``, ``seatback``...), in B1 or,
            for a plane in ``plane_bodies``, in its body's joint frame.
        elements: the force elements' drawing entries, in element order.
        plane_bodies: the Pinocchio joint id of the body carrying each plane that moves
            (the seatback and headrest on a recliner); the others are fixed in B1.
    """

    bodies: int
    visuals: tuple[VisualShape, ...]
    spheres: dict[str, ContactSphere]
    planes: dict[str, Plane]
    elements: tuple[dict, ...]
    plane_bodies: dict[str, int] = field(default_factory=dict)

    def to_json(self) -> dict:
        """Return the drawing as JSON-ready lists and numbers (every float exact).

        ``plane_bodies`` is written only when a plane moves, so a rigid seat's drawing is
        that of rearimpact before moving planes.
        """
        moving = {"plane_bodies": dict(self.plane_bodies)} if self.plane_bodies else {}
        return {
            "version": VERSION,
            "bodies": self.bodies,
            "visuals": [
                {
                    "link": v.link,
                    "joint_id": v.joint_id,
                    "kind": v.kind,
                    "size": list(v.size),
                    "rgba": list(v.rgba),
                    "placement": np.asarray(v.placement).tolist(),
                }
                for v in self.visuals
            ],
            "spheres": [
                {
                    "name": s.name,
                    "link": s.link,
                    "joint_id": s.joint_id,
                    "center": np.asarray(s.center).tolist(),
                    "radius": float(s.radius),
                }
                for s in self.spheres.values()
            ],
            "planes": {
                name: {
                    "origin": p.origin.tolist(),
                    "normal": p.normal.tolist(),
                    "u": p.u_axis.tolist(),
                    "half_u": p.half_u,
                    "half_v": p.half_v,
                    "taper": p.taper,
                }
                for name, p in self.planes.items()
            },
            "elements": list(self.elements),
            **moving,
        }

    @classmethod
    def of_result(cls, result: Result, source: str = "the result") -> Drawing:
        """Rebuild the drawing stored by :meth:`to_json` in ``result.metadata``.

        Raises:
            ResultError: naming ``source``: the drawing is missing (a result saved by an
                older rearimpact) or malformed.
        """
        data = result.metadata.get("drawing")
        if data is None:
            raise ResultError(
                f"{source}: the result carries no drawing geometry (saved by "
                "an older rearimpact); re-run its scenario to draw it"
            )
        try:
            if data["version"] == 1:
                data = _version_2(data)
            if data["version"] != VERSION:
                raise ValueError(f"version {data['version']!r}, expected {VERSION} or 1")
            return cls(
                int(data["bodies"]),
                tuple(
                    VisualShape(
                        v["link"],
                        int(v["joint_id"]),
                        np.array(v["placement"]),
                        v["kind"],
                        tuple(v["size"]),
                        tuple(v["rgba"]),
                    )
                    for v in data["visuals"]
                ),
                {
                    s["name"]: ContactSphere(
                        s["name"],
                        s["link"],
                        int(s["joint_id"]),
                        np.array(s["center"]),
                        float(s["radius"]),
                    )
                    for s in data["spheres"]
                },
                {
                    name: Plane(
                        np.array(p["origin"]),
                        np.array(p["normal"]),
                        np.array(p["u"]),
                        p["half_u"],
                        p["half_v"],
                        p["taper"],
                    )
                    for name, p in data["planes"].items()
                },
                tuple(_checked_entry(e) for e in data["elements"]),
                {name: int(body) for name, body in data.get("plane_bodies", {}).items()},
            )
        except (KeyError, TypeError, ValueError, AttributeError, IndexError, ScenarioError) as exc:
            raise ResultError(
                f"{source}: malformed drawing geometry in the metadata "
                f"({type(exc).__name__}: {exc})"
            ) from None


def _version_2(data: dict) -> dict:
    """Return a version-1 drawing (belts and contacts listed apart) as version 2."""
    belts = [
        {
            "kind": "path",
            "group": "belts",
            "name": b["name"],
            "points": b["path"],
            "force_channel": f"{b['name']}_force_N",
        }
        for b in data["belts"]
    ]
    contacts = [{"kind": "plane_contact", **c} for c in data["contacts"]]
    rest = {k: v for k, v in data.items() if k not in ("belts", "contacts")}
    return {**rest, "version": 2, "elements": [*contacts, *belts]}


def _checked_entry(entry: dict) -> dict:
    """Return a drawing entry whose keys are those of its kind, its points valid.

    Raises:
        ValueError: an unknown kind or other keys; ScenarioError: a bad point.
    """
    keys = DRAWING_KINDS.get(entry["kind"])
    if keys is None or set(entry) != keys:
        raise ValueError(
            f"drawing entry {sorted(entry)} of kind {entry['kind']!r}; allowed "
            f"kinds and keys: { ({k: sorted(v) for k, v in DRAWING_KINDS.items()}) }"
        )
    for point in entry.get("points", ()):
        BodyPoint(np.array(point["position"]), point["body"])
    return entry


def drawing_of(
    occupant: Occupant, planes: Mapping[str, Plane], elements: Sequence[ForceElement]
) -> Drawing:
    """Return the drawing of a built simulation's occupant, seat planes and force elements."""
    return Drawing(
        occupant.model.njoints - 1,
        occupant.visuals,
        {s.name: s for s in occupant.spheres},
        dict(planes),
        tuple(entry for entry in (e.drawing() for e in elements) if entry is not None),
        {
            e.name: e.plane_body
            for e in elements
            if isinstance(e, PlaneContact) and e.plane_body is not None
        },
    )
