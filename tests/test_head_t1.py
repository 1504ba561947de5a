"""Head-to-T1 channels (rearimpact/analysis/head_t1.py) on hand-posed configurations.

Two samples of the Stemper rig's occupant (chest held): the initial posture, then the
lower and the upper neck each extended 5°. By hand (x forward, z up, the neck
link 0.09957 m from T1 to the condyles, the head mass centre (0.01, 0, 0.04327) m in the
head frame; R_y(φ)·(x, z) = (x cos φ + z sin φ, ...)):

- head relative to T1: R_y(-5°)·R_y(-5°) = R_y(-10°), 10° of extension: +10;
- head mass centre ahead of T1: −0.09957 sin 5° + 0.01 cos 10° − 0.04327 sin 10° against
  0.01 at the start: −16.34 mm (rearward, negative).

The accelerations: a sled acceleration of 10 m/s² with the occupant at rest relative to
the sled reads, in a T1 frame pitched 25° forward, (10 cos 25°, 0, 10 sin 25°).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from rearimpact.analysis.head_t1 import head_t1_channels
from rearimpact.engine.simulation import Simulation, build
from rearimpact.model.rig import RigSpec, sled_links
from rearimpact.model.seat import set_rotation
from rearimpact.results.result import Result
from rearimpact.validation.experiment import load_experiment

STEMPER = (
    Path(__file__).resolve().parents[1] / "rearimpact" / "data" / "validation" / "stemper2004_1.8"
)


def _posed_result(sim: Simulation, qs: list[np.ndarray], sled_accel: float) -> Result:
    """A result whose samples are the configurations ``qs``, at rest relative to the sled."""
    model, data = sim.occupant.model, sim.occupant.model.createData()
    nb = model.njoints - 1
    rotation, position, com = [], [], []
    for q in qs:
        pin.forwardKinematics(model, data, q)
        rotation.append([data.oMi[j].rotation.copy() for j in range(1, nb + 1)])
        position.append([data.oMi[j].translation.copy() for j in range(1, nb + 1)])
        com.append([data.oMi[j].act(model.inertias[j].lever) for j in range(1, nb + 1)])
    n, zeros = len(qs), np.zeros((len(qs), nb, 3))
    sled = np.zeros((n, 3))
    sled[:, 2] = sled_accel
    return Result(
        time=np.arange(n) * 1e-3,
        q=np.array(qs),
        v=np.zeros((n, model.nv)),
        a=np.zeros((n, model.nv)),
        body_names=np.array([sim.link_of_joint[j] for j in range(1, nb + 1)]),
        joint_names=np.array(list(model.names)[1:]),
        joint_position=np.array(position),
        joint_velocity=zeros,
        joint_acceleration=zeros,
        com_position=np.array(com),
        com_velocity=zeros,
        com_acceleration=zeros,
        body_rotation=np.array(rotation),
        sled=sled,
        metadata={"roles": sim.occupant.roles.to_json(), "sled_links": sled_links(sim.occupant)},
    )


def test_extension_and_retraction_signs_on_a_posed_neck():
    sim = build(load_experiment(STEMPER).scenario)
    q0 = sim.q_initial
    q1 = q0.copy()
    set_rotation(sim.occupant.model, q1, "lower_neck", np.radians([0.0, -5.0, 0.0]))
    set_rotation(sim.occupant.model, q1, "upper_neck", np.radians([0.0, -5.0, 0.0]))
    channels = head_t1_channels(_posed_result(sim, [q0, q1], 0.0))
    assert channels["head_t1_extension_deg"] == pytest.approx([0.0, 10.0], abs=1e-9)
    s5, c10, s10 = np.sin(np.radians(5)), np.cos(np.radians(10)), np.sin(np.radians(10))
    expected = 1e3 * (-0.09957 * s5 + 0.01 * c10 - 0.04327 * s10 - 0.01)
    assert expected == pytest.approx(-16.34, abs=0.01)
    assert channels["head_t1_retraction_mm"] == pytest.approx([0.0, expected], abs=1e-6)


def test_accelerations_in_a_pitched_t1_frame():
    sim = build(load_experiment(STEMPER).scenario.replace(rig=RigSpec("chest", 25.0)))
    channels = head_t1_channels(_posed_result(sim, [sim.q_initial, sim.q_initial], 10.0))
    c, s = 10 * np.cos(np.radians(25)), 10 * np.sin(np.radians(25))
    for name in ("t1", "head_cg"):
        assert channels[f"{name}_ax_t1_m_s2"] == pytest.approx([c, c], abs=1e-9)
        assert channels[f"{name}_ay_t1_m_s2"] == pytest.approx([0, 0], abs=1e-9)
        assert channels[f"{name}_az_t1_m_s2"] == pytest.approx([s, s], abs=1e-9)
    assert channels["head_t1_extension_deg"] == pytest.approx([0, 0], abs=1e-9)
