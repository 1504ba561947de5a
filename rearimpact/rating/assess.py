"""Rate seats by a protocol: resolve them, run the protocol's pulses in parallel, score, write.

A seat is given as a scenario (a file, or the name of one in ``scenarios/``) that sets the
seat, restraint and occupant; its own pulse must be one of the protocol's, and every other
pulse the protocol needs is run on the same seat with ``[pulse]`` replaced by that pulse.
A seat may instead be given pulse by pulse, as scenarios joined by commas, one per protocol
pulse (``euroncap_medium.toml,euroncap_high.toml``; a comma marks this form, so
``euroncap_medium.toml,`` gives one pulse only); then every pulse must be given. Both are
checked before anything runs (:func:`plan_seats`), and so is ``--out``.

:func:`rate` writes, into a temporary sibling renamed onto ``out`` when complete
(:func:`rearimpact.outputs.replace_directory`): ``rating.json``, ``rating.md``, one
``<pulse>.png`` per pulse (:mod:`rearimpact.rating.plots`) and each run's result in
``results/<seat>_<pulse>/`` (readable by ``rearimpact assess RESULT_DIR``).
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from concurrent.futures import as_completed
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rearimpact.exceptions import ProtocolError, RearImpactError
from rearimpact.outputs import check_target, replace_directory
from rearimpact.rating.protocol import Protocol
from rearimpact.rating.scoring import (
    iihs_rating,
    points_geometry,
    score_criterion,
    score_pulse,
)
from rearimpact.shipped import shipped
from rearimpact.studies.pool import process_pool
from rearimpact.toml_reader import is_name

RATING_FILE = "rating.json"
ALLOWED = "a new or empty directory, or one holding only an earlier rating rearimpact wrote"
PLOTTED = (
    "nic",
    "t1_x_acceleration",
    "upper_neck_fx_forward",
    "upper_neck_fx_magnitude",
    "upper_neck_fz_tension",
)
"""The measures whose time histories the pictures draw."""


@dataclass(frozen=True)
class SeatPlan:
    """One seat to rate: its name and, per protocol pulse, the scenario file and tables."""

    name: str
    runs: dict[str, tuple[Path, dict]]


def _scenario_path(text: str) -> Path:
    """Return the scenario file a seat names: a file, or a name in ``scenarios/``.

    Raises:
        ProtocolError: a directory (such as a result directory), or no such file or name.
    """
    path = Path(text)
    if path.is_file():
        return path.resolve()
    allowed = "allowed: a scenario file or the name of a shipped scenario"
    if path.is_dir():
        raise ProtocolError(
            f"seat {text}: is a directory, not a scenario file (a result "
            f"directory is assessed without --protocol); {allowed}"
        )
    if is_name(text):
        for folder in (Path("scenarios"), shipped("scenarios")):
            candidate = folder / f"{text}.toml"
            if candidate.is_file():
                return candidate.resolve()
        raise ProtocolError(
            f"seat {text}: no such scenario file, nor scenarios/{text}.toml; {allowed}"
        )
    raise ProtocolError(f"seat {text}: no such scenario file; {allowed}")


def _pulse_shape(path: Path, data: dict) -> str:
    shape = data.get("pulse", {}).get("shape") if isinstance(data.get("pulse"), dict) else None
    if not isinstance(shape, str):
        raise ProtocolError(
            f"{path}: pulse.shape is missing; allowed: a scenario with a [pulse] table"
        )
    return shape


def plan_seats(seats: Sequence[str], protocol: Protocol) -> list[SeatPlan]:
    """Resolve and check every seat (module docstring) before any run.

    Raises:
        ProtocolError: a seat not found, a scenario whose pulse is not one of the
            protocol's, a pulse given twice, a seat without a head restraint, or, for a
            seat given per pulse, a missing one.
        ScenarioError: a scenario that does not load (with its pulse replaced).
    """
    from rearimpact.config.scenario import read_scenario_data, scenario_from_data

    allowed = ", ".join(f"{p.scenario_pulse} ({p.name})" for p in protocol.pulses.values())
    plans: list[SeatPlan] = []
    for text in seats:
        given: dict[str, tuple[Path, dict]] = {}
        per_pulse = "," in text
        for part in filter(None, (p.strip() for p in text.split(","))):
            path = _scenario_path(part)
            data = read_scenario_data(path)
            shape = _pulse_shape(path, data)
            pulse = protocol.pulse_of_shape(shape)
            if pulse is None:
                raise ProtocolError(
                    f"{path}: pulse.shape = {shape!r} is not a pulse of "
                    f"{protocol.name}; allowed: {allowed}"
                )
            if pulse.name in given:
                raise ProtocolError(
                    f"seat {text}: two scenarios for the {pulse.name} pulse "
                    f"({given[pulse.name][0]} and {path}); allowed: one each"
                )
            given[pulse.name] = (path, data)
        if not given:
            raise ProtocolError(
                f"seat {text!r}: names no scenario; allowed: a scenario "
                "file or name, or scenarios joined by commas"
            )
        first_path, first = next(iter(given.values()))
        name = str(first.get("name", first_path.stem))
        if per_pulse and len(given) < len(protocol.pulses):
            missing = [p for p in protocol.pulses if p not in given]
            raise ProtocolError(
                f"seat {text}: no scenario for the {', '.join(missing)} pulse of "
                f"{protocol.name}, which needs {', '.join(protocol.pulses)}; allowed: one "
                "scenario per pulse, or one scenario to run every pulse on"
            )
        runs = {}
        for pulse in protocol.pulses.values():
            path, data = given.get(pulse.name, (first_path, first))
            data = {**data, "name": f"{name}_{pulse.name}"}
            if pulse.name not in given:
                data["pulse"] = {"shape": pulse.scenario_pulse}
            scenario = scenario_from_data(data, path)
            if not scenario.seat.headrest or (scenario.rig is not None and not scenario.rig.seated):
                raise ProtocolError(
                    f"{path}: the seat has no head restraint ([seat] headrest "
                    "= false, or a rig without a [seat]); allowed: a seat "
                    "with one, which a rating protocol needs"
                )
            runs[pulse.name] = (path, data)
        if any(p.name == name for p in plans):
            raise ProtocolError(
                f"seat {text}: a second seat named {name!r}; allowed: seats of distinct names"
            )
        plans.append(SeatPlan(name, runs))
    return plans


@dataclass(frozen=True)
class PulseRun:
    """What one run gives the rating: criteria values, geometry, the pictured series."""

    values: dict[str, tuple[float | None, float | None]]
    flags: dict[str, str]
    geometry: dict[str, float]
    time: np.ndarray
    series: dict[str, np.ndarray]
    contact: tuple[float, float] | None
    hrc_window_end: float


def _run_pulse(path: Path, data: dict, criteria: tuple, result_dir: Path) -> PulseRun:
    """Worker: simulate one seat on one pulse, save the result, measure the criteria."""
    from rearimpact.config.scenario import scenario_from_data
    from rearimpact.engine.simulation import simulate
    from rearimpact.rating.geometry import seat_geometry
    from rearimpact.rating.measures import Run

    result = simulate(scenario_from_data(data, path))
    result.save(result_dir)
    run = Run(result)
    values, flags, series = {}, {}, {}
    for c in criteria:
        value = run.measure(c.measure, c.cfc, c.window, c.frame)
        values[c.name] = (value.value, value.time)
        if value.flag is not None:
            flags[c.name] = value.flag
        if c.measure in PLOTTED and value.series is not None:
            series[c.measure] = value.series
    series["headrest_force"] = np.asarray(
        result.channels.get("headrest_force_N", np.zeros_like(run.t))
    )
    return PulseRun(
        values,
        flags,
        seat_geometry(result, str(path)).as_dict(),
        run.t,
        series,
        run.contact,
        run.hrc_window[1],
    )


def check_out(out: str | Path) -> Path:
    """Check ``--out`` before any run (an existing rating may be replaced)."""
    return check_target(out, "--out", ALLOWED)


def rate(
    protocol: Protocol,
    plans: list[SeatPlan],
    out: str | Path,
    workers: int | None = None,
    log: Callable[[str], None] | None = None,
) -> dict:
    """Run every seat's pulses, score them and write the rating into ``out``.

    Returns:
        The rating as written to ``rating.json``.

    Raises:
        RearImpactError: a run failed; the message names the seat and pulse.
    """
    from rearimpact.rating.plots import plot_pulse
    from rearimpact.rating.report import markdown

    rating: dict = {}

    def write(staging: Path) -> None:
        runs = _run_all(protocol, plans, staging / "results", workers, log)
        rating.update(_rating(protocol, plans, runs))
        (staging / RATING_FILE).write_text(
            json.dumps(rating, indent=2, ensure_ascii=False) + "\n", encoding="utf-8"
        )
        (staging / "rating.md").write_text(markdown(rating), encoding="utf-8")
        for pulse in protocol.pulses:
            plot_pulse(
                protocol,
                pulse,
                {plan.name: runs[plan.name][pulse] for plan in plans},
                staging / f"{pulse}.png",
            )

    replace_directory(out, write, "--out", ALLOWED)
    return rating


def _run_all(
    protocol: Protocol,
    plans: list[SeatPlan],
    results: Path,
    workers: int | None,
    log: Callable[[str], None] | None,
) -> dict[str, dict[str, PulseRun]]:
    runs: dict[str, dict[str, PulseRun]] = {plan.name: {} for plan in plans}
    with process_pool(workers) as pool:
        futures = {
            pool.submit(
                _run_pulse, path, data, protocol.criteria_of(pulse), results / data["name"]
            ): (plan.name, pulse)
            for plan in plans
            for pulse, (path, data) in plan.runs.items()
        }
        for future in as_completed(futures):
            seat, pulse = futures[future]
            if future.exception() is not None:
                pool.shutdown(wait=True, cancel_futures=True)
                message = " ".join(
                    f"{type(future.exception()).__name__}: {future.exception()}".split()
                )
                raise RearImpactError(f"assess: seat {seat}, {pulse} pulse failed: {message}")
            runs[seat][pulse] = future.result()
            if log is not None:
                log(f"{seat}: {pulse} pulse done")
    return runs


def _criterion_json(scored, capped_by: tuple[str, ...], flag: str | None) -> dict:
    c = scored.criterion
    caps = scored.reaches_capping and (c.capping_group or c.name) in capped_by
    return {
        "pulse": c.pulse,
        "name": c.name,
        "measure": c.measure,
        "value": scored.value,
        "unit": c.unit,
        "time_ms": None if scored.time is None else scored.time * 1e3,
        "filter": f"CFC {c.cfc}" if c.cfc else "none",
        "window": c.window,
        "frame": c.frame,
        "frame_source": c.frame_source,
        "flag": flag,
        "higher_limit": c.higher_limit,
        "lower_limit": c.lower_limit,
        "capping_limit": c.capping_limit,
        "capping_group": c.capping_group,
        "reaches_capping": scored.reaches_capping,
        "caps_pulse": caps,
        "points": scored.points,
        "max_points": c.max_points if c.scored else None,
        "source": c.provenance.source,
        "checked": c.provenance.checked,
    }


def _rating(
    protocol: Protocol, plans: list[SeatPlan], runs: dict[str, dict[str, PulseRun]]
) -> dict:
    seats = []
    for plan in plans:
        seat_runs = runs[plan.name]
        first = seat_runs[next(iter(protocol.pulses))]
        scores = {
            pulse: score_pulse(
                tuple(
                    score_criterion(c, *seat_runs[pulse].values[c.name])
                    for c in protocol.criteria_of(pulse)
                ),
                spec.max_points or 0.0,
            )
            for pulse, spec in protocol.pulses.items()
        }
        entry = {
            "seat": plan.name,
            "scenarios": {p: str(path) for p, (path, _) in plan.runs.items()},
            "geometry": {"measured_mm": first.geometry},
        }
        entry["criteria"] = [
            _criterion_json(
                s, score.capped_by, seat_runs[s.criterion.pulse].flags.get(s.criterion.name)
            )
            for score in scores.values()
            for s in score.scored
        ]
        entry["flagged"] = [f"{c['pulse']}: {c['name']}" for c in entry["criteria"] if c["flag"]]
        capped_by = [
            f"{pulse}: {name}" for pulse, score in scores.items() for name in score.capped_by
        ]
        entry["capped"], entry["capped_by"] = bool(capped_by), capped_by
        if protocol.kind == "points":
            entry.update(_points_entry(protocol, scores, first.geometry))
        else:
            entry.update(_rating_entry(protocol, scores, first.geometry))
        seats.append(entry)
    return {
        "protocol": protocol.name,
        "title": protocol.title,
        "document": protocol.document,
        "kind": protocol.kind,
        "source": protocol.provenance.source,
        "checked": protocol.provenance.checked,
        "seats": seats,
    }


def _points_entry(protocol: Protocol, scores: dict, measured: dict[str, float]) -> dict:
    geometry = points_geometry(protocol.geometry, measured)
    dynamic = sum(score.points for score in scores.values())
    return {
        "total": geometry.points + dynamic,
        "max": protocol.max_points,
        "dynamic": dynamic,
        "pulses": [
            {
                "pulse": pulse,
                "points": score.points,
                "raw_points": score.raw_points,
                "max_points": score.max_points,
                "capped_by": list(score.capped_by),
            }
            for pulse, score in scores.items()
        ],
        "geometry": {
            "measured_mm": measured,
            "test_position_rules": geometry.rules,
            "test_position": geometry.test_position,
            "lowest_rearmost_credit": geometry.credit,
            "points": geometry.points,
            "max_points": protocol.geometry.max_points,
            "source": protocol.geometry.provenance.source,
            "checked": protocol.geometry.provenance.checked,
        },
        "modifiers": [
            {
                "name": m.name,
                "points": m.points,
                "rule": m.rule,
                "applied": False,
                "why": "not a property a simulation shows (declared by the seat's "
                "maker or found by inspection)",
            }
            for m in protocol.modifiers
        ],
    }


def _rating_entry(protocol: Protocol, scores: dict, measured: dict[str, float]) -> dict:
    (score,) = scores.values()
    values = {s.criterion.name: s.value for s in score.scored}
    outcome = iihs_rating(protocol.rules, values, measured["backset"], measured["below_head_top"])
    rules = protocol.rules
    return {
        "rating": outcome.overall,
        "dynamic_rating": outcome.dynamic,
        "seat_design": "pass" if outcome.seat_design_pass else "fail",
        "neck_force": outcome.neck_force,
        "geometry_rating": outcome.geometry,
        "tested": outcome.tested,
        "total": None,
        "max": None,
        "rules": _rules_json(rules),
    }


def _rules_json(rules) -> dict:
    """The IIHS limits and tables, so that a rating can be re-derived from rating.json."""
    return {
        "seat_design_pass_if_any": [
            {"criterion": name, "at_most": at_most} for name, at_most in rules.seat_design
        ],
        "neck_force": {
            "shear": rules.shear,
            "tension": rules.tension,
            "classes": [
                {"name": name, "shear_at_most": fx, "tension_at_most": fz}
                for name, fx, fz in rules.neck_classes
            ],
            "otherwise": rules.neck_otherwise,
        },
        "dynamic_rating": {
            "pass" if passed else "fail": row for passed, row in rules.dynamic.items()
        },
        "geometry_zones": [
            {"rating": rating, "backset_at_most": b, "below_head_top_at_most": h}
            for rating, b, h in rules.zones
        ],
        "geometry_otherwise": rules.zone_otherwise,
        "tested_geometry": list(rules.tested_geometry),
        "untested": rules.untested,
        "overall": "worse of geometry and dynamic",
    }
