"""The one progress bar of the package: tqdm on stderr, drawn only on a terminal.

A long operation (generation band by band, chunked writes, tiles, erosion, the reproduction)
shows its progress through :func:`progress_bar`. It draws when ``show`` is true and stderr is a
terminal, so a log file or a pipe gets no carriage-return clutter; ``show="always"`` draws on
any stream (a user who asks for it), False never.
"""

from __future__ import annotations

import sys
from typing import Any

__all__ = ["progress_bar"]


def progress_bar(total: int | None = None, *, desc: str, unit: str, show: bool | str = True, iterable: Any = None):
    """A tqdm bar of ``total`` steps (or over ``iterable``) on stderr, cleared when done.

    ``show``: True draws only when stderr is a terminal (tqdm's ``disable=None``), "always"
    draws on any stream, False never.

    >>> progress_bar(3, desc="demo", unit="step", show=False).disable
    True
    """
    from tqdm.auto import tqdm

    if show not in (True, False, "always"):
        from .errors import AnisoterrainError

        raise AnisoterrainError(f"progress must be True, False or 'always', got {show!r}")
    disable = True if show is False else (False if show == "always" else None)
    return tqdm(iterable, total=total, desc=desc, unit=unit, file=sys.stderr, disable=disable, leave=False)
