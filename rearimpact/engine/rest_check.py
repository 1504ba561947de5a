"""Whether settling ended settled: the fastest body's speed at the start of the event.

Settling (:func:`rearimpact.engine.simulation.simulate`, step 1) lets the occupant come to
rest under gravity with the pulse off. It keeps the small residual velocities (the
hysteretic contacts hold the weight on a slowly creeping branch), so a settled start is
not exactly still; a start where a body is still falling or being pushed is not settled,
and the event's channels (rotations relative to t = 0 among them) then carry a motion that
is not the impact's. :func:`rest_speed` measures the largest speed of a body's mass
centre relative to the vehicle at the end of settling, :func:`check_rest` sorts it:

- up to :data:`SETTLED_SPEED`: settled (the shipped scenarios end settling at a few mm/s,
  docs/reliability.md);
- up to :data:`MOVING_LIMIT`: the run goes on, and its summary says it did not start
  settled;
- beyond: refused, naming ``[simulation] settle_time``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from rearimpact.exceptions import SimulationError

SETTLED_SPEED = 0.03
"""Largest mass-centre speed of any body at the end of settling that counts as at rest
[m/s]: about ten times what the shipped scenarios end settling at."""
MOVING_LIMIT = 0.5
"""Largest mass-centre speed at the end of settling a run may start from [m/s]: a body
faster than one that has fallen freely for 50 ms (9.81 m/s^2 x 0.05 s = 0.49 m/s) is
plainly not held by the seat."""


@dataclass(frozen=True)
class Rest:
    """The fastest body at the end of settling.

    Attributes:
        speed: its mass-centre speed relative to the vehicle [m/s].
        body: its joint's name.
        settle_time: the settling time it followed [s] (0: settling was off).
    """

    speed: float
    body: str
    settle_time: float

    @property
    def settled(self) -> bool:
        """True when the start counts as at rest (:data:`SETTLED_SPEED`)."""
        return self.settle_time > 0 and self.speed <= SETTLED_SPEED

    def summary_line(self) -> str:
        """One line for the run summary."""
        if self.settle_time <= 0:
            return (
                "settling: off ([simulation] settle_time = 0): the event starts from the "
                "posed configuration at rest, not from a settled one"
            )
        text = (
            f"settling: {self.settle_time:g} s; at t = 0 the fastest body ({self.body}) "
            f"moves at {self.speed * 1e3:.3g} mm/s"
        )
        if self.settled:
            return text + f" (settled: at most {SETTLED_SPEED * 1e3:g} mm/s)"
        return (
            f"warning: not settled: {text}, above the {SETTLED_SPEED * 1e3:g} mm/s of a "
            "settled start; the channels carry that motion as well as the impact's"
        )

    def to_json(self) -> dict:
        """The metadata entry of a result (``settled`` is there for readers of the file)."""
        return {
            "speed_m_s": self.speed,
            "body": self.body,
            "settle_time_s": self.settle_time,
            "settled": self.settled,
        }

    @classmethod
    def from_json(cls, entry: dict) -> Rest:
        """Read back :meth:`to_json`."""
        return cls(float(entry["speed_m_s"]), str(entry["body"]), float(entry["settle_time_s"]))


def rest_speed(model: pin.Model, q: np.ndarray, v: np.ndarray) -> tuple[float, str]:
    """Return the largest mass-centre speed of a body [m/s] and its joint's name.

    The speed is that of each body's mass centre in the model's world frame (the vehicle
    frame B1 while settling, the pulse being off), from Pinocchio's forward kinematics.
    """
    data = model.createData()
    pin.forwardKinematics(model, data, q, v)
    speeds = []
    for joint in range(1, model.njoints):
        motion = data.v[joint]
        local = motion.linear + np.cross(motion.angular, model.inertias[joint].lever)
        speeds.append(float(np.linalg.norm(data.oMi[joint].rotation @ local)))
    fastest = int(np.argmax(speeds))
    return speeds[fastest], model.names[fastest + 1]


def check_rest(
    model: pin.Model, q: np.ndarray, v: np.ndarray, settle_time: float, where: str
) -> Rest:
    """Measure the start of the event and refuse one that is plainly not at rest.

    Args:
        model: the occupant model.
        q: configuration at the end of settling.
        v: generalised velocity there.
        settle_time: the settling time [s].
        where: the scenario, for the message.

    Raises:
        SimulationError: a body moves faster than :data:`MOVING_LIMIT`; the message
            names ``[simulation] settle_time`` and what the occupant can start from.
    """
    speed, body = rest_speed(model, q, v)
    rest = Rest(speed, body, settle_time)
    if settle_time > 0 and not speed <= MOVING_LIMIT:
        raise SimulationError(
            f"{where}: [simulation] settle_time = {settle_time:g}: the occupant is not "
            f"settled at its end ({body} moves at {speed:.3g} m/s; allowed at most "
            f"{MOVING_LIMIT:g} m/s); allowed: a seat and posture the occupant can rest in "
            "(headrest not pressing the head, seatback holding the torso)"
        )
    return rest
