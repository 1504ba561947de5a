"""The geometry a saved result carries so that it is drawn without its scenario file.

:func:`drawing_of` takes from the parts of a built
:class:`~rearimpact.engine.simulation.Simulation` what :mod:`rearimpact.apps.playback` draws: the
occupant's visual primitives and collision spheres (in their joint frames), the seat
planes as simulated (seatback angle, headrest, floor after any sweep override), the belt
paths and which spheres each plane contact carries.
:meth:`Drawing.to_json` is stored in ``Result.metadata["drawing"]``;
:meth:`Drawing.of_result` reads it back. A result saved before results carried it
(rearimpact 0.1.0 without this key) cannot be drawn: re-run its scenario.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from rearimpact.exceptions import ResultError, ScenarioError
from rearimpact.forces.belt import Belt, BeltPoint
from rearimpact.forces.plane_contact import Plane, PlaneContact
from rearimpact.model.occupant import ContactSphere, VisualShape

if TYPE_CHECKING:
    from collections.abc import Mapping, Sequence

    from rearimpact.forces.base import ForceElement
    from rearimpact.model.occupant import Occupant
    from rearimpact.results.result import Result

VERSION = 1


@dataclass(frozen=True)
class Drawing:
    """What is drawn of one run besides the body motion.

    Attributes:
        bodies: number of moving bodies of the occupant (the result's ``body_names``).
        visuals: the occupant's visual primitives.
        spheres: the occupant's collision spheres by name.
        planes: the seat planes by contact name (``seat_pan``, ``seatback``...).
        belts: each belt's name and path points.
        contacts: each plane contact's name (that of its plane) and sphere names.
    """

    bodies: int
    visuals: tuple[VisualShape, ...]
    spheres: dict[str, ContactSphere]
    planes: dict[str, Plane]
    belts: tuple[tuple[str, tuple[BeltPoint, ...]], ...]
    contacts: tuple[tuple[str, tuple[str, ...]], ...]

    def to_json(self) -> dict:
        """Return the drawing as JSON-ready lists and numbers (every float exact)."""
        return {
            "version": VERSION,
            "bodies": self.bodies,
            "visuals": [{"link": v.link, "joint_id": v.joint_id, "kind": v.kind,
                         "size": list(v.size), "rgba": list(v.rgba),
                         "placement": np.asarray(v.placement).tolist()} for v in self.visuals],
            "spheres": [{"name": s.name, "link": s.link, "joint_id": s.joint_id,
                         "center": np.asarray(s.center).tolist(), "radius": float(s.radius)}
                        for s in self.spheres.values()],
            "planes": {name: {"origin": p.origin.tolist(), "normal": p.normal.tolist(),
                              "u": p.u.tolist(), "half_u": p.half_u, "half_v": p.half_v,
                              "taper": p.taper} for name, p in self.planes.items()},
            "belts": [{"name": name, "path": [{"position": p.position.tolist(),
                                               "body": p.body} for p in path]}
                      for name, path in self.belts],
            "contacts": [{"name": name, "spheres": list(spheres)}
                         for name, spheres in self.contacts],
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
            raise ResultError(f"{source}: the result carries no drawing geometry (saved by "
                              "an older rearimpact); re-run its scenario to draw it")
        try:
            if data["version"] != VERSION:
                raise ValueError(f"version {data['version']!r}, expected {VERSION}")
            return cls(
                int(data["bodies"]),
                tuple(VisualShape(v["link"], int(v["joint_id"]), np.array(v["placement"]),
                                  v["kind"], tuple(v["size"]), tuple(v["rgba"]))
                      for v in data["visuals"]),
                {s["name"]: ContactSphere(s["name"], s["link"], int(s["joint_id"]),
                                          np.array(s["center"]), float(s["radius"]))
                 for s in data["spheres"]},
                {name: Plane(np.array(p["origin"]), np.array(p["normal"]), np.array(p["u"]),
                             p["half_u"], p["half_v"], p["taper"])
                 for name, p in data["planes"].items()},
                tuple((b["name"], tuple(BeltPoint(np.array(p["position"]), p["body"])
                                        for p in b["path"])) for b in data["belts"]),
                tuple((c["name"], tuple(c["spheres"])) for c in data["contacts"]),
            )
        except (KeyError, TypeError, ValueError, AttributeError, IndexError,
                ScenarioError) as exc:
            raise ResultError(f"{source}: malformed drawing geometry in the metadata "
                              f"({type(exc).__name__}: {exc})") from None


def drawing_of(occupant: Occupant, planes: Mapping[str, Plane],
               elements: Sequence[ForceElement]) -> Drawing:
    """Return the drawing of a built simulation's occupant, seat planes and force elements."""
    return Drawing(
        occupant.model.njoints - 1,
        occupant.visuals,
        {s.name: s for s in occupant.spheres},
        dict(planes),
        tuple((e.name, tuple(e.path)) for e in elements if isinstance(e, Belt)),
        tuple((e.name, tuple(e.sphere_names)) for e in elements
              if isinstance(e, PlaneContact)),
    )
