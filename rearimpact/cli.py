"""The ``rearimpact`` command line.

Every user error (bad scenario, bad URDF, divergence, energy balance) prints one line on
stderr and exits with status 2; nothing is written for a run that did not finish. Python
warnings raised on the way (numpy, SciPy, SALib) are collected: dropped when the command
ends in such an error, else printed once each after the output, one line, without the
source path; deprecation warnings (a library's about another's API, such as pyzmq's when
meshcat imports it) are not shown, as Python's defaults do. The
long commands draw a progress bar on stderr when it is a terminal
(:mod:`rearimpact.progress`). Parsing the arguments imports no simulation module, so
``--help`` and argument errors answer at once.
"""

from __future__ import annotations

import argparse
import sys
import textwrap
import time
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import NoReturn

from rearimpact._version import __version__
from rearimpact.exceptions import CalibrationError, OutputError, RearImpactError

DEFAULT_SCENARIO = "viano_22deg"
"""The scenario ``rearimpact channels`` lists when given none (a shipped one)."""


def _existing_file(text: str) -> Path:
    path = Path(text)
    if not path.is_file():
        raise argparse.ArgumentTypeError(f"no such file: {text}")
    return path


def _shipped_or_file(text: str, find: Callable[[str], Path], what: str) -> Path:
    """Return the file ``text`` names, a path or a shipped name, as an argparse type."""
    from rearimpact.exceptions import ScenarioError

    try:
        path = find(text)
    except ScenarioError:
        path = Path(text)
    if not path.is_file():
        raise argparse.ArgumentTypeError(
            f"no such file: {text} (nor the name of a shipped "
            f"{what}: rearimpact scenarios lists them)"
        )
    return path


def _scenario(text: str) -> Path:
    from rearimpact.shipped import scenario_file

    return _shipped_or_file(text, scenario_file, "scenario")


def _study(text: str) -> Path:
    from rearimpact.shipped import study_file

    return _shipped_or_file(text, study_file, "study")


def _scenario_folder(args: argparse.Namespace) -> Path:
    """Return ``--scenarios``, or the shipped scenarios when it is not given."""
    from rearimpact.shipped import shipped

    return Path(args.scenarios) if args.scenarios else shipped("scenarios")


def _run(args: argparse.Namespace) -> int:
    from rearimpact.config.scenario import load_scenario
    from rearimpact.engine.simulation import build, simulate
    from rearimpact.progress import PhaseProgress
    from rearimpact.report.criteria_file import write_criteria
    from rearimpact.report.figures import run_figures
    from rearimpact.report.summary import summary_lines
    from rearimpact.results.result import Result

    scenario = load_scenario(args.scenario)
    out = Path(args.out) if args.out else Path("out") / scenario.name
    inputs = _scenario_inputs(scenario, args.occupant)
    Result.check_target(out, "--out", inputs)
    sim = build(scenario, args.occupant)
    bar = PhaseProgress(scenario.name)
    start = time.perf_counter()
    try:
        result = simulate(sim, progress=bar)
        bar.finish()
    finally:
        bar.close()
    wall = time.perf_counter() - start
    result.save(out, "--out", inputs, with_csv=True)
    figures = run_figures(result)
    criteria = write_criteria(out, figures.criteria, result.metadata)
    print(f"{scenario.name}: simulated {scenario.duration * 1e3:.0f} ms in {wall:.2f} s")
    for line in summary_lines(result, figures):
        print(line)
    print(f"wrote {out / 'result.npz'}, {out / 'channels.csv'} and {criteria}")
    if args.view:
        from rearimpact.io.playback import view

        return view(out)
    return 0


def _scenario_inputs(scenario, occupant: Path | None) -> tuple[Path, ...]:
    """The files a run of ``scenario`` reads: the scenario, occupant, joint laws, pulse."""
    pulse = getattr(scenario.pulse, "source", None)
    found = (scenario.path, occupant or scenario.occupant, scenario.joints, pulse)
    return tuple(Path(p) for p in found if p and Path(p).is_file())


def _channels(args: argparse.Namespace) -> int:
    from rearimpact.config.scenario import load_scenario
    from rearimpact.engine.channel_catalogue import channel_catalogue
    from rearimpact.engine.simulation import build

    catalogue = channel_catalogue(build(load_scenario(args.scenario), args.occupant))
    rows = [("name", "unit", "frame", "description")]
    rows += [(c.name, c.unit, c.frame, c.description) for c in catalogue]
    widths = [max(len(row[k]) for row in rows) for k in range(3)]
    for row in rows:
        print(
            "  ".join(text.ljust(width) for text, width in zip(row, widths, strict=False))
            + "  "
            + row[3]
        )
    return 0


def _scenarios(args: argparse.Namespace) -> int:
    from rearimpact.shipped import copy_scenarios, describe, shipped_scenarios, shipped_studies

    if args.copy:
        written = copy_scenarios(args.copy, "--copy")
        print(
            f"copied {len(written)} files (scenarios, bases/, studies/) to {args.copy}; "
            f"edit them and run e.g. rearimpact run {Path(args.copy) / 'viano_22deg.toml'}"
        )
        return 0
    for title, found in (
        ("scenarios (rearimpact run NAME)", shipped_scenarios()),
        ("studies (rearimpact sweep NAME, rearimpact sensitivity NAME)", shipped_studies()),
    ):
        print(f"{title}:")
        width = max(map(len, found))
        for name, path in found.items():
            print(f"  {name.ljust(width)}  {describe(path)}")
    return 0


def _assess(args: argparse.Namespace) -> int:
    if args.protocol is None:
        return _assess_result(args)
    from rearimpact.rating.assess import check_out, plan_seats, rate
    from rearimpact.rating.protocol import load_protocol
    from rearimpact.rating.report import table_lines

    protocol = load_protocol(args.protocol)
    if args.out is None:
        raise OutputError(
            "assess --protocol: --out is missing; allowed: a directory for "
            "rating.json, rating.md and the pictures"
        )
    out = check_out(args.out)
    plans = plan_seats(args.targets, protocol)
    rating = rate(protocol, plans, out, args.workers, log=lambda line: print(line, file=sys.stderr))
    for line in table_lines(rating, short=True):
        print(line)
    if protocol.kind == "points":
        print("(capping-only criteria below their limits left out: rating.md lists every one)")
    print(
        f"wrote {out / 'rating.json'}, {out / 'rating.md'} and "
        f"{', '.join(f'{p}.png' for p in protocol.pulses)} to {out}"
    )
    return 0


def _assess_result(args: argparse.Namespace) -> int:
    """``assess RESULT_DIR``: the whiplash table of one saved run."""
    from rearimpact.analysis.whiplash import assess
    from rearimpact.results.result import Result

    if len(args.targets) != 1 or args.out is not None:
        raise OutputError(
            "assess without --protocol takes one result directory and no "
            "--out; allowed: assess RESULT_DIR, or assess SEAT... --protocol "
            "NAME --out DIR"
        )
    result_dir = args.targets[0]
    result = Result.load(result_dir)
    pulse = result.metadata.get("pulse", "pulse not recorded")
    print(f"{result.metadata.get('name', result_dir)}: {pulse}")
    for line in assess(result).lines():
        print(line)
    return 0


def _plot(args: argparse.Namespace) -> int:
    from rearimpact.outputs import output_file
    from rearimpact.report.result_plot import PLOT_FILE, plot_result
    from rearimpact.results.result import Result

    path = output_file(
        args.out or Path(args.result_dir) / PLOT_FILE,
        "--out",
        inputs=[Path(args.result_dir) / "result.npz"],
    )
    print(f"wrote {plot_result(Result.load(args.result_dir), path)}")
    return 0


def _view(args: argparse.Namespace) -> int:
    from rearimpact.io.playback import view

    return view(args.result_dir, args.speed, args.html, args.open, args.host)


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not value > 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return value


def _reproduce(args: argparse.Namespace) -> int:
    from rearimpact.paper.reproduce import RUNS, overview_lines, reproduce
    from rearimpact.progress import Bar

    start = time.perf_counter()
    with Bar(len(RUNS), "reproduce", unit="run") as bar:
        out = reproduce(
            Path(args.out),
            _scenario_folder(args),
            workers=args.workers,
            log=bar.write,
            validation_dir=Path(args.validation),
            progress=lambda done, total: bar.update(),
            bands_dir=Path(args.bands) if args.bands else None,
        )
    wall = time.perf_counter() - start
    print("\n".join(overview_lines(out)))
    tables = "summary.md, summary.csv and bands.csv" if args.bands else "summary.md and summary.csv"
    print(f"wrote Figs 6-15, {tables} to {out} in {wall:.1f} s wall time")
    return 0


def _validate(args: argparse.Namespace) -> int:
    from rearimpact.studies.pool import process_pool
    from rearimpact.validation.experiment import catalogue
    from rearimpact.validation.run import prepare, validate

    out = Path(args.out)
    prepared = prepare(catalogue(args.catalogue, args.only), out, args.duration)
    workers = min(args.workers or len(prepared), len(prepared))
    if workers > 1:
        with process_pool(workers) as pool:
            validate(prepared, out, pool)
    else:
        validate(prepared, out)
    print((out / "summary.md").read_text(encoding="utf-8"))
    print(f"wrote {len(prepared)} result directories, figures and summary.md/.csv to {out}")
    return 0


def _export(args: argparse.Namespace) -> int:
    from rearimpact.io.iso_mme import check_export_target, read_iso_mme, write_iso_mme
    from rearimpact.results.result import Result

    inputs = (args.result_dir,)
    check_export_target(args.iso_mme, "--iso-mme", inputs)
    mme = write_iso_mme(Result.load(args.result_dir), args.iso_mme, "--iso-mme", inputs)
    count = len(read_iso_mme(mme.parent).channels)
    print(f"wrote {count} channels in the ISO-MME layout: {mme}")
    return 0


def _scale(args: argparse.Namespace) -> int:
    from rearimpact.model.occupant import load_occupant
    from rearimpact.model.scaling import measure, write_scaled

    urdf, joints = write_scaled(
        args.out, args.stature, args.mass, args.sex, args.sitting_height, args.source
    )
    m = measure(load_occupant(urdf))
    print(
        f"wrote {urdf} ({m.mass:.2f} kg, stature {m.stature:.3f} m, sitting height "
        f"{m.sitting_height:.3f} m) and its joint laws {joints}"
    )
    return 0


def _calibrate(args: argparse.Namespace) -> int:
    from rearimpact.model.joint_laws import DEFAULT_JOINTS_FILE
    from rearimpact.outputs import write_file
    from rearimpact.paper.calibration import (
        DEFAULT_PARAMETERS,
        FITTED,
        calibrate,
        copy_instructions,
        evaluation_budget,
        leave_one_out,
        parameters_named,
        shipped_values,
        write_joint_set,
        write_report,
    )
    from rearimpact.progress import Bar

    if args.leave_one_out and args.fit:
        raise CalibrationError(
            "calibrate: --leave-one-out chooses the fitted cases itself; "
            "allowed: --fit or --leave-one-out, not both"
        )
    out, replace = _calibration_out(args, DEFAULT_JOINTS_FILE)
    chosen = args.parameters.split(",") if args.parameters is not None else DEFAULT_PARAMETERS
    names = tuple(p.name for p in parameters_named(chosen))
    held = shipped_values()
    fits = 7 if args.leave_one_out else 1
    start = time.perf_counter()
    with Bar(
        fits * evaluation_budget(args.max_evaluations, len(names)), "calibrate", unit="evaluation"
    ) as bar:
        options = dict(
            workers=args.workers,
            max_evaluations=args.max_evaluations,
            log=bar.write,
            parameters=names,
            held=held,
            progress=lambda done, budget, worst: bar.update(
                postfix=f"worst residual {worst:+.2f} deg"
            ),
        )
        if args.leave_one_out:
            cross_validation = leave_one_out(_scenario_folder(args), **options)
            result = cross_validation.all_cases
        else:
            result = calibrate(_scenario_folder(args), fitted=args.fit or FITTED, **options)
    written = [
        write_file(
            out / "joints_calibrated.toml",
            lambda p: write_joint_set(result, DEFAULT_JOINTS_FILE, p),
            "--out",
            replace=replace,
        ),
        write_file(
            out / "calibration.toml", lambda p: write_report(result, p), "--out", replace=replace
        ),
    ]
    for name, value in result.values.items():
        print(f"{name} = {value:.4g}" + ("" if name in names else " (held)"))
    for case in result.model:
        role = "fitted" if case in result.fitted else "predicted"
        print(
            f"{case:<20} {role:<9} model {result.model[case]:6.1f} deg, "
            f"residual {result.residual(case):+5.1f} deg"
        )
    if args.leave_one_out:
        from rearimpact.paper.leave_one_out_table import summary_lines, write_table

        table = cross_validation.table(_scenario_folder(args))
        written.append(
            write_file(
                out / "leave_one_out.csv", lambda p: write_table(table, p), "--out", replace=replace
            )
        )
        print("\n".join(summary_lines(table, out / "leave_one_out.csv")[2:]))
    evaluations = result.evaluations + (
        sum(c.evaluations for c in cross_validation.left_out.values()) if args.leave_one_out else 0
    )
    print(
        f"wrote {', '.join(map(str, written))} in {time.perf_counter() - start:.0f} s "
        f"({evaluations} evaluations)"
    )
    for line in copy_instructions(result, _scenario_folder(args)):
        print(line)
    if not args.scenarios:
        print(
            "(those are the shipped scenarios: to fit and run edited ones, copy them with "
            "'rearimpact scenarios --copy DIR' and pass --scenarios DIR)"
        )
    return 0


CALIBRATION_FILES = ("joints_calibrated.toml", "calibration.toml", "leave_one_out.csv")
"""What ``calibrate`` writes into ``--out``."""


def _calibration_out(args: argparse.Namespace, joints_file: Path) -> tuple[Path, bool]:
    """Check ``--out`` before any run; the shipped data folder only if asked.

    Returns:
        ``--out`` (absolute) and whether its files may be replaced although rearimpact
        did not write them (the shipped folder with ``--replace-shipped``).
    """
    from rearimpact.outputs import check_files

    shipped = Path(__file__).resolve().parent / "data"
    replace = Path(args.out).resolve() == shipped
    if replace and not args.replace_shipped:
        raise OutputError(
            f"--out {Path(args.out).absolute()}: is the shipped calibration "
            "folder; allowed: another folder, or this one with --replace-shipped"
        )
    names = CALIBRATION_FILES if args.leave_one_out else CALIBRATION_FILES[:2]
    out = check_files(args.out, names, "--out", (_scenario_folder(args), joints_file), replace)
    return out, replace


def _sweep(args: argparse.Namespace) -> int:
    from rearimpact.outputs import check_directory
    from rearimpact.studies.sweep import run_study

    check_directory(args.out, "--out", (args.study,))
    summary = run_study(
        args.study,
        args.out,
        args.workers,
        args.scheduler,
        args.resume or args.retry_failed,
        args.save_results,
        args.plot,
        retry_failed=args.retry_failed,
    )
    for line in summary.lines():
        print(line)
    return 1 if summary.failed else 0


def _sensitivity(args: argparse.Namespace) -> int:
    from rearimpact.outputs import check_directory
    from rearimpact.studies.sensitivity import load, run_sensitivity

    check_directory(args.out, "--out", (args.study,))
    if args.method == "sobol" and args.samples is None:
        from rearimpact.studies.converged_sobol import load_grown, run_converged_sobol

        study = load_grown(args.study, args.seed)
        report = run_converged_sobol(
            study,
            args.out,
            args.workers,
            args.scheduler,
            args.resume,
            on_round=lambda line: print(line, flush=True),
        )
    else:
        study = load(args.study, args.method, args.samples, args.seed)
        report = run_sensitivity(study, args.out, args.workers, args.scheduler, args.resume)
    for line in report.lines():
        print(line)
    return 1 if report.sweep.failed else 0


def _seed(text: str) -> int:
    if not text.isdigit() or int(text) > 2**32 - 1:
        raise argparse.ArgumentTypeError(f"expected an integer in [0, 2**32 - 1], got {text!r}")
    return int(text)


def _positive_int(text: str) -> int:
    if not text.isdigit() or int(text) < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return int(text)


def _paper_cases(text: str) -> tuple[str, ...]:
    from rearimpact.paper.huang1998 import PAPER_MAXIMA

    cases = tuple(c.strip() for c in text.split(",") if c.strip())
    unknown = [c for c in cases if c not in PAPER_MAXIMA]
    if not cases or unknown or len(set(cases)) != len(cases):
        raise argparse.ArgumentTypeError(
            f"{text!r}: expected distinct cases from {', '.join(PAPER_MAXIMA)}"
        )
    return cases


def _add_batch_options(parser: argparse.ArgumentParser) -> None:
    """Add the options of commands that run the paper's scenarios in parallel."""
    parser.add_argument(
        "--workers", type=_positive_int, help="parallel processes (default: the number of CPUs)"
    )
    parser.add_argument(
        "--scenarios",
        help="scenario directory (default: the shipped "
        "scenarios; rearimpact scenarios --copy DIR makes an editable copy)",
    )


def _add_executor_options(parser: argparse.ArgumentParser) -> None:
    """Add the options of commands that run a study's cases: a local pool or Dask."""
    where = parser.add_mutually_exclusive_group()
    where.add_argument(
        "--workers", type=_positive_int, help="local processes (default: the number of CPUs)"
    )
    where.add_argument(
        "--scheduler", help="Dask scheduler address, e.g. tcp://host:8786 (needs rearimpact[dask])"
    )


COMMANDS = {
    "run": (
        "Run one scenario: settle the occupant into the seat, apply the sled pulse, print "
        "the peaks, injury criteria and energy balance, and write result.npz, "
        "channels.csv and criteria.json into --out.",
        "rearimpact run viano_22deg --out out/viano_22deg\n"
        "  rearimpact run my_seat.toml --occupant me.urdf --view",
    ),
    "scenarios": (
        "List the scenarios and studies that ship with rearimpact (run them by "
        "name), or copy them into a new folder to edit.",
        "rearimpact scenarios\n  rearimpact scenarios --copy my_scenarios",
    ),
    "channels": (
        "List, without running it, every channel a scenario's run records: name, "
        "unit, frame and description.",
        "rearimpact channels euroncap_medium_yielding",
    ),
    "plot": (
        "Draw a saved result's standard channels (rotations, accelerations, contact and "
        "belt forces, upper-neck loads, energy balance) against time into one PNG.",
        "rearimpact plot out/viano_22deg\n  rearimpact plot out/viano_22deg --out viano_22deg.png",
    ),
    "view": (
        "Play a saved result in a browser with Meshcat: a live viewer on this machine, "
        "or one self-contained HTML file.",
        "rearimpact view out/viano_22deg --speed 0.05\n"
        "  rearimpact view out/viano_22deg --html run.html --open",
    ),
    "assess": (
        "Print the whiplash seat assessment of a saved run, each value with its filter "
        "and window; with --protocol, run and rate seats as Euro NCAP 2026 or IIHS do "
        "(points, capping, geometry) and write the rating.",
        "rearimpact assess out/euroncap_medium\n"
        "  rearimpact assess typical_modern typical_modern_rigid --protocol "
        "euroncap-2026 --out out/rating",
    ),
    "reproduce": (
        "Run the twelve scenarios of Huang (1998) in parallel and write Figs 6-15, "
        "summary.md and summary.csv (the published maxima beside the model's).",
        "rearimpact reproduce --out out/reproduce\n  rearimpact reproduce --bands out/paper_bands",
    ),
    "validate": (
        "Run the catalogue of human experiments (rearimpact/data/validation/, one "
        "folder each) and score every compared channel against its published "
        "corridor: share inside, ISO/TS 18571 rating, peak and time-of-peak errors.",
        "rearimpact validate --out out/validate\n"
        "  rearimpact validate --only stemper2004_1.8 --duration 0.03 --out out/smoke",
    ),
    "calibrate": (
        "Fit the neck and headrest parameters to the six maxima Huang (1998) "
        "publishes (scipy least squares), or run the leave-one-out check.",
        "rearimpact calibrate --out out/calibration\n"
        "  rearimpact calibrate --leave-one-out --out out/loo --workers 2",
    ),
    "export": (
        "Write a saved result in a crash-test data format (ISO/TS 13499, ISO-MME).",
        "rearimpact export out/viano_22deg --iso-mme out/viano_22deg_mme",
    ),
    "scale": (
        "Write an occupant URDF of another stature and mass (de Leva's segment tables), "
        "with its scaled joint laws beside it.",
        "rearimpact scale --stature 1.80 --mass 85 --sex male -o me.urdf",
    ),
    "sweep": (
        "Run a parameter study (a grid, a list or a Latin hypercube over scenario "
        "keys) on local processes or Dask; one table row per case, resumable.",
        "rearimpact sweep seatback_backset --out out/seatback_backset --plot",
    ),
    "sensitivity": (
        "Global sensitivity of a study's metrics to its parameters: Morris "
        "elementary effects or Sobol indices (SALib), with bootstrap intervals.",
        "rearimpact sensitivity paper_unknowns --out out/paper_unknowns\n"
        "  rearimpact sensitivity paper_unknowns --out out/sobol --method sobol "
        "--samples 64",
    ),
}
"""Each subcommand's ``--help`` description and example (tests/test_cli_help.py: every
subcommand has one)."""


def _describe(sub: argparse._SubParsersAction) -> None:
    """Give each subcommand of :data:`COMMANDS` its description and example."""
    for name, parser in sub.choices.items():
        if name in COMMANDS:
            description, example = COMMANDS[name]
            parser.description = textwrap.fill(description, 88)
            parser.epilog = f"example:\n  {example}"
            parser.formatter_class = argparse.RawDescriptionHelpFormatter


class OneLineParser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line (and exit 2), as every bad input's."""

    def error(self, message: str) -> NoReturn:
        """Print ``rearimpact: error: [command: ]message; see 'prog --help'``, exit 2."""
        command = self.prog.removeprefix("rearimpact").strip()
        where = f"{command}: " if command else ""
        self.exit(2, f"rearimpact: error: {where}{message}; see '{self.prog} --help'\n")


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser with every subcommand."""
    parser = OneLineParser(
        prog="rearimpact", description="Simulate a seated occupant in a rear-end impact."
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    for add in (
        _add_run,
        _add_scenarios,
        _add_channels,
        _add_plot,
        _add_view,
        _add_assess,
        _add_reproduce,
        _add_validate,
        _add_calibrate,
        _add_export,
        _add_scale,
        _add_sweep,
        _add_sensitivity,
    ):
        add(sub)
    _describe(sub)
    return parser


def _add_run(sub: argparse._SubParsersAction) -> None:
    run = sub.add_parser("run", help="run one scenario (a file or a shipped name)")
    run.add_argument(
        "scenario",
        type=_scenario,
        help="scenario TOML file, or the name of a shipped one (rearimpact scenarios lists them)",
    )
    run.add_argument("--out", help="output directory (default: out/<scenario name>)")
    run.add_argument(
        "--occupant", type=_existing_file, help="occupant URDF replacing the scenario's"
    )
    run.add_argument(
        "--view", action="store_true", help="play the result in a browser (Meshcat) after the run"
    )
    run.set_defaults(handler=_run)


def _add_scenarios(sub: argparse._SubParsersAction) -> None:
    sce = sub.add_parser(
        "scenarios",
        help="list the shipped scenarios and studies, or copy them out to start one's own",
    )
    sce.add_argument(
        "--copy",
        metavar="DIR",
        help="copy the shipped scenarios (with bases/ "
        "and studies/) into DIR, a folder that does not exist yet",
    )
    sce.set_defaults(handler=_scenarios)


def _add_assess(sub: argparse._SubParsersAction) -> None:
    assess = sub.add_parser(
        "assess",
        help="print a saved run's whiplash seat assessment; "
        "with --protocol, rate seats as Euro NCAP or IIHS do",
    )
    assess.add_argument(
        "targets",
        nargs="+",
        metavar="RESULT_DIR | SEAT",
        help="a result directory (rearimpact run --out); with --protocol, "
        "seats: scenario files or names (scenarios/NAME.toml), or one "
        "scenario per pulse joined by commas",
    )
    assess.add_argument(
        "--protocol",
        help="rate the seats by this protocol: euroncap-2026, "
        "iihs (iihs-2008), or a protocol TOML file (rearimpact/data/protocols)",
    )
    assess.add_argument(
        "--out",
        help="with --protocol: where to write rating.json, "
        "rating.md, one PNG per pulse and the runs' results",
    )
    assess.add_argument(
        "--workers", type=_positive_int, help="parallel processes (default: the number of CPUs)"
    )
    assess.set_defaults(handler=_assess)


def _add_channels(sub: argparse._SubParsersAction) -> None:
    channels = sub.add_parser(
        "channels",
        help="list the channels a scenario's run records: name, unit, frame, description",
    )
    channels.add_argument(
        "scenario",
        nargs="?",
        type=_scenario,
        default=DEFAULT_SCENARIO,
        help=f"scenario TOML file or shipped scenario name (default: {DEFAULT_SCENARIO})",
    )
    channels.add_argument(
        "--occupant", type=_existing_file, help="occupant URDF replacing the scenario's"
    )
    channels.set_defaults(handler=_channels)


def _add_plot(sub: argparse._SubParsersAction) -> None:
    plo = sub.add_parser("plot", help="draw a saved result's standard channels into a PNG")
    plo.add_argument("result_dir", help="directory holding result.npz (from 'run --out')")
    plo.add_argument(
        "--out", metavar="FILE", help="PNG to write (default: RESULT_DIR/channels.png)"
    )
    plo.set_defaults(handler=_plot)


def _add_view(sub: argparse._SubParsersAction) -> None:
    view = sub.add_parser("view", help="play a saved result in a browser (Meshcat)")
    view.add_argument("result_dir", help="directory holding result.npz (from 'run --out')")
    view.add_argument(
        "--speed",
        type=_positive_float,
        default=1.0,
        help="playback speed, 1 = real time (default); 0.05 stretches a 0.3 s event to 6 s",
    )
    view.add_argument(
        "--html",
        metavar="FILE",
        help="write one self-contained HTML file instead of starting a server",
    )
    view.add_argument("--open", action="store_true", help="open it in the default browser")
    view.add_argument(
        "--host",
        default="127.0.0.1",
        help="address the live viewer listens "
        "on (default 127.0.0.1, this machine only; another address warns)",
    )
    view.set_defaults(handler=_view)


def _add_reproduce(sub: argparse._SubParsersAction) -> None:
    rep = sub.add_parser(
        "reproduce", help="run the paper's scenarios; write Figs 6-15 and a summary"
    )
    rep.add_argument(
        "--out", default="out/reproduce", help="output directory (default: out/reproduce)"
    )
    _add_batch_options(rep)
    rep.add_argument(
        "--validation",
        default="data/validation",
        help="digitised curves to compare with (default: ./data/validation; absent is fine)",
    )
    rep.add_argument(
        "--bands",
        metavar="DIR",
        help="a finished sweep or sensitivity run "
        "(--out) of a study storing head_chest_rotation_deg curves: draw its "
        "5-95 %% bands on Figs 14-15 and tabulate its metrics' percentiles",
    )
    rep.set_defaults(handler=_reproduce)


def _add_validate(sub: argparse._SubParsersAction) -> None:
    val = sub.add_parser(
        "validate",
        help="run the catalogue of human experiments; score each "
        "against its corridors (ISO/TS 18571)",
    )
    val.add_argument(
        "--out",
        required=True,
        help="output directory: a result directory, a "
        "figure per experiment, summary.md and summary.csv",
    )
    val.add_argument("--only", metavar="ID", help="run one experiment of the catalogue")
    val.add_argument(
        "--workers",
        type=_positive_int,
        help="parallel processes (default: one per experiment, at most the number of CPUs)",
    )
    val.add_argument(
        "--catalogue",
        default=None,
        metavar="DIR",
        help="a catalogue folder (default: the shipped rearimpact/data/validation)",
    )
    val.add_argument(
        "--duration",
        type=_positive_float,
        metavar="S",
        help="shorten every run to S seconds (a smoke test; scored over what it covers)",
    )
    val.set_defaults(handler=_validate)


def _add_calibrate(sub: argparse._SubParsersAction) -> None:
    cal = sub.add_parser(
        "calibrate", help="fit the neck and headrest parameters to the paper's published maxima"
    )
    cal.add_argument(
        "--out",
        default="out/calibration",
        help="where to write "
        "joints_calibrated.toml and calibration.toml, and leave_one_out.csv "
        "(default: out/calibration)",
    )
    _add_batch_options(cal)
    cal.add_argument(
        "--max-evaluations",
        type=_positive_int,
        default=30,
        help="cap on the solver's function evaluations, half for each of its "
        "two stages; finite-difference Jacobians come on top (default: 30)",
    )
    cal.add_argument(
        "--fit",
        type=_paper_cases,
        metavar="CASES",
        help="comma-separated cases to fit, the others become predictions "
        "(default: all six: headrest_35deg,...,no_headrest_09deg)",
    )
    cal.add_argument(
        "--parameters",
        metavar="NAMES",
        help="comma-separated parameters to fit, from backset, "
        "neck_extension_scale, neck_extension_stop_deg, head_level; the others "
        "are held at their values in the shipped calibration.toml (default: "
        "backset,neck_extension_scale,head_level)",
    )
    cal.add_argument(
        "--leave-one-out",
        action="store_true",
        help="fit all six cases, then each five; write the prediction of each "
        "left-out case to --out/leave_one_out.csv (not with --fit)",
    )
    cal.add_argument(
        "--replace-shipped",
        action="store_true",
        help="allow --out to be the shipped rearimpact/data folder",
    )
    cal.set_defaults(handler=_calibrate)


def _add_export(sub: argparse._SubParsersAction) -> None:
    exp = sub.add_parser("export", help="write a saved result in a crash-test data format")
    exp.add_argument("result_dir", help="directory holding result.npz (from 'run --out')")
    exp.add_argument(
        "--iso-mme",
        required=True,
        metavar="OUT_DIR",
        help="write ISO-MME (ISO/TS 13499) channel files into OUT_DIR",
    )
    exp.set_defaults(handler=_export)


def _add_scale(sub: argparse._SubParsersAction) -> None:
    scale = sub.add_parser(
        "scale", help="write an occupant URDF (and joint laws) scaled to a stature and mass"
    )
    scale.add_argument("--stature", type=float, required=True, help="standing height [m]")
    scale.add_argument("--mass", type=float, required=True, help="body mass [kg]")
    scale.add_argument(
        "--sex", choices=("female", "male"), help="de Leva segment table (default male)"
    )
    scale.add_argument(
        "--sitting-height",
        type=float,
        help="erect sitting height [m] (default: the 50th male's ratio to stature)",
    )
    scale.add_argument(
        "--from",
        dest="source",
        type=_existing_file,
        help="scale this URDF instead of generating one",
    )
    scale.add_argument("-o", "--out", required=True, help="URDF to write")
    scale.set_defaults(handler=_scale)


def _add_sweep(sub: argparse._SubParsersAction) -> None:
    sweep = sub.add_parser("sweep", help="run a parameter study; stream one table row per case")
    sweep.add_argument(
        "study",
        type=_study,
        help="study TOML file, or the name of a shipped one (rearimpact scenarios lists them)",
    )
    sweep.add_argument("--out", required=True, help="output directory")
    _add_executor_options(sweep)
    sweep.add_argument(
        "--resume", action="store_true", help="skip the cases already in the table of --out"
    )
    sweep.add_argument(
        "--retry-failed",
        action="store_true",
        help="resume, running the failed cases of the table again",
    )
    sweep.add_argument(
        "--save-results", action="store_true", help="also save each case's result in --out/cases/"
    )
    sweep.add_argument("--plot", action="store_true", help="draw PNG plots of the metrics")
    sweep.set_defaults(handler=_sweep)


def _add_sensitivity(sub: argparse._SubParsersAction) -> None:
    sen = sub.add_parser(
        "sensitivity",
        help="global sensitivity analysis of a study: Morris or Sobol indices of each metric",
    )
    sen.add_argument(
        "study",
        type=_study,
        help="study TOML file with a sensitivity "
        "design, or the name of a shipped one (paper_unknowns)",
    )
    sen.add_argument("--out", required=True, help="output directory")
    sen.add_argument(
        "--method",
        choices=("morris", "sobol"),
        help="estimator (default: the study's design.method, else morris)",
    )
    sen.add_argument(
        "--samples",
        type=_positive_int,
        help="Morris trajectories or Sobol base "
        "points, a power of two, for a Saltelli sample (default: the study's "
        "design.samples; with --method sobol and no --samples the design grows "
        "until every total index's 95 %% interval is narrower than 0.05, "
        "indices from a polynomial chaos expansion: docs/sensitivity.md)",
    )
    sen.add_argument(
        "--seed", type=_seed, help="seed of the design (default: the study's design.seed, else 1)"
    )
    _add_executor_options(sen)
    sen.add_argument(
        "--resume",
        action="store_true",
        help="skip the cases already in the table of --out (same study, method, samples and seed)",
    )
    sen.set_defaults(handler=_sensitivity)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit:  # --help, --version or a usage error, printed by argparse
        if not _flushed_stdout():
            return BROKEN_PIPE_STATUS
        raise
    handler: Callable[[argparse.Namespace], int] = args.handler
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("default")
        for category in (DeprecationWarning, PendingDeprecationWarning):
            warnings.filterwarnings("ignore", category=category)
        try:
            status = handler(args)
            sys.stdout.flush()
        except RearImpactError as exc:
            print(f"rearimpact: error: {exc}", file=sys.stderr)
            return 2
        except KeyboardInterrupt:
            print("rearimpact: interrupted", file=sys.stderr)
            return 130
        except BrokenPipeError:
            _silence_stdout()
            return BROKEN_PIPE_STATUS
    for message in dict.fromkeys(" ".join(str(w.message).split()) for w in caught):
        print(f"rearimpact: warning: {message}", file=sys.stderr)
    return status


BROKEN_PIPE_STATUS = 141
"""Exit status when the reader of stdout went away (``| head``): 128 + SIGPIPE, as a shell
command killed by the signal reports."""


def _flushed_stdout() -> bool:
    """Flush stdout; False, with stdout silenced, when its reader has gone."""
    try:
        sys.stdout.flush()
    except BrokenPipeError:
        _silence_stdout()
        return False
    return True


def _silence_stdout() -> None:
    """Point stdout at the null device, so that flushing it at exit cannot fail again."""
    import os

    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())
    os.close(devnull)


if __name__ == "__main__":
    sys.exit(main())
