"""Build hook: the shipped folders and the kernels compiled ahead of time.

The wheel carries the top-level ``urdf/``, ``scenarios/`` and ``viz/``. They stay at the
top of the repository, where they are edited; here each is mapped to the package
``rearimpact._shipped.<folder>``, so ``pip install`` puts them inside the installed
package, where :func:`rearimpact.shipped.shipped` finds them. Which of their files ship,
and everything else, is declared in ``pyproject.toml``.

The numba kernels of ``rearimpact.forces.compiled_kernels.SIGNATURES`` are compiled with
``numba.pycc`` into the extension ``rearimpact.forces._kernels`` (so the wheel is a
platform wheel); without a C compiler the build goes on without it and the kernels are
compiled by numba at run time.
"""

import atexit
import os
import shutil
import sys
import tempfile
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


def compiled_kernels():
    """Return the setuptools extension holding every kernel of the table, compiled by pycc.

    ``None`` if numba has no pycc any more: the package then compiles with numba's JIT.

    The kernels are imported as numba dispatchers (``REARIMPACT_JIT=1``) with an empty
    numba cache, so that what they call is compiled afresh into the module, for a
    generic CPU of the platform (pycc's default).
    """
    os.environ["REARIMPACT_JIT"] = "1"
    numba_cache = tempfile.mkdtemp(prefix="rearimpact-build-numba-")
    atexit.register(shutil.rmtree, numba_cache, ignore_errors=True)
    os.environ["NUMBA_CACHE_DIR"] = numba_cache
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import importlib

    try:
        from numba.pycc import CC
    except ImportError as error:  # pycc is deprecated in numba: a numba without it
        print(f"rearimpact: kernels not compiled ahead of time ({error})", file=sys.stderr)
        return None

    from rearimpact.forces import compiled_kernels as table

    cc = CC(table.EXTENSION.rsplit(".", 1)[1], source_module=table.__name__)
    for qualified, (result, arguments) in table.SIGNATURES.items():
        module, function = qualified.rsplit(".", 1)
        func = getattr(importlib.import_module(module), function)
        func = getattr(func, "py_func", func)  # a dispatcher, or the filter's plain stage
        cc.export(table.export_name(qualified), f"{result}({', '.join(arguments)})")(func)
    digest = table.source_digest()

    def source_digest():
        return digest

    cc.export(table.DIGEST_FUNCTION, "i8()")(source_digest)
    extension = cc.distutils_extension(optional=True)
    assert extension.name == table.EXTENSION, extension.name
    return extension


setup(
    ext_modules=[extension for extension in [compiled_kernels()] if extension is not None],
    packages=[
        *find_namespace_packages(include=["rearimpact*"], exclude=["*__pycache__"]),
        *SHIPPED,
    ],
    package_dir=SHIPPED,
)
