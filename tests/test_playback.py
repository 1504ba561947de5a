"""Meshcat playback: scene contents against Pinocchio, and pictures from a real Chromium."""

from __future__ import annotations

import asyncio
import base64
import io
import json
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.request
from pathlib import Path

import matplotlib.image
import numpy as np
import pinocchio as pin
import pytest
from helpers.playback import frames
from scipy.spatial.transform import Rotation

import rearimpact
from rearimpact.cli import main
from rearimpact.forces.belt import Belt
from rearimpact.io import playback

pytest.importorskip("meshcat")

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
needs_chromium = pytest.mark.skipif(
    CHROMIUM is None,
    reason="Chromium is not installed (Debian package 'chromium'; .ci/run installs it)",
)
# Region of a 1280x720 picture where the occupant sits (rows, columns), from the camera
# set in playback.py; the seated occupant covers roughly a third of it.
REGION = (slice(150, 650), slice(380, 900))


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """An 80 ms headrest_22deg run (short settling, 0.5 ms samples), saved, with the contact
    law per sphere (one arrow per sphere; the default per segment: ``per_segment``)."""
    scenario = rearimpact.load_scenario(ROOT / "scenarios/headrest_22deg.toml").replace(
        duration=0.08, settle_time=0.05, output_interval=5e-4, contact_law_per="sphere"
    )
    sim = rearimpact.build(scenario)
    result = rearimpact.simulate(sim)
    out = tmp_path_factory.mktemp("run")
    result.save(out)
    return sim, result, out


@pytest.fixture(scope="module")
def scene(run):
    """The run's scene at real time, one frame per millisecond (every second sample)."""
    sim, result, _ = run
    return playback.build_scene(result, sim)


def _lowered(scene, kind):
    """Return {path: lowered command} for one command type."""
    out = {}
    for command in scene.commands:
        low = command.lower()
        if low["type"] == kind:
            out[low["path"]] = low
    return out


def _pose(position, quaternion):
    pose = np.eye(4)
    pose[:3, :3] = Rotation.from_quat(quaternion).as_matrix()
    pose[:3, 3] = position
    return pose


@pytest.mark.parametrize(
    ("speed", "frame_step", "stride"),
    [(1.0, 1e-3, 2), (0.05, 1e-3, 2), (0.05, 5e-4, 1), (2.0, 1e-2, 20)],
)
def test_frames_and_timing_follow_result_and_speed(run, speed, frame_step, stride):
    sim, result, _ = run
    scene = playback.build_scene(result, sim, speed=speed, frame_step=frame_step)
    expected = result.time[::stride]
    # frame times are copies of result samples: exact
    np.testing.assert_array_equal(scene.frame_times, expected)
    dt = stride * (result.time[1] - result.time[0])
    # playback duration = simulated span / speed; 1e-12 covers float rounding of fps
    assert scene.fps == pytest.approx(speed / dt, rel=1e-12)
    assert scene.duration == pytest.approx((expected[-1] - expected[0]) / speed, rel=1e-9)
    animation = scene.commands[-1].lower()
    assert animation["type"] == "set_animation"
    for clip in animation["animations"]:
        assert clip["clip"]["fps"] == scene.fps
        for track in clip["clip"]["tracks"]:
            times = [key["time"] for key in track["keys"]]
            assert times == list(range(len(expected))), (clip["path"], track["name"])


def test_every_visual_primitive_maps_to_a_meshcat_geometry(run, scene):
    sim, result, _ = run
    objects = {
        p: c for p, c in _lowered(scene, "set_object").items() if p.startswith("/meshcat/occupant/")
    }
    visuals = sim.occupant.visuals
    assert len(visuals) == 17 and len(objects) == len(visuals)
    for k, shape in enumerate(visuals):
        body = result.body_names[shape.joint_id - 1]
        low = objects[f"/meshcat/occupant/{body}/{k:02d}_{shape.link}_{shape.kind}"]
        geometry = low["object"]["geometries"][0]
        if shape.kind == "box":
            assert geometry["type"] == "BoxGeometry"
            dims = (geometry["width"], geometry["height"], geometry["depth"])
            assert dims == pytest.approx(shape.size, abs=0)
        elif shape.kind == "cylinder":
            assert geometry["type"] == "CylinderGeometry"
            assert geometry["radiusTop"] == geometry["radiusBottom"] == shape.size[0]
            assert geometry["height"] == shape.size[1]
        else:
            assert geometry["type"] == "SphereGeometry" and geometry["radius"] == shape.size[0]
        material = low["object"]["materials"][0]
        rgb = [(material["color"] >> s & 255) / 255 for s in (16, 8, 0)]
        # colours are quantised to 8 bits: half a step is 0.5/255
        assert rgb == pytest.approx(shape.rgba[:3], abs=0.5 / 255 + 1e-12)


def test_transforms_at_a_frame_equal_pinocchio_placements(run, scene):
    sim, result, _ = run
    k = len(scene.frame_times) // 2
    sample = int(np.flatnonzero(result.time == scene.frame_times[k])[0])
    model = sim.occupant.model
    data = model.createData()
    pin.forwardKinematics(model, data, result.q[sample])
    statics = _lowered(scene, "set_transform")
    for b, body in enumerate(result.body_names):
        position = frames(scene, f"occupant/{body}", "position")[k]
        quaternion = frames(scene, f"occupant/{body}", "quaternion")[k]
        omi = data.oMi[b + 1]
        # the result stores float64 kinematics from the same Pinocchio model; 1e-9 m / rad
        # allows for the quaternion round trip only
        np.testing.assert_allclose(position, omi.translation, atol=1e-9)
        np.testing.assert_allclose(
            Rotation.from_quat(quaternion).as_matrix(), omi.rotation, atol=1e-9
        )
    for k_shape, shape in enumerate(sim.occupant.visuals):
        body = result.body_names[shape.joint_id - 1]
        node = _pose(
            frames(scene, f"occupant/{body}", "position")[k],
            frames(scene, f"occupant/{body}", "quaternion")[k],
        )
        local = (
            np.array(
                statics[f"/meshcat/occupant/{body}/{k_shape:02d}_{shape.link}_{shape.kind}"][
                    "matrix"
                ]
            )
            .reshape(4, 4)
            .T
        )
        world = node @ local
        expected = data.oMi[shape.joint_id].homogeneous @ shape.placement
        np.testing.assert_allclose(world[:3, 3], expected[:3, 3], atol=1e-9)
        if shape.kind == "cylinder":
            # a Meshcat cylinder's axis is its local y; it must lie on the URDF's local z
            np.testing.assert_allclose(world[:3, 1], expected[:3, 2], atol=1e-9)
        else:
            np.testing.assert_allclose(world[:3, :3], expected[:3, :3], atol=1e-9)


def test_seat_panels_have_real_size_and_angle(run, scene):
    sim, result, _ = run
    objects, statics = _lowered(scene, "set_object"), _lowered(scene, "set_transform")
    assert {"seat_pan", "seatback", "headrest"} <= set(sim.planes)
    for name, plane in sim.planes.items():
        geometry = objects[f"/meshcat/seat/{name}"]["object"]["geometries"][0]
        assert (geometry["width"], geometry["height"]) == pytest.approx(
            (2 * min(plane.half_u, 1.0), 2 * min(plane.half_v, 1.0)), abs=1e-12
        )
        pose = np.array(statics[f"/meshcat/seat/{name}"]["matrix"]).reshape(4, 4).T
        np.testing.assert_allclose(pose[:3, 2], plane.normal, atol=1e-12)
        np.testing.assert_allclose(pose[:3, 0], plane.u_axis, atol=1e-12)
        front = pose[:3, 3] + 0.5 * geometry["depth"] * pose[:3, 2]
        np.testing.assert_allclose(front, plane.origin, atol=1e-12)


def test_belt_segments_join_their_path_points(run, scene):
    sim, result, _ = run
    belts = [e for e in sim.elements if isinstance(e, Belt)]
    assert belts, "headrest_22deg has a lap belt"
    k = len(scene.frame_times) - 1
    data = sim.occupant.model.createData()
    pin.forwardKinematics(sim.occupant.model, data, result.q[-1])
    for belt in belts:
        points = [
            p.position if p.body is None else data.oMi[p.body].act(p.position) for p in belt.path
        ]
        for i, (a, b) in enumerate(zip(points[:-1], points[1:], strict=True)):
            name = f"belts/{belt.name}/{i}"
            pose = _pose(frames(scene, name, "position")[k], frames(scene, name, "quaternion")[k])
            length = frames(scene, name, "scale")[k][1]
            ends = [pose[:3, 3] + s * 0.5 * length * pose[:3, 1] for s in (-1, 1)]
            # Pinocchio vs the result's stored kinematics: same float64 values, 1e-9 m
            np.testing.assert_allclose(ends, [a, b], atol=1e-9)


def test_contact_arrows_scale_with_the_sphere_force(run, scene):
    sim, result, _ = run
    force = result.channel("seatback_back_upper_force_N")[::2]
    length = frames(scene, "overlays/contact_forces/seatback/back_upper", "scale")[:, 1]
    assert force.max() > 100.0, "the upper back loads the seatback in this run"
    np.testing.assert_allclose(length, np.maximum(playback.ARROW_SCALE * force, 1e-6), rtol=1e-12)


def test_bad_speed_is_rejected(run, capsys):
    sim, result, out = run
    with pytest.raises(rearimpact.RearImpactError, match="speed = 0.0"):
        playback.build_scene(result, sim, speed=0.0)
    with pytest.raises(SystemExit) as exit_info:
        main(["view", str(out), "--speed", "-1"])
    assert exit_info.value.code == 2
    assert "expected a positive number, got '-1'" in capsys.readouterr().err


def _screenshot(url: str, path: Path, budget_ms: int) -> np.ndarray:
    """Return the RGB picture [0, 1] of ``url`` in headless Chromium, 1280x720."""
    with tempfile.TemporaryDirectory(ignore_cleanup_errors=True) as profile:
        subprocess.run(
            [
                CHROMIUM,
                "--headless",
                "--no-sandbox",
                "--disable-gpu",
                "--disable-background-networking",
                "--no-first-run",
                "--disable-component-update",
                "--disable-sync",
                f"--user-data-dir={profile}",
                f"--screenshot={path}",
                "--window-size=1280,720",
                f"--virtual-time-budget={budget_ms}",
                url,
            ],
            capture_output=True,
            timeout=60,
            check=True,
        )
    return matplotlib.image.imread(path)[..., :3]


def _changed(a: np.ndarray, b: np.ndarray) -> float:
    """Share of pixels in the occupant region whose colour differs by > 0.1 (of 3)."""
    return float(np.mean(np.abs(a[REGION] - b[REGION]).sum(axis=-1) > 0.1))


@pytest.fixture(scope="module")
def static_pictures(run, tmp_path_factory):
    sim, result, _ = run
    if CHROMIUM is None:
        pytest.skip("Chromium is not installed")
    out = tmp_path_factory.mktemp("html")
    page = playback.write_html(playback.build_scene(result, sim, speed=0.05), out / "run.html")
    url = page.resolve().as_uri()
    return {
        "empty": _screenshot(f"{url}?t=0&hide=meshcat/occupant", out / "empty.png", 2000),
        "start": _screenshot(f"{url}?t=0", out / "start.png", 2000),
        "late": _screenshot(f"{url}?t=0.08", out / "late.png", 2000),
        "html": page.read_text(encoding="utf-8"),
    }


@needs_chromium
def test_static_html_draws_the_occupant_and_moves(static_pictures):
    pictures = static_pictures
    assert "<script src" not in pictures["html"] and "<link" not in pictures["html"]
    # the occupant covers about a third of the region; a tenth is a clear "drawn"
    assert _changed(pictures["start"], pictures["empty"]) > 0.10
    # 80 ms into the pulse the torso and head have moved by centimetres: > 1 % of pixels
    assert _changed(pictures["start"], pictures["late"]) > 0.01


async def _devtools_pictures(url: str, times: list[float], speed: float):
    """Open ``url`` in headless Chromium over the DevTools protocol; seek and capture.

    Waits until Meshcat has loaded the animation, then for each simulated time [s] pauses
    the animation there and takes a 1280x720 screenshot. Returns the animation duration
    reported by the browser [s] and the RGB pictures.
    """
    from tornado.websocket import websocket_connect

    with tempfile.TemporaryDirectory(ignore_cleanup_errors=True) as profile:
        browser = subprocess.Popen(
            [
                CHROMIUM,
                "--headless",
                "--no-sandbox",
                "--disable-gpu",
                "--disable-background-networking",
                "--no-first-run",
                "--disable-component-update",
                "--disable-sync",
                f"--user-data-dir={profile}",
                "--remote-debugging-port=0",
                "--window-size=1280,720",
                "about:blank",
            ],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
        )
        try:
            line = ""
            while "DevTools listening on" not in line:
                line = browser.stderr.readline()
                assert line, "Chromium exited before opening its DevTools port"
            port = line.split("ws://127.0.0.1:")[1].split("/")[0]
            with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list") as reply:
                page = next(t for t in json.load(reply) if t["type"] == "page")
            socket = await websocket_connect(page["webSocketDebuggerUrl"], max_message_size=1 << 26)
            ids = iter(range(1, 1 << 30))

            async def call(method, **params):
                key = next(ids)
                await socket.write_message(
                    json.dumps({"id": key, "method": method, "params": params})
                )
                while True:
                    message = json.loads(await socket.read_message())
                    if message.get("id") == key:
                        return message["result"]

            async def evaluate(expression):
                result = await call(
                    "Runtime.evaluate", expression=expression, awaitPromise=True, returnByValue=True
                )
                return result["result"].get("value")

            await call(
                "Emulation.setDeviceMetricsOverride",
                width=1280,
                height=720,
                deviceScaleFactor=1,
                mobile=False,
            )
            await call("Page.navigate", url=url)
            deadline = time.monotonic() + 30
            loaded = "typeof viewer !== 'undefined' && viewer.animator.duration > 0"
            while not await evaluate(loaded):
                assert time.monotonic() < deadline, "the scene never reached the browser"
                await asyncio.sleep(0.2)
            duration = await evaluate("viewer.animator.duration")
            pictures = []
            for t in times:
                await evaluate(
                    f"viewer.animator.pause(); viewer.animator.seek({t / speed});"
                    "new Promise((r) => requestAnimationFrame(() => "
                    "requestAnimationFrame(() => r(true))))"
                )
                shot = await call("Page.captureScreenshot", format="png")
                png = io.BytesIO(base64.b64decode(shot["data"]))
                pictures.append(matplotlib.image.imread(png, format="png")[..., :3])
            socket.close()
            return duration, pictures
        finally:
            browser.terminate()
            browser.wait(timeout=20)


@needs_chromium
def test_live_server_draws_the_occupant_moves_and_stops(run, scene, static_pictures):
    _, _, out = run
    speed = 0.05
    proc = subprocess.Popen(
        [sys.executable, "-m", "rearimpact.cli", "view", str(out), "--speed", str(speed)],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        url, deadline = "", time.monotonic() + 45
        while not url.startswith("http://127.0.0.1") and time.monotonic() < deadline:
            url = proc.stdout.readline().strip()
        assert url.startswith("http://127.0.0.1"), "rearimpact view printed no local URL"
        duration, (start, late) = asyncio.run(_devtools_pictures(url, [0.0, 0.08], speed))
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=20)
    # three.js's clip duration (last frame / fps) against the scene's; three.js keeps key
    # times in a Float32Array: 1e-6 relative covers its 6e-8 rounding
    assert duration == pytest.approx(scene.duration / speed, rel=1e-6)
    assert _changed(start, static_pictures["empty"]) > 0.10
    # the same frame as the static page's t = 0 (same camera and scene): nearly no change
    assert _changed(start, static_pictures["start"]) < 0.01
    assert _changed(start, late) > 0.01
    with pytest.raises(urllib.error.URLError):
        urllib.request.urlopen(url, timeout=5)


@pytest.fixture(scope="module")
def yielding(tmp_path_factory):
    """120 ms of euroncap_medium_yielding (short settling, 0.5 ms samples) and its scene."""
    scenario = rearimpact.load_scenario(ROOT / "scenarios/euroncap_medium_yielding.toml")
    sim = rearimpact.build(scenario.replace(duration=0.12, settle_time=0.05, output_interval=5e-4))
    result = rearimpact.simulate(sim)
    return sim, result, playback.build_scene(result)


def test_moving_seatback_and_headrest_are_drawn_in_the_seatback_frame(yielding):
    sim, result, scene = yielding
    objects, statics = _lowered(scene, "set_object"), _lowered(scene, "set_transform")
    for name in ("seatback", "headrest"):
        assert f"/meshcat/seat/{name}" not in objects
        pose = np.array(statics[f"/meshcat/occupant/seatback/seat_{name}"]["matrix"])
        # the panel's pose in the seatback frame is its B1 pose at the design angle
        np.testing.assert_allclose(pose.reshape(4, 4).T[:3, 2], sim.planes[name].normal, atol=1e-12)
    assert "/meshcat/seat/seat_pan" in objects
    quaternion = frames(scene, "occupant/seatback", "quaternion")
    angle = sim.occupant.model.idx_qs[sim.occupant.model.getJointId("seatback")]
    q = result.q[::2, angle]
    assert np.max(q) > np.radians(3.0), "the seatback opens by degrees in this run"
    # the frame turns about -y by the joint angle in every frame (rotation matrix of the
    # recorded kinematics vs the joint coordinate): rounding only
    expected = Rotation.from_rotvec(np.outer(q, [0.0, -1.0, 0.0])).as_quat()
    np.testing.assert_allclose(np.abs(np.sum(quaternion * expected, axis=1)), 1.0, atol=1e-9)


@needs_chromium
def test_static_html_turns_the_seatback(yielding, tmp_path):
    """With the occupant hidden, the seatback and headrest panels are all that moves."""
    _, result, scene = yielding
    page = playback.write_html(playback.build_scene(result, speed=0.05), tmp_path / "y.html")
    bodies = [b for b in result.body_names if b != "seatback"]
    hidden = ",".join([*(f"meshcat/occupant/{b}" for b in bodies), "meshcat/overlays"])
    url = page.resolve().as_uri()
    peak = float(result.time[np.argmax(result.channels["seatback_rotation_deg"])])
    start = _screenshot(f"{url}?t=0&hide={hidden}", tmp_path / "start.png", 2000)
    opened = _screenshot(f"{url}?t={peak}&hide={hidden}", tmp_path / "open.png", 2000)
    still = _screenshot(
        f"{url}?t=0&hide={hidden},meshcat/occupant/seatback", tmp_path / "still.png", 2000
    )
    # the panels cover a few per cent of the region; turned by degrees they leave part of it
    assert _changed(start, still) > 0.01, "the seatback panels are not drawn"
    assert _changed(start, opened) > 0.005, "the seatback panels do not turn"


def _smoothstep_fade(margin, taper):
    """Edge factor of one in-plane axis: 1 inside, smoothstep over ``taper``, 0 outside."""
    if taper == 0.0:
        return 1.0 if margin >= 0.0 else 0.0
    s = min(max(margin / taper, 0.0), 1.0)
    return s * s * (3.0 - 2.0 * s)


def _hand_contact_point(result, plane, plane_body, spheres, k):
    """The contact point [m] of a segment's ``spheres`` at sample ``k``, or None.

    Written from the law's definition (PlaneContact): a sphere penetrates by
    ``x = max(r - (c - o)·n, 0)``, faded by the edge weight ``w`` (smoothstep over the
    plane's taper inside each border) to ``y = w·x``, at ``c - (r - x/2)·n``; the
    segment's ``Y = (Σ y^16)^(1/16)`` and its point the mean of the spheres' weighted by
    ``(y/Y)^15·w``. ``None`` when none penetrates.
    """
    if plane_body is None:
        turn, shift = np.eye(3), np.zeros(3)
    else:
        turn = result.body_rotation[k, plane_body - 1]
        shift = result.joint_position[k, plane_body - 1]
    o, n = shift + turn @ plane.origin, turn @ plane.normal
    u, v = turn @ plane.u_axis, turn @ plane.v_axis
    points, depths, weights = [], [], []
    for sphere in spheres:
        b = sphere.joint_id - 1
        c = result.joint_position[k, b] + result.body_rotation[k, b] @ sphere.center
        w = _smoothstep_fade(plane.half_u - abs((c - o) @ u), plane.taper) * _smoothstep_fade(
            plane.half_v - abs((c - o) @ v), plane.taper
        )
        x = max(sphere.radius - (c - o) @ n, 0.0) if w > 0.0 else 0.0
        points.append(c - (sphere.radius - 0.5 * x) * n)
        depths.append(w * x)
        weights.append(w)
    depths, weights = np.array(depths), np.array(weights)
    if depths.max() == 0.0:
        return None
    y = np.sum(depths**16) ** (1 / 16)
    return np.average(points, axis=0, weights=(depths / y) ** 15 * weights)


def _spheres(sim):
    return {s.name: s for s in sim.occupant.spheres}


def _segment_run(name, duration):
    """A run of scenario ``name`` with the law per segment, no settling, 0.5 ms samples."""
    scenario = rearimpact.load_scenario(ROOT / f"scenarios/{name}.toml").replace(
        contact_law_per="segment", duration=duration, settle_time=0.0, output_interval=5e-4
    )
    sim = rearimpact.build(scenario)
    return sim, rearimpact.simulate(sim)


@pytest.fixture(scope="module")
def per_segment(tmp_path_factory):
    """60 ms of headrest_22deg with the law per segment, saved, reloaded and drawn from the
    saved drawing alone (no scenario)."""
    sim, result = _segment_run("headrest_22deg", 0.06)
    out = tmp_path_factory.mktemp("segment")
    result.save(out)
    loaded = rearimpact.Result.load(out)
    return sim, result, playback.build_scene(loaded), out


def _load_fell(result, element, pair, n, k, window=0.003):
    """Whether the pair's normal force at sample ``k`` is below its maximum of the last
    ``window`` [s]: friction holds the bristles at the normal load of about the last
    millisecond (ContactLaw), so while the load falls it may exceed ``mu`` times it."""
    force = np.column_stack([result.channel(f"{element}_{pair}_force_{a}_N") for a in "xyz"])
    start = int(np.searchsorted(result.time, result.time[k] - window))
    return force[k] @ n < max(force[j] @ n for j in range(start, k + 1))


FLOAT64 = {"position": 1e-9, "length": 1e-9, "direction": 1e-9}
"""Tolerances of an arrow drawn from the run in memory: float64 rounding."""
FLOAT32 = {"position": 1e-7, "length": 2.0**-23, "direction": 1e-6}
"""Tolerances of an arrow drawn from a saved result (float32 channels, 2^-24 relative):
points of at most 1 m to 6e-8 m, a force to 2^-24 (the length to twice that), a unit
direction from three rounded components to 1e-7 (1e-6 leaves room)."""


def _check_pair_arrows(sim, result, scene, contacts, tolerance=FLOAT64):
    """Check each pair's arrow against the law's definition in every frame; return the
    pairs that carried force.

    Position: against :func:`_hand_contact_point` from the recorded body motion, in the
    frames where the pair carries at least 1 N. Both are float64 sums of a few products
    of the same recorded kinematics (the element's from its right-hand-side evaluation,
    the result's from the RNEA placements). The weighted mean is ill-conditioned at
    touch (at t = 0 the spheres are posed on the seat, 3e-17 m deep, 6e-13 N); from 1 N
    (20 µm on K0 = 48 570 N/m) a 1e-16 m rounding of a depth moves the point by 1e-12 m
    per 0.1 m of sphere spread, so 1e-9 m is rounding. Direction: along the recorded
    force and within the friction cone about the plane normal (Coulomb,
    ``|F_t| <= mu·F_n``, where the normal force is not falling), 1e-9 for rounding.
    Length: ARROW_SCALE per newton of the element's own magnitude channel, 1e-9 relative.
    A scene drawn from a saved result is checked to ``tolerance`` :data:`FLOAT32` instead.
    """
    stride = 2
    loaded = set()
    for element in (e for e in sim.elements if getattr(e, "name", None) in contacts):
        for pair in element.pair_names:
            path = f"overlays/contact_forces/{element.name}/{pair}"
            position = frames(scene, path, "position")
            axis = Rotation.from_quat(frames(scene, path, "quaternion")).apply([0.0, 1.0, 0.0])
            length = frames(scene, path, "scale")[:, 1]
            force = result.channel(f"{element.name}_{pair}_force_N")[::stride]
            np.testing.assert_allclose(
                length,
                np.maximum(playback.ARROW_SCALE * force, 1e-6),
                rtol=tolerance["length"],
                err_msg=path,
            )
            spheres = [
                _spheres(sim)[name]
                for name, seg in zip(element.sphere_names, element.segments, strict=True)
                if seg == pair
            ]
            for frame, k in enumerate(range(0, len(result.time), stride)):
                if force[frame] < 1.0:
                    continue
                loaded.add((element.name, pair))
                expected = _hand_contact_point(
                    result, element.plane, element.plane_body, spheres, k
                )
                assert expected is not None, (path, result.time[k])
                np.testing.assert_allclose(
                    position[frame],
                    expected,
                    atol=tolerance["position"],
                    err_msg=f"{path} at {result.time[k]} s",
                )
                turn = (
                    np.eye(3)
                    if element.plane_body is None
                    else result.body_rotation[k, element.plane_body - 1]
                )
                n = turn @ element.plane.normal
                recorded = [result.channel(f"{element.name}_{pair}_force_{a}_N")[k] for a in "xyz"]
                np.testing.assert_allclose(
                    axis[frame],
                    recorded / np.linalg.norm(recorded),
                    atol=tolerance["direction"],
                    err_msg=path,
                )
                normal = axis[frame] @ n
                tangential = np.linalg.norm(axis[frame] - normal * n)
                assert normal > 0.0, (path, result.time[k])
                if not _load_fell(result, element.name, pair, n, k):
                    assert tangential <= element.law.mu * normal * (1 + tolerance["direction"]), (
                        path,
                        tangential,
                    )
    return loaded


def test_segment_arrows_sit_at_the_pairs_contact_point_along_the_force(per_segment):
    sim, result, scene, _ = per_segment
    contacts = ("seat_pan", "seatback", "headrest", "floor")
    drawn = {
        p.entries[-2:]
        for p in scene.animation.clips
        if p.entries[:3] == ("meshcat", "overlays", "contact_forces")
    }
    pairs = {
        (e.name, pair)
        for e in sim.elements
        if getattr(e, "name", None) in contacts
        for pair in e.pair_names
    }
    assert drawn == pairs and len(pairs) == 11
    loaded = _check_pair_arrows(sim, result, scene, contacts, FLOAT32)
    # in 60 ms the pelvis, mid torso and chest load the seat and the feet the floor
    assert {("seat_pan", "pelvis"), ("seatback", "chest"), ("floor", "foot_left")} <= loaded
    sliding = result.channel("seat_pan_pelvis_force_x_N")
    assert np.max(np.abs(sliding)) > 100.0, "friction tilts the pelvis arrow in this run"


def test_segment_arrows_follow_the_yielding_seatback():
    sim, result = _segment_run("euroncap_medium_yielding", 0.08)
    scene = playback.build_scene(result)
    angle = sim.occupant.model.idx_qs[sim.occupant.model.getJointId("seatback")]
    # 1 deg at the chest, 0.5 m above the pivot, moves the plane by 9 mm >> 1e-9 m
    assert np.max(result.q[:, angle]) > np.radians(1.0), "the seatback opens in this run"
    loaded = _check_pair_arrows(sim, result, scene, ("seatback", "headrest"))
    assert ("seatback", "chest") in loaded


def test_sphere_arrows_stay_at_the_sphere_along_the_normal(run, scene):
    sim, result, _ = run
    assert not [name for name in result.channels if "_point_" in name]
    seatback = next(e for e in sim.elements if getattr(e, "name", None) == "seatback")
    sphere = _spheres(sim)["back_upper"]
    path = "overlays/contact_forces/seatback/back_upper"
    position, quaternion = frames(scene, path, "position"), frames(scene, path, "quaternion")
    n, o, r = seatback.plane.normal, seatback.plane.origin, sphere.radius
    for frame, k in enumerate(range(0, len(result.time), 2)):
        b = sphere.joint_id - 1
        c = result.joint_position[k, b] + result.body_rotation[k, b] @ sphere.center
        x = max(r - (c - o) @ n, 0.0)
        # the same formula on the same float64 kinematics: rounding, 1e-9 m
        np.testing.assert_allclose(position[frame], c - (r - 0.5 * x) * n, atol=1e-9)
        np.testing.assert_allclose(
            Rotation.from_quat(quaternion[frame]).apply([0, 1, 0]), n, atol=1e-9
        )


@needs_chromium
def test_static_html_draws_the_segment_arrows(per_segment, tmp_path):
    """With the occupant hidden, the arrows are drawn at 60 ms; hiding them blanks them."""
    _, _, _, out = per_segment
    page = tmp_path / "segment.html"
    assert main(["view", str(out), "--speed", "0.05", "--html", str(page)]) == 0
    url = page.resolve().as_uri()
    arrows = _screenshot(f"{url}?t=0.06&hide=meshcat/occupant", tmp_path / "arrows.png", 2000)
    none = _screenshot(
        f"{url}?t=0.06&hide=meshcat/occupant,meshcat/overlays/contact_forces",
        tmp_path / "none.png",
        2000,
    )
    # eleven cones, the seatback's about 0.3 m long: well over 0.2 % of the region
    assert _changed(arrows, none) > 0.002
