"""Browser playback of a saved result with Meshcat: a live viewer or one self-contained HTML.

:func:`build_scene` turns a :class:`~rearimpact.results.result.Result` into a :class:`Scene`: the
Meshcat commands that draw the occupant's URDF visual primitives, the seat planes as
translucent panels at their real size and angle, the belts and springs, and the overlays (contact
force arrows, head mass-centre path), plus one Meshcat animation that moves them. Everything
is drawn in the vehicle frame B1. :func:`write_html` packs the scene with Meshcat's
browser viewer into one HTML file that needs no server and no network; :func:`serve`
sends it to a Meshcat server whose web page listens on 127.0.0.1 unless told otherwise.
The browser-side parts and the Meshcat tree layout are described in ``viz/README.md``.

Meshcat is imported only here and in the server process (:mod:`rearimpact.io.meshcat_server`),
so the rest of the package runs without it.
"""

from __future__ import annotations

import base64
import contextlib
import io
import ipaddress
import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
import webbrowser
from dataclasses import dataclass
from html import escape
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from scipy.spatial.transform import Rotation

from rearimpact.analysis.seat_outputs import placed_plane
from rearimpact.engine.drawing import Drawing, drawing_of
from rearimpact.exceptions import RearImpactError
from rearimpact.model.occupant import VisualShape
from rearimpact.model.roles import Roles
from rearimpact.outputs import output_file, write_text
from rearimpact.results.result import RESULT_FILE, Result

if TYPE_CHECKING:
    from rearimpact.engine.simulation import Simulation

ROOT = "/meshcat"
LOOPBACK = "127.0.0.1"  # where the live viewer's web page listens unless told otherwise
FRAME_STEP = 1e-3  # [s] of simulated time between animation frames
ARROW_SCALE = 2e-4  # [m/N] contact arrow length per newton
ARROW_RADIUS = 0.012  # [m] at the tail
BELT_RADIUS = 0.008  # [m] unloaded webbing
BELT_FORCE_SCALE = 2000.0  # [N] tension that doubles the drawn belt thickness
MIN_THICKNESS = 0.25  # of BELT_RADIUS, for a path whose force is a push
PANEL_THICKNESS = 0.02  # [m] seat panels, drawn behind the contact surface
PANEL_RGBA = {"floor": (0.5, 0.5, 0.5, 0.12)}
DEFAULT_PANEL_RGBA = (0.45, 0.45, 0.5, 0.45)
CAMERA_TARGET = (-0.12, 0.0, 0.3)  # [m] in B1
CAMERA_OFFSET = (0.45, 1.7, 0.15)  # [m] in B1, from the target
_Y_TO_Z = np.array([[1.0, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]])

HOOK_JS = """
(function () {
  const info = window.rearimpact;
  const params = new URLSearchParams(window.location.search || window.location.hash.slice(1));
  info.seek = function (t) {
    const playback = Math.max(0, (t - info.t0) / info.speed);
    viewer.animator.pause();
    viewer.animator.seek(playback);
    viewer.animator.display_progress(playback);
  };
  if (params.has("t")) {
    info.seek(parseFloat(params.get("t")));
  }
  (params.get("hide") || "").split(",").filter((p) => p).forEach(function (p) {
    viewer.scene_tree.find(p.split("/").filter((s) => s)).set_property("visible", false);
  });
})();
"""


@dataclass(frozen=True)
class Scene:
    """Meshcat commands that draw and animate one result.

    Attributes:
        commands: Meshcat command objects (``meshcat.commands``), in sending order; the
            last one is the animation.
        frame_times: (m,) simulated time of each animation frame [s].
        fps: animation frames per second of playback [1/s]; frame ``k`` plays at
            ``k / fps = (frame_times[k] - frame_times[0]) / speed``.
        speed: playback speed, 1 = real time.
        name: run name shown as the page title.
    """

    commands: tuple
    frame_times: np.ndarray
    fps: float
    speed: float
    name: str

    @property
    def duration(self) -> float:
        """Playback duration of the animation [s]."""
        return (len(self.frame_times) - 1) / self.fps

    @property
    def animation(self):
        """The ``meshcat.animation.Animation`` of the scene."""
        return self.commands[-1].animation


def _meshcat():
    try:
        import meshcat
        import meshcat.animation
        import meshcat.commands
        import meshcat.geometry
        import meshcat.path
        import meshcat.transformations
    except ImportError as exc:
        raise RearImpactError(
            f"playback needs the meshcat package ({exc}); install it with "
            "'python -m pip install meshcat'"
        ) from None
    return meshcat


def _hex(rgba: tuple[float, ...]) -> int:
    r, g, b = (int(round(255 * np.clip(c, 0.0, 1.0))) for c in rgba[:3])
    return (r << 16) | (g << 8) | b


def _material(mc, rgba: tuple[float, ...]):
    return mc.geometry.MeshLambertMaterial(color=_hex(rgba), opacity=float(rgba[3]))


def shape_geometry(shape: VisualShape):
    """Return the Meshcat geometry of a URDF visual primitive and its pose in the joint frame.

    Meshcat cylinders lie along their local y axis, URDF cylinders along z, so a cylinder's
    pose gets a +90 degree turn about x.

    Args:
        shape: the visual primitive.

    Returns:
        ``(geometry, placement)``: a ``meshcat.geometry`` object and a 4x4 pose [m].
    """
    geometry = _meshcat().geometry
    if shape.kind == "box":
        return geometry.Box(list(shape.size)), shape.placement
    if shape.kind == "cylinder":
        radius, length = shape.size
        return geometry.Cylinder(length, radius), shape.placement @ _Y_TO_Z
    if shape.kind == "sphere":
        return geometry.Sphere(shape.size[0]), shape.placement
    raise RearImpactError(
        f"visual of link '{shape.link}' has kind '{shape.kind}'; allowed: box, cylinder, sphere"
    )


def _frame_indices(result: Result, frame_step: float) -> np.ndarray:
    dt = float(result.time[1] - result.time[0])
    stride = max(1, int(round(frame_step / dt)))
    return np.arange(0, len(result.time), stride)


def _y_towards(direction: np.ndarray) -> np.ndarray:
    """Return (n, 4) quaternions (x, y, z, w) turning +y onto each row of ``direction``."""
    d = direction / np.maximum(np.linalg.norm(direction, axis=-1, keepdims=True), 1e-12)
    y = np.array([0.0, 1.0, 0.0])
    axis = np.cross(y, d)
    s = np.linalg.norm(axis, axis=-1)
    c = d @ y
    angle = np.arctan2(s, c)
    axis = np.where(s[:, None] > 1e-12, axis / np.maximum(s, 1e-12)[:, None], [[1.0, 0, 0]])
    return Rotation.from_rotvec(axis * angle[:, None]).as_quat()


class _Builder:
    """Collects commands and animation tracks for :func:`build_scene`."""

    def __init__(self, mc, fps: float, frames: int) -> None:
        self.mc = mc
        self.commands: list = []
        self.animation = mc.animation.Animation(default_framerate=fps)
        self.fps = fps
        self.keys = list(range(frames))

    def path(self, name: str):
        return self.mc.path.Path(tuple(p for p in f"{ROOT}/{name}".split("/") if p))

    def add(self, name: str, geometry, rgba, pose: np.ndarray | None = None) -> None:
        path = self.path(name)
        self.commands.append(self.mc.commands.SetObject(geometry, _material(self.mc, rgba), path))
        if pose is not None:
            self.commands.append(self.mc.commands.SetTransform(np.asarray(pose, float), path))

    def animate(self, name: str, position, quaternion=None, scale=None) -> None:
        """Add position (m, 3), quaternion (m, 4) x, y, z, w and scale (m, 3) tracks."""
        tracks = {}
        for prop, jstype, values in (
            ("position", "vector3", position),
            ("quaternion", "quaternion", quaternion),
            ("scale", "vector3", scale),
        ):
            if values is not None:
                tracks[prop] = self.mc.animation.AnimationTrack(
                    prop, jstype, list(self.keys), np.asarray(values, float).tolist()
                )
        clip = self.mc.animation.AnimationClip(tracks=tracks, fps=self.fps)
        self.animation.clips[self.path(name)] = clip

    def set_property(self, path: str, key: str, value) -> None:
        self.commands.append(
            self.mc.commands.SetProperty(
                key, value, self.mc.path.Path(tuple(p for p in path.split("/") if p))
            )
        )


def build_scene(
    result: Result,
    simulation: Simulation | Drawing | None = None,
    speed: float = 1.0,
    frame_step: float = FRAME_STEP,
) -> Scene:
    """Build the Meshcat scene and animation of a result.

    Args:
        result: the saved run.
        simulation: the :class:`~rearimpact.engine.simulation.Simulation` it came from (seat
            planes, belts, contacts, occupant), or a :class:`~rearimpact.engine.drawing.Drawing`;
            when ``None``, the drawing the result carries (:mod:`rearimpact.engine.drawing`): no
            scenario file is read.
        speed: playback speed factor, 1 = real time (a 0.3 s event at 0.05 lasts 6 s).
        frame_step: simulated time between animation frames [s], rounded to a whole
            number of result samples; three.js interpolates between frames.

    Returns:
        The scene; animation frame ``k`` shows result sample ``k * stride``.

    Raises:
        RearImpactError: a non-positive speed or frame step, a result that carries no
            drawing (saved by an older rearimpact), or one that does not match the
            simulation's occupant.
    """
    for key, value in (("speed", speed), ("frame_step", frame_step)):
        if not (np.isfinite(value) and value > 0):
            raise RearImpactError(f"playback {key} = {value!r}; allowed: > 0")
    mc = _meshcat()
    drawing = _drawing(result, simulation)
    index = _frame_indices(result, frame_step)
    times = result.time[index]
    fps = speed / float(times[1] - times[0]) if len(times) > 1 else 1.0
    builder = _Builder(mc, fps, len(index))
    rotation = result.body_rotation[index]
    origin = result.joint_position[index]
    _add_occupant(builder, result, drawing, rotation, origin)
    _add_seat(builder, result, drawing)
    for entry in drawing.elements:
        DRAWERS[entry["kind"]](builder, result, drawing, entry, index, rotation, origin)
    _add_head_path(builder, result, index)
    _set_view(builder)
    return Scene(
        tuple(builder.commands),
        times,
        fps,
        float(speed),
        str(result.metadata.get("name", "rearimpact")),
    )


def _drawing(result: Result, simulation: Simulation | Drawing | None) -> Drawing:
    """Return what to draw (see :func:`build_scene`), checked against the result's bodies."""
    if simulation is None:
        drawing = Drawing.of_result(result)
    else:
        drawing = (
            simulation
            if isinstance(simulation, Drawing)
            else drawing_of(simulation.occupant, simulation.planes, simulation.elements)
        )
    if len(result.body_names) != drawing.bodies:
        raise RearImpactError(
            f"the result has {len(result.body_names)} bodies but its drawing has "
            f"{drawing.bodies} moving bodies"
        )
    return drawing


def _add_occupant(
    builder: _Builder, result: Result, drawing: Drawing, rotation: np.ndarray, origin: np.ndarray
) -> None:
    """Animate every body's frame and add its visual primitives to it."""
    nb = drawing.bodies
    quaternion = Rotation.from_matrix(rotation.reshape(-1, 3, 3)).as_quat().reshape(-1, nb, 4)
    for b, body in enumerate(result.body_names):
        builder.animate(f"occupant/{body}", origin[:, b], quaternion[:, b])
    for k, shape in enumerate(drawing.visuals):
        geometry, pose = shape_geometry(shape)
        body = "sled" if shape.joint_id == 0 else result.body_names[shape.joint_id - 1]
        builder.add(
            f"occupant/{body}/{k:02d}_{shape.link}_{shape.kind}", geometry, shape.rgba, pose
        )


def _add_seat(builder: _Builder, result: Result, drawing: Drawing) -> None:
    """Add each seat plane as a thin panel behind its contact surface.

    A plane carried by a body (the seatback and headrest on a recliner) is drawn in that
    body's animated frame, ``occupant/<body>/seat_<name>``, so it turns with the body in
    every frame; the others are fixed in B1 under ``seat/<name>``.
    """
    for name, plane in drawing.planes.items():
        frame = np.eye(4)
        frame[:3, :3] = np.column_stack((plane.u_axis, plane.v_axis, plane.normal))
        frame[:3, 3] = plane.origin - 0.5 * PANEL_THICKNESS * plane.normal
        size = [2 * min(plane.half_u, 1.0), 2 * min(plane.half_v, 1.0), PANEL_THICKNESS]
        body = drawing.plane_bodies.get(name)
        path = (
            f"seat/{name}"
            if body is None
            else f"occupant/{result.body_names[body - 1]}/seat_{name}"
        )
        builder.add(
            path, builder.mc.geometry.Box(size), PANEL_RGBA.get(name, DEFAULT_PANEL_RGBA), frame
        )


def _set_view(builder: _Builder) -> None:
    """Hide the grid, set the background and camera, show B1's axes; start the animation."""
    mc = builder.mc
    builder.set_property("/Grid", "visible", False)
    builder.set_property("/Background", "top_color", [1.0, 1.0, 1.0])
    builder.set_property("/Background", "bottom_color", [0.85, 0.87, 0.9])
    builder.set_property("/Axes", "visible", False)
    builder.commands.append(
        mc.commands.SetObject(mc.geometry.triad(0.2), path=builder.path("B1_axes"))
    )
    builder.commands.append(
        mc.commands.SetTransform(
            mc.transformations.translation_matrix(-np.asarray(CAMERA_TARGET)), builder.path("")
        )
    )
    dx, dy, dz = CAMERA_OFFSET
    builder.set_property("/Cameras/default/rotated/<object>", "position", [dx, dz, -dy])
    builder.commands.append(mc.commands.SetAnimation(builder.animation, play=True, repetitions=1))


def _world(rotation: np.ndarray, origin: np.ndarray, joint: int, local: np.ndarray) -> np.ndarray:
    """Return (m, 3) B1 positions of a point fixed in joint ``joint``'s frame [m].

    Joint 0 is the sled (B1 itself): the bodies a rig holds (:mod:`rearimpact.model.rig`).
    """
    if joint == 0:
        return np.broadcast_to(np.asarray(local, dtype=float), (len(rotation), 3))
    return np.einsum("mij,j->mi", rotation[:, joint - 1], local) + origin[:, joint - 1]


def _add_path(
    builder: _Builder, result, drawing: Drawing, entry: dict, index, rotation, origin
) -> None:
    """Draw a ``path`` entry (a belt, a spring): one cylinder per segment, thickened by force.

    The thickness is ``1 + F/BELT_FORCE_SCALE`` times :data:`BELT_RADIUS`, at least
    :data:`MIN_THICKNESS` times (a spring pushing hard).
    """
    points = [
        np.broadcast_to(p["position"], (len(index), 3))
        if p["body"] is None
        else _world(rotation, origin, p["body"], np.asarray(p["position"], dtype=float))
        for p in entry["points"]
    ]
    channel = entry["force_channel"]
    force = result.channels[channel][index] if channel in result.channels else 0.0
    thick = np.broadcast_to(
        np.maximum(1.0 + np.asarray(force) / BELT_FORCE_SCALE, MIN_THICKNESS), (len(index),)
    )
    geometry = builder.mc.geometry.Cylinder(1.0, BELT_RADIUS)
    for k, (a, b) in enumerate(zip(points[:-1], points[1:], strict=True)):
        name = f"{entry['group']}/{entry['name']}/{k}"
        builder.add(name, geometry, (0.15, 0.15, 0.15, 1.0))
        span = b - a
        length = np.linalg.norm(span, axis=1)
        builder.animate(
            name, 0.5 * (a + b), _y_towards(span), np.column_stack((thick, length, thick))
        )


def _add_arrow(
    builder: _Builder, path: str, point: np.ndarray, direction: np.ndarray, force: np.ndarray
) -> None:
    """Animate a cone under ``path``, its tip at ``point`` (m, 3) [m], along ``direction``.

    The cone is :data:`ARROW_SCALE` long per newton of ``force`` (m,) [N].
    """
    geometry = builder.mc.geometry.Cylinder(1.0, radiusTop=0.0, radiusBottom=ARROW_RADIUS)
    tip = np.eye(4)
    tip[1, 3] = -0.5
    length = np.maximum(ARROW_SCALE * force, 1e-6)
    ones = np.ones_like(length)
    builder.add(f"{path}/arrow", geometry, (0.85, 0.1, 0.1, 1.0), tip)
    builder.animate(path, point, _y_towards(direction), np.column_stack((ones, length, ones)))


def _add_contact_arrows(
    builder: _Builder, result, drawing: Drawing, entry: dict, index, rotation, origin
) -> None:
    """Draw a ``plane_contact`` entry: a force arrow at each sphere, along the normal."""
    contact = entry["name"]
    plane = drawing.planes[contact]
    face, n = placed_plane(
        rotation, origin, drawing.plane_bodies.get(contact), plane.origin, plane.normal
    )
    for name in entry["spheres"]:
        channel = f"{contact}_{name}_force_N"
        if channel not in result.channels:
            continue
        sphere = drawing.spheres[name]
        centre = _world(rotation, origin, sphere.joint_id, sphere.center)
        depth = sphere.radius - np.sum((centre - face) * n, axis=1)
        point = centre - (sphere.radius - 0.5 * np.maximum(depth, 0.0))[:, None] * n
        _add_arrow(
            builder,
            f"overlays/contact_forces/{contact}/{name}",
            point,
            n,
            result.channels[channel][index],
        )


def _add_pair_arrows(
    builder: _Builder, result, drawing: Drawing, entry: dict, index, rotation, origin
) -> None:
    """Draw a ``contact_pairs`` entry: an arrow per pair at its recorded contact point.

    The arrow points along the pair's recorded force (normal and friction), along the
    plane normal while the force is zero. A pair whose channels the result lacks is not
    drawn (as a sphere without its force channel in :func:`_add_contact_arrows`).
    """
    contact = entry["name"]
    plane = drawing.planes[contact]
    _, n = placed_plane(
        rotation, origin, drawing.plane_bodies.get(contact), plane.origin, plane.normal
    )
    for name in entry["pairs"]:
        stem = f"{contact}_{name}"
        columns = [
            [f"{stem}_{quantity}_{axis}_{unit}" for axis in "xyz"]
            for quantity, unit in (("point", "m"), ("force", "N"))
        ]
        if not all(c in result.channels for group in columns for c in group):
            continue
        point, force = (
            np.column_stack([result.channels[c][index] for c in group]) for group in columns
        )
        size = np.linalg.norm(force, axis=1)
        direction = np.where(size[:, None] > 0.0, force, n)
        _add_arrow(builder, f"overlays/contact_forces/{contact}/{name}", point, direction, size)


DRAWERS = {
    "path": _add_path,
    "plane_contact": _add_contact_arrows,
    "contact_pairs": _add_pair_arrows,
}
"""How each kind of drawing entry (:data:`~rearimpact.forces.element_type.DRAWING_KINDS`)
is drawn."""


def _add_head_path(builder: _Builder, result, index) -> None:
    head = Roles.from_metadata(result.metadata).link("head")
    if head not in list(result.body_names):
        return
    mc = builder.mc
    com = result.com_position[index, result.body_index(head)]
    line = mc.geometry.Line(
        mc.geometry.PointsGeometry(com.T.astype(np.float32)),
        mc.geometry.LineBasicMaterial(color=0xD62728, linewidth=2.0),
    )
    builder.commands.append(mc.commands.SetObject(line, path=builder.path("overlays/head_path")))
    builder.add("overlays/head_com", mc.geometry.Sphere(0.015), (0.84, 0.15, 0.16, 1.0))
    builder.animate("overlays/head_com", com)


def _packed(command) -> bytes:
    import umsgpack

    return umsgpack.packb(command.lower())


def html(scene: Scene) -> str:
    """Return the self-contained HTML page of a scene (Meshcat viewer, scene, seek hook).

    The run name (from the scenario) is HTML-escaped in the title; every other
    scenario-derived string (link, belt and contact names in the Meshcat paths) travels
    inside the base64 command messages, which hold no markup.
    """
    mc = _meshcat()
    viewer_js = (Path(mc.viewer_assets_path()) / "dist" / "main.min.js").read_text("utf-8")
    messages = json.dumps([base64.b64encode(_packed(c)).decode("ascii") for c in scene.commands])
    info = json.dumps(
        {
            "t0": float(scene.frame_times[0]),
            "speed": scene.speed,
            "duration": scene.duration,
            "frames": len(scene.frame_times),
        }
    )
    return f"""<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>{escape(scene.name)} - rearimpact</title>
<style>body {{margin: 0;}} #meshcat-pane {{width: 100vw; height: 100vh; overflow: hidden;}}
</style></head>
<body>
<div id="meshcat-pane"></div>
<script>{viewer_js}</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
window.rearimpact = {info};
{messages}.forEach(function (m) {{
  viewer.handle_command_bytearray(Uint8Array.from(atob(m), (c) => c.charCodeAt(0)));
}});
</script>
<script>{HOOK_JS}</script>
</body>
</html>
"""


def write_html(
    scene: Scene, path: str | Path, option: str = "HTML file", inputs: tuple[str | Path, ...] = ()
) -> Path:
    """Write the self-contained HTML page of a scene; return its path.

    The file is written by :func:`rearimpact.outputs.write_text`: a new name, or one
    rearimpact wrote, never one of ``inputs`` or a file inside them.

    Raises:
        OutputError: ``path`` may not be written (named as ``option``).
    """
    return write_text(path, html(scene), option, inputs)


@dataclass
class LiveViewer:
    """A Meshcat server (:mod:`rearimpact.io.meshcat_server`) showing a scene.

    Attributes:
        url: the viewer's web address.
        process: the server's ``subprocess.Popen``.
        visualizer: the ``meshcat.Visualizer`` connected to the server.
    """

    url: str
    process: subprocess.Popen
    visualizer: object

    def close(self) -> None:
        """Stop the server process."""
        if self.process.poll() is None:
            self.process.terminate()
            self.process.wait(timeout=10)

    def __enter__(self) -> LiveViewer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def is_loopback(host: str) -> bool:
    """Whether ``host`` is ``localhost`` or a loopback address (127.0.0.0/8, ::1)."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def _check_host(host: str) -> None:
    """Bind a throw-away socket on ``host``, or raise naming why the viewer cannot."""
    try:
        family, kind, _, _, address = socket.getaddrinfo(host, 0, type=socket.SOCK_STREAM)[0]
        with socket.socket(family, kind) as probe:
            probe.bind(address)
    except OSError as exc:
        raise RearImpactError(
            f"--host {host}: the viewer cannot listen there "
            f"({exc.strerror or exc}); allowed: a name or address of this "
            "machine, e.g. 127.0.0.1"
        ) from None


def _start_server(host: str) -> tuple[subprocess.Popen, str]:
    """Start :mod:`rearimpact.io.meshcat_server` on ``host``; return it and its ZeroMQ URL."""
    with tempfile.TemporaryFile("w+") as log:
        process = subprocess.Popen(
            [sys.executable, "-u", "-m", "rearimpact.io.meshcat_server", host, str(os.getpid())],
            stdout=subprocess.PIPE,
            stderr=log,
            text=True,
        )
        urls = {}
        for line in process.stdout:
            key, _, value = line.strip().partition("=")
            urls[key] = value
            if key == "web_url":
                return process, urls["zmq_url"]
        process.wait(timeout=10)
        log.seek(0)
        lines = [line for line in log.read().splitlines() if line.strip()] or ["no message"]
    raise RearImpactError(f"--host {host}: the viewer server could not start there ({lines[-1]})")


def serve(scene: Scene, host: str = LOOPBACK) -> LiveViewer:
    """Start a Meshcat server whose web page listens on ``host`` and send it the scene.

    A browser that opens the URL (now or later) receives the whole scene and starts the
    animation; Meshcat's "Animations" panel plays, pauses, scrubs and rescales time. A
    ``host`` other than a loopback address prints a warning: every machine that reaches
    it can watch.

    Raises:
        RearImpactError: ``host`` is not an address of this machine, or the server
            could not start there.
    """
    mc = _meshcat()
    _check_host(host)
    if not is_loopback(host):
        print(
            f"rearimpact: warning: the viewer listens on {host}, not on loopback: anyone "
            "who can reach this machine there can open it",
            file=sys.stderr,
            flush=True,
        )
    process, zmq_url = _start_server(host)
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            visualizer = mc.Visualizer(zmq_url=zmq_url)
        viewer = LiveViewer(visualizer.url(), process, visualizer)
        for command in scene.commands:
            visualizer.window.send(command)
    except BaseException:
        process.terminate()
        process.wait(timeout=10)
        raise
    return viewer


def view(
    result_dir: str | Path,
    speed: float = 1.0,
    html_path: str | Path | None = None,
    open_browser: bool = False,
    host: str = LOOPBACK,
) -> int:
    """Play a saved result: write ``html_path``, or serve it until interrupted.

    Only the result is read (its drawing geometry, :mod:`rearimpact.engine.drawing`), never
    its scenario or URDF file.

    Args:
        result_dir: directory holding ``result.npz``.
        speed: playback speed factor, 1 = real time.
        html_path: write this self-contained HTML file instead of starting a server.
        open_browser: open the page in the default browser.
        host: address the live viewer's web server listens on (default loopback).

    Returns:
        Exit status 0.

    Raises:
        RearImpactError: an unusable ``html_path`` or ``host`` (checked first), a
            corrupt result or one without drawing geometry.
    """
    if html_path is not None:
        html_path = output_file(html_path, "--html", inputs=(result_dir,))
    else:
        _check_host(host)
    result = Result.load(result_dir)
    drawing = Drawing.of_result(result, str(Path(result_dir) / RESULT_FILE))
    scene = build_scene(result, drawing, speed=speed)
    if html_path is not None:
        path = write_html(scene, html_path, "--html", inputs=(result_dir,))
        print(
            f"wrote {path} ({len(scene.frame_times)} frames, {scene.duration:.2f} s at "
            f"speed {speed:g})"
        )
        if open_browser:
            webbrowser.open(path.resolve().as_uri())
        return 0
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))
    with serve(scene, host) as viewer:
        print(
            f"playback of {scene.name}: {len(scene.frame_times)} frames, "
            f"{scene.duration:.2f} s at speed {speed:g}",
            flush=True,
        )
        print(viewer.url, flush=True)
        if open_browser:
            webbrowser.open(viewer.url)
        try:
            while viewer.process.poll() is None:
                time.sleep(0.5)
        except KeyboardInterrupt:
            pass
    return 0
