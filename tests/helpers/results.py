"""A synthetic Result whose every motion and load has a closed form (half-sine bumps).

Two bodies (neck carried by ``lower_neck``, head by ``upper_neck``), axes parallel to the
vehicle, the sled at rest; the criteria of it follow by hand (``tests/test_injury.py``).
"""

from __future__ import annotations

import math

import numpy as np

from rearimpact.analysis.injury import criteria_channels
from rearimpact.results.result import Result

G = 9.80665
A_T1, T_T1 = 100.0, 0.100  # T1 forward acceleration bump [m/s^2], [s], from t = 0
A_HEAD, S_HEAD, T_HEAD = 40.0, 0.0, 0.100  # head bump [m/s^2], start [s], length [s]
F0, M0, S_LOAD, T_LOAD = 300.0, 20.0, 0.040, 0.050  # neck loads [N], [N·m], [s], [s]


def bump(t: np.ndarray, amplitude: float, start: float, length: float):
    """Half-sine acceleration from ``start`` and its exact velocity and position."""
    u = np.clip(t - start, 0.0, length)
    w = math.pi / length
    a = np.where((t >= start) & (t <= start + length), amplitude * np.sin(w * u), 0.0)
    v = amplitude / w * (1.0 - np.cos(w * u))
    x = amplitude / w * (u - np.sin(w * u) / w) + (2 * amplitude / w) * np.clip(
        t - start - length, 0.0, None
    )
    return a, v, x


def with_sample(result: Result, name: str, index: int, value: float) -> Result:
    """Return a copy of ``result`` whose channel ``name`` holds ``value`` at ``index``."""
    changed = result.channels[name].copy()
    changed[index] = value
    fields = {k: getattr(result, k) for k in result.__dataclass_fields__}
    return Result(**{**fields, "channels": {**result.channels, name: changed}})


def synthetic(
    dt: float = 1e-4,
    duration: float = 0.2,
    headrest: bool = True,
    constant_head_g: float | None = None,
) -> Result:
    t = np.arange(round(duration / dt) + 1) * dt
    n = t.size
    a1, v1, x1 = bump(t, A_T1, 0.0, T_T1)
    ah, vh, xh = bump(t, A_HEAD, S_HEAD, T_HEAD)
    if constant_head_g is not None:
        ah, vh, xh = (
            np.full(n, constant_head_g * G),
            constant_head_g * G * t,
            0.5 * (constant_head_g * G) * t**2,
        )
    zeros = np.zeros(n)
    pos = np.zeros((n, 2, 3))
    vel = np.zeros((n, 2, 3))
    acc = np.zeros((n, 2, 3))
    pos[:, 0, 0], vel[:, 0, 0], acc[:, 0, 0] = x1, v1, a1
    pos[:, 1, 0], vel[:, 1, 0], acc[:, 1, 0] = xh, vh, ah
    load, _, _ = bump(t, 1.0, S_LOAD, T_LOAD)
    channels = {
        "upper_neck_fx_N": F0 * load,
        "upper_neck_fz_N": 0.5 * F0 * load,
        "upper_neck_my_Nm": -M0 * load,
        "head_chest_rotation_deg": bump(t, 10.0, 0.02, 0.1)[0],
    }
    for section in ("lower_neck", "lumbar"):
        for comp in ("fx_N", "fz_N", "my_Nm"):
            channels[f"{section}_{comp}"] = 2.0 * load
    if headrest:
        channels["headrest_force_N"] = np.clip(100.0 * (1 - np.abs(t - 0.07) / 0.02), 0, None)
    result = Result(
        time=t,
        q=np.zeros((n, 1)),
        v=np.zeros((n, 1)),
        a=np.zeros((n, 1)),
        body_names=np.array(["neck", "head"]),
        joint_names=np.array(["lower_neck", "upper_neck"]),
        joint_position=pos,
        joint_velocity=vel,
        joint_acceleration=acc,
        com_position=pos,
        com_velocity=vel,
        com_acceleration=acc,
        body_rotation=np.broadcast_to(np.eye(3), (n, 2, 3, 3)).copy(),
        sled=np.column_stack([zeros, zeros, zeros]),
        channels=channels,
        metadata={"name": "synthetic"},
    )
    return result.with_channels(criteria_channels(result))
