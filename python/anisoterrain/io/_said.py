"""What the C libraries print while a checked write runs, held back from the terminal.

GDAL's TIFF driver reports a failed ``write``/``seek`` of its virtual file layer through libtiff's
default handler, which prints ``_tiffWriteProc: No space left on device.`` straight on the
process's standard error (file descriptor 2), past GDAL's error handler and rasterio's logging,
once per failed block and from GDAL's worker threads too. A checked write
(:func:`anisoterrain.io.atomic_outputs`, :func:`anisoterrain.io.atomic_folder`) runs inside
:func:`held_stderr`: descriptor 2 points at an unnamed temporary file for the duration, while
Python's own ``sys.stderr`` (progress bars, notes) keeps writing to the terminal. When the write
fails, :meth:`Held.summary` puts the distinct lines into the one error message (its cause); when it
succeeds, or fails for a reason that is not a write failure, the held lines are written to the
terminal as they came, so nothing is lost.
"""

from __future__ import annotations

import collections
import contextlib
import os
import sys
import tempfile

__all__ = ["Held", "held_stderr"]

#: The most distinct lines a summary quotes (the rest are counted).
SUMMARY_LINES = 3


class Held:
    """The bytes printed on descriptor 2 inside :func:`held_stderr` (read while it runs)."""

    def __init__(self, file):
        self._file = file
        self.told = False

    def text(self):
        """Everything held so far, decoded (invalid bytes replaced)."""
        if self._file is None:
            return ""
        self._file.flush()
        return os.pread(self._file.fileno(), os.fstat(self._file.fileno()).st_size, 0).decode(errors="replace")

    def summary(self):
        """``"; the libraries said: LINE (N times); ..."``, the distinct lines in order of first
        appearance, or ``""`` when nothing was printed. The lines are then not replayed."""
        counts = collections.Counter(filter(None, (line.strip().rstrip(".") for line in self.text().splitlines())))
        self.told = True
        if not counts:
            return ""
        quoted = [f"{line} ({n} times)" if n > 1 else line for line, n in list(counts.items())[:SUMMARY_LINES]]
        more = len(counts) - SUMMARY_LINES
        return "; the libraries said: " + "; ".join(quoted) + (f"; and {more} other lines" if more > 0 else "")


@contextlib.contextmanager
def held_stderr():
    """Point descriptor 2 at a temporary file for the block; yield a :class:`Held`.

    ``sys.stderr``, when it writes to descriptor 2, is pointed at the terminal's descriptor for
    the block, so Python's output still shows as it is written; a ``sys.stderr`` that writes
    elsewhere (a test's capture) is left alone. Nested blocks hold into the outer one's file.
    Where descriptor 2 cannot be duplicated (closed), nothing is held.
    """
    try:
        sys.stderr.flush()
    except (AttributeError, OSError, ValueError):
        pass
    try:
        saved = os.dup(2)
    except OSError:
        yield Held(None)
        return
    file = tempfile.TemporaryFile()
    held = Held(file)
    swapped = _writes_to_fd2(sys.stderr)
    previous = sys.stderr
    os.dup2(file.fileno(), 2)
    if swapped:
        sys.stderr = open(saved, "w", buffering=1, closefd=False, encoding=getattr(previous, "encoding", None))
    try:
        yield held
    finally:
        if swapped:
            sys.stderr.flush()
            sys.stderr = previous
        os.dup2(saved, 2)
        try:
            if not held.told:
                _replay(held.text(), saved)
        finally:
            os.close(saved)
            file.close()


def _writes_to_fd2(stream):
    """Whether ``stream`` writes to descriptor 2 (the real standard error, not a capture)."""
    try:
        return stream.fileno() == 2
    except (AttributeError, OSError, ValueError):
        return False


def _replay(text, fd):
    """Write ``text`` to the descriptor ``fd`` (the terminal), ignoring a closed one."""
    data = text.encode()
    with contextlib.suppress(OSError):
        while data:
            data = data[os.write(fd, data) :]
