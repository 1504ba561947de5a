"""One run of rearimpact against MuJoCo's RK4 on the same occupant and event, in one process.

The MuJoCo model is built independently of rearimpact's dynamics, from the same built
scenario (``scenarios/viano_22deg.toml`` unless another is named): one MuJoCo body per
Pinocchio joint with its placement, mass, mass centre and inertia; a free joint at the
root, ball joints for the spherical ones, hinges for the revolute ones; every contact
sphere of the plane contacts as a sphere geom on its body and every seat plane as a
finite box whose face is the plane; gravity minus the sled pulse set before each step.
MuJoCo's own soft contacts and linear joint springs (stand-ins of equal count, not the
project's laws) make the work per step comparable, not the physics: it is a peer for
speed only. MuJoCo steps RK4 at 0.1 ms over the event from a Python loop and keeps
``qpos``, ``qvel`` and ``qacc`` every step (rearimpact's output interval), as a user
of its Python bindings would.

Printed, as the best and median of several alternating runs: ``rearimpact.simulate``
with the settled state reused (a sweep, a rerun, the disk cache), the same recorded with
``kinematics_only`` (no accelerations or section loads: a calibration's run), with
settling computed (the first run of a seat and posture), the event's integration alone
(no recording), MuJoCo's run, and the ratios, run by run.

Needs ``pip install mujoco`` (the ``bench`` extra). Run from the repository root:
``python benchmarks/bench_mujoco.py [SCENARIO]``.
"""

import os
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

import rearimpact
from rearimpact.engine import settled_states
from rearimpact.engine.integrators import integrate
from rearimpact.engine.simulation import _settle
from rearimpact.forces.plane_contact import PlaneContact

ROOT = Path(__file__).resolve().parent.parent
REPEATS = 5
STEP = 1e-4
"""MuJoCo's step [s]; its output is kept every step."""
SPRING = (50.0, 2.0)
"""Stand-in joint stiffness [N·m/rad] and damping [N·m·s/rad] of every non-root joint."""


def _quat_wxyz(rotation: np.ndarray) -> str:
    x, y, z, w = pin.Quaternion(rotation).coeffs()
    return f"{w:.17g} {x:.17g} {y:.17g} {z:.17g}"


def _vec(x) -> str:
    return " ".join(f"{c:.17g}" for c in np.asarray(x, dtype=float))


def mjcf(sim) -> str:
    """Return the MJCF of the built simulation's occupant, its contact spheres and planes."""
    model = sim.occupant.model
    spheres: dict[int, list[str]] = {j: [] for j in range(model.njoints)}
    planes = []
    for element in sim.elements:
        if not isinstance(element, PlaneContact):
            continue
        if element.plane_body is not None:
            raise SystemExit(f"{element.name}: a plane on a moving body is not modelled here")
        for body, centre, radius in zip(
            _sphere_bodies(element), element.centers, element.radii, strict=True
        ):
            spheres[body].append(
                f'<geom type="sphere" size="{radius:.17g}" pos="{_vec(centre)}" '
                'contype="1" conaffinity="0"/>'
            )
        plane = element.plane
        half = [min(plane.half_u, 5.0), min(plane.half_v, 5.0), 0.05]
        frame = np.column_stack([plane.u_axis, plane.v_axis, plane.normal])
        centre = plane.origin - 0.05 * plane.normal
        planes.append(
            f'<geom type="box" size="{_vec(half)}" pos="{_vec(centre)}" '
            f'quat="{_quat_wxyz(frame)}" contype="0" conaffinity="1"/>'
        )
    children: dict[int, list[int]] = {j: [] for j in range(model.njoints)}
    for j in range(1, model.njoints):
        children[model.parents[j]].append(j)

    def body(j: int) -> str:
        placement = model.jointPlacements[j]
        inertia = model.inertias[j]
        kind = model.joints[j].shortname()
        if kind == "JointModelFreeFlyer":
            joint = "<freejoint/>"
        elif kind == "JointModelSpherical":
            joint = f'<joint type="ball" stiffness="{SPRING[0]}" damping="{SPRING[1]}"/>'
        else:
            axis = model.joints[j].extract().axis
            joint = (
                f'<joint type="hinge" axis="{_vec(axis)}" stiffness="{SPRING[0]}" '
                f'damping="{SPRING[1]}"/>'
            )
        i = inertia.inertia
        full = _vec([i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]])
        inner = "".join(body(c) for c in children[j])
        return (
            f'<body name="{model.names[j]}" pos="{_vec(placement.translation)}" '
            f'quat="{_quat_wxyz(placement.rotation)}">{joint}'
            f'<inertial pos="{_vec(inertia.lever)}" mass="{inertia.mass:.17g}" '
            f'fullinertia="{full}"/>{"".join(spheres[j])}{inner}</body>'
        )

    return (
        f'<mujoco><option timestep="{STEP}" integrator="RK4"/><worldbody>'
        f"{''.join(planes)}{''.join(body(c) for c in children[0])}</worldbody></mujoco>"
    )


def _sphere_bodies(element: PlaneContact) -> np.ndarray:
    """The Pinocchio joint id each of the element's spheres is fixed to."""
    return np.repeat(
        np.array(element.bodies)[element._pair_body_index], np.diff(element.pair_bounds)
    )[np.argsort(element.pair_order)]


def mujoco_run(mj, model, data, qpos0, pulse, duration: float) -> np.ndarray:
    """Step the event with RK4, keeping ``qpos``, ``qvel`` and ``qacc`` each step."""
    mj.mj_resetData(model, data)
    data.qpos[:] = qpos0
    n = int(round(duration / STEP))
    kept = np.empty((n + 1, model.nq + 2 * model.nv))
    gravity = model.opt.gravity
    g = gravity[0]
    for k in range(n + 1):
        if k:
            gravity[0] = g - pulse.acceleration(data.time)
            mj.mj_step(model, data)
        kept[k, : model.nq] = data.qpos
        kept[k, model.nq : model.nq + model.nv] = data.qvel
        kept[k, model.nq + model.nv :] = data.qacc
    gravity[0] = g
    return kept


def mujoco_qpos(pin_model, q: np.ndarray) -> np.ndarray:
    """Map a Pinocchio configuration to MuJoCo's (quaternions x, y, z, w -> w, x, y, z)."""
    out = []
    for j in range(1, pin_model.njoints):
        part = q[pin_model.idx_qs[j] : pin_model.idx_qs[j] + pin_model.nqs[j]]
        if len(part) == 7:
            part = np.r_[part[:3], part[6], part[3:6]]
        elif len(part) == 4:
            part = np.r_[part[3], part[:3]]
        out.append(part)
    return np.concatenate(out)


def main() -> None:
    import mujoco as mj

    os.environ[settled_states.CACHE_ENV] = "off"
    path = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "scenarios/viano_22deg.toml"
    scenario = rearimpact.load_scenario(path)
    sim = rearimpact.build(scenario)
    result = rearimpact.simulate(sim)
    model = mj.MjModel.from_xml_string(mjcf(sim))
    data = mj.MjData(model)
    qpos0 = mujoco_qpos(sim.occupant.model, result.q[0])
    data.qpos[:] = qpos0
    mj.mj_forward(model, data)
    at_start = data.ncon
    kept = mujoco_run(mj, model, data, qpos0, scenario.pulse, scenario.duration)
    print(
        f"{scenario.name}: MuJoCo {mj.__version__} model: {model.nbody - 1} bodies, "
        f"{model.nq} qpos, {model.ngeom} geoms, mass {sum(model.body_mass):.2f} kg "
        f"(rearimpact {pin.computeTotalMass(sim.occupant.model):.2f} kg); "
        f"{at_start} contacts at t = 0, {data.ncon} at the end; "
        f"finite: {bool(np.isfinite(kept).all())}"
    )
    walls = {"reused": [], "kinematics": [], "computed": [], "integration": [], "mujoco": []}
    times = np.linspace(0.0, scenario.duration, scenario.samples + 1)
    for _ in range(REPEATS):
        t = time.perf_counter()
        rearimpact.simulate(sim)
        walls["reused"].append(time.perf_counter() - t)
        t = time.perf_counter()
        rearimpact.simulate(sim, kinematics_only=True)
        walls["kinematics"].append(time.perf_counter() - t)
        settled_states._memory.clear()
        t = time.perf_counter()
        rearimpact.simulate(sim)
        walls["computed"].append(time.perf_counter() - t)
        q0, v0, memory, state = _settle(sim)
        t = time.perf_counter()
        integrate(sim.dynamics(scenario.pulse), scenario.integrator, q0, v0, times, memory, state)
        walls["integration"].append(time.perf_counter() - t)
        t = time.perf_counter()
        mujoco_run(mj, model, data, qpos0, scenario.pulse, scenario.duration)
        walls["mujoco"].append(time.perf_counter() - t)
    for name, label in (
        ("reused", "rearimpact.simulate, settled state reused"),
        ("kinematics", "  the same, kinematics_only=True"),
        ("computed", "rearimpact.simulate, settling computed"),
        ("integration", "rearimpact's event integration alone"),
        ("mujoco", f"MuJoCo RK4 at {STEP:g} s, Python loop"),
    ):
        print(f"  {label:<44} best {min(walls[name]):.3f} s, median {np.median(walls[name]):.3f} s")
    mujoco = np.array(walls["mujoco"])
    for name in ("reused", "kinematics", "computed", "integration"):
        ratio = np.array(walls[name]) / mujoco
        print(
            f"  ratio to MuJoCo, {name:<12}: median {np.median(ratio):.2f} "
            f"(run by run {', '.join(f'{r:.2f}' for r in ratio)})"
        )


if __name__ == "__main__":
    main()
