"""Calibration of the parameters Huang (1998) leaves out, against his published maxima.

The paper gives no neck properties, no headrest geometry and no initial head posture,
yet its Figs 14-15 publish the maximum head rotation relative to the chest for six cases
(ΔV 4.2 m/s). Four parameters are fitted to a stated subset of those maxima with
``scipy.optimize.least_squares``; cases left out of the subset are predictions:

- ``backset`` [m]: horizontal gap between the back of the head and the headrest face;
- ``neck_extension_scale`` [-]: factor on the linear extension stiffness ``k1_neg`` of
  both neck joints of the literature set ``data/joints.toml`` (flexion, ``k1_pos``, keeps
  its value), whatever joint set the scenarios name;
- ``neck_extension_stop_deg`` [deg]: extension stop angle of each neck joint from the
  anatomical (URDF zero) posture;
- ``head_level`` [-]: fraction of the seatback recline the initial neck flexion takes
  out of the head's pitch (1: head level, 0: in line with the torso).

Fitted (default): all six cases, so none is a prediction; four parameters meet six
targets. The fit first minimises ``Σ r²`` (Gauss-Newton converges fast from the start
values), then ``Σ r⁴`` from there (residuals ``r·|r|`` [deg²]), which weights
the worst case as an acceptance band of ±3° on every case does. Each
evaluation runs the cases shortened to 200 ms (every peak occurs before 130 ms) with
RK4 at 0.4 ms and 1 ms output, which moves the peaks by < 0.05°.

:func:`calibrate` writes ``joints_calibrated.toml`` (the literature joint set with the
fitted neck values) and ``calibration.toml`` (parameters, targets, residuals, date). The
scenario-side values (``backset``, ``head_level``) are copied by hand into the one base
scenario each lives in (:data:`SCENARIO_HOMES`); :func:`copy_instructions` says where.
"""

from __future__ import annotations

import dataclasses
import datetime
import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

from rearimpact.apps.huang1998 import PAPER_MAXIMA
from rearimpact.apps.pool import process_pool
from rearimpact.config.integrator_settings import IntegratorSettings
from rearimpact.config.scenario import Scenario, load_scenario
from rearimpact.engine.simulation import build, simulate
from rearimpact.exceptions import RearImpactError
from rearimpact.forces.joint_resistance import DEFAULT_JOINTS_FILE, load_joint_laws

FITTED = tuple(PAPER_MAXIMA)
NECK_JOINTS = ("lower_neck", "upper_neck")
"""The neck's joint roles (a joints TOML keys its laws by joint role)."""
SCENARIO_HOMES = {
    "backset": ("bases/huang1998_headrest.toml", "seat"),
    "head_level": ("bases/huang1998.toml", "posture"),
}
"""Where each scenario-side parameter is written: base file (under the scenario folder)
and table; the paper scenarios inherit it from there (see ``scenarios/README.md``)."""
FAST_RUN = dict(duration=0.2, output_interval=1e-3, integrator=IntegratorSettings("rk4", 4e-4))


@dataclass(frozen=True)
class Parameter:
    """One calibrated parameter: name, start value, bounds and unit."""

    name: str
    start: float
    lower: float
    upper: float
    unit: str


PARAMETERS = (
    Parameter("backset", 0.136, 0.0, 0.20, "m"),
    Parameter("neck_extension_scale", 0.5, 0.2, 3.0, "-"),
    Parameter("neck_extension_stop_deg", 17.0, 10.0, 45.0, "deg"),
    Parameter("head_level", 0.85, 0.0, 1.0, "-"),
)
"""Start values, set by hand where the extension stop limits the 9° and 22° cases without
headrest (the paper's 11° drop from 22° to 9° follows the head-level posture's 13° less
extension range there). Started where the stop is out of reach (31°), and on an earlier
arm posture from the literature values (backset 50 mm, k1 × 1, stop 22.5°, head level),
Gauss-Newton ended in local minima with a worst case of 4-5°."""


@functools.cache
def _joint_laws(joints_file: Path) -> dict:
    """The laws of ``joints_file``, read once per process (a calibration reads them 500 times)."""
    return load_joint_laws(joints_file)


@functools.cache
def _fast_case(case: Path) -> Scenario:
    """The scenario of ``case`` shortened to :data:`FAST_RUN`, read once per process."""
    return load_scenario(case).replace(**FAST_RUN)


def neck_laws(joints_file: Path, scale: float, stop_deg: float) -> dict:
    """Return the joint laws of ``joints_file`` with the neck extension values replaced.

    Extension is the negative side of each neck joint's y axis: ``k1_neg`` is scaled by
    ``scale`` and the lower stop set to ``-stop_deg``; flexion (``k1_pos``, the upper
    stop) keeps the value of ``joints_file``.
    """
    laws = dict(_joint_laws(joints_file))
    for joint in NECK_JOINTS:
        x, y, z = laws[joint]
        laws[joint] = (x, dataclasses.replace(y, k1_neg=y.k1_neg * scale,
                                              lower=-math.radians(stop_deg)), z)
    return laws


def peak_rotation(case: Path, values: Sequence[float]) -> float:
    """Run one case with the parameter ``values``; return its peak head-chest rotation [deg]."""
    backset, scale, stop, head_level = values
    scenario = _fast_case(case)
    scenario = scenario.replace(
        seat=dataclasses.replace(scenario.seat, backset=backset),
        posture=dataclasses.replace(scenario.posture, head_level=head_level),
    )
    sim = build(scenario).with_joint_laws(neck_laws(DEFAULT_JOINTS_FILE, scale, stop))
    return float(np.max(simulate(sim).channel("head_chest_rotation_deg")))


def _run(args: tuple[Path, tuple[float, ...]]) -> float:
    return peak_rotation(*args)


@dataclass(frozen=True)
class Calibration:
    """Outcome of a calibration: fitted values and the model's maxima per case [deg]."""

    values: dict[str, float]
    model: dict[str, float]
    fitted: tuple[str, ...]
    evaluations: int

    def residual(self, case: str) -> float:
        """Model minus paper for ``case`` [deg]."""
        return self.model[case] - PAPER_MAXIMA[case]


def _stage_cap(max_evaluations: int) -> int:
    return max(1, max_evaluations // 2)


def evaluation_budget(max_evaluations: int = 30) -> int:
    """Return the most evaluations :func:`calibrate` makes with ``max_evaluations``.

    Each stage's solver evaluations are capped at half of ``max_evaluations``; each may be
    followed by a finite-difference Jacobian of one evaluation per parameter.
    """
    return 2 * _stage_cap(max_evaluations) * (1 + len(PARAMETERS))


def calibrate(
    scenario_dir: Path,
    fitted: Sequence[str] = FITTED,
    workers: int | None = None,
    max_evaluations: int = 30,
    log: Callable[[str], None] | None = None,
    progress: Callable[[int, int, float], None] | None = None,
) -> Calibration:
    """Fit :data:`PARAMETERS` to the paper maxima of the ``fitted`` cases (Σ r², then Σ r⁴).

    Args:
        scenario_dir: folder holding the ``headrest_*`` and ``no_headrest_*`` scenarios.
        fitted: cases whose maxima are fitted; the others are predicted.
        workers: parallel runs (default: the core count).
        max_evaluations: cap on the solver's function evaluations, half per stage
            (scipy does not count those of its finite-difference Jacobians).
        log: receives one line per evaluation.
        progress: called after each evaluation with the evaluations so far, the
            :func:`evaluation_budget` and that evaluation's worst residual (the one of
            largest magnitude, model minus paper [deg]).

    Raises:
        RearImpactError: a case's run failed (e.g. a SimulationError: divergence, or an
            energy balance off by more than 1 %); the one-line message names the case and
            the parameter values.
    """
    cases = {name: Path(scenario_dir) / f"{name}.toml" for name in PAPER_MAXIMA}
    lower = np.array([p.lower for p in PARAMETERS])
    upper = np.array([p.upper for p in PARAMETERS])
    scale = upper - lower
    budget = evaluation_budget(max_evaluations)
    evaluations = 0
    with process_pool(workers) as pool:

        def maxima(values: np.ndarray, names: Sequence[str]) -> dict[str, float]:
            futures = [pool.submit(_run, (cases[n], tuple(values))) for n in names]
            peaks: dict[str, float] = {}
            for name, future in zip(names, futures, strict=True):
                try:
                    peaks[name] = future.result()
                except Exception as exc:
                    for other in futures:
                        other.cancel()
                    named = ", ".join(f"{p.name} = {v:.4g}"
                                      for p, v in zip(PARAMETERS, values, strict=True))
                    message = " ".join(f"{type(exc).__name__}: {exc}".split())
                    raise RearImpactError(f"calibrate: case {name} ({cases[name]}) failed "
                                          f"with {named}: {message}") from exc
            return peaks

        def residuals(u: np.ndarray) -> np.ndarray:
            nonlocal evaluations
            evaluations += 1
            values = lower + u * scale
            model = maxima(values, fitted)
            res = np.array([model[n] - PAPER_MAXIMA[n] for n in fitted])
            if log:
                log(f"evaluation {evaluations}: {np.round(values, 4).tolist()} -> "
                    f"residuals {np.round(res, 2).tolist()} deg")
            if progress:
                progress(evaluations, budget, float(res[np.argmax(np.abs(res))]))
            return res

        def quartic(u: np.ndarray) -> np.ndarray:
            res = residuals(u)
            return res * np.abs(res)

        start = (np.array([p.start for p in PARAMETERS]) - lower) / scale
        stage_cap = _stage_cap(max_evaluations)
        stage = least_squares(residuals, start, bounds=(0.0, 1.0), diff_step=0.05,
                              max_nfev=stage_cap)
        fit = least_squares(quartic, stage.x, bounds=(0.0, 1.0), diff_step=0.05,
                            max_nfev=stage_cap)
        values = lower + fit.x * scale
        model = maxima(values, tuple(PAPER_MAXIMA))
    return Calibration(dict(zip((p.name for p in PARAMETERS), values.tolist(), strict=True)),
                       model, tuple(fitted), evaluations)


def copy_instructions(calibration: Calibration, scenario_dir: Path) -> list[str]:
    """Return one line per :data:`SCENARIO_HOMES` value: what to write, in which file."""
    return [f"set {key} = {calibration.values[key]:.3f} in [{table}] of "
            f"{Path(scenario_dir) / base}"
            for key, (base, table) in SCENARIO_HOMES.items()]


def write_joint_set(calibration: Calibration, joints_file: Path, path: Path) -> None:
    """Write the literature joint set with the calibrated neck values as TOML."""
    laws = neck_laws(joints_file, calibration.values["neck_extension_scale"],
                     calibration.values["neck_extension_stop_deg"])
    lines = [
        "# Joint set calibrated by `rearimpact calibrate` on "
        f"{datetime.date.today().isoformat()}: {joints_file.name} with the neck extension",
        "# stiffness and stop fitted to Huang (1998) Figs 14-15 (see calibration.toml).",
        "# Units: k1 [N m/rad], k3 [N m/rad^3], c [N m s/rad], lower/upper [rad],",
        "# k_stop [N m/rad^2], e_stop [-].",
    ]
    for joint, law in laws.items():
        axes = zip("xyz", law, strict=True) if isinstance(law, tuple) else [(None, law)]
        for axis, axis_law in axes:
            lines.append(f"\n[{joint}.{axis}]" if axis else f"\n[{joint}]")
            lines.extend(f"{f.name} = {float(getattr(axis_law, f.name))!r}"
                         for f in dataclasses.fields(axis_law))
    path.write_text("\n".join(lines) + "\n")


def write_report(calibration: Calibration, path: Path) -> None:
    """Write ``calibration.toml``: date, parameters, targets, model values and residuals."""
    lines = [
        "# Written by `rearimpact calibrate`: parameters fitted to Huang (1998) Figs 14-15.",
        f'date = "{datetime.date.today().isoformat()}"',
        f"evaluations = {calibration.evaluations}",
        f"fitted_cases = {list(calibration.fitted)}",
        "\n[parameters]",
    ]
    units = {p.name: p.unit for p in PARAMETERS}
    lines += [f"{k} = {v!r}  # [{units[k]}]" for k, v in calibration.values.items()]
    for case, paper in PAPER_MAXIMA.items():
        role = "fitted" if case in calibration.fitted else "predicted"
        lines += [f"\n[cases.{case}]", f'role = "{role}"', f"paper_deg = {paper}",
                  f"model_deg = {calibration.model[case]:.3f}",
                  f"residual_deg = {calibration.residual(case):.3f}"]
    path.write_text("\n".join(lines) + "\n")
