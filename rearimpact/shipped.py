"""The files rearimpact ships beside its code, found the same way in a checkout and installed.

The occupant URDFs, the scenarios (with their ``bases/`` and ``studies/``) and the viewer
notes live at the top of the repository (``urdf/``, ``scenarios/``, ``viz/``), where a
contributor edits them. ``setup.py`` maps them into the wheel as
``rearimpact/_shipped/<folder>/``, so an installed package carries them and no copy is
committed. :func:`shipped` returns the folder in either layout; a scenario or study is
also found by name (:func:`scenario_file`, :func:`study_file`), so
``rearimpact run viano_22deg`` works from any directory.
"""

from __future__ import annotations

import shutil
import tomllib
from importlib.resources import files
from pathlib import Path

from rearimpact.exceptions import OutputError, RearImpactError, ScenarioError

FOLDERS = ("urdf", "scenarios", "viz")
"""The top-level folders of the repository that the wheel carries."""
INSTALLED = "_shipped"
"""The folder inside the installed package that holds :data:`FOLDERS`."""
DEFAULT_OCCUPANT = "occupant_50m.urdf"
"""The occupant of a scenario without ``[occupant]``: the 50th-percentile male."""


def shipped(folder: str) -> Path:
    """Return the shipped folder ``folder`` (one of :data:`FOLDERS`).

    Raises:
        RearImpactError: neither the installed nor the checkout layout holds it (a broken
            install); names both places looked in.
    """
    if folder not in FOLDERS:
        raise ValueError(f"shipped folder {folder!r}; allowed: one of {', '.join(FOLDERS)}")
    package = Path(str(files("rearimpact")))
    places = (package / INSTALLED / folder, package.parent / folder)
    for place in places:
        if place.is_dir():
            return place.resolve()
    raise RearImpactError(
        f"the shipped {folder}/ folder is missing (looked in {places[0]} "
        f"and {places[1]}); allowed: an installed rearimpact wheel or a "
        "checkout of the repository (reinstall the package)"
    )


def default_occupant() -> Path:
    """Return the URDF of a scenario that names no occupant (:data:`DEFAULT_OCCUPANT`)."""
    return shipped("urdf") / DEFAULT_OCCUPANT


def shipped_scenarios() -> dict[str, Path]:
    """Return the shipped scenarios by name (file stem), sorted; bases and studies excluded."""
    return {p.stem: p for p in sorted(shipped("scenarios").glob("*.toml"))}


def shipped_studies() -> dict[str, Path]:
    """Return the shipped studies (``scenarios/studies/``) by name (file stem), sorted."""
    return {p.stem: p for p in sorted((shipped("scenarios") / "studies").glob("*.toml"))}


def _named(text: str | Path, known: dict[str, Path], what: str) -> Path:
    """Return the file ``text``, else the shipped ``what`` of that name (with or without .toml).

    A ``text`` with a folder part is a path whatever it holds, so the reader names it
    when it is missing; a bare name that is neither a file here nor shipped is refused.
    """
    path = Path(text)
    if path.is_file() or path.parent != Path("."):
        return path
    name = str(text).removesuffix(".toml")
    if name in known:
        return known[name]
    raise ScenarioError(
        f"{text}: no such file, and no shipped {what} of that name; allowed: "
        f"a {what} file or one of {', '.join(known)} (rearimpact scenarios "
        "lists them)"
    )


def scenario_file(text: str | Path) -> Path:
    """Return the scenario file ``text`` names: a path, else a shipped scenario's name.

    Raises:
        ScenarioError: a bare name that is neither a file nor shipped; lists the names.
    """
    return _named(text, shipped_scenarios(), "scenario")


def study_file(text: str | Path) -> Path:
    """Return the study file ``text`` names: a path, else a shipped study's name.

    Raises:
        ScenarioError: a bare name that is neither a file nor shipped; lists the names.
    """
    return _named(text, shipped_studies(), "study")


def describe(path: Path) -> str:
    """Return the ``description`` a shipped scenario or study file gives itself ("" if none)."""
    description = tomllib.loads(path.read_text(encoding="utf-8")).get("description", "")
    return description if isinstance(description, str) else ""


def copy_scenarios(target: str | Path, option: str = "target") -> list[Path]:
    """Copy the shipped scenarios, their ``bases/`` and ``studies/`` into a new folder.

    The copies run as they are: they name no file outside the folder (the occupant is the
    default one, :func:`default_occupant`).

    Args:
        target: a folder that does not exist yet.
        option: the name of the argument, for the message.

    Returns:
        The files written.

    Raises:
        OutputError: ``target`` exists or cannot be created.
    """
    target = Path(target)
    if target.exists() or target.is_symlink():
        raise OutputError(
            f"{option} {target}: exists; allowed: a folder that does not exist "
            "yet (the copies would mix with its files)"
        )
    try:
        shutil.copytree(
            shipped("scenarios"),
            target,
            ignore=shutil.ignore_patterns("__pycache__", "__init__.py"),
        )
    except OSError as exc:
        raise OutputError(
            f"{option} {target}: cannot write there ({exc}); allowed: a writable location"
        ) from None
    return sorted(p for p in target.rglob("*") if p.is_file())
