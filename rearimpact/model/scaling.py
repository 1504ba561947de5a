"""Occupants of other sizes: the scaling law, scaled URDFs and scaled joint laws.

Scaling law, relative to the 50th-percentile male reference
(:data:`rearimpact.model.anthropometry.REFERENCE`, stature ``H0`` = 1.753 m, mass ``m0`` =
78.2 kg), for an occupant of stature ``H`` and mass ``m``:

- lengths: ``λ_L = H/H0``. A generated occupant takes its de Leva segment lengths from
  its own stature and table (so joint placements follow the stature), its seat plane from
  its sitting height (default ``λ_L`` × 0.884 m), and multiplies the assumed lengthwise
  dimensions of the reference (sphere offsets along a segment, buttock-knee length) by
  ``λ_L``;
- breadths, depths and contact-sphere radii: ``λ_W = sqrt(λ_m/λ_L)`` with
  ``λ_m = m/m0``: a cross-section of the same tissue density carries mass per unit
  height, so its area scales as ``λ_m/λ_L``;
- segment masses: ``m`` times de Leva's fractions; inertias: those masses times de Leva's
  radii of gyration of the scaled lengths (mass × length², positive definite and
  triangle-consistent by construction);
- joint laws: a moment is a stress (the same tissue) times a cross-section area times a
  lever across it, so ``k1``, ``k3`` and ``k_stop`` scale by ``λ_k = λ_W³`` (``λ_L³`` for
  a geometrically similar body, Mertz's dummy scaling); dampers keep the damping ratio,
  ``c`` × ``λ_c = sqrt(λ_k · λ_m) · λ_L`` (``sqrt(stiffness × inertia)``, inertia ∝
  ``m L²``); stop angles and ``e_stop`` are unchanged. The laws scaled are the reference
  occupant's (``rearimpact/data/joints.toml``), written next to the URDF as
  ``<name>.joints.toml`` for the scenario's ``[occupant] joints`` key.

:func:`scale_urdf` scales an arbitrary convention-following URDF instead (``--from``):
every length by ``λ_L``, every mass by ``λ_m``, every inertia by ``λ_m λ_L²`` (its own
mass distribution kept), with ``H0`` and ``m0`` measured on that file (:func:`measure`).

``python -m rearimpact.model.scaling`` rewrites the shipped ``urdf/occupant_05f.urdf`` and
``urdf/occupant_95m.urdf`` with their joint laws.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
from lxml import etree

from rearimpact.checks import bad_value
from rearimpact.exceptions import ModelError
from rearimpact.model.anthropometry import REFERENCE, Anthropometry
from rearimpact.model.joint_laws import (
    DEFAULT_JOINTS_FILE,
    AxisLaw,
    load_joint_laws,
    symmetric_key,
)
from rearimpact.model.occupant import Occupant, load_occupant
from rearimpact.model.occupant_generator import urdf_text
from rearimpact.model.segment_tables import TABLES
from rearimpact.model.urdf_reader import parse_xml
from rearimpact.model.urdf_writer import fmt
from rearimpact.outputs import check_file, write_file, write_text
from rearimpact.shipped import shipped

_LENGTH_ATTRIBUTES = {"sphere": ("radius",), "cylinder": ("radius", "length"), "box": ("size",)}
_ORIGINS = ("joint/origin", "link/inertial/origin", "link/collision/origin", "link/visual/origin")
"""The origins the occupant model reads (:mod:`rearimpact.model.urdf_reader`): the ones scaled."""


@dataclass(frozen=True)
class ScaleFactors:
    """Ratios of a scaled occupant to its reference (see the module docstring) [-].

    Attributes:
        length: ``λ_L``, stature ratio.
        mass: ``λ_m``, mass ratio.
    """

    length: float
    mass: float

    def __post_init__(self) -> None:
        for name in ("length", "mass"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ModelError(
                    "scale factor: "
                    + bad_value(
                        name,
                        value,
                        "a finite number > 0 (zero or negative lengths or masses are not physical)",
                    )
                )

    @property
    def breadth(self) -> float:
        """``λ_W = sqrt(λ_m/λ_L)``: breadths, depths, sphere radii."""
        return math.sqrt(self.mass / self.length)

    @property
    def inertia(self) -> float:
        """``λ_m λ_L²``: moments of inertia of a uniformly scaled body."""
        return self.mass * self.length**2

    @property
    def stiffness(self) -> float:
        """``λ_k = λ_W³``: joint stiffness ``k1``, ``k3``, ``k_stop``."""
        return self.breadth**3

    @property
    def damping(self) -> float:
        """``λ_c = sqrt(λ_k λ_m) λ_L``: joint damping ``c`` at the same damping ratio."""
        return math.sqrt(self.stiffness * self.mass) * self.length


def factors(
    stature: float,
    mass: float,
    ref_stature: float = REFERENCE.stature,
    ref_mass: float = REFERENCE.mass,
) -> ScaleFactors:
    """Return the scale factors from a reference (default the 50th male) [m, kg].

    Raises:
        ModelError: a stature or mass is not a finite positive number.
    """
    for name, value in (
        ("stature", stature),
        ("mass", mass),
        ("reference stature", ref_stature),
        ("reference mass", ref_mass),
    ):
        if not (math.isfinite(value) and value > 0.0):
            raise ModelError(f"scaling: {bad_value(name, value, 'a finite number > 0')}")
    return ScaleFactors(stature / ref_stature, mass / ref_mass)


def scaled_anthropometry(
    stature: float,
    mass: float,
    sex: str = "male",
    sitting_height: float | None = None,
    name: str = "occupant_scaled",
) -> Anthropometry:
    """Return the occupant of ``stature`` [m] and ``mass`` [kg] by the scaling law.

    Args:
        stature: standing height [m].
        mass: body mass [kg].
        sex: ``"male"`` or ``"female"``: de Leva's table for the segment data.
        sitting_height: erect sitting height [m]; default the reference's ratio to stature.
        name: robot name.

    Raises:
        ModelError: a non-positive or non-finite input, or an unknown sex.
    """
    if sex not in TABLES:
        raise ModelError(f"sex {sex!r}; allowed: {', '.join(TABLES)}")
    f = factors(stature, mass)
    sitting_source = "given"
    if sitting_height is None:
        sitting_height = REFERENCE.sitting_height * f.length
        sitting_source = "reference ratio to stature"
    command = (
        f"rearimpact scale: stature {stature:g} m, mass {mass:g} kg, sex {sex}, "
        f"sitting height {sitting_height:g} m"
    )
    extra = (
        f"\n  Scaled ({command}) from the reference occupant_50m (1.753 m, 78.2 kg):\n"
        f"  length factor {f.length:.5f} on its assumed lengthwise dimensions, breadth factor\n"
        f"  sqrt(mass ratio / length ratio) = {f.breadth:.5f} on its breadths, depths and sphere\n"
        f"  radii; joint laws in {name}.joints.toml: stiffness x {f.stiffness:.5f}, damping x\n"
        f"  {f.damping:.5f} (scaling law: rearimpact/model/scaling.py).\n"
    )
    return Anthropometry(
        name=name,
        title=f"{sex} occupant scaled to {stature:.3f} m and {mass:.1f} kg",
        sex=sex,
        mass=mass,
        stature=stature,
        sitting_height=sitting_height,
        buttock_knee_length=REFERENCE.buttock_knee_length * f.length,
        length_factor=f.length,
        breadth=f.breadth,
        generator="rearimpact scale",
        mass_source="requested",
        sitting_source=sitting_source,
        buttock_knee_source="reference 0.616 m x length factor",
        extra=extra,
    )


def _shipped(
    name: str,
    title: str,
    stature: float,
    mass: float,
    sex: str,
    sitting_height: float,
    mass_source: str,
    sitting_source: str,
    sources: str,
) -> Anthropometry:
    a = scaled_anthropometry(stature, mass, sex, sitting_height, name)
    return dataclasses.replace(
        a,
        title=title,
        generator="python -m rearimpact.model.scaling",
        mass_source=mass_source,
        sitting_source=sitting_source,
        extra=sources + a.extra,
    )


FEMALE_05 = _shipped(
    "occupant_05f",
    "5th-percentile adult female of Hybrid III size",
    1.501,
    48.99,
    "female",
    0.787,
    "Hybrid III 5th female 108.0 lb",
    "Hybrid III 5th female",
    "\n  Totals from NHTSA's 'Hybrid III 5th Percentile Female' data sheet: 108.0 lb, stature\n"
    "  59.1 in, erect sitting height 31.0 in (its segment weights are compared in\n"
    "  urdf/README.md). Segment data from de Leva's female table.\n",
)
MALE_95 = _shipped(
    "occupant_95m",
    "95th-percentile adult male of Hybrid III size",
    1.880,
    101.15,
    "male",
    0.930,
    "Hybrid III 95th male 223 lb",
    "0.884 m x Huston 95th/50th male ratio",
    "\n  Totals: Hybrid III 95th male 188 cm and 223 lb (Wikipedia 'Hybrid III', unconfirmed\n"
    "  against 49 CFR 572). Erect sitting height 0.884 m x 0.975/0.927 (Huston, Principles of\n"
    "  Biomechanics: 95th and 50th male sitting heights), keeping the Hybrid III measure.\n",
)
SHIPPED = (FEMALE_05, MALE_95)


def joint_laws_text(f: ScaleFactors, base: str | Path = DEFAULT_JOINTS_FILE, note: str = "") -> str:
    """Return a joints TOML: the laws of ``base`` scaled by ``f`` (see the module docstring).

    Args:
        f: scale factors relative to the occupant ``base`` is written for.
        base: joints TOML to scale (default the reference occupant's shipped laws).
        note: a line saying what the file is for.
    """
    lines = [
        f"# {note}" if note else "# Scaled joint-resistance laws.",
        f"# GENERATED from {Path(base).name} by rearimpact.model.scaling: k1, k3, k_stop x "
        f"{f.stiffness:.6g} (= (mass ratio / length ratio)^1.5),",
        f"# c x {f.damping:.6g} (= sqrt(stiffness factor x mass ratio) x length ratio); "
        "stop angles and e_stop unchanged.",
        f"# Mass ratio {f.mass:.6g}, length ratio {f.length:.6g}.",
    ]

    def axis(table: str, law: AxisLaw) -> None:
        lines.extend(["", f"[{table}]"])
        for key, value in law.toml_items():
            value *= {
                "k1": f.stiffness,
                "k3": f.stiffness,
                "k_stop": f.stiffness,
                "c": f.damping,
            }.get(symmetric_key(key), 1.0)
            lines.append(f"{key} = {value!r}")

    for joint, law in load_joint_laws(base).items():
        if isinstance(law, tuple):
            for name, axis_law in zip("xyz", law, strict=True):
                axis(f"{joint}.{name}", axis_law)
        else:
            axis(joint, law)
    return "\n".join(lines) + "\n"


@dataclass(frozen=True)
class Measures:
    """Whole-body dimensions of an occupant model in its zero posture.

    Attributes:
        mass: total mass [kg].
        stature: standing height with straight legs [m]: top of the head above the
            H-point, plus hip-knee and knee-ankle distances, plus the depth of the lowest
            foot sphere below the ankle joint.
        sitting_height: top of the head above the lowest pelvis or thigh sphere (the seat
            plane) [m].
    """

    mass: float
    stature: float
    sitting_height: float


def measure(occupant: Occupant) -> Measures:
    """Measure mass, stature and sitting height of an occupant (see :class:`Measures`).

    The top of the head is the highest point of the head link's collision and visual
    spheres; the legs are the left ones. The links are those of the occupant's roles.

    Raises:
        ModelError: a link role needed for the measurement is missing or has no sphere.
    """
    purpose = "measuring the stature"
    model = occupant.model
    head, pelvis, thigh_left, thigh_right, shank_left, foot_left = map(
        occupant.roles.link,
        ("head", "pelvis", "thigh_left", "thigh_right", "shank_left", "foot_left"),
    )
    for link in (head, pelvis, thigh_left, shank_left, foot_left):
        occupant.joint_id(link, purpose)
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))

    def extreme(links: tuple[str, ...], sign: float, visuals: bool) -> float:
        points = [
            data.oMi[s.joint_id].act(s.center)[2] + sign * s.radius
            for s in occupant.spheres_on(links)
        ]
        if visuals:
            points += [
                (data.oMi[v.joint_id].homogeneous @ v.placement)[2, 3] + sign * v.size[0]
                for v in occupant.visuals
                if v.link in links and v.kind == "sphere"
            ]
        if not points:
            raise ModelError(f"{occupant.path}: {purpose} needs spheres on {list(links)}")
        return max(points) if sign > 0 else min(points)

    top = extreme((head,), 1.0, True)
    seat = extreme((pelvis, thigh_left, thigh_right), -1.0, False)
    knee = model.jointPlacements[occupant.joint_id(shank_left, purpose)].translation
    ankle = model.jointPlacements[occupant.joint_id(foot_left, purpose)].translation
    foot = occupant.spheres_on((foot_left,))
    if not foot:
        raise ModelError(f"{occupant.path}: {purpose} needs spheres on ['{foot_left}']")
    sole = -min(s.center[2] - s.radius for s in foot)
    legs = float(np.linalg.norm(knee) + np.linalg.norm(ankle)) + sole
    return Measures(occupant.mass, top + legs, top - seat)


def scale_urdf(source: str | Path, stature: float, mass: float) -> tuple[str, ScaleFactors]:
    """Scale any convention-following URDF to ``stature`` [m] and ``mass`` [kg].

    Returns:
        (URDF text, the factors relative to ``source``'s measured stature and mass).

    Raises:
        ModelError: ``source`` breaks the conventions, or the factors are not positive.
    """
    source = Path(source)
    ref = measure(load_occupant(source))
    f = factors(stature, mass, ref.stature, ref.mass)
    tree = parse_xml(source)
    root = tree.getroot()
    for path in _ORIGINS:
        for element in root.iterfind(path):
            if "xyz" in element.attrib:
                xyz = [float(x) * f.length for x in element.get("xyz").split()]
                element.set("xyz", fmt(*xyz))
    for element in root.iterfind("link/*/geometry/*"):
        for key in _LENGTH_ATTRIBUTES.get(element.tag, ()):
            values = [float(x) * f.length for x in element.get(key).split()]
            element.set(key, fmt(*values))
    for element in root.iterfind("link/inertial/mass"):
        element.set("value", f"{float(element.get('value')) * f.mass:.5f}")
    for element in root.iterfind("link/inertial/inertia"):
        for key in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"):
            element.set(key, f"{float(element.get(key, '0')) * f.inertia:.5e}")
    root.insert(
        0,
        etree.Comment(
            f" GENERATED by rearimpact scale from {source.name} to stature {stature:g} m, mass "
            f"{mass:g} kg: from a measured {ref.stature:.4f} m, {ref.mass:.3f} kg, lengths x "
            f"{f.length:.5f}, masses x {f.mass:.5f}, inertias x {f.inertia:.5f} (mass x "
            "length^2); joint laws: stiffness x (mass ratio / length ratio)^1.5, damping x "
            "sqrt(stiffness ratio x mass ratio) x length ratio, relative to occupant_50m "
            "(rearimpact/model/scaling.py) "
        ),
    )
    return '<?xml version="1.0"?>\n' + etree.tostring(tree, encoding="unicode") + "\n", f


STATURE_RANGE = (0.5, 2.5)
"""Standing heights :func:`write_scaled` accepts [m]: about a one-year-old to the tallest
adults; the de Leva proportions are adults', so far from 1.5-2.0 m the model is coarse."""
MASS_RANGE = (10.0, 300.0)
"""Body masses :func:`write_scaled` accepts [kg]."""
SITTING_HEIGHT_RANGE = (0.25, 1.4)
"""Erect sitting heights :func:`write_scaled` accepts [m]."""


def write_scaled(
    out: str | Path,
    stature: float,
    mass: float,
    sex: str | None = None,
    sitting_height: float | None = None,
    source: str | Path | None = None,
) -> tuple[Path, Path]:
    """Write a scaled occupant URDF and its scaled joint laws next to it.

    Args:
        out: URDF to write; the joint laws go to ``<stem>.joints.toml`` beside it.
        stature: standing height [m].
        mass: body mass [kg].
        sex: de Leva table (generated occupants only; default male).
        sitting_height: erect sitting height [m] (generated occupants only).
        source: a URDF to scale instead of generating one.

    Returns:
        (URDF path, joints TOML path).

    Raises:
        ModelError: dimensions outside :data:`STATURE_RANGE`, :data:`MASS_RANGE` or
            :data:`SITTING_HEIGHT_RANGE`, an unusable ``source``, or options that conflict.
        OutputError: ``out`` or its joint-law file is ``source``, or an existing file
            rearimpact did not write (:func:`rearimpact.outputs.check_file`); checked
            before anything is written.
    """
    for name, value, (low, high), unit in (
        ("stature", stature, STATURE_RANGE, "m"),
        ("mass", mass, MASS_RANGE, "kg"),
        ("sitting height", sitting_height, SITTING_HEIGHT_RANGE, "m"),
    ):
        if value is not None and not low <= value <= high:
            raise ModelError(
                f"{name} = {value:g} {unit}; allowed: a human "
                f"{name} from {low:g} to {high:g} {unit}"
            )
    out = check_file(out, "--out", inputs=() if source is None else (source,))
    joints = check_file(
        out.with_name(f"{out.stem}.joints.toml"),
        "--out (joint laws)",
        inputs=() if source is None else (source,),
    )
    if source is not None:
        if sex is not None or sitting_height is not None:
            raise ModelError(
                "--sex and --sitting-height apply to generated occupants; with "
                "--from the source file's proportions are scaled"
            )
        text, _ = scale_urdf(source, stature, mass)
    else:
        text = urdf_text(
            scaled_anthropometry(stature, mass, sex or "male", sitting_height, out.stem)
        )
    law_factors = factors(stature, mass)

    def write_checked(staged: Path) -> None:
        staged.write_text(text, encoding="utf-8")
        try:
            load_occupant(staged)
        except ModelError as exc:
            raise ModelError(
                f"stature {stature} m and mass {mass} kg give a non-physical "
                f"model, not written: {exc}"
            ) from None

    write_file(out, write_checked, "--out")
    write_text(
        joints,
        joint_laws_text(law_factors, note=f"Joint laws for {out.name}."),
        "--out (joint laws)",
    )
    return out, joints


def main() -> None:
    """Write the shipped scaled occupants and their joint laws into ``urdf/``."""
    folder = shipped("urdf")
    for a in SHIPPED:
        out = folder / f"{a.name}.urdf"
        out.write_text(urdf_text(a), encoding="utf-8")
        joints = folder / f"{a.name}.joints.toml"
        joints.write_text(
            joint_laws_text(factors(a.stature, a.mass), note=f"Joint laws for {out.name}."),
            encoding="utf-8",
        )
        print(f"wrote {out} and {joints}")


if __name__ == "__main__":
    main()
