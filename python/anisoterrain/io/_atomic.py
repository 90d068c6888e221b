"""Atomic outputs: write under temporary names in the same folder, rename on success.

Every writer of the package goes through :func:`atomic_outputs`. The outputs of one call (a
single file, a Zarr directory, or the two files of ENVI and of the sidecar formats) either all
land under their final names or none does:

1. existing outputs are refused with a :class:`FileExistsError` unless ``force``;
2. the writer writes to hidden temporary names beside the targets (same file system, so the
   renames below are atomic);
3. on success, any existing target is first moved aside, then each temporary is renamed into
   place with :func:`os.replace`; if one rename fails, the renamed ones are removed and the
   moved-aside originals restored, so the folder is as it was;
4. on any exception in the writer (``KeyboardInterrupt`` included), every temporary is removed.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import shutil
from pathlib import Path

__all__ = ["atomic_outputs", "check_writable", "temporary_name"]


def check_writable(targets, force):
    """Refuse existing targets unless ``force``; the folder must exist."""
    for target in targets:
        if not target.parent.is_dir():
            raise FileNotFoundError(f"cannot write {target}: the folder {target.parent} does not exist")
        if (target.exists() or target.is_symlink()) and not force:
            raise FileExistsError(f"{target} exists; pass force=True (--force on the command line) to overwrite it")


def temporary_name(target, tag="tmp"):
    """A hidden, unique name beside ``target`` that keeps its extension (``.x.tif.tmp-1a2b3c4d.tif``)."""
    return target.with_name(f".{target.name}.{tag}-{secrets.token_hex(4)}{target.suffix}")


def _remove(path, side_files=True):
    """Remove a file, link or directory tree and (for our unique temporary names only) the
    side files GDAL may have put beside it (``.aux.xml``, ``.ovr``, a COG's staging file)."""
    extra = list(path.parent.glob(path.name + ".*")) if side_files else []
    for candidate in [path, *extra]:
        if candidate.is_dir() and not candidate.is_symlink():
            shutil.rmtree(candidate, ignore_errors=True)
        else:
            with contextlib.suppress(FileNotFoundError):
                candidate.unlink()


@contextlib.contextmanager
def atomic_outputs(targets, *, force=False):
    """Yield temporary paths for ``targets``; rename them all into place on success.

    Parameters
    ----------
    targets : sequence of str or Path
        The final output paths (files or directories).
    force : bool
        Replace existing targets instead of raising :class:`FileExistsError`.

    Yields
    ------
    list of Path
        One temporary path per target, in the same folder; nothing exists there yet.
    """
    targets = [Path(t) for t in targets]
    check_writable(targets, force)
    temps = [temporary_name(t) for t in targets]
    try:
        yield temps
        missing = [str(t) for t, tmp in zip(targets, temps, strict=True) if not (tmp.exists() or tmp.is_symlink())]
        if missing:
            raise RuntimeError(f"the writer did not produce {', '.join(missing)}")
        _commit(targets, temps, force)
    finally:
        for tmp in temps:
            _remove(tmp)


def _commit(targets, temps, force):
    """Move existing targets aside, rename the temporaries into place, roll back on failure."""
    check_writable(targets, force)  # again: something may have appeared while we wrote
    aside, placed = [], []
    try:
        for target in targets:
            if target.exists() or target.is_symlink():
                backup = temporary_name(target, "old")
                os.replace(target, backup)
                aside.append((target, backup))
        for target, tmp in zip(targets, temps, strict=True):
            os.replace(tmp, target)
            placed.append(target)
    except BaseException:
        for target in placed:
            _remove(target, side_files=False)
        for target, backup in aside:
            os.replace(backup, target)
        raise
    for _, backup in aside:
        _remove(backup)
