"""ISO-MME (ISO/TS 13499) export of a result's crash-test channels, and a small reader.

Layout written into the output directory, for a test named ``<test>`` (the scenario name,
characters other than letters, digits, ``-`` and ``_`` replaced by ``_``)::

    <test>.mme               test information
    Channel/<test>.chn       channel list: "Name of channel 001 :<code> / <name>"
    Channel/<test>.001 ...   one file per channel: "key :value" header, then one sample
                             per line (implicit time base: first sample and interval)

Channel codes follow ISO/TS 13499 (16 characters): test object ``1`` and seat position
``1`` (vehicle 1, front left) for the occupant, ``10`` for the sled; fine location 3 of
the occupant's channels names the human model simulated (:func:`occupant_code`): ``VH``
50th percentile human male, ``VF`` 5th percentile human female, ``VM`` 95th percentile
human male, ``00`` (not defined) for a scaled or custom occupant or a result that does
not record its occupant; the test-object text says the same with the measured stature
and mass. Filter class ``0`` (unfiltered: the simulated channels are exported as
computed, to be filtered in the reader's tool as each criterion requires).

The export is written whole into a temporary sibling directory and renamed onto the
target (:func:`~rearimpact.outputs.replace_directory`); the target must be new, an
empty directory or an earlier export holding only what rearimpact wrote (checked before
anything is written), and a failure (a non-finite channel) leaves nothing behind.

Units are SI. Axes: the head accelerations and the section loads are in the body's SAE
J211 local axes (x forward, y right, z down; loads on the distal part); T1 and sled
accelerations are along the vehicle's x axis. Accelerations are kinematic (no 1 g
gravity offset).
"""

from __future__ import annotations

import dataclasses
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rearimpact.exceptions import ChannelError, RearImpactError
from rearimpact.outputs import check_target, replace_directory
from rearimpact.results.result import Result

__all__ = [
    "DUMMY_CODES",
    "EDITION",
    "ISO_MME_CHANNELS",
    "IsoMmeChannel",
    "IsoMmeSpec",
    "IsoMmeTest",
    "check_export_target",
    "iso_test_name",
    "occupant_code",
    "read_iso_mme",
    "write_iso_mme",
]

EDITION = "1.6"
SLED_CHANNEL = "sled_acceleration"
_KEY_WIDTH = 28
DUMMY_FIELD = slice(10, 12)
"""Fine location 3 of a channel code, which names the dummy or human model."""
DUMMY_CODES: dict[str, tuple[str, str]] = {
    "50M": ("VH", "50th percentile human male"),
    "05F": ("VF", "5th percentile human female"),
    "95M": ("VM", "95th percentile human male"),
}
"""ISO/TS 13499 fine location 3 and its description for each shipped reference occupant
(keys of :data:`rearimpact.engine.provenance.REFERENCES`)."""
ALLOWED_TARGET = "a new or empty directory, or an earlier export holding only what rearimpact wrote"


@dataclass(frozen=True)
class IsoMmeSpec:
    """How one result channel is exported.

    Attributes:
        code: ISO/TS 13499 channel code (16 characters).
        channel: result channel name, or :data:`SLED_CHANNEL` for ``Result.sled``.
        name: channel description.
        unit: ISO-MME unit string.
        reference: reference system of the axes.
    """

    code: str
    channel: str
    name: str
    unit: str
    reference: str

    def __post_init__(self) -> None:
        if not re.fullmatch(r"[A-Z0-9]{16}", self.code):
            raise ValueError(f"IsoMmeSpec.code {self.code!r}: 16 capitals or digits expected")


def _loads(section: str, fine: str, label: str) -> tuple[IsoMmeSpec, ...]:
    return tuple(
        IsoMmeSpec(
            f"11{fine}VH{dim}{axis.upper()}0",
            f"{section}_{kind}{axis}_{unit}",
            f"{label} {'FORCE' if kind == 'f' else 'MOMENT'} {axis.upper()}",
            unit,
            "local J211",
        )
        for kind, dim, unit in (("f", "FO", "N"), ("m", "MO", "Nm"))
        for axis in "xyz"
    )


ISO_MME_CHANNELS: tuple[IsoMmeSpec, ...] = (
    *(
        IsoMmeSpec(
            f"11HEAD0000VHAC{a.upper()}0",
            f"head_cg_a{a}_m_s2",
            f"HEAD CG ACCELERATION {a.upper()}",
            "m/(s*s)",
            "local J211",
        )
        for a in "xyz"
    ),
    IsoMmeSpec("11THSP0100VHACX0", "t1_ax_vehicle_m_s2", "T1 ACCELERATION X", "m/(s*s)", "vehicle"),
    *_loads("upper_neck", "NECKUP00", "UPPER NECK"),
    *_loads("lower_neck", "NECKLO00", "LOWER NECK"),
    *_loads("lumbar", "LUSP0000", "LUMBAR SPINE"),
    IsoMmeSpec(
        "11HERE000000FOR0", "headrest_force_N", "HEAD RESTRAINT FORCE RESULTANT", "N", "vehicle"
    ),
    IsoMmeSpec("10SLED000000ACX0", SLED_CHANNEL, "SLED ACCELERATION X", "m/(s*s)", "vehicle"),
)
"""Exported channels, coded for the 50th percentile male (``VH``; :func:`occupant_code`
gives the dummy field of another occupant); those the result lacks are left out."""


@dataclass(frozen=True)
class IsoMmeChannel:
    """One channel read back.

    Attributes:
        code: channel code.
        unit: unit string.
        time: (n,) sample times [s] from the implicit time base.
        values: (n,) samples.
        info: every header field, as text.
    """

    code: str
    unit: str
    time: np.ndarray
    values: np.ndarray
    info: dict[str, str]


@dataclass(frozen=True)
class IsoMmeTest:
    """A test read back: its information and channels by code."""

    name: str
    info: dict[str, str]
    channels: dict[str, IsoMmeChannel]


def iso_test_name(result: Result) -> str:
    """The test name used for the file names (module docstring)."""
    return re.sub(r"[^A-Za-z0-9_-]", "_", str(result.metadata.get("name") or "rearimpact"))


def _line(key: str, value: object) -> str:
    return f"{key:<{_KEY_WIDTH}}:{value}"


def _number(x: float) -> str:
    return f"{x:.9E}"


def _uniform_step(t: np.ndarray) -> float:
    dt = float((t[-1] - t[0]) / (t.size - 1))
    if np.max(np.abs(np.diff(t) - dt)) > 1e-6 * dt:
        raise ChannelError("ISO-MME export needs a uniform time base (implicit time channel)")
    return dt


def occupant_code(result: Result) -> tuple[str, str]:
    """Return the dummy field (fine location 3) and test-object text of the occupant.

    Taken from ``result.metadata["occupant_description"]``
    (:func:`rearimpact.engine.provenance.occupant_description`): a shipped reference occupant
    has its ISO/TS 13499 human-model code; any other, or a result that does not record
    its occupant, ``00`` (not defined).
    """
    occupant = result.metadata.get("occupant_description")
    if not isinstance(occupant, dict) or not occupant:
        return "00", "human multibody model (the result does not record which occupant)"
    if occupant.get("reference") in DUMMY_CODES:
        code, text = DUMMY_CODES[occupant["reference"]]
        return code, f"{text} multibody model"
    parts = [
        f"{label} {value:{form}} {unit}"
        for key, label, form, unit in (
            ("stature_m", "stature", ".3f", "m"),
            ("mass_kg", "mass", ".1f", "kg"),
        )
        if isinstance(value := occupant.get(key), int | float)
    ]
    urdf = occupant.get("urdf")
    source = f"{Path(urdf).name}; " if isinstance(urdf, str) else ""
    return "00", (
        f"human multibody model, {', '.join(parts) or 'size not recorded'} "
        f"({source}no ISO/TS 13499 size code)"
    )


def check_export_target(
    out_dir: str | Path, option: str = "ISO-MME directory", inputs: tuple[str | Path, ...] = ()
) -> Path:
    """Check before exporting that :func:`write_iso_mme` may write ``out_dir``.

    Raises:
        OutputError: naming ``option``, the path and what is allowed
            (:func:`~rearimpact.outputs.check_target`).
    """
    return check_target(out_dir, option, ALLOWED_TARGET, inputs)


def write_iso_mme(
    result: Result,
    out_dir: str | Path,
    option: str = "ISO-MME directory",
    inputs: tuple[str | Path, ...] = (),
) -> Path:
    """Write the result's crash-test channels in the ISO-MME layout.

    Args:
        result: a simulation result with a uniform time base.
        out_dir: directory to create, or an empty one; written whole or not at all.
        option: how messages name ``out_dir``.
        inputs: the files the export read (the result directory); ``out_dir`` may not
            be, lie in or hold one.

    Returns:
        The path of the ``.mme`` file.

    Raises:
        ChannelError: non-uniform time base, or a non-finite sample in an exported
            channel; nothing is written.
        OutputError: ``out_dir`` is a file, a non-empty directory or not writable.
    """
    check_export_target(out_dir, option)
    t = np.asarray(result.time, dtype=float)
    dt = _uniform_step(t)
    dummy, occupant = occupant_code(result)
    columns = []
    for spec in ISO_MME_CHANNELS:
        if spec.channel != SLED_CHANNEL and spec.channel not in result.channels:
            continue
        values = np.asarray(
            result.sled[:, 2] if spec.channel == SLED_CHANNEL else result.channels[spec.channel],
            dtype=float,
        )
        if not np.isfinite(values).all():
            raise ChannelError(f"ISO-MME export: channel {spec.channel} has non-finite samples")
        if spec.code[DUMMY_FIELD] == "VH":
            spec = dataclasses.replace(spec, code=spec.code[:10] + dummy + spec.code[12:])
        columns.append((spec, values))
    name = iso_test_name(result)
    meta = result.metadata
    mme = [
        _line("Data format edition number", EDITION),
        _line("Laboratory name", "rearimpact (simulation)"),
        _line("Laboratory test ref. number", name),
        _line("Title", f"rearimpact simulation {name}"),
        _line("Type of the test", "Sled test, rear impact (simulation)"),
        _line("Number of test objects", 1),
        _line("Name of test object 1", occupant),
        _line(
            "Comments",
            f"scenario {meta.get('scenario', 'NOVALUE')}; pulse "
            f"{meta.get('pulse', 'NOVALUE')}; rearimpact "
            f"{meta.get('rearimpact_version', 'NOVALUE')}",
        ),
    ]
    chn = [_line("Instrumentation standard", "ISO 6487"), _line("Number of channels", len(columns))]
    files = {f"{name}.mme": mme}
    for k, (spec, x) in enumerate(columns, start=1):
        chn.append(_line(f"Name of channel {k:03d}", f"{spec.code} / {spec.name}"))
        files[f"Channel/{name}.{k:03d}"] = [
            _line("Name of the channel", spec.name),
            _line("Channel code", spec.code),
            _line("Unit", spec.unit),
            _line("Reference system", spec.reference),
            _line("Sampling interval", _number(dt)),
            _line("Time of first sample", _number(t[0])),
            _line("Number of samples", x.size),
            _line("Reference channel", "implicit"),
            _line("Data source", "simulation"),
            _line("Dimension", spec.code[12:14]),
            _line("Direction", spec.code[14]),
            _line("Channel frequency class", "NOVALUE"),
            _line("First global maximum value", _number(x.max())),
            _line("Time of maximum value", _number(t[int(np.argmax(x))])),
            _line("First global minimum value", _number(x.min())),
            _line("Time of minimum value", _number(t[int(np.argmin(x))])),
            *map(_number, x),
        ]
    files[f"Channel/{name}.chn"] = chn

    def write(staging: Path) -> None:
        (staging / "Channel").mkdir()
        for relative, lines in files.items():
            (staging / relative).write_text("\n".join(lines) + "\n", encoding="utf-8")

    return replace_directory(out_dir, write, option, ALLOWED_TARGET, inputs) / f"{name}.mme"


def _header(lines: list[str], path: Path) -> tuple[dict[str, str], int]:
    """Parse ``key :value`` lines up to the first line without a colon."""
    info: dict[str, str] = {}
    for i, line in enumerate(lines):
        if ":" not in line:
            return info, i
        key, value = line.split(":", 1)
        if key.strip() in info:
            raise RearImpactError(f"{path}: header key '{key.strip()}' occurs twice")
        info[key.strip()] = value.strip()
    return info, len(lines)


def read_iso_mme(directory: str | Path) -> IsoMmeTest:
    """Read an ISO-MME test folder with an implicit time base (as written here).

    Raises:
        RearImpactError: no single ``.mme`` file, a missing channel file, or a channel
            whose sample count disagrees with its header.
    """
    directory = Path(directory)
    mme = sorted(directory.glob("*.mme"))
    if len(mme) != 1:
        raise RearImpactError(f"{directory}: expected one .mme file, found {len(mme)}")
    name = mme[0].stem
    info, _ = _header(mme[0].read_text(encoding="utf-8").splitlines(), mme[0])
    chn_path = directory / "Channel" / f"{name}.chn"
    if not chn_path.is_file():
        raise RearImpactError(f"{chn_path}: channel list missing")
    chn, _ = _header(chn_path.read_text(encoding="utf-8").splitlines(), chn_path)
    channels: dict[str, IsoMmeChannel] = {}
    for key in chn:
        match = re.fullmatch(r"Name of channel (\d+)", key)
        if not match:
            continue
        path = directory / "Channel" / f"{name}.{match.group(1)}"
        if not path.is_file():
            raise RearImpactError(f"{path}: channel file missing (listed in {chn_path})")
        lines = path.read_text(encoding="utf-8").splitlines()
        header, start = _header(lines, path)
        values = np.array([float(x) for x in lines[start:] if x.strip()])
        n = int(header["Number of samples"])
        if values.size != n:
            raise RearImpactError(f"{path}: {values.size} samples, header says {n}")
        time = float(header["Time of first sample"]) + float(
            header["Sampling interval"]
        ) * np.arange(n)
        code = header["Channel code"]
        channels[code] = IsoMmeChannel(code, header["Unit"], time, values, header)
    return IsoMmeTest(name, info, channels)
