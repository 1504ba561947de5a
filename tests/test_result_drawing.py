"""A saved result is drawn from what it carries, never from its scenario or URDF file.

Short runs (5 ms, no settling, 1 ms samples) are saved and drawn after their scenario has
been edited or deleted, or after a sweep case changed the seatback angle; the playback
HTML escapes the scenario name; the live viewer's web server listens on loopback.
"""

from __future__ import annotations

import dataclasses
import html.parser
import json
import shutil
import urllib.request
from pathlib import Path

import numpy as np
import pytest
from helpers.cli import SHORT, URDF, write
from helpers.studies import BASE

from rearimpact.cli import main
from rearimpact.io import playback
from rearimpact.results.result import Result

pytest.importorskip("meshcat")

TINY = SHORT.replace("\nduration = 0.02\n", "\nduration = 0.005\n").replace(
    "settle_time = 0.05", "settle_time = 0.0"
)


def _seatback_normal(scene) -> np.ndarray:
    """The drawn seatback panel's normal (its local z axis in B1)."""
    for command in scene.commands:
        low = command.lower()
        if low["type"] == "set_transform" and low["path"] == "/meshcat/seat/seatback":
            return np.array(low["matrix"]).reshape(4, 4).T[:3, 2]
    raise AssertionError("no seatback panel in the scene")


def _normal_at(angle_deg: float) -> np.ndarray:
    """A seatback reclined by ``angle_deg`` from vertical faces forward and up."""
    b = np.radians(angle_deg)
    return np.array([np.cos(b), 0.0, np.sin(b)])


def test_test_scenario_is_tiny():
    assert "duration = 0.005" in TINY and "settle_time = 0.0" in TINY
    assert "back_angle_deg = 22.0" in TINY


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory) -> Path:
    """A 5 ms run of viano_22deg with a private URDF copy; scenario and URDF deleted."""
    tmp = tmp_path_factory.mktemp("tiny")
    urdf = tmp / "occupant.urdf"
    shutil.copy(URDF, urdf)
    scenario = write(tmp, TINY.replace(URDF.as_posix(), urdf.as_posix()))
    out = tmp / "out"
    assert main(["run", str(scenario), "--out", str(out)]) == 0
    scenario.unlink()
    urdf.unlink()
    return out


def test_view_needs_neither_scenario_nor_urdf(tiny_run, tmp_path, capsys):
    page = tmp_path / "page.html"
    assert main(["view", str(tiny_run), "--html", str(page)]) == 0
    assert "wrote" in capsys.readouterr().out
    assert page.stat().st_size > 100_000, "the Meshcat viewer and the scene are inlined"


def test_an_edited_scenario_does_not_change_the_drawing(tmp_path):
    scenario = write(tmp_path, TINY)
    out = tmp_path / "out"
    assert main(["run", str(scenario), "--out", str(out)]) == 0
    scenario.write_text(TINY.replace("back_angle_deg = 22.0", "back_angle_deg = 35.0"))
    scene = playback.build_scene(Result.load(out))
    # the stored plane is the simulated one: exact to float64 rounding of cos and sin
    np.testing.assert_allclose(_seatback_normal(scene), _normal_at(22.0), atol=1e-12)


def test_a_sweep_case_is_drawn_with_its_own_seatback(tmp_path):
    study = tmp_path / "study.toml"
    study.write_text(
        f'name = "recline"\nbase = "{BASE.as_posix()}"\n[fixed]\n'
        '"simulation.duration" = 0.005\n"simulation.settle_time" = 0.0\n'
        '"simulation.output_interval" = 1e-3\n[design]\ntype = "grid"\n'
        '[design.parameters]\n"seat.back_angle_deg" = [14.9]\n'
        '[[metrics]]\nchannel = "neck_rotation_deg"\n'
    )
    out = tmp_path / "sweep"
    assert main(["sweep", str(study), "--out", str(out), "--save-results", "--workers", "1"]) == 0
    (case,) = (out / "cases").iterdir()
    loaded = Result.load(case)
    resolved = json.loads(loaded.metadata["scenario_resolved"])
    assert resolved["seat"]["back_angle_deg"] == 14.9 and resolved["duration"] == 0.005
    scene = playback.build_scene(loaded)
    normal = _seatback_normal(scene)
    np.testing.assert_allclose(normal, _normal_at(14.9), atol=1e-12)
    assert not np.allclose(normal, _normal_at(22.0), atol=1e-3), "base scenario's seatback"


def test_an_old_result_without_drawing_is_refused(tiny_run, tmp_path, capsys):
    result = Result.load(tiny_run)
    metadata = {k: v for k, v in result.metadata.items() if k != "drawing"}
    dataclasses.replace(result, metadata=metadata).save(tmp_path / "old")
    assert main(["view", str(tmp_path / "old"), "--html", str(tmp_path / "p.html")]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and "carries no drawing geometry" in err[0], err
    assert err[0].startswith(f"rearimpact: error: {tmp_path / 'old' / 'result.npz'}: ")
    assert "re-run its scenario" in err[0]
    assert not (tmp_path / "p.html").exists()


def test_a_malformed_drawing_is_one_line(tiny_run, tmp_path, capsys):
    result = Result.load(tiny_run)
    broken = {**result.metadata["drawing"], "planes": {"seatback": {"origin": [0, 0]}}}
    dataclasses.replace(result, metadata={**result.metadata, "drawing": broken}).save(
        tmp_path / "broken"
    )
    assert main(["view", str(tmp_path / "broken"), "--html", str(tmp_path / "p.html")]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and "malformed drawing geometry in the metadata" in err[0], err


class _Title(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.inside, self.title, self.scripts = False, "", 0

    def handle_starttag(self, tag, attrs):
        self.inside = tag == "title"
        self.scripts += tag == "script"

    def handle_endtag(self, tag):
        self.inside = False

    def handle_data(self, data):
        if self.inside:
            self.title += data


def test_the_scenario_name_is_escaped_in_the_html(tiny_run):
    result = Result.load(tiny_run)
    name = "</title><script>alert(1)</script>"
    scene = playback.build_scene(
        dataclasses.replace(result, metadata={**result.metadata, "name": name})
    )
    page = playback.html(scene)
    parser = _Title()
    parser.feed(page)
    assert parser.title == f"{name} - rearimpact"
    # the page's own scripts: the Meshcat viewer, the scene loader and the seek hook
    assert parser.scripts == 3
    assert "<script>alert(1)" not in page


def _listening(pid: int) -> set[tuple[str, int]]:
    psutil = pytest.importorskip("psutil")
    return {
        (c.laddr.ip, c.laddr.port)
        for c in psutil.Process(pid).net_connections("inet")
        if c.status == psutil.CONN_LISTEN
    }


@pytest.fixture(scope="module")
def scene(tiny_run):
    return playback.build_scene(Result.load(tiny_run))


def test_live_viewer_listens_on_loopback_only(scene, capsys):
    with playback.serve(scene) as viewer:
        addresses = _listening(viewer.process.pid)
        assert viewer.url.startswith("http://127.0.0.1:")
        with urllib.request.urlopen(viewer.url, timeout=10) as reply:
            assert reply.status == 200
    # the web page and the command socket
    assert len(addresses) == 2 and {ip for ip, _ in addresses} == {"127.0.0.1"}, addresses
    assert "warning" not in capsys.readouterr().err


def test_another_host_is_served_with_a_warning(scene, capsys):
    with playback.serve(scene, host="0.0.0.0") as viewer:
        addresses = _listening(viewer.process.pid)
        port = int(viewer.url.rsplit(":", 1)[1].split("/")[0])
    assert ("0.0.0.0", port) in addresses
    assert {ip for ip, p in addresses if p != port} == {"127.0.0.1"}, "command socket"
    err = capsys.readouterr().err
    assert "warning: the viewer listens on 0.0.0.0, not on loopback" in err


@pytest.mark.parametrize("host", ["192.0.2.254", "not a host"])
def test_a_host_that_cannot_be_bound_is_one_line(tiny_run, host, capsys):
    # 192.0.2.254 (TEST-NET-1) is an address of no interface here; the second no name
    assert main(["view", str(tiny_run), "--host", host]) == 2
    err = capsys.readouterr().err
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(
        f"rearimpact: error: --host {host}: the viewer cannot listen there ("
    ), lines
    assert "allowed: a name or address of this machine" in lines[0]
