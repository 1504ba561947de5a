"""The human neck law set: passive segment data lumped into two joints, damping fitted on one test.

The shipped neck law (``data/joints.toml``) is the Hybrid III dummy's. This module derives
the human one, ``data/joints_human.toml`` (``[occupant] joints = "human"``), from:

1. **Passive segments** (Nightingale et al. 2007, ``data/sources/nightingale2007``): the
   mean flexion and extension moment–rotation of O–C2, C4–C5 and C6–C7, 0–3.5 N·m. Levels
   in series carry the same moment and their rotations add: the upper neck joint is O–C2,
   the lower one the six levels C2–C3 … C7–T1, of which Nightingale tested two
   (:data:`LOWER_LEVELS`: C2–C3 and C3–C4 taken as C4–C5, C5–C6 and C7–T1 as C6–C7, an
   assumption). At the data's largest moment the neck's rotation is about the volunteers'
   range of motion (docs/neck.md), so the data end at the range.
2. **Large angles**: the data stop at 10–15 % of the segments' failure moment; each joint's
   law is made to reach the failure level, 3.5 N·m / :data:`FAILURE_FRACTION`, within
   :data:`ANCHOR_BEYOND_DEG` of its last data point (an assumption: a ligamentous stop at
   the end of the range). The fit (:func:`fit_side`) is the joints file's axis law
   ``k1·θ + k3·θ³ + k_stop·(θ − θs)²`` per side, least squares on the data's moments plus
   that anchor.
3. **Muscle tone** is not in the law: :mod:`rearimpact.forces.muscle_tone` holds the
   seated posture.
4. **Damping** of each neck joint, which no quasi-static data give, fitted on Stemper et al.
   (2004) at 1.8 m/s only (:func:`calibrate`: head–T1 extension and head retraction scored
   as ``rearimpact validate`` scores them, share inside the corridor and ISO/TS 18571
   against its midline); 2.6 m/s is a prediction, never fitted.

The lateral and axial axes keep the literature set's values (no human data here).
``python -m rearimpact.studies.human_neck --out DIR`` refits the damping and writes
``joints_human.toml`` and ``human_neck_calibration.toml`` there; ``--score`` scores the
shipped set on both speeds.
"""

from __future__ import annotations

import argparse
import datetime
import math
import re
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares, minimize

from rearimpact.config.scenario import JOINT_SETS
from rearimpact.engine.simulation import simulate
from rearimpact.exceptions import CalibrationError
from rearimpact.model.joint_laws import DEFAULT_JOINTS_FILE
from rearimpact.outputs import check_file, write_text
from rearimpact.validation.experiment import load_experiment
from rearimpact.validation.scoring import score

DATA = Path(__file__).resolve().parents[1] / "data"
NIGHTINGALE = DATA / "sources" / "nightingale2007" / "moment_angle.csv"
"""Nightingale 2007 segment moment–rotation curves (see its README for the layout)."""
UPPER_LEVELS = {"OC2A": 1}
"""Mean curves lumped in the upper neck joint, and how many levels each stands for."""
LOWER_LEVELS = {"C45A": 3, "C67A": 3}
"""Mean curves lumped in the lower neck joint (C2–T1, six levels), and how many each
stands for: C2–C3, C3–C4 and C4–C5 as C4–C5; C5–C6, C6–C7 and C7–T1 as C6–C7."""
JOINT_LEVELS = {"upper_neck": UPPER_LEVELS, "lower_neck": LOWER_LEVELS}
MOMENT_GRID = np.linspace(0.0, 3.5, 15)
"""Moments [N·m] at which the lumped rotations are formed and the law is fitted."""
FAILURE_FRACTION = 0.12
"""The data's largest moment as a fraction of failure (10–15 % in the source) [-]."""
ANCHOR_BEYOND_DEG = 10.0
"""Rotation past the last data point where the law reaches the failure level [deg]."""
E_STOP = 0.5
"""Stop energy dissipation, as every stop of the literature set (a choice) [-]."""
EXPERIMENTS = {speed: DATA / "validation" / f"stemper2004_{speed}" for speed in ("1.8", "2.6")}
"""The Stemper 2004 experiment folders (scenario and corridor files)."""
CALIBRATION_SPEED = "1.8"
START_DAMPING = {"upper_neck": 0.1, "lower_neck": 0.5}
"""Start of the damping fit [N·m·s/rad]: the best of a coarse grid (docs/neck.md)."""
DAMPING_BOUNDS = (0.01, 5.0)


@dataclass(frozen=True)
class SideFit:
    """One side (flexion or extension) of one neck joint's sagittal law.

    Attributes:
        k1: linear stiffness [N·m/rad].
        k3: cubic stiffness [N·m/rad³].
        stop: stop onset, the magnitude of the angle [rad].
        k_stop: stop stiffness [N·m/rad²].
        rms: root-mean-square moment residual over the data [N·m].
    """

    k1: float
    k3: float
    stop: float
    k_stop: float
    rms: float

    def moment(self, theta: np.ndarray) -> np.ndarray:
        """Return the law's moment magnitude [N·m] at rotation magnitudes ``theta`` [rad]."""
        excess = np.maximum(theta - self.stop, 0.0)
        return self.k1 * theta + self.k3 * theta**3 + self.k_stop * excess**2


def level_curves(path: Path = NIGHTINGALE) -> dict[tuple[str, str], tuple[np.ndarray, np.ndarray]]:
    """Return each curve of the file as moment magnitudes [N·m] and rotations [deg].

    Keyed by (mode, curve), e.g. ``("EXT", "OC2A")``; magnitudes (extension is negative in
    the file).
    """
    lines = path.read_text().splitlines()
    modes, curves = lines[0].split(";"), lines[1].split(";")
    values = np.array([[float(x) for x in line.split(";")] for line in lines[3:] if line])
    return {
        (modes[i], curves[i]): (np.abs(values[:, i]), np.abs(values[:, i + 1]))
        for i in range(0, values.shape[1], 2)
    }


def joint_rotation(mode: str, joint: str, path: Path = NIGHTINGALE) -> np.ndarray:
    """Return the joint's lumped rotation [rad] at :data:`MOMENT_GRID` (levels in series)."""
    curves = level_curves(path)
    total = np.zeros_like(MOMENT_GRID)
    for curve, count in JOINT_LEVELS[joint].items():
        moment, rotation = curves[mode, curve]
        total += count * np.interp(MOMENT_GRID, moment, rotation)
    return np.radians(total)


def fit_side(rotation: np.ndarray) -> SideFit:
    """Fit the axis law to ``rotation`` [rad] at :data:`MOMENT_GRID` and the failure anchor."""
    anchor = np.array([rotation[-1] + math.radians(ANCHOR_BEYOND_DEG)])
    failure = MOMENT_GRID[-1] / FAILURE_FRACTION

    def residuals(p: np.ndarray) -> np.ndarray:
        law = SideFit(*p, rms=0.0)
        return np.r_[
            law.moment(rotation) - MOMENT_GRID,
            3.0 * MOMENT_GRID[-1] * (law.moment(anchor)[0] - failure) / failure,
        ]

    fit = least_squares(
        residuals,
        [2.0, 5.0, 0.8 * rotation[-1], 100.0],
        bounds=([0.0, 0.0, 0.01, 0.0], [np.inf, np.inf, math.pi / 2, np.inf]),
    )
    law = SideFit(*fit.x, rms=0.0)
    rms = float(np.sqrt(np.mean((law.moment(rotation) - MOMENT_GRID) ** 2)))
    return SideFit(*fit.x, rms=rms)


def neck_tables(damping: dict[str, float]) -> dict[str, dict[str, float]]:
    """Return each neck joint's y-axis law as joints-TOML keys (SI, radians).

    Args:
        damping: ``c`` [N·m·s/rad] of ``upper_neck`` and ``lower_neck``.
    """
    out = {}
    for joint in JOINT_LEVELS:
        flexion, extension = (fit_side(joint_rotation(m, joint)) for m in ("FLEX", "EXT"))
        out[joint] = {
            "k1_neg": extension.k1,
            "k1_pos": flexion.k1,
            "k3_neg": extension.k3,
            "k3_pos": flexion.k3,
            "c": damping[joint],
            "lower": -extension.stop,
            "upper": flexion.stop,
            "k_stop_lower": extension.k_stop,
            "k_stop_upper": flexion.k_stop,
            "e_stop": E_STOP,
        }
    return out


def joint_set_text(damping: dict[str, float], note: str) -> str:
    """Return ``joints_human.toml``: the literature set with the neck's y axes replaced."""
    text = DEFAULT_JOINTS_FILE.read_text()
    for joint, keys in neck_tables(damping).items():
        body = "".join(
            f"{k} = {float(f'{v:.6g}') if abs(v) > 1e-9 else 0.0!r}\n" for k, v in keys.items()
        )
        table = f"[{joint}.y]  # human: θ < 0 extension, θ > 0 flexion\n{body}\n"
        text, count = re.subn(rf"\[{joint}\.y\][^\[]*", table, text, count=1)
        if count != 1:
            raise CalibrationError(f"{DEFAULT_JOINTS_FILE}: no [{joint}.y] table to replace")
    header = (
        "# HUMAN neck joint set, written by `python -m rearimpact.studies.human_neck`"
        f" ({note}).\n# Neck y axes (flexion/extension): derived from Nightingale et al. 2007"
        " segment data\n# (rearimpact/data/sources/nightingale2007), O-C2 in upper_neck,"
        " C2-T1 in lower_neck,\n# reaching the segments' failure level 10 deg past the data;"
        " damping fitted on Stemper\n# 2004 at 1.8 m/s only (docs/neck.md). Every other"
        " joint and axis: joints.toml,\n# whose comments follow (its neck comments describe"
        " the Hybrid III law it replaces).\n#\n"
    )
    return header + text


def scores(result, speed: str) -> dict[str, tuple[float, float]]:
    """Return (share inside, ISO/TS 18571 against the midline) per Stemper curve.

    The scoring of ``rearimpact validate`` (:func:`rearimpact.validation.scoring.score`).
    """
    experiment = load_experiment(EXPERIMENTS[speed])
    out = {}
    for curve in experiment.curves:
        s = score(curve.corridor, result.time, result.channels[curve.channel])
        out[curve.name] = (s.inside, s.iso.overall)
    return out


def run_experiment(joints_file: Path, speed: str):
    """Run the Stemper experiment at ``speed`` with the joint set ``joints_file``."""
    scenario = load_experiment(EXPERIMENTS[speed]).scenario.replace(joints=joints_file)
    return simulate(scenario)


def calibrate(max_evaluations: int = 20) -> tuple[dict[str, float], dict, list[str]]:
    """Fit the two neck dampings on Stemper 1.8 m/s; return them, the scores and a log.

    The objective is the sum over both channels of ``(1 − ISO) + (1 − inside)``, in the
    logarithm of each damping (Nelder–Mead, bounded by :data:`DAMPING_BOUNDS`).
    """
    log: list[str] = []
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "joints_human.toml"

        def objective(x: np.ndarray) -> float:
            c = np.clip(np.exp(x), *DAMPING_BOUNDS)
            damping = dict(zip(JOINT_LEVELS, c.tolist(), strict=True))
            path.write_text(joint_set_text(damping, "calibration trial"))
            s = scores(run_experiment(path, CALIBRATION_SPEED), CALIBRATION_SPEED)
            value = sum((1 - iso) + (1 - inside) for inside, iso in s.values())
            log.append(f"{damping} -> {s} -> {value:.4f}")
            return value

        start = np.log([START_DAMPING[j] for j in JOINT_LEVELS])
        fit = minimize(
            objective,
            start,
            method="Nelder-Mead",
            options={"maxfev": max_evaluations, "xatol": 0.05, "fatol": 1e-3},
        )
    damping = dict(zip(JOINT_LEVELS, np.clip(np.exp(fit.x), *DAMPING_BOUNDS).tolist(), strict=True))
    return damping, fit, log


def main(argv: Sequence[str] | None = None) -> int:
    """Refit the damping (``--out DIR``) or score the shipped set (``--score``)."""
    parser = argparse.ArgumentParser(
        prog="python -m rearimpact.studies.human_neck", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--out", type=Path, help="folder for joints_human.toml and the report")
    parser.add_argument("--max-evaluations", type=int, default=20)
    parser.add_argument(
        "--score",
        action="store_true",
        help="score the shipped joints_human.toml on both Stemper speeds",
    )
    args = parser.parse_args(argv)
    if args.score:
        for speed in EXPERIMENTS:
            role = "calibration" if speed == CALIBRATION_SPEED else "prediction"
            for kind, (inside, iso) in scores(
                run_experiment(JOINT_SETS["human"], speed), speed
            ).items():
                print(
                    f"stemper2004_{speed} ({role}) {kind}: inside {100 * inside:.0f} %, "
                    f"ISO/TS 18571 {iso:.3f}"
                )
        return 0
    if args.out is None:
        parser.error("give --out DIR or --score")
    for name in ("joints_human.toml", "human_neck_calibration.toml"):
        check_file(args.out / name, "--out")
    damping, fit, log = calibrate(args.max_evaluations)
    today = datetime.date.today().isoformat()
    write_text(args.out / "joints_human.toml", joint_set_text(damping, f"fitted {today}"), "--out")
    lines = [
        f'date = "{today}"',
        f'fitted_on = "stemper2004_{CALIBRATION_SPEED}"',
        f"evaluations = {fit.nfev}",
        f"objective = {fit.fun:.6g}",
        "",
        "[damping]",
    ]
    lines += [f"{joint} = {c:.6g}  # [N·m·s/rad]" for joint, c in damping.items()]
    lines += ["", "# trials:"] + [f"# {entry}" for entry in log]
    write_text(args.out / "human_neck_calibration.toml", "\n".join(lines) + "\n", "--out")
    print(f"damping {damping}; wrote {args.out / 'joints_human.toml'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
