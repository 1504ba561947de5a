"""Calibration of the parameters Huang (1998) leaves out, against his published maxima.

The paper gives no neck properties, no headrest geometry and no initial head posture,
yet its Figs 14-15 publish the maximum head rotation relative to the chest for six cases
(ΔV 4.2 m/s). A chosen few of four parameters (:data:`PARAMETERS`) are fitted to a stated
subset of those maxima with ``scipy.optimize.least_squares``; cases left out of the subset
are predictions, and the parameters not chosen are held at their shipped values
(:func:`shipped_values`, ``data/calibration.toml``):

- ``backset`` [m]: horizontal gap between the back of the head and the headrest face;
- ``neck_extension_scale`` [-]: factor on the linear extension stiffness ``k1_neg`` of
  both neck joints of the literature set ``data/joints.toml`` (flexion, ``k1_pos``, keeps
  its value), whatever joint set the scenarios name;
- ``neck_extension_stop_deg`` [deg]: extension stop angle of each neck joint from the
  anatomical (URDF zero) posture;
- ``head_level`` [-]: fraction of the seatback recline the initial neck flexion takes
  out of the head's pitch (1: head level, 0: in line with the torso).

Fitted by default (:data:`DEFAULT_PARAMETERS`): the backset, the neck extension stiffness
and ``head_level``; the extension stop is held at its published onset (why: the docstring
of :data:`DEFAULT_PARAMETERS`). The fit first minimises ``Σ r²`` (Gauss-Newton converges
fast from the start values), then ``Σ r⁴`` from there (residuals ``r·|r|`` [deg²]), which
weights the worst case as an acceptance band of ±3° on every case does. Each evaluation
runs the cases shortened to 200 ms (every peak occurs before 155 ms) with RK4 at 0.4 ms
and 1 ms output, which moves the peaks by < 0.05° (headrest 35°: 18.742° against 18.745°
over 300 ms at 0.1 ms output; no headrest 9°: 45.0155° against 45.0156°, at the fitted
values). The runs of one evaluation and the points of one finite-difference Jacobian go to
the process pool together, and a case's peak is run once per distinct set of the values it
depends on (a case without headrest does not depend on the backset); the fit is that of
scipy's own finite differences, evaluation for evaluation.

:func:`leave_one_out` fits all six cases, then each set of five warm-started from that
fit, and predicts the left-out case (:mod:`rearimpact.paper.leave_one_out_table` writes
the table). :func:`calibrate` writes nothing; :func:`write_joint_set` writes
``joints_calibrated.toml`` (the literature joint set with the fitted neck values) and
:func:`write_report` ``calibration.toml`` (parameters, targets, residuals, date). The
scenario-side values (``backset``, ``head_level``) are copied by hand into the one base
scenario each lives in (:data:`SCENARIO_HOMES`); :func:`copy_instructions` says where.
"""

from __future__ import annotations

import contextlib
import dataclasses
import datetime
import functools
import math
import subprocess
import tomllib
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

from rearimpact._version import __version__
from rearimpact.config.integrator_settings import IntegratorSettings
from rearimpact.config.scenario import Scenario, load_scenario
from rearimpact.engine.simulation import build, simulate
from rearimpact.exceptions import CalibrationError, RearImpactError
from rearimpact.model.joint_laws import DEFAULT_JOINTS_FILE, load_joint_laws
from rearimpact.paper.huang1998 import PAPER_MAXIMA
from rearimpact.paper.leave_one_out_table import Row, Table
from rearimpact.studies.pool import process_pool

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
SHIPPED_REPORT = Path(__file__).resolve().parents[1] / "data" / "calibration.toml"
"""The shipped calibration report, whose ``[parameters]`` hold the parameters not fitted."""
DIFF_STEP = 0.05
"""Finite-difference step of the Jacobian, as a fraction of each parameter's range [-]."""


@dataclass(frozen=True)
class Parameter:
    """One calibrated parameter: name, start value, bounds and unit."""

    name: str
    start: float
    lower: float
    upper: float
    unit: str


PARAMETERS = (
    Parameter("backset", 0.175, 0.0, 0.25, "m"),
    Parameter("neck_extension_scale", 1.0, 0.2, 3.0, "-"),
    Parameter("neck_extension_stop_deg", 35.0, 10.0, 45.0, "deg"),
    Parameter("head_level", 0.766, 0.0, 1.0, "-"),
)
"""Every parameter a calibration may fit. Start values: the literature neck law of
``data/joints.toml`` as published (scale 1, extension stop 35° per joint: the Hybrid III
corridor law with the volunteer extension range of motion, 70° for the whole neck), the
earlier fit's head level, and a backset near where the per-segment seatback contact puts
the 22° headrest maximum (``docs/calibration.md``)."""
DEFAULT_PARAMETERS = ("backset", "neck_extension_scale", "head_level")
"""The parameters fitted unless others are named. The headrest maxima are set by how far
the head turns before it meets the headrest (the backset) and how hard the neck resists on
the way (the extension stiffness); the spread of the maxima over the seatback angles by the
extension range the initial head posture leaves (``head_level``, a posture the paper's
photographs imply). The extension stop is held at its published onset: with the literature
law no paper run reaches it (the lower neck joint, which takes most of the extension, stays
below its 35°: ``docs/calibration.md``), so the maxima carry no information on it, and its
stiffness (Hybrid III corridor, 123 N·m/rad²) is too low to hold the head even where it is
reached. Fitting the stop angle instead put it far inside the published 64-76° extension
range of motion (``docs/calibration.md``)."""


def parameters_named(names: Iterable[str]) -> tuple[Parameter, ...]:
    """Return the :data:`PARAMETERS` called ``names``, in the order given.

    Raises:
        CalibrationError: a name is unknown or repeated, or none is given.
    """
    names = tuple(names)
    known = {p.name: p for p in PARAMETERS}
    bad = [n for n in names if n not in known]
    if not names or bad or len(set(names)) != len(names):
        what = (
            f"unknown {', '.join(map(repr, bad))}" if bad else "repeated names" if names else "none"
        )
        raise CalibrationError(
            f"calibrate --parameters {','.join(names)!r}: {what}; allowed: "
            f"distinct names from {', '.join(known)}"
        )
    return tuple(known[n] for n in names)


def shipped_values(report: Path = SHIPPED_REPORT) -> dict[str, float]:
    """Return the ``[parameters]`` of a calibration report (default: the shipped one).

    Raises:
        CalibrationError: the file is unreadable or lacks one of :data:`PARAMETERS`.
    """
    try:
        values = tomllib.loads(Path(report).read_text(encoding="utf-8"))["parameters"]
        return {p.name: float(values[p.name]) for p in PARAMETERS}
    except (OSError, tomllib.TOMLDecodeError, KeyError, TypeError, ValueError) as exc:
        raise CalibrationError(
            f"{report}: cannot read [parameters] ({type(exc).__name__}: "
            f"{exc}); allowed: a calibration.toml written by "
            f"'rearimpact calibrate' giving "
            f"{', '.join(p.name for p in PARAMETERS)}"
        ) from None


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
        laws[joint] = (
            x,
            dataclasses.replace(y, k1_neg=y.k1_neg * scale, lower=-math.radians(stop_deg)),
            z,
        )
    return laws


def peak_rotation(case: Path, values: Mapping[str, float]) -> float:
    """Run one case with the parameter ``values`` (every one of :data:`PARAMETERS`).

    Returns:
        The case's peak head-chest rotation [deg].
    """
    scenario = _fast_case(case)
    scenario = scenario.replace(
        seat=dataclasses.replace(scenario.seat, backset=values["backset"]),
        posture=dataclasses.replace(scenario.posture, head_level=values["head_level"]),
    )
    laws = neck_laws(
        DEFAULT_JOINTS_FILE, values["neck_extension_scale"], values["neck_extension_stop_deg"]
    )
    sim = build(scenario).with_joint_laws(laws)
    rotation = simulate(sim, kinematics_only=True).channel("head_chest_rotation_deg")
    return float(np.max(rotation))


def _run(args: tuple[Path, dict[str, float]]) -> float:
    return peak_rotation(*args)


@dataclass(frozen=True)
class Calibration:
    """Outcome of a calibration: fitted values and the model's maxima per case [deg].

    Attributes:
        values: every parameter of :data:`PARAMETERS` by name, fitted or held.
        model: the model's maximum of each case [deg].
        fitted: the cases fitted.
        evaluations: parameter points evaluated (each runs the fitted cases it has not
            run before).
        parameters: the parameters fitted; the others were held.
        runs: simulations run (a case and a point run once, shared by the fits of a
            :func:`leave_one_out`).
    """

    values: dict[str, float]
    model: dict[str, float]
    fitted: tuple[str, ...]
    evaluations: int
    parameters: tuple[str, ...] = DEFAULT_PARAMETERS
    runs: int = 0

    def residual(self, case: str) -> float:
        """Model minus paper for ``case`` [deg]."""
        return self.model[case] - PAPER_MAXIMA[case]


def _stage_cap(max_evaluations: int) -> int:
    return max(1, max_evaluations // 2)


def evaluation_budget(max_evaluations: int = 30, parameters: int = len(DEFAULT_PARAMETERS)) -> int:
    """Return the most evaluations :func:`calibrate` makes with ``max_evaluations``.

    Each stage's solver evaluations are capped at half of ``max_evaluations``; each may be
    followed by a finite-difference Jacobian of one evaluation per parameter.
    """
    return 2 * _stage_cap(max_evaluations) * (1 + parameters)


Point = tuple[tuple[str, float], ...]
"""Parameter values as sorted (name, value) pairs: a hashable point."""


def residuals(peaks: Mapping[str, float]) -> np.ndarray:
    """Return model minus paper [deg] of each case of ``peaks``, in its order."""
    return np.array([peak - PAPER_MAXIMA[name] for name, peak in peaks.items()])


class _Runs:
    """The runs of a calibration: the cases, the pool, and every peak computed so far.

    A case's peak is kept under the values it depends on: all of them, but the backset
    for a case without headrest (it has no headrest plane to move), so that the backset
    column of a Jacobian runs only the headrest cases.
    """

    def __init__(
        self,
        scenario_dir: Path,
        pool: Executor,
        log: Callable[[str], None] | None,
        progress: Callable[[int, float], None] | None,
    ) -> None:
        self.cases = {name: Path(scenario_dir) / f"{name}.toml" for name in PAPER_MAXIMA}
        self.headrest = {
            name: load_scenario(path).seat.headrest for name, path in self.cases.items()
        }
        self.pool, self.log, self.progress = pool, log, progress
        self.peaks: dict[tuple[str, Point], float] = {}
        self.evaluations = 0

    def _key(self, name: str, values: Mapping[str, float]) -> tuple[str, Point]:
        return name, tuple(
            sorted(
                (k, float(v)) for k, v in values.items() if k != "backset" or self.headrest[name]
            )
        )

    def maxima(
        self, points: Sequence[Mapping[str, float]], names: Sequence[str]
    ) -> list[dict[str, float]]:
        """Return the peak of each case of ``names`` [deg] at each point.

        The runs not made before go to the pool at once; each point that needed one is
        counted, logged and reported with its residuals.

        Raises:
            RearImpactError: a run failed; the message names its case and values.
        """
        todo: dict[tuple[str, Point], tuple[str, dict[str, float]]] = {}
        for values in points:
            for name in names:
                key = self._key(name, values)
                if key not in self.peaks and key not in todo:
                    todo[key] = (name, dict(values))
        futures = {
            key: self.pool.submit(_run, (self.cases[name], values))
            for key, (name, values) in todo.items()
        }
        for key, future in futures.items():
            try:
                self.peaks[key] = future.result()
            except Exception as exc:
                for other in futures.values():
                    other.cancel()
                name, values = todo[key]
                named = ", ".join(f"{p.name} = {values[p.name]:.4g}" for p in PARAMETERS)
                message = " ".join(f"{type(exc).__name__}: {exc}".split())
                raise RearImpactError(
                    f"calibrate: case {name} ({self.cases[name]}) failed with {named}: {message}"
                ) from exc
        out, counted = [], set()
        for values in points:
            keys = {name: self._key(name, values) for name in names}
            out.append({name: self.peaks[key] for name, key in keys.items()})
            point = tuple(sorted(values.items()))
            if point not in counted and any(key in todo for key in keys.values()):
                counted.add(point)
                self._report(values, residuals(out[-1]))
        return out

    def _report(self, values: Mapping[str, float], res: np.ndarray) -> None:
        """Count an evaluation; log and report it."""
        self.evaluations += 1
        if self.log:
            shown = [round(values[p.name], 4) for p in PARAMETERS]
            self.log(
                f"evaluation {self.evaluations}: {shown} -> residuals "
                f"{np.round(res, 2).tolist()} deg"
            )
        if self.progress:
            self.progress(self.evaluations, float(res[np.argmax(np.abs(res))]))


def _fit(
    runs: _Runs,
    fitted: Sequence[str],
    parameters: Sequence[Parameter],
    held: Mapping[str, float],
    start: Mapping[str, float],
    max_evaluations: int,
) -> Calibration:
    """Fit ``parameters`` to the ``fitted`` maxima from ``start`` (Σ r², then Σ r⁴).

    ``held`` gives every other parameter. scipy's finite differences hand their points to
    ``workers`` together, which runs them as one batch before scipy reads them one by one.
    """
    lower = np.array([p.lower for p in parameters])
    upper = np.array([p.upper for p in parameters])
    scale = upper - lower
    first = (runs.evaluations, len(runs.peaks))

    def point(u: np.ndarray) -> dict[str, float]:
        return {
            **held,
            **{p.name: float(v) for p, v in zip(parameters, lower + u * scale, strict=True)},
        }

    def linear(u: np.ndarray) -> np.ndarray:
        return residuals(runs.maxima([point(u)], fitted)[0])

    def quartic(u: np.ndarray) -> np.ndarray:
        res = linear(u)
        return res * np.abs(res)

    def workers(fun: Callable[[np.ndarray], np.ndarray], us: Iterable[np.ndarray]) -> list:
        us = list(us)
        runs.maxima([point(u) for u in us], fitted)
        return [fun(u) for u in us]

    x0 = np.array([start[p.name] for p in parameters])
    u0 = np.clip((x0 - lower) / scale, 0.0, 1.0)
    cap = _stage_cap(max_evaluations)
    options = dict(bounds=(0.0, 1.0), diff_step=DIFF_STEP, max_nfev=cap, workers=workers)
    stage = least_squares(linear, u0, **options)
    fit = least_squares(quartic, stage.x, **options)
    values = point(fit.x)
    model = runs.maxima([values], FITTED)[0]
    return Calibration(
        values,
        model,
        tuple(fitted),
        runs.evaluations - first[0],
        tuple(p.name for p in parameters),
        len(runs.peaks) - first[1],
    )


@dataclass(frozen=True)
class LeaveOneOut:
    """The fit on all six cases and, for each case, the fit on the other five.

    Attributes:
        all_cases: the fit on all six maxima.
        left_out: by case, the fit on the five others (warm-started from ``all_cases``).
        revision: the source revision the fits ran on (:func:`source_revision`).
    """

    all_cases: Calibration
    left_out: dict[str, Calibration]
    revision: str = ""

    def prediction(self, case: str) -> float:
        """The maximum of ``case`` predicted by the fit that left it out [deg]."""
        return self.left_out[case].model[case]

    def error(self, case: str) -> float:
        """The left-out prediction minus the paper's value [deg]."""
        return self.prediction(case) - PAPER_MAXIMA[case]

    def table(self, scenario_dir: Path) -> Table:
        """Return the leave-one-out table, saying when and on what model it was made."""
        everything = self.all_cases
        free = everything.parameters
        about = {
            "date": datetime.date.today().isoformat(),
            "model": f"rearimpact {__version__} ({self.revision}), scenario folder "
            f"{Path(scenario_dir)}, neck laws from {DEFAULT_JOINTS_FILE.name}",
            "fitted parameters": ", ".join(free),
            "held": ", ".join(
                f"{k} = {v:.6g}" for k, v in everything.values.items() if k not in free
            )
            or "none",
            "fitted on all six": ", ".join(f"{k} = {everything.values[k]:.6g}" for k in free),
            "evaluations": str(
                everything.evaluations + sum(c.evaluations for c in self.left_out.values())
            ),
        }
        rows = tuple(
            Row(
                case,
                PAPER_MAXIMA[case],
                everything.model[case],
                self.prediction(case),
                {k: self.left_out[case].values[k] for k in free},
            )
            for case in FITTED
        )
        return Table(rows, about)


def source_revision() -> str:
    """Return the git revision of the source tree (``git describe --dirty``), if any."""
    try:
        done = subprocess.run(
            ["git", "describe", "--always", "--dirty"],
            capture_output=True,
            text=True,
            cwd=Path(__file__).parent,
            timeout=10,
            check=True,
        )
    except (OSError, subprocess.SubprocessError):
        return "not a git checkout"
    return f"git {done.stdout.strip()}"


@contextlib.contextmanager
def _session(
    scenario_dir: Path,
    fitted: Sequence[str],
    parameters: Sequence[str],
    held: Mapping[str, float] | None,
    fits: int,
    max_evaluations: int,
    workers: int | None,
    log: Callable[[str], None] | None,
    progress: Callable[[int, int, float], None] | None,
) -> Iterator[tuple[_Runs, tuple[Parameter, ...], dict[str, float]]]:
    """Check the names (raising before any run), then yield the runs, parameters and held.

    ``progress`` counts against ``fits`` times the :func:`evaluation_budget`.

    Raises:
        CalibrationError: an unknown or repeated parameter, an unknown case, or a held
            value missing.
    """
    free = parameters_named(parameters)
    unknown = [c for c in fitted if c not in PAPER_MAXIMA]
    if not fitted or unknown:
        raise CalibrationError(
            f"calibrate: fitted cases {list(fitted)}; allowed: one or "
            f"more of {', '.join(PAPER_MAXIMA)}"
        )
    held = dict(shipped_values() if held is None else held)
    missing = [p.name for p in PARAMETERS if p not in free and p.name not in held]
    if missing:
        raise CalibrationError(
            f"calibrate: no value for {', '.join(missing)}; allowed: fit it or give its held value"
        )
    budget = fits * evaluation_budget(max_evaluations, len(free))
    report = None if progress is None else (lambda done, worst: progress(done, budget, worst))
    with process_pool(workers) as pool:
        yield _Runs(scenario_dir, pool, log, report), free, held


def calibrate(
    scenario_dir: Path,
    fitted: Sequence[str] = FITTED,
    workers: int | None = None,
    max_evaluations: int = 30,
    log: Callable[[str], None] | None = None,
    progress: Callable[[int, int, float], None] | None = None,
    parameters: Sequence[str] = DEFAULT_PARAMETERS,
    held: Mapping[str, float] | None = None,
) -> Calibration:
    """Fit ``parameters`` to the paper maxima of the ``fitted`` cases (Σ r², then Σ r⁴).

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
        parameters: names of the :data:`PARAMETERS` to fit, each starting at its
            ``start``.
        held: values of the others (default: :func:`shipped_values`).

    Raises:
        CalibrationError: an unknown parameter or case, before any run.
        RearImpactError: a case's run failed (e.g. a SimulationError: divergence, or an
            energy balance off by more than 1 %); the one-line message names the case and
            the parameter values.
    """
    with _session(
        scenario_dir, fitted, parameters, held, 1, max_evaluations, workers, log, progress
    ) as (runs, free, held):
        return _fit(runs, fitted, free, held, {p.name: p.start for p in free}, max_evaluations)


def leave_one_out(
    scenario_dir: Path,
    workers: int | None = None,
    max_evaluations: int = 30,
    log: Callable[[str], None] | None = None,
    progress: Callable[[int, int, float], None] | None = None,
    parameters: Sequence[str] = DEFAULT_PARAMETERS,
    held: Mapping[str, float] | None = None,
) -> LeaveOneOut:
    """Fit all six maxima, then each five from that fit; predict each left-out case.

    Arguments as for :func:`calibrate`; ``progress`` counts the evaluations of all seven
    fits against seven times the :func:`evaluation_budget`.

    Raises:
        As :func:`calibrate`.
    """
    revision = source_revision()
    with _session(
        scenario_dir, FITTED, parameters, held, 7, max_evaluations, workers, log, progress
    ) as (runs, free, held):
        everything = _fit(
            runs, FITTED, free, held, {p.name: p.start for p in free}, max_evaluations
        )
        left_out = {
            case: _fit(
                runs,
                tuple(c for c in FITTED if c != case),
                free,
                held,
                everything.values,
                max_evaluations,
            )
            for case in FITTED
        }
    return LeaveOneOut(everything, left_out, revision)


def copy_instructions(calibration: Calibration, scenario_dir: Path) -> list[str]:
    """Return one line per :data:`SCENARIO_HOMES` value: what to write, in which file."""
    return [
        f"set {key} = {calibration.values[key]:.3f} in [{table}] of {Path(scenario_dir) / base}"
        for key, (base, table) in SCENARIO_HOMES.items()
    ]


def write_joint_set(calibration: Calibration, joints_file: Path, path: Path) -> None:
    """Write the literature joint set with the calibrated neck values as TOML."""
    laws = neck_laws(
        joints_file,
        calibration.values["neck_extension_scale"],
        calibration.values["neck_extension_stop_deg"],
    )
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
            lines.extend(
                f"{f.name} = {float(getattr(axis_law, f.name))!r}"
                for f in dataclasses.fields(axis_law)
            )
    path.write_text("\n".join(lines) + "\n")


def write_report(calibration: Calibration, path: Path) -> None:
    """Write ``calibration.toml``: date, parameters, targets, model values and residuals."""
    lines = [
        "# Written by `rearimpact calibrate`: parameters fitted to Huang (1998) Figs 14-15.",
        f'date = "{datetime.date.today().isoformat()}"',
        f"evaluations = {calibration.evaluations}",
        f"runs = {calibration.runs}",
        f"fitted_cases = {list(calibration.fitted)}",
        f"fitted_parameters = {list(calibration.parameters)}",
        "\n[parameters]",
    ]
    units = {p.name: p.unit for p in PARAMETERS}
    lines += [
        f"{k} = {v!r}  # [{units[k]}]" + ("" if k in calibration.parameters else ", held")
        for k, v in calibration.values.items()
    ]
    for case, paper in PAPER_MAXIMA.items():
        role = "fitted" if case in calibration.fitted else "predicted"
        lines += [
            f"\n[cases.{case}]",
            f'role = "{role}"',
            f"paper_deg = {paper}",
            f"model_deg = {calibration.model[case]:.3f}",
            f"residual_deg = {calibration.residual(case):.3f}",
        ]
    path.write_text("\n".join(lines) + "\n")
