"""The result of one simulation: state, body kinematics, channels and energy balance.

Frames: B1 is the vehicle frame (x forward, y left, z up, origin at the seat reference
point); R is the inertial frame that coincides with B1 at t = 0, the vehicle translating
along +x. Quantities in R add the sled's displacement, velocity and acceleration back.
Accelerations are kinematic (gravity is not subtracted as an accelerometer would).
"""

from __future__ import annotations

import csv
import io
import json
import zipfile
import zlib
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import orjson

from rearimpact.exceptions import ChannelError, RearImpactError, ResultError
from rearimpact.outputs import check_target, replace_directory

FRAMES = ("B1", "R")
ARRAY_FIELDS = (
    "time",
    "q",
    "v",
    "a",
    "body_names",
    "joint_names",
    "joint_position",
    "joint_velocity",
    "joint_acceleration",
    "com_position",
    "com_velocity",
    "com_acceleration",
    "body_rotation",
    "sled",
)
RESULT_FILE = "result.npz"
CSV_FILE = "channels.csv"
NAME_KEYS = ("body_names", "joint_names", "channels_names", "energy_names")
REQUIRED_KEYS = (
    *ARRAY_FIELDS,
    "channels_names",
    "channels_values",
    "energy_names",
    "energy_values",
    "metadata",
)
CSV_CHUNK = 2000
"""Rows of ``channels.csv`` formatted at once (:meth:`Result.write_csv`)."""
TARGET_ALLOWED = "a new or empty directory, or one holding only an older result rearimpact wrote"
FORMAT_KEY = "format"
FORMAT = 2
"""The layout of ``result.npz``: 2 stores every real array but ``time`` as float32,
deflated; 1 (no ``format`` key, earlier versions) stored float64, uncompressed. Both load."""
FULL_PRECISION = ("time",)
"""Arrays stored as float64: the sample times, whose differences set every derivative."""
STORED_FLOAT = np.float32
COMPRESSION_LEVEL = 1
"""zlib level of the deflated arrays: level 6 saves 2 % more space at 2.5 times the time."""
RECORDED_KEY = "recorded"
"""The metadata key of a result recorded with less than every family of arrays."""
KINEMATICS_ONLY = "kinematics only"
"""Its value for a result without accelerations and section loads
(:func:`rearimpact.engine.recording.record` ``kinematics_only``): ``a``,
``joint_acceleration`` and ``com_acceleration`` are NaN and the channels computed from
them are absent, so :meth:`Result.save` refuses it."""


@dataclass(frozen=True)
class Result:
    """A simulation result; every array's first axis is time.

    Attributes:
        time: (n,) sample times [s], increasing, uniform.
        q: (n, nq) configuration (Pinocchio layout; quaternions x, y, z, w).
        v: (n, nv) generalised velocity.
        a: (n, nv) generalised acceleration.
        body_names: (nb,) link carried by each moving joint, joint order (pelvis first).
        joint_names: (nb,) Pinocchio joint names (``root`` is the free-flyer at the pelvis).
        joint_position: (n, nb, 3) joint centres in B1 [m].
        joint_velocity: (n, nb, 3) their velocities relative to B1 [m/s].
        joint_acceleration: (n, nb, 3) their accelerations relative to B1 [m/s^2].
        com_position: (n, nb, 3) body mass centres in B1 [m].
        com_velocity: (n, nb, 3) [m/s], relative to B1.
        com_acceleration: (n, nb, 3) [m/s^2], relative to B1.
        body_rotation: (n, nb, 3, 3) rotation B1 <- body (link) frame.
        sled: (n, 3) vehicle displacement [m], velocity [m/s], acceleration [m/s^2] along x.
        channels: named output channels, names ending in their unit (``_N``, ``_deg``...);
            a read-only :class:`Channels` mapping of non-writeable arrays (a dict given
            to the constructor is copied into one). Their units, frames and meanings:
            :func:`rearimpact.engine.channel_catalogue.channel_catalogue`.
        energy: kinetic, potential, elastic, dissipated, pulse_work, active_work, residual [J].
        metadata: JSON-serialisable facts about the run (scenario, occupant, integrator).
    """

    time: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    body_names: np.ndarray
    joint_names: np.ndarray
    joint_position: np.ndarray
    joint_velocity: np.ndarray
    joint_acceleration: np.ndarray
    com_position: np.ndarray
    com_velocity: np.ndarray
    com_acceleration: np.ndarray
    body_rotation: np.ndarray
    sled: np.ndarray
    channels: Mapping[str, np.ndarray] = field(default_factory=dict)
    energy: dict[str, np.ndarray] = field(default_factory=dict)
    metadata: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "channels", Channels(self.channels))
        n = len(self.time)
        if n < 2 or np.any(np.diff(self.time) <= 0) or not np.all(np.isfinite(self.time)):
            raise RearImpactError("Result.time must hold at least 2 increasing finite samples")
        nb = len(self.body_names)
        shapes = {
            "q": (n, None),
            "v": (n, None),
            "a": (n, self.v.shape[1]),
            "joint_position": (n, nb, 3),
            "joint_velocity": (n, nb, 3),
            "joint_acceleration": (n, nb, 3),
            "com_position": (n, nb, 3),
            "com_velocity": (n, nb, 3),
            "com_acceleration": (n, nb, 3),
            "body_rotation": (n, nb, 3, 3),
            "sled": (n, 3),
        }
        for key, shape in shapes.items():
            arr = getattr(self, key)
            if arr.ndim != len(shape) or any(
                s is not None and s != d for s, d in zip(shape, arr.shape, strict=True)
            ):
                raise RearImpactError(f"Result.{key} has shape {arr.shape}; expected {shape}")
        for group in ("channels", "energy"):
            for name, arr in getattr(self, group).items():
                if np.shape(arr) != (n,):
                    raise RearImpactError(
                        f"Result {group[:-1]} '{name}' has shape {np.shape(arr)}; expected ({n},)"
                    )

    def with_channels(self, extra: Mapping[str, np.ndarray]) -> Result:
        """Return a copy whose channels are these followed by ``extra`` (which must be new).

        Raises:
            RearImpactError: a name of ``extra`` is already a channel.
        """
        taken = sorted(set(extra) & set(self.channels))
        if taken:
            raise RearImpactError(f"Result.with_channels: already channels: {', '.join(taken)}")
        return replace(self, channels={**self.channels, **extra})

    def channel(self, name: str) -> np.ndarray:
        """Return a channel by name.

        Raises:
            ChannelError: the result has no channel ``name``; the message lists those it has.
        """
        if name in self.channels:
            return self.channels[name]
        raise ChannelError(
            f"channel = '{name}' is not in the result; allowed: {', '.join(sorted(self.channels))}"
        )

    def body_index(self, link: str) -> int:
        """Index of a body (link name) in the per-body arrays."""
        names = list(self.body_names)
        if link not in names:
            raise KeyError(f"no body '{link}'; available: {', '.join(names)}")
        return names.index(link)

    def _in_frame(self, b1: np.ndarray, level: int, frame: str) -> np.ndarray:
        if frame not in FRAMES:
            raise ValueError(f"frame {frame!r}; allowed: {FRAMES}")
        if frame == "B1":
            return b1
        out = b1.copy()
        out[..., 0] += self.sled[:, level][:, None]
        return out

    def joint_kinematics(self, frame: str = "B1") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return joint-centre position [m], velocity [m/s], acceleration [m/s^2] in ``frame``."""
        return tuple(
            self._in_frame(x, k, frame)
            for k, x in enumerate(
                (self.joint_position, self.joint_velocity, self.joint_acceleration)
            )
        )

    def com_kinematics(self, frame: str = "B1") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return mass-centre position [m], velocity [m/s], acceleration [m/s^2] in ``frame``."""
        return tuple(
            self._in_frame(x, k, frame)
            for k, x in enumerate((self.com_position, self.com_velocity, self.com_acceleration))
        )

    def save(
        self,
        directory: str | Path,
        option: str = "result directory",
        inputs: tuple[str | Path, ...] = (),
        clean_staging: bool = True,
        with_csv: bool = False,
    ) -> Path:
        """Write ``result.npz`` (and ``channels.csv`` if ``with_csv``) as all of ``directory``.

        The files are written into a temporary sibling directory that then replaces
        ``directory`` (:func:`~rearimpact.outputs.replace_directory`): a failure leaves an
        older result there untouched, and a re-run leaves no file of the older one. Only a
        directory that is new, empty or holds nothing but what rearimpact wrote there is
        replaced.

        ``result.npz`` holds everything (the state, the kinematics, every channel, the
        energy terms and the metadata): every real array but :data:`FULL_PRECISION` is
        stored as float32 (a relative rounding of at most 2^-24 = 6e-8 of each value; it
        reloads as float64), and the arrays are deflated (:data:`COMPRESSION_LEVEL`).
        ``channels.csv`` repeats the channels at full precision for a spreadsheet
        (:meth:`write_csv`).

        Args:
            directory: the result directory.
            option: how messages name it (``--out``).
            inputs: the files the run read; ``directory`` may not be, lie in or hold one.
            clean_staging: first remove the staging folders of dead processes beside
                ``directory`` (a sweep does that once for all its cases).
            with_csv: also write ``channels.csv``.

        Raises:
            ResultError: the result was recorded with kinematics only (:data:`KINEMATICS_ONLY`).
            OutputError: ``directory`` is a file, holds an entry rearimpact did not write,
                is or holds an input, or is not writable.
        """
        if self.metadata.get(RECORDED_KEY) == KINEMATICS_ONLY:
            raise ResultError(
                f"{option} {directory}: the result was recorded with kinematics only (no "
                "accelerations, no section loads); allowed: a result simulated in full "
                "(simulate without kinematics_only)"
            )
        arrays = {key: getattr(self, key) for key in ARRAY_FIELDS}
        arrays["body_names"] = np.asarray(self.body_names, dtype=str)
        arrays["joint_names"] = np.asarray(self.joint_names, dtype=str)
        for group in ("channels", "energy"):
            names = list(getattr(self, group))
            arrays[f"{group}_names"] = np.asarray(names, dtype=str)
            arrays[f"{group}_values"] = (
                np.stack([getattr(self, group)[k] for k in names])
                if names
                else np.zeros((0, len(self.time)))
            )
        arrays["metadata"] = np.asarray(json.dumps(self.metadata))
        arrays[FORMAT_KEY] = np.asarray(FORMAT)

        def write(staging: Path) -> None:
            _write_npz(staging / RESULT_FILE, arrays)
            if with_csv:
                self.write_csv(staging / CSV_FILE)

        return replace_directory(directory, write, option, TARGET_ALLOWED, inputs, clean_staging)

    @staticmethod
    def check_target(
        directory: str | Path, option: str = "result directory", inputs: tuple[str | Path, ...] = ()
    ) -> Path:
        """Check before a run that :meth:`save` may write ``directory``; return it absolute.

        Raises:
            OutputError: as :meth:`save` would, naming ``option``.
        """
        return check_target(directory, option, TARGET_ALLOWED, inputs)

    def write_csv(self, path: Path) -> None:
        """Write ``time_s`` then every channel and energy term (``energy_<term>_J``) as CSV.

        Every number is written in its shortest form that reads back to the same float64
        (``repr``-like; exponents as ``1e-7``), so the CSV holds the values exactly. The
        rows are formatted :data:`CSV_CHUNK` at a time, so the text never sits in memory
        whole (it is several times the size of the arrays).
        """
        columns = {"time_s": self.time, **self.channels}
        columns.update({f"energy_{k}_J": v for k, v in self.energy.items()})
        header = io.StringIO()
        csv.writer(header).writerow(columns)
        table = np.column_stack([np.asarray(v, dtype=float) for v in columns.values()])
        tmp = path.with_suffix(".tmp")
        with tmp.open("w", newline="") as handle:
            handle.write(header.getvalue())
            for start in range(0, len(table), CSV_CHUNK):
                handle.write(_csv_rows(table[start : start + CSV_CHUNK]))
        tmp.replace(path)

    @classmethod
    def load(cls, directory: str | Path) -> Result:
        """Reload a saved result through the validating constructor.

        Reads both layouts (:data:`FORMAT`); the float32 arrays of format 2 come back
        as float64.

        Raises:
            ResultError: ``directory`` is a file, holds no ``result.npz``, or one that is
                not a readable zip of arrays, lacks a key, holds a key of the wrong type or
                shape, holds metadata that is not a JSON object, or is of a newer format;
                the message names the file and the problem.
        """
        path = Path(directory) / RESULT_FILE
        if Path(directory).is_file():
            raise ResultError(
                f"{directory}: a file, not a result folder; allowed: the folder "
                f"holding {RESULT_FILE} (the --out of rearimpact run)"
            )
        if not path.is_file():
            raise ResultError(
                f"{path}: no saved result here; allowed: the folder holding "
                f"{RESULT_FILE} (the --out of rearimpact run)"
            )
        z = _read_npz(path)
        version = z.pop(FORMAT_KEY, np.asarray(1))
        if version.shape != () or version.dtype.kind not in "iu" or int(version) > FORMAT:
            raise ResultError(
                f"{path}: result format {version!s}; allowed: 1 to {FORMAT} "
                "(a newer rearimpact wrote it)"
            )
        missing = [key for key in REQUIRED_KEYS if key not in z]
        if missing:
            raise ResultError(f"{path}: not a complete result: missing {', '.join(missing)}")
        kwargs = {key: _checked(path, key, z[key]) for key in ARRAY_FIELDS}
        for group in ("channels", "energy"):
            names = _checked(path, f"{group}_names", z[f"{group}_names"])
            values = _checked(path, f"{group}_values", z[f"{group}_values"])
            if values.ndim != 2 or len(values) != len(names):
                raise ResultError(
                    f"{path}: {group}_values has shape {values.shape}; expected "
                    f"({len(names)}, samples) for {len(names)} names"
                )
            kwargs[group] = dict(zip(names.tolist(), values, strict=True))
        kwargs["metadata"] = _metadata(path, z["metadata"])
        try:
            return cls(**kwargs)
        except RearImpactError as exc:
            raise ResultError(f"{path}: {exc}") from None


class Channels(Mapping):
    """A read-only mapping of channel name to a non-writeable (n,) array.

    The arrays are read-only views of the ones given (the originals are not changed);
    a pickled copy is read-only again when unpickled.
    """

    def __init__(self, channels: Mapping[str, np.ndarray]) -> None:
        self._arrays = {name: _read_only(arr) for name, arr in channels.items()}

    def __getitem__(self, name: str) -> np.ndarray:
        return self._arrays[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._arrays)

    def __len__(self) -> int:
        return len(self._arrays)

    def __repr__(self) -> str:
        return f"Channels({', '.join(self._arrays)})"

    def __reduce__(self):
        return Channels, (self._arrays,)


def _read_only(array: np.ndarray) -> np.ndarray:
    view = np.asarray(array).view()
    view.flags.writeable = False
    return view


def _csv_rows(table: np.ndarray) -> str:
    """Return the CSV lines of a 2-D float table, shortest round-trip numbers."""
    if np.isfinite(table).all():
        text = orjson.dumps(np.ascontiguousarray(table), option=orjson.OPT_SERIALIZE_NUMPY)
        return text.decode("ascii")[2:-2].replace("],[", "\r\n") + "\r\n"
    return "".join(",".join(map(repr, row)) + "\r\n" for row in table.tolist())


def _write_npz(path: Path, arrays: Mapping[str, np.ndarray]) -> None:
    """Write ``arrays`` as a deflated ``.npz`` (real arrays as :data:`STORED_FLOAT`).

    The arrays named in :data:`FULL_PRECISION` keep their type.
    """
    with zipfile.ZipFile(
        path, "w", zipfile.ZIP_DEFLATED, compresslevel=COMPRESSION_LEVEL
    ) as archive:
        for key, value in arrays.items():
            array = np.asarray(value)
            if array.dtype.kind == "f" and key not in FULL_PRECISION:
                array = array.astype(STORED_FLOAT)
            with archive.open(f"{key}.npy", "w", force_zip64=True) as handle:
                np.lib.format.write_array(handle, array, allow_pickle=False)


def _read_npz(path: Path) -> dict[str, np.ndarray]:
    """Read every array of an ``.npz`` (no pickles), or raise naming what is wrong."""
    try:
        z = np.load(path, allow_pickle=False)
        if not isinstance(z, np.lib.npyio.NpzFile):
            raise ResultError(f"{path}: holds a single array, not a saved result")
        with z:
            return {key: z[key] for key in z.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, zlib.error) as exc:
        reason = " ".join(str(exc).split()) or type(exc).__name__
        if "pickle" in reason:
            reason = "neither a zip of .npy arrays nor a .npy array"
        raise ResultError(
            f"{path}: not a readable result file ({reason}); allowed: the "
            "result.npz written by rearimpact run or Result.save"
        ) from None


def _checked(path: Path, key: str, array: np.ndarray) -> np.ndarray:
    """Check the element type of a stored array: text for names, real numbers otherwise."""
    if key in NAME_KEYS:
        if array.dtype.kind != "U" or array.ndim != 1:
            raise ResultError(
                f"{path}: {key} holds {array.dtype} of shape {array.shape}; "
                "expected a 1-D array of text"
            )
    elif array.dtype.kind not in "fiu":
        raise ResultError(f"{path}: {key} holds {array.dtype}; expected real numbers")
    elif array.dtype.kind == "f":
        return array.astype(float, copy=False)
    return array


def _metadata(path: Path, array: np.ndarray) -> dict:
    if array.dtype.kind != "U" or array.ndim != 0:
        raise ResultError(
            f"{path}: metadata holds {array.dtype} of shape {array.shape}; expected JSON text"
        )
    try:
        metadata = json.loads(str(array))
    except ValueError as exc:
        raise ResultError(f"{path}: metadata is not valid JSON ({exc})") from None
    except RecursionError:
        raise ResultError(
            f"{path}: metadata nests too deep to read; expected the JSON object rearimpact writes"
        ) from None
    if not isinstance(metadata, dict):
        raise ResultError(f"{path}: metadata is {type(metadata).__name__}; expected a JSON object")
    return metadata
