"""Huang (1998): "lap belts efficiently prevent the occupant sliding upward along the seatback".

The claim as the model answers it, in the paper run whose pelvis ramps furthest (dv_9.6,
ΔV 9.6 m/s): with the loose lap belt the pelvis ramps 54.5 mm (peak at 203 ms, belt
1.14 kN at 206 ms), without it 55.6 mm (at 216 ms), measured on the model of 2026-12-24
(muscle tone holding the upper body, refitted). The belt takes up its 50 mm of slack only
at the top of the ramp, so it trims the ramp by about 2 % rather than preventing it.
"""

from pathlib import Path

import numpy as np
import pytest

import rearimpact

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "dv_9.6.toml"


@pytest.fixture(scope="module")
def runs():
    scenario = rearimpact.load_scenario(SCENARIO)
    return rearimpact.simulate(scenario), rearimpact.simulate(scenario.replace(belts=()))


def test_the_lap_belt_engages_in_dv_9_6(runs):
    belted, _ = runs
    # [N]: the belt is taut and loaded (1.14 kN), not only past its slack; a belt that never
    # took up the 50 mm slack reads 0
    assert belted.channel("lap_force_N").max() > 100.0


def test_the_belted_pelvis_ramps_less_than_the_unbelted_one(runs):
    belted, unbelted = runs
    ramp_belted = float(np.max(belted.channel("pelvis_ramp_mm")))
    ramp_free = float(np.max(unbelted.channel("pelvis_ramp_mm")))
    # 0.3 mm: far above the 0.004 mm the ramp moved between the shipped 0.2 ms step and
    # 0.05 ms (54.48 against 54.482 mm belted, 55.56 against 55.565 free; 2026-12-24)
    assert ramp_belted < ramp_free - 0.3, (ramp_belted, ramp_free)
    # the belt acts when it is taut: its force peaks near the belted ramp's top (13 ms
    # before it; the pelvis is still ramping, slowed, while the belt unloads)
    force = belted.channel("lap_force_N")
    top = belted.time[np.argmax(belted.channel("pelvis_ramp_mm"))]
    assert abs(belted.time[np.argmax(force)] - top) < 0.02
