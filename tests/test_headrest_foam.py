"""The head restraint: foam of finite thickness on a frame (``ContactLaw.thickness``,
``frame_stiffness``), and the FMVSS 202a S4.2.5 energy-absorption test it is sized by.

Hand values: K0 = 48 570 N/m, a 50 mm foam on a 70 kN/m frame. The headform test
(49 CFR 571.202a S4.2.5): a 6.8 kg, 165 mm headform at 24.1 km/h must not exceed 80 g for
more than 3 ms; it is integrated here as a point mass on one sphere of the law, RK4 at
2 µs (the contact period is ~20 ms, so the step error is far below the 1 g margins).
"""

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from helpers.contacts import FLOOR, contact
from helpers.kinematics import kin_for

from rearimpact.config.scenario import HEADREST, read_scenario_data, scenario_from_data
from rearimpact.exceptions import ScenarioError
from rearimpact.forces.contact_law import ContactLaw

ROOT = Path(__file__).resolve().parents[1]
FOAM = dataclasses.replace(HEADREST, c=0.0, mu=0.0)
G = 9.80665


def test_frame_adds_its_stiffness_beyond_the_foam_thickness():
    element = contact(law=FOAM)
    # 30 mm: foam alone, loading K0·Y; 60 mm: K0·Y + 70 000·(Y - 0.05)
    for depth, expected in ((0.03, 48_570 * 0.03), (0.06, 48_570 * 0.06 + 70_000 * 0.01)):
        out = element.evaluate(kin_for([0, 0, 0.1 - depth], linear=[0, 0, -0.1]), np.zeros(1))
        assert out.forces[:, 2].sum() == pytest.approx(expected, rel=1e-12)


def test_frame_energy_is_stored_and_its_force_is_its_gradient():
    # on unloading at Smax = 0.07 (E = 0.56, K1 = 0): V = H·K0·Y²/2 + K2·(Y - S)⁴/4
    # + k_f·(Y - t)²/2, and Fn = dV/dY (central difference, quartic: ~1e-9 relative)
    element = contact(law=FOAM)
    memory, y = np.array([0.07]), 0.06
    k2 = 0.56 * 48_570 * 0.07 / 0.05**3
    stored = element.stored_energy(kin_for([0, 0, 0.1 - y]), memory)
    assert stored == pytest.approx(
        0.5 * 0.44 * 48_570 * y**2 + 0.25 * k2 * 0.04**4 + 0.5 * 70_000 * 0.01**2, rel=1e-12
    )
    h = 1e-6
    slope = (
        element.stored_energy(kin_for([0, 0, 0.1 - y - h]), memory)
        - element.stored_energy(kin_for([0, 0, 0.1 - y + h]), memory)
    ) / (2 * h)
    force = element.evaluate(kin_for([0, 0, 0.1 - y], linear=[0, 0, 0.1]), memory)
    assert slope == pytest.approx(force.forces[:, 2].sum(), rel=1e-7)


def headform(law: ContactLaw, speed: float = 24.1 / 3.6, mass: float = 6.8):
    """Peak deceleration [g] and time above 80 g [s] of the FMVSS 202a headform."""
    element = contact(law=law, plane=FLOOR, radius=0.0825)
    memory = np.zeros(1)

    def accel(z, v):
        kin = kin_for([0, 0, z], linear=[0, 0, v])
        return element.evaluate(kin, memory).forces[:, 2].sum() / mass

    z, v, h, peak, above = 0.0825, -speed, 2e-6, 0.0, 0.0
    while v < 0.0:
        k1 = (v, accel(z, v))
        k2 = (v + h / 2 * k1[1], accel(z + h / 2 * k1[0], v + h / 2 * k1[1]))
        k3 = (v + h / 2 * k2[1], accel(z + h / 2 * k2[0], v + h / 2 * k2[1]))
        k4 = (v + h * k3[1], accel(z + h * k3[0], v + h * k3[1]))
        z += h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        v += h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        memory = np.maximum(memory, 0.0825 - z)
        g = accel(z, v) / G
        peak, above = max(peak, g), above + (h if g > 80.0 else 0.0)
    return peak, above


def test_the_head_restraint_meets_fmvss_202a_energy_absorption():
    # without damping the hand calculation of HEADREST's docstring: 78.8 g at the
    # deepest point (the foam's 61 J, then the frame); with the shipped damping lower
    assert headform(dataclasses.replace(HEADREST, c=0.0))[0] == pytest.approx(78.8, abs=0.1)
    peak, above = headform(HEADREST)
    assert peak < 80.0 and above == 0.0
    # the seat foam with its unlimited hardening, the earlier headrest, fails it
    old = dataclasses.replace(HEADREST, K1=32_246_220.0, thickness=np.inf, frame_stiffness=0.0)
    peak, above = headform(old)
    assert peak > 150.0 and above > 3e-3


@pytest.mark.parametrize(
    ("key", "value"), [("thickness", -0.01), ("thickness", 0.0), ("frame_stiffness", -1.0)]
)
def test_headrest_keys_are_checked(key, value):
    path = ROOT / "scenarios/headrest_22deg.toml"
    data = read_scenario_data(path)
    data.setdefault("contact", {}).setdefault("headrest", {})[key] = value
    with pytest.raises(ScenarioError) as info:
        scenario_from_data(data, path)
    message = str(info.value)
    assert f"contact.headrest.{key}" in message and "\n" not in message, message
