"""The seatback alone on its recliner joint: a weak recliner and a vehicle-fixed dummy link."""

from pathlib import Path

from helpers.models import link, write_urdf
from rearimpact.config.integrator_settings import IntegratorSettings
from rearimpact.forces.recliner import Recliner, ReclinerLaw, ReclinerSpec
from rearimpact.model.mounted import with_mounted_bodies
from rearimpact.model.occupant import load_occupant

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
YIELDING = SCENARIOS / "euroncap_medium_yielding.toml"
SPEC = ReclinerSpec(
    "recliner",
    ReclinerLaw(
        yield_moment=100.0,
        stiffness=2000.0,
        unloading_stiffness=5000.0,
        hardening=200.0,
        damping=50.0,
    ),
)
"""A weak recliner that the seatback's own inertia makes yield under a few g."""
BACK_ANGLE = 25.0  # [deg]
RK4 = IntegratorSettings(method="rk4", step=2e-4)


def seatback_alone(tmp_path, spec=SPEC, elements=True):
    """Return (model, recliner or None): the seatback body on a vehicle-fixed dummy link."""
    occupant = load_occupant(write_urdf(tmp_path, link("fixture")), floating=False)
    occupant = with_mounted_bodies(occupant, [spec.body(BACK_ANGLE)])
    model = occupant.model
    recliner = Recliner("recliner", spec.law, model.getJointId("seatback")) if elements else None
    return model, recliner
