"""Issue 27's tracebacks and misleading messages, each now one line naming what is allowed.

Every test here is an experiment of the issue (or one the fuzzing of every subcommand's
inputs found) that failed on the code before: a traceback, a message blaming the wrong
thing, a refusal by rounding, a table read whole before its bad line, duplicated grid
values run twice, or warnings printed before the error.
"""

from __future__ import annotations

import subprocess
import sys
import warnings
from pathlib import Path

import pytest
from helpers.cli import one_error_line
from helpers.results import synthetic
from helpers.studies import write_study

import rearimpact.cli
from rearimpact.cli import main
from rearimpact.config.scenario import MAX_BASE_DEPTH, load_scenario
from rearimpact.config.study import load_study
from rearimpact.exceptions import RearImpactError, ScenarioError
from rearimpact.io.iso_mme import occupant_code
from rearimpact.pulses.tabulated import Tabulated
from rearimpact.studies.executors import check_scheduler_address

ROOT = Path(__file__).resolve().parents[1]


def test_a_tls_scheduler_without_certificates_is_one_line(monkeypatch):
    pytest.importorskip("distributed")
    monkeypatch.delenv("DASK_DISTRIBUTED__COMM__TLS__CA_FILE", raising=False)
    with pytest.raises(
        RearImpactError,
        match=r"--scheduler 'tls://127.0.0.1:8786': a tls:// "
        r"scheduler needs the client's certificates, .*; allowed: set "
        r"distributed.comm.tls.ca-file",
    ):
        check_scheduler_address("tls://127.0.0.1:8786")


@pytest.mark.parametrize("address", ["ws://127.0.0.1:8786", "ucx://127.0.0.1:1", "inproc://x"])
def test_an_unsupported_scheduler_protocol_is_named(address):
    pytest.importorskip("distributed")
    scheme = address.split("://")[0]
    with pytest.raises(
        RearImpactError,
        match=rf"the protocol {scheme}:// is not supported; "
        r"allowed: tcp, tls",
    ):
        check_scheduler_address(address)


def test_sweep_with_a_tls_scheduler_is_one_line_and_exit_2(tmp_path, capsys):
    pytest.importorskip("distributed")
    study = write_study(tmp_path, "[10.0]", '[[metrics]]\nchannel = "neck_rotation_deg"\n')
    assert (
        main(
            [
                "sweep",
                str(study),
                "--out",
                str(tmp_path / "out"),
                "--scheduler",
                "tls://127.0.0.1:8786",
            ]
        )
        == 2
    )
    assert "tls:// scheduler needs the client's certificates" in one_error_line(capsys)


def test_a_base_chain_deeper_than_allowed_is_one_line(tmp_path):
    for i in range(MAX_BASE_DEPTH + 1):
        (tmp_path / f"b{i}.toml").write_text(f'base = "b{i + 1}.toml"\n')
    (tmp_path / f"b{MAX_BASE_DEPTH + 1}.toml").write_text('name = "end"\n')
    with pytest.raises(
        ScenarioError,
        match=rf"b0.toml: its base files nest more than "
        rf"{MAX_BASE_DEPTH} deep .*; allowed: a chain of at most",
    ):
        load_scenario(tmp_path / "b0.toml")


def test_a_chain_of_1500_bases_is_no_recursion_error(tmp_path):
    for i in range(1500):
        (tmp_path / f"b{i}.toml").write_text(f'base = "b{i + 1}.toml"\n')
    (tmp_path / "b1500.toml").write_text('name = "end"\n')
    with pytest.raises(ScenarioError, match="nest more than"):
        load_scenario(tmp_path / "b0.toml")


@pytest.mark.parametrize("description", [5, "text", [], {"mass_kg": "heavy"}])
def test_export_of_a_result_with_a_malformed_occupant_record_does_not_crash(description):
    result = synthetic(duration=0.05)
    edited = type(result)(
        **{**result.__dict__, "metadata": {**result.metadata, "occupant_description": description}}
    )
    code, text = occupant_code(edited)
    assert code == "00" and text.startswith("human multibody model")


def test_a_closed_pipe_ends_quietly(tmp_path):
    script = (
        "import sys; from rearimpact.cli import main; sys.exit(main(['channels', "
        f"{str(ROOT / 'scenarios' / 'viano_22deg.toml')!r}]))"
    )
    process = subprocess.run(
        f'{sys.executable} -c "{script}" | head -1',
        shell=True,
        capture_output=True,
        text=True,
        cwd=ROOT,
        env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"},
    )
    assert process.stdout.startswith("name")
    assert "Traceback" not in process.stderr and "BrokenPipe" not in process.stderr


def write_pulse(tmp_path: Path, text: str | bytes) -> Path:
    path = tmp_path / "pulse.csv"
    (path.write_bytes if isinstance(text, bytes) else path.write_text)(text)
    return path


def test_a_table_at_the_documented_1_us_spacing_loads(tmp_path):
    rows = "".join(f"{k}e-06,{1.0 if k else 0.0}\n" for k in range(6))  # 4e-06 - 3e-06 < 1e-6
    pulse = Tabulated.from_csv(write_pulse(tmp_path, "time_s,accel_g\n" + rows + "0.01,0\n"))
    assert len(pulse.time) == 7


def test_a_step_below_1_us_is_still_refused_with_what_is_allowed(tmp_path):
    path = write_pulse(tmp_path, "time_s,accel_g\n0,0\n1e-06,1\n1.5e-06,0\n")
    with pytest.raises(
        ScenarioError,
        match=r"line 4: time_s = 1.5e-06 is not greater than the "
        r"previous time 1e-06 by 1e-06 s or more; allowed: strictly increasing "
        r"times, at least 1e-06 s apart",
    ):
        Tabulated.from_csv(path)


def test_a_bad_line_is_reported_without_reading_the_rest(tmp_path):
    """Line 6 is bad; far below it is a byte that is not UTF-8. Reading the whole file
    first (as before) reports that byte; reading line by line stops at line 6."""
    head = "time_s,accel_g\n0,0\n0.001,1\n0.002,1\n0.003,1\n0.001,1\n"
    body = "".join(f"{0.004 + k * 1e-5:.6f},1\n" for k in range(200_000))
    path = write_pulse(tmp_path, (head + body).encode() + b"\xff\n")
    with pytest.raises(
        ScenarioError,
        match=r"line 6: time_s = 0.001 is not greater than the "
        r"previous time 0.003",
    ):
        Tabulated.from_csv(path)


def test_a_non_utf8_line_is_named(tmp_path):
    path = write_pulse(tmp_path, b"time_s,accel_g\r\n0,0\r\n0.001,\xff\r\n")
    with pytest.raises(ScenarioError, match=r"line 3: byte 0xff is not UTF-8 text"):
        Tabulated.from_csv(path)


@pytest.mark.parametrize("values", ["[22, 22.0]", "[0.0, -0.0]", "[0.1, 0.1]"])
def test_a_grid_value_given_twice_is_refused(tmp_path, values):
    study = write_study(tmp_path, values, '[[metrics]]\nchannel = "neck_rotation_deg"\n')
    with pytest.raises(
        ScenarioError,
        match=r"allowed: a non-empty list of distinct finite "
        r"numbers, strings or booleans \(22 and 22.0, or 0.0 and -0.0, are the "
        r"same number\)",
    ):
        load_study(study)


def test_a_bad_samples_option_is_named_as_the_option(tmp_path, capsys):
    path = tmp_path / "study.toml"
    path.write_text(
        write_study(tmp_path, "[10.0]", "")
        .read_text()
        .replace('type = "grid"', 'type = "sensitivity"\nsamples = 8')
        .replace('"seat.back_angle_deg" = [10.0]', '"seat.back_angle_deg" = [10.0, 20.0]')
        + '[[metrics]]\nchannel = "neck_rotation_deg"\n'
    )
    assert (
        main(
            [
                "sensitivity",
                str(path),
                "--out",
                str(tmp_path / "out"),
                "--method",
                "sobol",
                "--samples",
                "3",
            ]
        )
        == 2
    )
    line = one_error_line(capsys)
    assert f"{path}: --samples 3 (from the command line); allowed: " in line
    assert "design.samples" not in line


def test_a_missing_key_says_what_is_allowed(tmp_path):
    path = write_study(tmp_path, "[10.0]", '[[metrics]]\nchannel = "neck_rotation_deg"\n')
    path.write_text(
        path.read_text()
        .replace('type = "grid"', 'type = "lhs"\nsamples = 4')
        .replace('"seat.back_angle_deg" = [10.0]', '"seat.back_angle_deg" = [10.0, 20.0]')
    )
    with pytest.raises(
        ScenarioError,
        match=r"missing key 'design.seed'; allowed: an integer "
        r">= 0 and <= 4294967295",
    ):
        load_study(path)


def test_warnings_before_an_error_are_not_printed(monkeypatch, capsys):
    def noisy(args):
        warnings.warn("overflow encountered in multiply", RuntimeWarning, stacklevel=1)
        raise ScenarioError("s.toml: seat.backset = 9; allowed: a number in [-0.03, 0.3] [m]")

    monkeypatch.setattr(rearimpact.cli, "_channels", noisy)
    assert main(["channels"]) == 2
    assert one_error_line(capsys) == (
        "rearimpact: error: s.toml: seat.backset = 9; allowed: a number in [-0.03, 0.3] [m]"
    )


def test_warnings_of_a_finished_command_are_one_line_each_without_source(monkeypatch, capsys):
    def noisy(args):
        for _ in range(3):
            warnings.warn("divide by zero encountered in divide", RuntimeWarning, stacklevel=1)
        return 0

    monkeypatch.setattr(rearimpact.cli, "_channels", noisy)
    assert main(["channels"]) == 0
    assert capsys.readouterr().err.splitlines() == [
        "rearimpact: warning: divide by zero encountered in divide"
    ]


@pytest.mark.parametrize("reader", ["head -1", "true"])
def test_assess_into_a_closed_pipe_ends_quietly(tmp_path, reader):
    """``assess RES | head -1`` and a reader gone before the first line (``| true``) end
    with nothing on stderr: no BrokenPipeError traceback, no 'Exception ignored' at exit
    (before: the buffered output was flushed after ``main`` returned, which printed that
    and exited 120). Status 141 when the write failed; 0 when ``head`` took the whole
    small output before it left."""
    synthetic(duration=0.2).save(tmp_path / "res")
    script = (
        "import sys; from rearimpact.cli import main; "
        f"sys.exit(main(['assess', {str(tmp_path / 'res')!r}]))"
    )
    command = f'(sleep 0.5; {sys.executable} -c "{script}"; echo status $? >&2) | {reader}'
    process = subprocess.run(
        command,
        shell=True,
        capture_output=True,
        text=True,
        cwd=ROOT,
        env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"},
        timeout=120,
    )
    assert process.stderr in ("status 141\n", "status 0\n" if reader != "true" else ""), (
        process.stderr
    )
    assert process.stdout == ("" if reader == "true" else process.stdout.splitlines()[0] + "\n")


@pytest.mark.parametrize("arguments", [["--help"], ["--version"], ["sweep", "--help"]])
def test_help_into_a_closed_pipe_ends_quietly(arguments):
    """argparse prints and exits; the flush at exit found the reader gone and printed
    'Exception ignored ... BrokenPipeError' (status 120) before the fix."""
    script = f"import sys; from rearimpact.cli import main; sys.exit(main({arguments!r}))"
    command = f'(sleep 0.5; {sys.executable} -c "{script}"; echo status $? >&2) | true'
    process = subprocess.run(
        command,
        shell=True,
        capture_output=True,
        text=True,
        cwd=ROOT,
        env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"},
        timeout=120,
    )
    assert process.stderr == "status 141\n", process.stderr


@pytest.fixture(scope="module")
def drawable():
    """A 10 ms headrest_22deg run without settling: a result that carries its drawing."""
    import rearimpact

    scenario = rearimpact.load_scenario(ROOT / "scenarios" / "headrest_22deg.toml").replace(
        duration=0.01, settle_time=0.0, output_interval=1e-3
    )
    return rearimpact.simulate(rearimpact.build(scenario))


def test_view_html_prints_no_library_deprecation_warning(drawable, tmp_path):
    """meshcat imports pyzmq's deprecated ``zmq.eventloop.ioloop``: the CLI, collecting
    warnings with the 'default' action, printed 'rearimpact: warning: zmq.eventloop.ioloop
    is deprecated in pyzmq 17...' after every ``view --html`` (in a fresh process)."""
    pytest.importorskip("meshcat")
    drawable.save(tmp_path / "res")
    script = (
        "import sys; from rearimpact.cli import main; "
        f"sys.exit(main(['view', {str(tmp_path / 'res')!r}, '--html', "
        f"{str(tmp_path / 'v.html')!r}]))"
    )
    done = subprocess.run(
        [sys.executable, "-c", script],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"},
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    assert done.stderr == "", done.stderr
    assert (tmp_path / "v.html").is_file()


def test_view_of_a_result_without_its_contact_point_channels_draws_the_rest(
    drawable, tmp_path, capsys
):
    """Fuzzing ``view`` with edited results: one whose channels lack a contact pair's
    point and force channels (``seat_pan_pelvis_point_x_m``...) raised a KeyError
    traceback; the pair's arrow is now left out, as a sphere's without its channel is."""
    pytest.importorskip("meshcat")
    kept = {k: v for k, v in drawable.channels.items() if "_point_" not in k}
    assert len(kept) < len(drawable.channels)
    type(drawable)(**{**drawable.__dict__, "channels": kept}).save(tmp_path / "res")
    assert main(["view", str(tmp_path / "res"), "--html", str(tmp_path / "v.html")]) == 0
    assert "Traceback" not in capsys.readouterr().err
    assert (tmp_path / "v.html").is_file()
