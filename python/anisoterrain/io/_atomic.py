"""Atomic outputs: write under temporary names in the same folder, rename on success.

Every writer of the package goes through :func:`atomic_outputs` or :func:`atomic_folder`
(both public as :mod:`anisoterrain.io` ``.atomic_outputs`` and ``.atomic_folder``). The
outputs of one call either all land under their final names or none does:

- :func:`atomic_outputs` for a known list of paths (a single file, a Zarr directory, the two
  files of ENVI and of the sidecar formats, the image and figure of ``anisoterrain sar``): it
  yields one temporary path per target;
- :func:`atomic_folder` for a set of outputs in one folder whose writers may add files of
  their own (tiles with their sidecars, a reproduction with its DEMs, figures and report): it
  yields an empty staging folder beside (or inside) the target folder; whatever is written
  there lands in the folder together.

The steps:

1. existing outputs are refused with a :class:`FileExistsError` unless ``force``;
2. the writer writes to hidden temporary names beside the targets (same file system, so the
   renames below are atomic);
3. on success, any existing target is first moved aside, then each temporary is renamed into
   place with :func:`os.replace`; if one rename fails, the renamed ones are removed and the
   moved-aside originals restored, so the folder is as it was;
4. on any exception in the writer (``KeyboardInterrupt`` included), every temporary (or the
   staging folder) is removed.

Only a process killed outright (SIGKILL, power loss) can leave a hidden temporary
(``.NAME.tmp-XXXXXXXX.EXT`` or ``.NAME.stage-XXXXXXXX``) behind; no final name ever holds a
partial output.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import shutil
from pathlib import Path

__all__ = ["atomic_folder", "atomic_outputs", "check_writable", "temporary_name", "write_together"]


def check_writable(targets, force):
    """Refuse existing targets unless ``force``; the folder of each must exist.

    Parameters
    ----------
    targets : sequence of str or Path
        Output paths (files or directories).
    force : bool
        Existing targets are allowed (they will be replaced).

    Raises
    ------
    FileNotFoundError
        When the folder of a target does not exist.
    FileExistsError
        When a target exists (a file, directory or dangling link) and ``force`` is false.
    """
    for target in map(Path, targets):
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

    Raises
    ------
    FileExistsError, FileNotFoundError
        From :func:`check_writable`, before the block runs and again before the renames.
    RuntimeError
        When the block ends without having written one of the temporaries.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from anisoterrain.io import atomic_outputs
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> with atomic_outputs([folder / "a.txt", folder / "b.txt"]) as (a, b):
    ...     _ = a.write_text("first"), b.write_text("second")
    >>> sorted(p.name for p in folder.iterdir())
    ['a.txt', 'b.txt']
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


def write_together(writers, *, force=False):
    """Write ``{path: write(temporary_path)}`` so that every file lands, or none.

    Each ``write`` gets its target's temporary path (:func:`atomic_outputs`); all are renamed
    into place when every one has succeeded.
    """
    with atomic_outputs(list(writers), force=force) as temps:
        for write, tmp in zip(writers.values(), temps, strict=True):
            write(tmp)


@contextlib.contextmanager
def atomic_folder(folder, *, names=(), force=False):
    """Yield an empty staging folder; move everything written there into ``folder`` on success.

    The outputs land together: if the block raises, nothing of it reaches ``folder`` and the
    staging folder is removed; if it succeeds, each entry of the staging folder replaces (with
    ``force``) or joins the entries of ``folder`` with the rollback of :func:`atomic_outputs`.
    A missing ``folder`` is staged beside it and renamed into place whole, so a failure does not
    even leave an empty folder. Entries of an existing ``folder`` that the block does not write
    are left as they are.

    Parameters
    ----------
    folder : str or Path
        The output folder. Its parent must exist.
    names : sequence of str
        The names the block will write (``"index.json"``, ``"tile_0_0.tif"``, ...): refused
        before the block runs when they exist in ``folder`` and ``force`` is false, and required
        at the end. Files a writer adds on its own (sidecars) are checked at the end.
    force : bool
        Replace existing entries of ``folder``.

    Yields
    ------
    pathlib.Path
        The staging folder (hidden, on the same file system as ``folder``).

    Raises
    ------
    FileExistsError, FileNotFoundError, NotADirectoryError
        Before the block runs (and again before the renames) for an existing entry without
        ``force``, a missing parent, or a ``folder`` that is a file.
    RuntimeError
        When the block ends without having written one of ``names``.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from anisoterrain.io import atomic_folder
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "run"
    >>> with atomic_folder(out, names=["a.txt"]) as stage:
    ...     _ = (stage / "a.txt").write_text("first"), (stage / "a.txt.json").write_text("{}")
    >>> sorted(p.name for p in out.iterdir())
    ['a.txt', 'a.txt.json']
    """
    folder = Path(folder)
    existed = _check_folder(folder, names, force)
    stage = (folder if existed else folder.parent) / f".{folder.name}.stage-{secrets.token_hex(4)}"
    stage.mkdir()
    try:
        yield stage
        missing = [name for name in names if not (stage / name).exists()]
        if missing:
            raise RuntimeError(f"the writer did not produce {', '.join(str(folder / n) for n in missing)}")
        if not existed and not (folder.exists() or folder.is_symlink()):
            os.replace(stage, folder)  # the whole folder at once
            return
        folder.mkdir(exist_ok=True)  # (it appeared while we wrote: join it entry by entry)
        entries = sorted(stage.iterdir())
        _commit([folder / entry.name for entry in entries], entries, force)
    finally:
        if stage.exists():
            shutil.rmtree(stage, ignore_errors=True)


def _check_folder(folder, names, force):
    """Whether ``folder`` exists (as a directory); refuse existing ``names`` in it unless ``force``."""
    if folder.exists() and not folder.is_dir():
        raise NotADirectoryError(f"cannot write into {folder}: it is a file, not a folder")
    if not folder.parent.is_dir():
        raise FileNotFoundError(f"cannot write {folder}: the folder {folder.parent} does not exist")
    if not folder.is_dir():
        return False
    check_writable([folder / name for name in names], force)
    return True
