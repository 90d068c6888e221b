"""The package's one exception type for bad input and bad data.

:class:`AnisoterrainError` is a :class:`ValueError`, so code that caught ``ValueError`` before still
catches it. The command line prints it as one line on stderr (``anisoterrain: error: ...``) and exits
with status 2; every other exception keeps its traceback, because it is a bug, not a user's mistake.
The compiled core raises it too (its errors on caller input are mapped to it by the bindings).
"""

from __future__ import annotations

from . import _core

AnisoterrainError = _core.AnisoterrainError

__all__ = ["AnisoterrainError"]
