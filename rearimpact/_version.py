"""The package version, read from the installed package's metadata (``pyproject.toml``)."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("rearimpact")
except PackageNotFoundError:  # a source tree on sys.path without ``pip install``
    __version__ = "0+unknown"
