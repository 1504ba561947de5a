"""The channels a simulation will record, with their units, frames and meanings, before a run.

:func:`channel_catalogue` lists, in the order of :attr:`Result.channels
<rearimpact.results.result.Result.channels>`:

1. each force element's channels, described by its type's
   :attr:`~rearimpact.forces.base.ForceElement.channel_patterns` (a type that describes
   none gets a line saying so, not a guess);
2. the recorder's own channels (:func:`~rearimpact.engine.recording.recorded_channel_names`):
   each element's dissipated energy and the section loads;
3. the derived channels (:func:`~rearimpact.analysis.derived.derived_channels`), whose
   names depend on the links the occupant has: they are learnt by deriving them from a
   placeholder record of the occupant's bodies at rest, so the list cannot drift from
   what a run computes.

Frames: B1 the vehicle frame (x forward, y left, z up), R the inertial frame, SAE J211
axes x forward, y right, z down (:mod:`rearimpact.engine.section_forces`), "-" a
scalar (a magnitude, an energy, a ratio).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rearimpact.analysis.derived import derived_channels
from rearimpact.engine.drawing import drawing_of
from rearimpact.engine.recording import recorded_channel_names
from rearimpact.engine.simulation import Simulation
from rearimpact.forces.base import ChannelPattern, ForceElement
from rearimpact.model.rig import sled_links
from rearimpact.results.result import Result

__all__ = ["ChannelInfo", "channel_catalogue"]

_J211 = "SAE J211 section axes"
RECORDER_PATTERNS = (
    ChannelPattern(
        "(?P<element>.+)_dissipated_(?P<term>[a-z]+)_J",
        "J",
        "-",
        "energy force element {element} booked as dissipated by its {term} "
        "since t = 0, from its law's own terms",
    ),
    ChannelPattern(
        "(?P<element>.+)_active_(?P<term>[a-z]+)_J",
        "J",
        "-",
        "work force element {element} did on the occupant from its own source "
        "({term}) since t = 0, booked from its own state (active work)",
    ),
    ChannelPattern(
        "(?P<element>.+)_dissipated_J",
        "J",
        "-",
        "energy dissipated by force element {element} since t = 0",
    ),
    ChannelPattern(
        "(?P<element>.+)_energy_defect_J",
        "J",
        "-",
        "work of force element {element} on the bodies that its stored energy, "
        "booked dissipated energy and booked active work do not account for, "
        "since t = 0",
    ),
    ChannelPattern(
        "(?P<joint>.+)_f(?P<axis>[xyz])_N",
        "N",
        _J211,
        "{joint} section force along {axis}: what a load cell there reads",
    ),
    ChannelPattern(
        "(?P<joint>.+)_m(?P<axis>[xyz])_Nm",
        "N·m",
        _J211,
        "{joint} section moment about {axis}: what a load cell there reads",
    ),
)
"""How the recorder's own channels are described."""
DERIVED_PATTERNS = (
    ChannelPattern(
        "head_chest_rotation_deg",
        "deg",
        "B1 x-z plane",
        "sagittal rotation of the head relative to the chest since t = 0, "
        "positive when the head extends",
    ),
    ChannelPattern(
        "(?P<link>.+)_rotation_deg",
        "deg",
        "B1 x-z plane",
        "sagittal rotation of the {link} since t = 0, positive rearward (extension)",
    ),
    ChannelPattern(
        "(?P<link>.+)_accel_g",
        "g",
        "R",
        "magnitude of the {link} mass-centre acceleration (gravity not subtracted)",
    ),
    ChannelPattern(
        "(?P<link>.+)_accel_x_b1_g",
        "g",
        "B1",
        "forward acceleration of the {link} mass centre relative to the vehicle",
    ),
    ChannelPattern(
        "(?P<link>.+)_(?P<axis>[xz])_b1_m", "m", "B1", "{axis} coordinate of the {link} mass centre"
    ),
    ChannelPattern(
        "head_cg_a(?P<axis>[xyz])_m_s2",
        "m/s²",
        "head SAE J211 axes",
        "inertial acceleration of the head mass centre along {axis}, gravity not "
        "included (a zeroed accelerometer)",
    ),
    ChannelPattern(
        "head_cg_ax_vehicle_m_s2",
        "m/s²",
        "R, vehicle x axis",
        "inertial forward acceleration of the head mass centre",
    ),
    ChannelPattern(
        "head_cg_vx_vehicle_m_s",
        "m/s",
        "R, vehicle x axis",
        "inertial forward velocity of the head mass centre",
    ),
    ChannelPattern(
        "t1_ax_vehicle_m_s2",
        "m/s²",
        "R, vehicle x axis",
        "inertial forward acceleration of T1 (the lower_neck joint centre)",
    ),
    ChannelPattern(
        "t1_vx_vehicle_m_s",
        "m/s",
        "R, vehicle x axis",
        "inertial forward velocity of T1 (the lower_neck joint centre)",
    ),
    ChannelPattern(
        "head_t1_extension_deg",
        "deg",
        "T1 frame, about its lateral axis",
        "rotation of the head relative to T1 (the chest frame) since t = 0, extension positive",
    ),
    ChannelPattern(
        "head_t1_retraction_mm",
        "mm",
        "B1 x",
        "horizontal displacement of the head mass centre relative to T1 (the "
        "lower_neck joint centre on the chest) since t = 0, rearward negative",
    ),
    ChannelPattern(
        "t1_a(?P<axis>[xyz])_t1_m_s2",
        "m/s²",
        "T1 frame (chest axes)",
        "inertial acceleration of T1 (the lower_neck joint centre) along the T1 "
        "frame's {axis} axis, gravity not included",
    ),
    ChannelPattern(
        "head_cg_a(?P<axis>[xyz])_t1_m_s2",
        "m/s²",
        "T1 frame (chest axes)",
        "inertial acceleration of the head mass centre along the T1 frame's "
        "{axis} axis, gravity not included",
    ),
    ChannelPattern(
        "pelvis_ramp_mm",
        "mm",
        "B1, up the seatback",
        "travel of the pelvis mass centre up the seatback since t = 0",
    ),
    ChannelPattern(
        "head_headrest_distance_m",
        "m",
        "B1, horizontal",
        "head mass centre to head-restraint face at head mass-centre height, "
        "positive in front of it",
    ),
)
"""How the derived channels are described."""


@dataclass(frozen=True)
class ChannelInfo:
    """What one channel holds.

    Attributes:
        name: the key in :attr:`Result.channels <rearimpact.results.result.Result.channels>`.
        unit: its unit (``"1"`` for a ratio, ``""`` if its element does not say).
        frame: the frame or axes it is expressed in, ``"-"`` for a scalar.
        description: one line.
    """

    name: str
    unit: str
    frame: str
    description: str


def channel_catalogue(sim: Simulation) -> tuple[ChannelInfo, ...]:
    """Return every channel a run of ``sim`` records, in the result's channel order."""
    dynamics = sim.dynamics(sim.scenario.pulse)
    elements = [_element_channel(e, name) for e in dynamics.elements for name in e.channel_names]
    own = recorded_channel_names(dynamics, sim.occupant.roles)[len(elements) :]
    derived = derived_channels(_placeholder(sim), sim.scenario.seat)
    return (
        *elements,
        *(_known_channel(name, RECORDER_PATTERNS) for name in own),
        *(_known_channel(name, DERIVED_PATTERNS) for name in derived),
    )


def _described(
    name: str, patterns: tuple[ChannelPattern, ...], element: str = ""
) -> ChannelInfo | None:
    """Return channel ``name`` as the first of ``patterns`` it matches describes it."""
    for pattern in patterns:
        described = pattern.describe(name, element)
        if described is not None:
            return ChannelInfo(name, *described)
    return None


def _element_channel(element: ForceElement, name: str) -> ChannelInfo:
    return _described(name, element.channel_patterns, element.name) or ChannelInfo(
        name,
        "",
        "",
        f"a channel of force element {element.name} "
        f"({type(element).__name__} declares no description of it)",
    )


def _known_channel(name: str, patterns: tuple[ChannelPattern, ...]) -> ChannelInfo:
    info = _described(name, patterns)
    if info is None:
        raise LookupError(f"channel {name} matches no pattern of the catalogue")
    return info


def _placeholder(sim: Simulation) -> Result:
    """Return a two-sample record of the occupant's bodies at rest, all frames aligned."""
    model = sim.occupant.model
    nb = model.njoints - 1
    points = np.zeros((2, nb, 3))
    return Result(
        time=np.array([0.0, 1.0]),
        q=np.zeros((2, model.nq)),
        v=np.zeros((2, model.nv)),
        a=np.zeros((2, model.nv)),
        body_names=np.array([sim.link_of_joint[b + 1] for b in range(nb)]),
        joint_names=np.array(list(model.names)[1:]),
        joint_position=points,
        joint_velocity=points,
        joint_acceleration=points,
        com_position=points,
        com_velocity=points,
        com_acceleration=points,
        body_rotation=np.broadcast_to(np.eye(3), (2, nb, 3, 3)),
        sled=np.zeros((2, 3)),
        metadata={
            "roles": sim.occupant.roles.to_json(),
            "sled_links": sled_links(sim.occupant),
            "drawing": drawing_of(sim.occupant, sim.planes, sim.elements).to_json(),
        },
    )
