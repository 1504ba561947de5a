"""Step-size convergence of the reported figures (rearimpact.report.convergence).

The rule of ``compare`` on hand-made figures; ``reported_figures`` against what the CLI
summary prints (short runs, no settling); and one full paper run at the shipped step and a
quarter of it, every figure required to agree.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import pytest

import rearimpact
from rearimpact.analysis.injury import injury_criteria
from rearimpact.config.integrator_settings import IntegratorSettings
from rearimpact.report.convergence import (
    Deviation,
    check,
    compare,
    figure_kind,
    format_table,
    quantity,
    refined,
    reported_figures,
    worst,
)
from rearimpact.report.summary import summary_lines

ROOT = Path(__file__).resolve().parents[1]

BASE = {
    "peak head_chest_rotation_deg": 43.3,
    "peak seatback_force_N": 1500.0,
    "peak lap_force_N": 0.0,
    "NIC": 12.0,
    "head-to-torso rotation": 43.3,
    "upper_neck fz max": 540.0,
    "upper_neck fz min": -5.0,
    "head rebound velocity": 1.2,
}


def changed(**values) -> dict[str, float]:
    out = dict(BASE)
    out.update({name.replace("__", " "): v for name, v in values.items()})
    return out


def by_name(deviations: list[Deviation]) -> dict[str, Deviation]:
    return {d.name: d for d in deviations}


# --- the rule -------------------------------------------------------------------------


def test_identical_figures_pass():
    deviations = compare(BASE, dict(BASE))
    assert [d.name for d in deviations] == list(BASE)
    assert all(d.ok and d.difference == 0.0 and d.ratio == 0.0 for d in deviations)


def test_small_changes_within_the_rule_pass():
    fine = changed(
        **{
            "peak head_chest_rotation_deg": 43.38,
            "peak seatback_force_N": 1512.0,
            "NIC": 12.1,
            "head-to-torso rotation": 43.21,
        }
    )
    deviations = by_name(compare(BASE, fine))
    assert all(d.ok for d in deviations.values())
    assert deviations["peak seatback_force_N"].difference == pytest.approx(12.0)
    assert deviations["peak seatback_force_N"].allowed == pytest.approx(15.12)
    assert deviations["head-to-torso rotation"].allowed == 0.1


@pytest.mark.parametrize("name", ["peak head_chest_rotation_deg", "head-to-torso rotation"])
def test_a_rotation_off_by_0_2_deg_fails(name):
    d = by_name(compare(BASE, changed(**{name: BASE[name] + 0.2})))[name]
    assert d.kind == "rotation"
    assert not d.ok
    assert d.difference == pytest.approx(0.2)
    assert d.allowed == 0.1
    assert d.ratio == pytest.approx(2.0)


def test_a_rotation_is_judged_in_degrees_not_relative():
    # 0.2 deg is only 0.5 % of 43 deg, but the rule for rotations is absolute
    big = by_name(compare(BASE, changed(**{"head-to-torso rotation": 43.5})))
    assert not big["head-to-torso rotation"].ok
    # and 0.09 deg of a 1 deg rotation (9 %) passes
    small = by_name(compare({"peak neck_rotation_deg": 1.0}, {"peak neck_rotation_deg": 1.09}))
    assert small["peak neck_rotation_deg"].ok


@pytest.mark.parametrize(
    "name", ["peak seatback_force_N", "NIC", "head rebound velocity", "upper_neck fz max"]
)
def test_a_figure_off_by_2_percent_fails(name):
    d = by_name(compare(BASE, changed(**{name: 1.02 * BASE[name]})))[name]
    assert d.kind == "value"
    assert not d.ok
    assert d.ratio == pytest.approx(2.0 / 1.02)


def test_the_rule_is_symmetric_in_coarse_and_fine():
    fine = changed(**{"peak seatback_force_N": 1515.0})
    forward = by_name(compare(BASE, fine))["peak seatback_force_N"]
    backward = by_name(compare(fine, BASE))["peak seatback_force_N"]
    assert forward.allowed == backward.allowed == pytest.approx(15.15)
    assert forward.ok and backward.ok
    assert forward.difference == -backward.difference


def test_a_near_zero_minimum_is_judged_against_the_channel_magnitude():
    # -5 N -> -8 N is 60 % of the minimum itself, but 0.6 % of the channel's 540 N
    d = by_name(compare(BASE, changed(upper_neck__fz__min=-8.0)))["upper_neck fz min"]
    assert d.ok
    assert d.allowed == pytest.approx(5.4)
    assert quantity("upper_neck fz min") == quantity("upper_neck fz max") == "upper_neck fz"
    # the allowance is the channel's, not unlimited: -5 N -> -11 N (6 N > 5.4 N) fails
    assert not by_name(compare(BASE, changed(upper_neck__fz__min=-11.0)))["upper_neck fz min"].ok


def test_the_pair_scale_is_the_larger_extreme_whichever_sign():
    coarse = {"lumbar fx max": 3.0, "lumbar fx min": -800.0}
    fine = {"lumbar fx max": 9.0, "lumbar fx min": -802.0}
    deviations = by_name(compare(coarse, fine))
    assert deviations["lumbar fx max"].allowed == pytest.approx(8.02)
    assert deviations["lumbar fx max"].ok
    assert deviations["lumbar fx min"].ok


def test_a_zero_force_passes_while_zero_and_fails_when_it_appears():
    assert by_name(compare(BASE, BASE))["peak lap_force_N"].ok
    d = by_name(compare(BASE, changed(**{"peak lap_force_N": 40.0})))["peak lap_force_N"]
    assert not d.ok
    assert d.allowed == pytest.approx(0.4)


def test_a_criterion_missing_in_one_run_is_a_deviation():
    nan = changed(NIC=math.nan)  # the summary said "not available"
    absent = {k: v for k, v in BASE.items() if k != "NIC"}
    for coarse, fine in ((nan, BASE), (BASE, nan), (absent, BASE), (BASE, absent)):
        d = by_name(compare(coarse, fine))["NIC"]
        assert not d.ok
        assert math.isnan(d.difference)
        assert d.ratio == math.inf
    assert worst(compare(nan, BASE)).name == "NIC"


def test_a_criterion_missing_in_both_runs_passes():
    coarse = {**BASE, "HIC36": math.nan}
    d = by_name(compare(coarse, dict(coarse)))["HIC36"]
    assert d.ok
    assert d.ratio == 0.0


def test_figures_only_the_fine_run_has_come_last():
    fine = {**BASE, "T-HRC start": 0.05}
    deviations = compare(BASE, fine)
    assert deviations[-1].name == "T-HRC start"
    assert not deviations[-1].ok


def test_tolerances_are_parameters():
    fine = changed(NIC=12.3, **{"head-to-torso rotation": 43.6})
    strict = by_name(compare(BASE, fine))
    loose = by_name(compare(BASE, fine, rel=0.05, deg=0.5))
    assert not strict["NIC"].ok and not strict["head-to-torso rotation"].ok
    assert loose["NIC"].ok and loose["head-to-torso rotation"].ok


def test_worst_and_table():
    fine = changed(NIC=12.3, **{"head-to-torso rotation": 43.35})
    deviations = compare(BASE, fine)
    assert worst(deviations).name == "NIC"
    assert worst([]) is None
    table = format_table(deviations)
    assert len(table) == 1 + len(deviations)
    assert any(line.startswith("NIC") and line.endswith("FAIL") for line in table)
    assert format_table(deviations, only_failures=True)[1:] == [
        line for line in table if "FAIL" in line
    ]


def test_figure_kind():
    assert figure_kind("peak chest_rotation_deg") == "rotation"
    assert figure_kind("head-to-torso rotation") == "rotation"
    for name in (
        "peak head_accel_g",
        "peak headrest_force_N",
        "NIC",
        "Nkm",
        "HIC15",
        "T1 x-acceleration",
        "lower_neck my max",
        "head rebound velocity",
    ):
        assert figure_kind(name) == "value", name


# --- refinement -----------------------------------------------------------------------


@pytest.fixture(scope="module")
def scenario():
    return rearimpact.load_scenario(ROOT / "scenarios" / "no_headrest_09deg.toml")


def test_refined_quarters_the_rk4_step(scenario):
    fine = refined(scenario)
    assert scenario.integrator.method == "rk4"
    assert fine.integrator.step == pytest.approx(scenario.integrator.step / 4)
    assert fine.replace(integrator=scenario.integrator) == scenario
    assert refined(scenario, 2).integrator.step == pytest.approx(scenario.integrator.step / 2)


def test_refined_tightens_dopri5_tolerances_100x(scenario):
    adaptive = scenario.replace(integrator=IntegratorSettings("dopri5", 1e-4, 1e-5, 1e-7))
    fine = refined(adaptive).integrator
    assert fine.rtol == pytest.approx(1e-7)
    assert fine.atol == pytest.approx(1e-9)
    assert (fine.method, fine.step, fine.max_step, fine.min_step) == (
        "dopri5",
        1e-4,
        adaptive.integrator.max_step,
        adaptive.integrator.min_step,
    )


@pytest.mark.parametrize("factor", [0, -4, math.nan, math.inf])
def test_refined_rejects_a_bad_factor(scenario, factor):
    with pytest.raises(ValueError, match="factor"):
        refined(scenario, factor)


# --- reported_figures covers the summary ----------------------------------------------

LINE = re.compile(r"^  (?P<name>.+?)\s+(?P<rest>[+-]?(?:\d|nan|inf)\S*.*|not available: .*)$")
NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*(?:e[+-]?\d+)?|nan|inf)")


def printed_figures(lines: list[str]) -> dict[str, float]:
    """The figures of a run summary, parsed from its text: {name: value, NaN if n/a}."""
    out: dict[str, float] = {}
    for line in lines:
        if not line.startswith("  "):
            continue  # pulse, criteria header, energy residual, integrator
        match = LINE.match(line)
        assert match, f"unparsed summary line: {line!r}"
        name, rest = match["name"], match["rest"]
        if rest.startswith("not available"):
            out[name] = math.nan
        elif re.match(rf"{NUMBER.pattern} / {NUMBER.pattern} ", rest):
            hi, lo = NUMBER.findall(rest)[:2]
            out[f"{name} max"], out[f"{name} min"] = float(hi), float(lo)
        else:
            out[name] = float(NUMBER.match(rest).group())
    return out


@pytest.fixture(scope="module", params=[0.02, 0.2], ids=["20ms", "200ms"])
def short_run(request):
    scenario = rearimpact.load_scenario(ROOT / "scenarios" / "headrest_22deg.toml").replace(
        duration=request.param, settle_time=0.0
    )
    return rearimpact.simulate(scenario)


def test_reported_figures_are_what_the_summary_prints(short_run):
    printed = printed_figures(summary_lines(short_run))
    figures = reported_figures(short_run)
    assert set(printed) == set(figures)
    for name, value in printed.items():
        if math.isnan(value):
            assert math.isnan(figures[name]), name
        else:
            # the summary prints 3 decimals (peaks) or 4 significant digits (criteria)
            assert figures[name] == pytest.approx(value, rel=1e-3, abs=1e-3), name


def test_a_long_enough_run_reports_every_criterion(short_run):
    figures = reported_figures(short_run)
    if short_run.time[-1] < 0.15:
        assert math.isnan(figures["NIC"])  # window not inside the record: "not available"
        return
    for name in (
        "NIC",
        "Nkm",
        "Nij",
        "HIC15",
        "HIC36",
        "T1 x-acceleration",
        "head-to-torso rotation",
        "head rebound velocity",
        "peak headrest_force_N",
        "peak lap_force_N",
        "peak head_accel_g",
        "peak chest_accel_g",
        *(
            f"{s} {c} {e}"
            for s in ("upper_neck", "lower_neck", "lumbar")
            for c in ("fx", "fz", "my")
            for e in ("max", "min")
        ),
    ):
        assert math.isfinite(figures[name]), name


def test_every_criterion_in_degrees_is_judged_as_a_rotation(short_run):
    criteria = injury_criteria(short_run)
    for name, c in criteria.values.items():
        assert (figure_kind(name) == "rotation") == (c.unit == "deg"), name


# --- the shipped settings are converged -----------------------------------------------


@pytest.mark.slow
@pytest.mark.parametrize("name", ["no_headrest_09deg", "dv_6.4"])
def test_paper_scenario_is_converged_at_the_shipped_step(name):
    """A paper run at the shipped RK4 step against a quarter of it: no_headrest_09deg had
    NIC 5 % apart at the old 0.1 ms step; dv_6.4 had HIC15 2.1 % apart (a head striking
    the headrest at 4 m/s) before the contact damping built up over ``damping_depth``."""
    deviations = check(ROOT / "scenarios" / f"{name}.toml")
    failed = [d for d in deviations if not d.ok]
    w = worst(deviations)
    assert not failed, (
        f"{len(failed)} of {len(deviations)} figures not converged (worst {w.name}: "
        f"{w.coarse:.5g} -> {w.fine:.5g}, {100 * w.ratio:.0f} % of the allowance):\n"
        + "\n".join(format_table(failed))
    )
