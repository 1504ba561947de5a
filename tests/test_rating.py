"""Seat rating: the protocols' rules against hand-worked examples, the strict protocol
reader, and the command line's bad-input answers (all before any run).

Every expected number below is worked by hand from the limits in the protocol files
(rearimpact/data/protocols/), not taken from the code's output.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from rearimpact.exceptions import ProtocolError
from rearimpact.rating.protocol import load_protocol, protocol_names
from rearimpact.rating.scoring import (
    iihs_rating,
    points_geometry,
    reaches,
    score_criterion,
    score_pulse,
    sliding_points,
)

ROOT = Path(__file__).resolve().parents[1]
G0 = 9.80665  # [m/s^2] standard gravity, the g of the T1 criterion
EURO = load_protocol("euroncap-2026")
IIHS = load_protocol("iihs")


def medium(name: str):
    return EURO.criterion("medium", name)


def test_every_shipped_protocol_loads_and_every_limit_has_a_source():
    for name in protocol_names():
        protocol = load_protocol(name)
        assert protocol.criteria, name
        assert all(c.provenance.source for c in protocol.criteria), name


@pytest.mark.parametrize(
    ("nic", "points"),
    [
        (11.0, 0.5),  # exactly at the higher limit: full points
        (24.0, 0.0),  # exactly at the lower limit: none
        (17.5, 0.5 * (24 - 17.5) / 13),  # between: 0.5 x 6.5 / 13 = 0.25
        (20.32, 0.5 * (24 - 20.32) / 13),  # 0.14154
        (-3.0, 0.5),  # below zero counts as zero: full points
        (30.0, 0.0),  # past the lower limit
    ],
)
def test_medium_nic_sliding_scale_by_hand(nic, points):
    assert score_criterion(medium("NIC"), nic, None).points == pytest.approx(points, abs=1e-12)


def test_sliding_scale_of_a_height_whose_higher_limit_is_above_the_lower():
    """Euro NCAP effective height: 1 at 825 mm, 0 at 790 mm; 807.5 mm is half way."""
    assert sliding_points(807.5, 825.0, 790.0, 1.0) == pytest.approx(0.5)
    assert sliding_points(830.0, 825.0, 790.0, 1.0) == 1.0
    assert sliding_points(790.0, 825.0, 790.0, 1.0) == 0.0


def test_equal_limits_are_a_step_the_limit_itself_scoring_zero():
    """Backset: 1 below 45 mm, else 0."""
    assert sliding_points(44.9, 45.0, 45.0, 1.0) == 1.0
    assert sliding_points(45.0, 45.0, 45.0, 1.0) == 0.0


def _medium_pulse(**values):
    """Score the medium pulse with every criterion at 0 except ``values`` (by name)."""
    named = {c.name: values.get(c.name, 0.0) for c in EURO.criteria_of("medium")}
    named.setdefault("T-HRC start", 60.0)
    named.update({k: v for k, v in values.items()})
    scored = tuple(score_criterion(c, named[c.name], None) for c in EURO.criteria_of("medium"))
    return score_pulse(scored, 1.5)


def test_medium_pulse_sum_by_hand():
    """NIC 17.5 (0.25), +Fx 110 N (0.5 x 80/160 = 0.25), Fz 555 N (0.5 x 195/390 = 0.25)."""
    score = _medium_pulse(**{"NIC": 17.5, "upper neck Fx": 110.0, "upper neck Fz": 555.0})
    assert score.capped_by == ()
    assert score.points == pytest.approx(0.75, abs=1e-12)


def test_a_value_past_a_capping_limit_gives_the_pulse_nothing():
    """NIC 27.5 >= 27 caps the medium pulse, though Fx and Fz earn full points."""
    score = _medium_pulse(**{"NIC": 27.5, "upper neck Fx": 10.0, "upper neck Fz": 100.0})
    assert score.raw_points == pytest.approx(1.0)
    assert score.capped_by == ("NIC",) and score.points == 0.0
    at_limit = _medium_pulse(**{"head rebound velocity": 5.2})
    assert at_limit.capped_by == ("head rebound velocity",)  # reaching the limit caps
    below = _medium_pulse(**{"head rebound velocity": 5.19})
    assert below.capped_by == () and below.points == pytest.approx(1.5)


def test_the_t1_capping_needs_both_t1_and_a_late_contact():
    """Medium: T1 >= 15.55 g caps only together with T-HRC(start) >= 92 ms."""
    assert _medium_pulse(**{"T1 x-acceleration": 16.0, "T-HRC start": 80.0}).capped_by == ()
    assert _medium_pulse(**{"T1 x-acceleration": 15.0, "T-HRC start": 95.0}).capped_by == ()
    assert _medium_pulse(**{"T1 x-acceleration": 16.0, "T-HRC start": 95.0}).capped_by == (
        "T1 and T-HRC",
    )
    assert reaches(None, 92.0)  # no contact at all: it never starts before 92 ms


def test_geometry_score_by_hand():
    """Height 807.5 mm (0.5) and backset 40 mm (1): worse 0.5, plus 0.5 credit = 1.0.
    Height 830 mm, backset 65 mm: test position 0 (backset >= 45), credit 0.5 (>= 790 mm,
    <= 70 mm). Backset 75 mm: no credit, 0 points."""
    score = points_geometry(EURO.geometry, {"effective_height": 807.5, "backset": 40.0})
    assert (score.test_position, score.credit, score.points) == pytest.approx((0.5, 0.5, 1.0))
    score = points_geometry(EURO.geometry, {"effective_height": 830.0, "backset": 65.0})
    assert (score.test_position, score.credit, score.points) == pytest.approx((0.0, 0.5, 0.5))
    score = points_geometry(EURO.geometry, {"effective_height": 830.0, "backset": 75.0})
    assert score.points == 0.0


def test_iihs_example_is_consistent_with_the_files_rules():
    """A consistency check, not a validation: 2005 Subaru Impreza WRX (seat-neck-data.md §5,
    the stored IIHS page): backset 85 mm, 45 mm below the head top; T1 9.9 g, contact
    101 ms, "Pass/fail: Fail"; shear 137 N, tension 678 N; "Force rating: 2".

    Only "Fail" is checked against the page (both values past 9.5 g and 70 ms). The page
    prints no dynamic or overall rating in its text and does not define "force rating";
    137 N / 678 N are low by the file's bounds, so "2" cannot be the neck class on a
    low = 1 scale and is left unread. The fail + low = marginal row of the file's table was
    fitted to this same example, so the dynamic and overall ratings below only restate the
    file's (unchecked) rules.
    """
    values = {
        "T1 x-acceleration": 9.9,
        "head restraint contact time": 101.0,
        "upper neck shear": 137.0,
        "upper neck tension": 678.0,
    }
    rating = iihs_rating(IIHS.rules, values, backset=85.0, below_head_top=45.0)
    assert not rating.seat_design_pass
    assert rating.neck_force == "low"
    assert rating.geometry == "acceptable"
    assert (rating.dynamic, rating.overall) == ("marginal", "marginal")


def test_iihs_rules_by_hand():
    """One seat-design test met passes; marginal geometry is not tested and is poor."""
    values = {
        "T1 x-acceleration": 12.0,
        "head restraint contact time": 65.0,
        "upper neck shear": 400.0,
        "upper neck tension": 500.0,
    }
    rating = iihs_rating(IIHS.rules, values, backset=50.0, below_head_top=30.0)
    assert rating.seat_design_pass and rating.neck_force == "moderate"
    assert (rating.dynamic, rating.geometry, rating.overall) == ("acceptable", "good", "acceptable")
    poor = iihs_rating(IIHS.rules, values, backset=100.0, below_head_top=30.0)
    assert (poor.geometry, poor.tested, poor.overall) == ("marginal", False, "poor")


def _protocol_file(tmp_path: Path, old: str, new: str) -> Path:
    text = (ROOT / "rearimpact/data/protocols/euroncap-2026.toml").read_text(encoding="utf-8")
    assert text.count(old) >= 1, old
    path = tmp_path / "euroncap-2026.toml"
    path.write_text(text.replace(old, new, 1), encoding="utf-8")
    return path


@pytest.mark.parametrize(
    ("old", "new", "parts"),
    [
        ("cfc = 60\n", "cfc = 61\n", ("criteria[0].cfc = 61", "60, 180, 600, 1000")),
        ("higher_limit = 11.0", "higher_limit = 30.0", ("criteria[0].lower_limit", "> higher")),
        ('measure = "nic"', 'measure = "nicc"', ("criteria[0].measure", "allowed")),
        (
            "max_points = 0.5\n",
            "max_points = 0.5\nlimit = 3\n",
            ("unknown key 'criteria[0].limit'",),
        ),
        (
            'scenario_pulse = "euroncap_high"',
            'scenario_pulse = "euroncap_hgh"',
            ("pulses.high.scenario_pulse",),
        ),
        (
            "checked = false\n\n[pulses.medium]",
            'checked = "no"\n\n[pulses.medium]',
            ("protocol.checked", "true or false"),
        ),
        ("max_points = 1.5\n", "max_points = 1.0\n", ("pulses.medium.max_points = 1", "1.5")),
        ("max_points = 4.0", "max_points = 5.0", ("protocol.max_points = 5", "together, 4")),
    ],
)
def test_a_bad_protocol_file_is_one_line_naming_file_and_key(tmp_path, old, new, parts):
    path = _protocol_file(tmp_path, old, new)
    with pytest.raises(ProtocolError) as info:
        load_protocol(path)
    message = str(info.value)
    assert "\n" not in message and str(path) in message, message
    for part in parts:
        assert part in message, message


def test_an_empty_geometry_rule_list_is_refused(tmp_path):
    """``test_position = []`` would leave the worse of no rules to take after every run."""
    text = (ROOT / "rearimpact/data/protocols/euroncap-2026.toml").read_text(encoding="utf-8")
    start = text.index("[[geometry.test_position]]")
    end = text.index("[geometry.lowest_rearmost]")
    path = _protocol_file(tmp_path, text[start:end], "test_position = []\n\n")
    with pytest.raises(
        ProtocolError,
        match=r"geometry.test_position = \[\]; allowed: one or "
        "more",
    ):
        load_protocol(path)


def test_two_pulses_of_one_scenario_pulse_are_refused(tmp_path):
    path = _protocol_file(
        tmp_path, 'scenario_pulse = "euroncap_high"', 'scenario_pulse = "euroncap_medium"'
    )
    with pytest.raises(
        ProtocolError,
        match="pulses.high.scenario_pulse = 'euroncap_medium'; "
        r"allowed: a shape no other pulse runs \(pulses.medium runs it\)",
    ):
        load_protocol(path)


def _iihs_file(tmp_path: Path, old: str, new: str) -> Path:
    text = (ROOT / "rearimpact/data/protocols/iihs-2008.toml").read_text(encoding="utf-8")
    assert text.count(old) == 1, old
    path = tmp_path / "iihs-2008.toml"
    path.write_text(text.replace(old, new), encoding="utf-8")
    return path


@pytest.mark.parametrize(
    ("old", "new", "match"),
    [
        (
            '{ name = "moderate", shear_at_most = 730.0',
            '{ name = "low", shear_at_most = 730.0',
            r"neck_force.classes = \['low', 'low', 'high'\]; allowed: each of low, moderate, high",
        ),
        (
            '{ name = "low", shear_at_most = 340.0',
            '{ name = "moderate", shear_at_most = 340.0',
            r"neck_force.classes = \['moderate', 'moderate', 'high'\]",
        ),
        (
            "shear_at_most = 730.0",
            "shear_at_most = 300.0",
            r"neck_force.classes\[1\] = \[300.0, 1130.0\]; allowed: every limit above",
        ),
        (
            '{ rating = "marginal", backset_at_most = 110.0',
            '{ rating = "good", backset_at_most = 110.0',
            r"geometry.zones = \['good', 'acceptable', 'good', 'poor'\]",
        ),
        (
            "below_head_top_at_most = 100.0",
            "below_head_top_at_most = 80.0",
            r"geometry.zones\[2\] = \[110.0, 80.0\]; allowed: every limit above",
        ),
    ],
)
def test_iihs_classes_and_zones_once_in_order_with_increasing_limits(tmp_path, old, new, match):
    with pytest.raises(ProtocolError, match=match):
        load_protocol(_iihs_file(tmp_path, old, new))


def _cli(capsys, *argv: str) -> tuple[int, str]:
    from rearimpact.cli import main

    status = main(list(argv))
    return status, capsys.readouterr().err


def test_assess_unknown_protocol_is_one_line_exit_2(capsys, tmp_path):
    status, err = _cli(
        capsys,
        "assess",
        "typical_modern",
        "--protocol",
        "euroncap-2099",
        "--out",
        str(tmp_path / "o"),
    )
    assert status == 2 and err.count("\n") == 1 and "euroncap-2026" in err, err
    assert not (tmp_path / "o").exists()


def test_assess_a_scenario_whose_pulse_is_not_the_protocols(capsys, tmp_path):
    status, err = _cli(
        capsys, "assess", "viano_22deg", "--protocol", "euroncap-2026", "--out", str(tmp_path / "o")
    )
    assert status == 2 and err.count("\n") == 1, err
    assert "pulse.shape = 'half_sine' is not a pulse of euroncap-2026" in err, err
    assert not (tmp_path / "o").exists()


def test_assess_a_seat_given_per_pulse_without_the_high_pulse(capsys, tmp_path):
    status, err = _cli(
        capsys,
        "assess",
        "euroncap_medium,",
        "--protocol",
        "euroncap-2026",
        "--out",
        str(tmp_path / "o"),
    )
    assert status == 2 and err.count("\n") == 1, err
    assert "no scenario for the high pulse" in err, err
    assert not (tmp_path / "o").exists()


def test_a_seat_without_a_head_restraint_is_refused_before_any_run(capsys, tmp_path):
    seat = tmp_path / "nohr.toml"
    seat.write_text(
        f'name = "nohr"\nbase = "{ROOT / "scenarios/bases/typical_modern.toml"}"\n'
        '[pulse]\nshape = "euroncap_medium"\n[seat]\nheadrest = false\n'
    )
    status, err = _cli(
        capsys, "assess", str(seat), "--protocol", "iihs", "--out", str(tmp_path / "o")
    )
    assert status == 2 and err.count("\n") == 1, err
    assert f"{seat}: the seat has no head restraint" in err and "failed" not in err, err
    assert not (tmp_path / "o").exists()


def test_a_directory_given_as_a_seat_is_named_as_one(capsys, tmp_path):
    status, err = _cli(
        capsys, "assess", str(tmp_path), "--protocol", "iihs", "--out", str(tmp_path / "o")
    )
    assert status == 2 and f"seat {tmp_path}: is a directory, not a scenario file" in err, err
    assert "scenarios//" not in err


def test_assess_protocol_needs_out(capsys):
    status, err = _cli(capsys, "assess", "typical_modern", "--protocol", "iihs")
    assert status == 2 and "--out" in err, err


def _capped_by_hand(criteria: list[dict]) -> list[str]:
    """What caps a pulse, from rating.json's written values and limits alone: a criterion
    without a group at or past its capping limit (no contact reaches a contact-time
    limit), or a group all of whose members are."""

    def reached(c: dict) -> bool:
        return c["value"] is None or c["value"] >= c["capping_limit"]

    capping = [c for c in criteria if c["capping_limit"] is not None]
    alone = [c["name"] for c in capping if c["capping_group"] is None and reached(c)]
    groups = {c["capping_group"] for c in capping if c["capping_group"] is not None}
    return alone + [
        g for g in groups if all(reached(c) for c in capping if c["capping_group"] == g)
    ]


def test_euro_ncap_capping_rederived_from_rating_json():
    """Medium: NIC 28 >= 27 caps; T1 16 g >= 15.55 with T-HRC 95 >= 92 ms caps as a group;
    high: all below, so it keeps its points."""
    medium = {c.name: 0.0 for c in EURO.criteria_of("medium")}
    medium.update({"NIC": 28.0, "T1 x-acceleration": 16.0, "T-HRC start": 95.0})
    high = {c.name: 0.0 for c in EURO.criteria_of("high")}
    high["T-HRC start"] = 60.0
    seat = _rating_json(
        EURO,
        {"medium": medium, "high": high},
        {"backset": 40.0, "effective_height": 830.0, "below_head_top": 0.0},
    )["seats"][0]
    by_pulse = {p["pulse"]: p for p in seat["pulses"]}
    for pulse in ("medium", "high"):
        own = [c for c in seat["criteria"] if c["pulse"] == pulse]
        assert sorted(by_pulse[pulse]["capped_by"]) == sorted(_capped_by_hand(own))
    assert sorted(
        _capped_by_hand([c for c in seat["criteria"] if c["pulse"] == "medium"])
    ) == sorted(["NIC", "T1 and T-HRC"])
    assert by_pulse["medium"]["points"] == 0.0 and by_pulse["high"]["points"] == 1.5


@pytest.fixture(scope="module")
def euroncap_rating(tmp_path_factory) -> tuple[dict, Path]:
    """``assess typical_modern typical_modern_rigid --protocol euroncap-2026``, run once."""
    from rearimpact.cli import main

    out = tmp_path_factory.mktemp("euroncap") / "o"
    status = main(
        [
            "assess",
            "typical_modern",
            "typical_modern_rigid",
            "--protocol",
            "euroncap-2026",
            "--out",
            str(out),
            "--workers",
            "2",
        ]
    )
    assert status == 0
    return json.loads((out / "rating.json").read_text(encoding="utf-8")), out


@pytest.mark.slow
def test_rating_json_points_rederived(euroncap_rating):
    """The issue's check: every criterion's points re-derived from rating.json's own value
    and limits by the sliding-scale formula, each pulse's capping and sum, the total."""
    rating, out = euroncap_rating
    for seat in rating["seats"]:
        for c in seat["criteria"]:
            if c["higher_limit"] is not None:
                hand = c["max_points"] * min(
                    1.0,
                    max(
                        0.0,
                        (c["lower_limit"] - c["value"]) / (c["lower_limit"] - c["higher_limit"]),
                    ),
                )
                assert c["points"] == pytest.approx(hand, abs=1e-12), c
        for pulse in seat["pulses"]:
            own = [c for c in seat["criteria"] if c["pulse"] == pulse["pulse"]]
            capped = _capped_by_hand(own)
            assert sorted(pulse["capped_by"]) == sorted(capped), (pulse, capped)
            expect = 0.0 if capped else sum(c["points"] or 0.0 for c in own)
            assert pulse["points"] == pytest.approx(expect, abs=1e-12)
        assert seat["total"] == pytest.approx(seat["dynamic"] + seat["geometry"]["points"])
    assert (out / "medium.png").is_file() and (out / "high.png").is_file()


@pytest.mark.slow
@pytest.mark.xfail(
    strict=True,
    reason=(
        "known miss, docs/rating.md: the yielding recliner turns the head restraint away from "
        "the head (T-HRC 81 ms against 52 ms rigid), so NIC and upper-neck Fx are higher than on "
        "the rigid seat of the same 55 mm backset; strict, so a model that meets it is noticed"
    ),
)
def test_the_typical_seat_scores_above_its_rigid_twin(euroncap_rating):
    """The issue's expectation: the typical (yielding) seat scores above the rigid one."""
    typical, rigid = euroncap_rating[0]["seats"]
    assert typical["total"] > rigid["total"]


class _Record:
    """A stand-in result: 0-100 ms at 0.1 ms, constant accelerations, no head-restraint
    contact (so the NIC window is the first 150 ms, here the whole record)."""

    def __init__(self, **channels):
        import numpy as np

        self.time = np.linspace(0.0, 0.1, 1001)
        self.channels = {k: np.full(self.time.size, v) for k, v in channels.items()}
        self.metadata, self.body_names = {}, ["head"]
        x = -0.5 * self.time  # the head still moving rearward at 0.5 m/s at the end
        self.com_position = np.zeros((self.time.size, 1, 3))
        self.com_position[:, 0, 0] = x
        self.com_velocity = np.zeros((self.time.size, 1, 3))
        self.com_velocity[:, 0, 0] = -0.5


SENSOR_AND_VEHICLE = _Record(
    head_cg_ax_m_s2=10.0, t1_ax_t1_m_s2=30.0, head_cg_ax_vehicle_m_s2=10.0, t1_ax_vehicle_m_s2=20.0
)


@pytest.mark.parametrize(
    ("frame", "nic", "t1_g"),
    [
        ("sensor", 0.2 * 20.0 + (20.0 * 0.1) ** 2, 30.0 / G0),  # a_rel 20 m/s^2, v_rel 2 m/s
        ("vehicle", 0.2 * 10.0 + (10.0 * 0.1) ** 2, 20.0 / G0),  # a_rel 10 m/s^2, v_rel 1 m/s
    ],
)
def test_nic_and_t1_read_the_frame_the_protocol_names(frame, nic, t1_g):
    """By hand: constant accelerations pass the CFC 60 filter unchanged, NIC = 0.2 a_rel +
    (a_rel t)^2 peaks at 100 ms; the sensor frame reads the head along its own x and T1
    along the chest's, the vehicle frame both along the vehicle's x."""
    from rearimpact.rating.measures import Run

    run = Run(SENSOR_AND_VEHICLE)
    value = run.measure("nic", 60, "t_hrc_end", frame)
    assert value.value == pytest.approx(nic, rel=1e-6)
    assert run.measure("t1_x_acceleration", 60, "t_hrc_end", frame).value == pytest.approx(
        t1_g, rel=1e-6
    )
    assert value.flag is not None and "record's end (t = 100.0 ms)" in value.flag


def test_the_shipped_protocols_read_sensor_frames():
    """Euro NCAP and IIWPG state the dummy accelerometers' own axes (protocol files)."""
    framed = [
        c for p in (EURO, IIHS) for c in p.criteria if c.measure in ("nic", "t1_x_acceleration")
    ]
    assert len(framed) == 5 and all(c.frame == "sensor" and c.frame_source for c in framed)


def test_a_head_still_moving_rearward_is_a_flagged_zero_rebound_not_an_abort():
    from rearimpact.rating.measures import Run

    value = Run(SENSOR_AND_VEHICLE).measure("head_rebound_velocity", None, "record")
    assert value.value == 0.0
    assert "still moving rearward at the record's end (t = 100.0 ms)" in value.flag


def _rating_json(protocol, values: dict[str, dict], geometry: dict[str, float]) -> dict:
    """rating.json's content for one seat whose criteria have ``values`` (by pulse, name)."""
    import numpy as np

    from rearimpact.rating.assess import PulseRun, SeatPlan, _rating

    runs = {
        pulse: PulseRun(
            {n: (v, None) for n, v in named.items()}, {}, geometry, np.zeros(2), {}, None, 0.0
        )
        for pulse, named in values.items()
    }
    plan = SeatPlan("seat", {pulse: (Path(f"{pulse}.toml"), {}) for pulse in values})
    return json.loads(json.dumps(_rating(protocol, [plan], {"seat": runs})))


def _iihs_from_json(seat: dict) -> str:
    """Re-derive the IIHS overall rating from rating.json's entry alone (no project code)."""
    rules, value = seat["rules"], {c["name"]: c["value"] for c in seat["criteria"]}
    passed = any(
        value[t["criterion"]] is not None and value[t["criterion"]] <= t["at_most"]
        for t in rules["seat_design_pass_if_any"]
    )
    neck = rules["neck_force"]
    shear, tension = value[neck["shear"]] or 0.0, value[neck["tension"]] or 0.0
    klass = next(
        (
            c["name"]
            for c in neck["classes"]
            if shear <= c["shear_at_most"] and tension <= c["tension_at_most"]
        ),
        neck["otherwise"],
    )
    dynamic = rules["dynamic_rating"]["pass" if passed else "fail"][klass]
    m = seat["geometry"]["measured_mm"]
    zone = next(
        (
            z["rating"]
            for z in rules["geometry_zones"]
            if m["backset"] <= z["backset_at_most"]
            and m["below_head_top"] <= z["below_head_top_at_most"]
        ),
        rules["geometry_otherwise"],
    )
    order = ["good", "acceptable", "marginal", "poor"]
    if zone not in rules["tested_geometry"]:
        return rules["untested"]
    return max(zone, dynamic, key=order.index)


@pytest.mark.parametrize(
    ("values", "geometry", "hand"),
    [
        # T1 9.0 <= 9.5 g passes; |Fx| 400 N > 340: moderate; pass + moderate = acceptable;
        # backset 60 <= 70, 50 <= 60 mm: good; overall the worse: acceptable.
        (
            {
                "T1 x-acceleration": 9.0,
                "head restraint contact time": 80.0,
                "upper neck shear": 400.0,
                "upper neck tension": 500.0,
            },
            {"backset": 60.0, "below_head_top": 50.0, "effective_height": 0.0},
            "acceptable",
        ),
        # 12 g and 90 ms fail; 800 N > 730: high; fail + high = poor.
        (
            {
                "T1 x-acceleration": 12.0,
                "head restraint contact time": 90.0,
                "upper neck shear": 800.0,
                "upper neck tension": 500.0,
            },
            {"backset": 60.0, "below_head_top": 50.0, "effective_height": 0.0},
            "poor",
        ),
        # passes and low (good dynamic), but backset 95 mm is past 90: marginal, untested: poor.
        (
            {
                "T1 x-acceleration": 9.0,
                "head restraint contact time": 60.0,
                "upper neck shear": 100.0,
                "upper neck tension": 300.0,
            },
            {"backset": 95.0, "below_head_top": 50.0, "effective_height": 0.0},
            "poor",
        ),
    ],
)
def test_an_iihs_rating_is_rederived_from_rating_json_alone(values, geometry, hand):
    """rating.json carries every IIHS limit and table (9.5 g, 70 ms, 340/730/1130 N, the
    zones): the entry alone gives the rating, and it is the hand-worked one."""
    seat = _rating_json(IIHS, {"iiwpg": values}, geometry)["seats"][0]
    limits = seat["rules"]
    assert [t["at_most"] for t in limits["seat_design_pass_if_any"]] == [9.5, 70.0]
    assert [
        (c["shear_at_most"], c["tension_at_most"]) for c in limits["neck_force"]["classes"]
    ] == [(340.0, 730.0), (730.0, 1130.0)]
    assert _iihs_from_json(seat) == seat["rating"] == hand


BACK = math.radians(25.0)
"""The hand-built seat's seatback angle [rad]; the restraint face is parallel to it."""


def _hand_built_seat(spheres: list[dict]) -> SimpleNamespace:
    """A stand-in result: head ``spheres`` (B1, on joint 2), a restraint face through
    (-0.30, 0, 0.65) parallel to a 25 deg seatback, top 0.125 m up it, hips at x 0.10,
    z 0.07 (m)."""
    normal = [math.cos(BACK), 0.0, math.sin(BACK)]
    up = [-math.sin(BACK), 0.0, math.cos(BACK)]
    drawing = {
        "planes": {
            "headrest": {"origin": [-0.30, 0.0, 0.65], "normal": normal, "u": up, "half_u": 0.125}
        },
        "spheres": [{"link": "head", "joint_id": 2, **s} for s in spheres],
    }
    positions = np.array([[[0, 0, 0], [0, 0, 0], [0.1, 0.1, 0.07], [0.1, -0.1, 0.07]]], float)
    return SimpleNamespace(
        metadata={"drawing": drawing},
        joint_position=positions,
        body_rotation=np.broadcast_to(np.eye(3), (1, 4, 3, 3)),
        joint_names=np.array(["root", "upper_neck", "hip_left", "hip_right"]),
    )


def test_seat_geometry_of_a_hand_built_seat():
    """A head sphere r 0.08 m at (-0.20, 0, 0.70) on the hand-built seat. By hand:
    face x at z 0.70 = -0.30 - 0.05 tan 25; backset = -0.28 - that; top = origin + 0.125 u;
    height = (top - H) . u; below head top = 0.78 - top z."""
    from rearimpact.rating.geometry import seat_geometry

    b = BACK
    result = _hand_built_seat([{"center": [-0.20, 0.0, 0.70], "radius": 0.08}])
    top_x, top_z = -0.30 - 0.125 * math.sin(b), 0.65 + 0.125 * math.cos(b)
    geometry = seat_geometry(result)
    assert geometry.backset == pytest.approx((-0.28 + 0.30 + 0.05 * math.tan(b)) * 1e3, abs=1e-9)
    assert geometry.effective_height == pytest.approx(
        ((top_x - 0.1) * -math.sin(b) + (top_z - 0.07) * math.cos(b)) * 1e3, abs=1e-9
    )
    assert geometry.below_head_top == pytest.approx((0.78 - top_z) * 1e3, abs=1e-9)


def test_backset_is_the_nearest_rear_point_not_the_rearmost():
    """Two head spheres whose rear points are 0.1 mm apart in x and 45 mm apart in height,
    before a face inclined 25 deg: the rearmost (upper, x -0.2801) reads
    -0.2801 - (-0.30 - 0.095 tan 25) = 64.2 mm, the lower (x -0.2800, z 0.700) reads
    -0.28 - (-0.30 - 0.05 tan 25) = 43.3 mm; the backset is the nearer, 43.3 mm (it read
    the rearmost sphere's 64.2 mm, a jump of 21 mm for a 0.1 mm change of posture)."""
    from rearimpact.rating.geometry import seat_geometry

    result = _hand_built_seat(
        [
            {"center": [-0.20, 0.0, 0.70], "radius": 0.08},
            {"center": [-0.2101, 0.0, 0.745], "radius": 0.07},
        ]
    )
    assert seat_geometry(result).backset == pytest.approx(
        (-0.28 + 0.30 + 0.05 * math.tan(BACK)) * 1e3, abs=1e-9
    )


def test_the_pictures_draw_the_protocols_limits():
    """Euro NCAP high: the -Fx capping limit below zero on the Fx panel, T-HRC 92 ms on the
    contact panel; IIHS: T1 9.5 g, contact 70 ms, the neck classes' 340 / 730 N shear."""
    from rearimpact.rating.plots import limit_lines

    euro = limit_lines(EURO, "high")
    assert -360.0 in [v for v, *_ in euro["upper_neck_fx_forward"]]
    assert 92.0 in [v for v, *_ in euro["headrest_force"]]
    iihs = limit_lines(IIHS, "iiwpg")
    assert 9.5 in [v for v, *_ in iihs["t1_x_acceleration"]]
    assert 70.0 in [v for v, *_ in iihs["headrest_force"]]
    assert {340.0, 730.0} <= {v for v, *_ in iihs["upper_neck_fx_magnitude"]}
