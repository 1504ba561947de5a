"""Build hook: the wheel carries the top-level ``urdf/``, ``scenarios/`` and ``viz/``.

They stay at the top of the repository, where they are edited; here each is mapped to the
package ``rearimpact._shipped.<folder>``, so ``pip install`` puts them inside the
installed package, where :func:`rearimpact.shipped.shipped` finds them. Which of their
files ship, and everything else, is declared in ``pyproject.toml``.
"""

from pathlib import Path

from setuptools import find_namespace_packages, setup

FOLDERS = ("urdf", "scenarios", "viz")
"""The folders of ``rearimpact.shipped.FOLDERS`` (tests/test_wheel.py checks the wheel)."""
SHIPPED = {
    "rearimpact._shipped." + ".".join(sub.parts): sub.as_posix()
    for folder in FOLDERS
    for sub in (Path(folder), *sorted(p for p in Path(folder).rglob("*") if p.is_dir()))
    if "__pycache__" not in sub.parts
}
"""Each shipped folder and subfolder (``scenarios/bases``) as the package it becomes."""

setup(
    packages=[
        *find_namespace_packages(include=["rearimpact*"], exclude=["*__pycache__"]),
        *SHIPPED,
    ],
    package_dir=SHIPPED,
)
