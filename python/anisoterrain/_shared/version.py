"""The installed package's version, for the metadata every writer records."""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

__all__ = ["__version__"]

try:
    __version__ = version("anisoterrain")
except PackageNotFoundError:  # running from a source tree without installing
    __version__ = "0.0.0+unknown"
