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

Every output is checked before it is renamed: each write and the final close raise on a
short write or a full disk (:func:`write_bytes` and :func:`write_text` write files of their own
that way), every temporary is flushed to the disk with :func:`os.fsync` (each file of a
directory too), and a GeoTIFF or PNG (written by GDAL, whose "No space left on device" is only a
message) is reopened and read block by block (:func:`verify_output`). Any failure is an
:class:`OSError` "cannot write PATH: CAUSE" naming the final path, and the old file is untouched.
What GDAL and libtiff print on the process's standard error meanwhile is held back
(:func:`~anisoterrain.io._said.held_stderr`): it joins the CAUSE of a failure, so the command
line prints one line, and is printed as it came after a write that succeeds.

The temporaries of the writes under way are registered (:func:`live_temporaries`) so that a
signal handler can remove them (:func:`remove_temporaries`; the command line installs one for
SIGTERM, SIGINT and SIGHUP). Only a process killed outright (SIGKILL, power loss) can leave a
hidden temporary (``.NAME.tmp-XXXXXXXX.EXT`` or ``.NAME.stage-XXXXXXXX``) behind; no final name
ever holds a partial output.
"""

from __future__ import annotations

import contextlib
import errno
import os
import secrets
import shutil
from pathlib import Path

from ._said import held_stderr

__all__ = [
    "atomic_folder",
    "atomic_outputs",
    "check_writable",
    "live_temporaries",
    "remove_temporaries",
    "sync_tree",
    "temporary_name",
    "verify_output",
    "write_bytes",
    "write_text",
    "write_together",
]

#: The temporaries and staging folders of the writes under way (removed on a signal), each with
#: its final path (a writer called on another's temporary, as ``write_together`` does, names the final one).
_LIVE: dict[Path, Path] = {}
#: The largest piece handed to one ``os.write`` (some systems refuse writes over 2 GiB).
_PIECE = 1 << 26


def live_temporaries():
    """The temporaries and staging folders of the writes under way, sorted."""
    return sorted(_LIVE)


def remove_temporaries():
    """Remove every temporary of the writes under way (for a signal handler); the targets are left as they are."""
    for path in list(_LIVE):
        _remove(path)
        _LIVE.pop(path, None)


def write_bytes(path, data):
    """Write ``data`` (bytes or any buffer) to the new file ``path``, every write checked, then fsync.

    Raises
    ------
    OSError
        On a short write (a full disk: ``ENOSPC``), a failed fsync or close; the caller's
        :func:`atomic_outputs` then removes the file.
    """
    view = memoryview(data).cast("B")
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o666)
    try:
        while view:
            written = os.write(fd, view[:_PIECE])
            if written <= 0:
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))
            view = view[written:]
        os.fsync(fd)
    finally:
        os.close(fd)


def write_text(path, text):
    """:func:`write_bytes` of ``text`` in UTF-8 (sidecars, headers, reports, the viewer's HTML)."""
    write_bytes(path, text.encode("utf-8"))


def sync_tree(path):
    """Flush ``path`` to the disk: a file, or every file and folder of a directory tree."""
    path = Path(path)
    if path.is_symlink() or not path.exists():
        return
    if not path.is_dir():
        with open(path, "rb") as handle:
            os.fsync(handle.fileno())
        return
    for folder, _, files in os.walk(path):
        for name in files:
            sync_tree(Path(folder) / name)
        _sync_folder(folder)


def _sync_folder(folder):
    """fsync a folder (its entries: the renames); not every system can open one."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError as error:
        if error.errno not in (errno.EINVAL, errno.EBADF, errno.ENOTSUP):
            raise
    finally:
        os.close(fd)


#: Outputs written by GDAL or an image library, reopened and read back before they are renamed.
VERIFIED = (".tif", ".tiff", ".png")


def verify_output(path, shown=None):
    """Reopen a GeoTIFF or PNG at ``path`` and read every block of every band.

    GDAL reports a failed write at close (a full disk) only as a printed message; a file that
    does not read back whole is refused here instead. Other formats are checked as they are
    written (:func:`write_bytes`, Python's and the libraries' own checked writes).

    Raises
    ------
    OSError
        "cannot write SHOWN: ..." when the file cannot be opened or a block cannot be read.
    """
    path = Path(path)
    if path.suffix.lower() not in VERIFIED or not path.is_file():
        return
    import warnings

    import rasterio
    from rasterio.errors import NotGeoreferencedWarning, RasterioError

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", NotGeoreferencedWarning)
            with rasterio.Env(GDAL_PAM_ENABLED="NO"), rasterio.open(path) as src:
                for index in src.indexes:
                    for _, window in src.block_windows(index):
                        src.read(index, window=window)
    except (RasterioError, OSError) as error:
        shown = _final(Path(shown or path))
        cause = str(error).replace(str(path), path.name)
        raise failure(
            errno.EIO, f"cannot write {shown}: it does not read back ({cause}){_space_note(shown.parent, errno.EIO)}"
        ) from None


def _final(path):
    """The final path of ``path``: itself, or, for the temporary of a write under way or a path
    in a staging folder (a tile written into :func:`atomic_folder`'s stage), the path it will
    have when that write lands."""
    for _ in range(len(_LIVE) + 1):
        if path in _LIVE:
            path = _LIVE[path]
            continue
        stage = next((parent for parent in path.parents if parent in _LIVE), None)
        if stage is None:
            break
        path = _LIVE[stage] / path.relative_to(stage)
    return path


def failure(code, message):
    """An OSError whose text is ``message`` alone (no "[Errno N]" prefix), with ``errno`` ``code``."""
    error = OSError(message)
    error.errno = code
    return error


def _is_write_failure(error):
    """Whether ``error`` is a failure of the file system or of a file library (GDAL through
    rasterio, HDF5 through h5py): an OSError, or an error of those libraries."""
    module = type(error).__module__ or ""
    return isinstance(error, OSError) or module.startswith(("rasterio", "h5py"))


def _named(error, targets, temps, held):
    """``error`` as an OSError "cannot write TARGET: CAUSE" (the target whose temporary it names);
    a cause that does not say so is told when the target's file system is (nearly) full, and
    what the C libraries printed meanwhile (``held``, :func:`~anisoterrain.io._said.held_stderr`)
    is added to it."""
    text = str(error)
    if isinstance(error, OSError) and text.startswith("cannot write"):
        said = held.summary()
        if not said:
            return error
        return failure(getattr(error, "errno", None) or errno.EIO, text + said)
    target = targets[0]
    for final, tmp in zip(targets, temps, strict=True):
        if tmp.name in text or tmp.name in str(getattr(error, "filename", "")):
            target = final
    target = _final(target)
    cause = getattr(error, "strerror", None) or text
    code = getattr(error, "errno", None) or errno.EIO
    return failure(code, f"cannot write {target}: {cause}{_space_note(target.parent, code)}{held.summary()}")


def _space_note(folder, code):
    """``" (its file system is full: N bytes free)"`` when under 1 MiB is free there, else ``""``."""
    if code == errno.ENOSPC:
        return ""
    folder = next((f for f in (folder, *folder.parents) if f.is_dir()), folder)  # (a folder not made yet)
    try:
        free = shutil.disk_usage(folder).free
    except OSError:
        return ""
    return f" (its file system is full: {free} bytes free)" if free < 1 << 20 else ""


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
    _LIVE.update(zip(temps, targets, strict=True))
    try:
        with held_stderr() as held:
            try:
                yield temps
                missing = [
                    str(t) for t, tmp in zip(targets, temps, strict=True) if not (tmp.exists() or tmp.is_symlink())
                ]
                if missing:
                    raise RuntimeError(f"the writer did not produce {', '.join(missing)}")
                for target, tmp in zip(targets, temps, strict=True):
                    verify_output(tmp, target)
                    sync_tree(tmp)
            except Exception as error:
                if not _is_write_failure(error):
                    raise
                raise _named(error, targets, temps, held) from error
        _commit(targets, temps, force)
    finally:
        for tmp in temps:
            _remove(tmp)
            _LIVE.pop(tmp, None)


def _commit(targets, temps, force, removed=()):
    """Move existing targets (and the ``removed`` entries) aside, rename the temporaries into
    place, roll back on failure; the moved-aside ones are deleted on success."""
    check_writable(targets, force)  # again: something may have appeared while we wrote
    aside, placed = [], []
    try:
        for target in [*targets, *removed]:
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
    for folder in {target.parent for target in targets}:
        _sync_folder(folder)  # the renames themselves reach the disk


def write_together(writers, *, force=False):
    """Write ``{path: write(temporary_path)}`` so that every file lands, or none.

    Each ``write`` gets its target's temporary path (:func:`atomic_outputs`); all are renamed
    into place when every one has succeeded.
    """
    with atomic_outputs(list(writers), force=force) as temps:
        for write, tmp in zip(writers.values(), temps, strict=True):
            write(tmp)


@contextlib.contextmanager
def atomic_folder(folder, *, names=(), force=False, stale=()):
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
    stale : sequence of str
        Entries of an existing ``folder`` that belong to the set but that the block did not write
        again (the tiles of an earlier, larger grid): removed when the new set lands (with
        ``force``; without it they are refused like ``names``), restored if it does not.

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
    existed = _check_folder(folder, [*names, *stale], force)
    stage = (folder if existed else folder.parent) / f".{folder.name}.stage-{secrets.token_hex(4)}"
    stage.mkdir()
    _LIVE[stage] = folder
    try:
        with held_stderr() as held:
            try:
                yield stage
                missing = [name for name in names if not (stage / name).exists()]
                if missing:
                    raise RuntimeError(f"the writer did not produce {', '.join(str(folder / n) for n in missing)}")
                for entry in stage.rglob("*"):
                    verify_output(entry, folder / entry.relative_to(stage))
                sync_tree(stage)
            except Exception as error:
                if not _is_write_failure(error):
                    raise
                raise _named(error, [folder], [stage], held) from error
        if not existed and not (folder.exists() or folder.is_symlink()):
            os.replace(stage, folder)  # the whole folder at once
            _sync_folder(folder.parent)
            return
        folder.mkdir(exist_ok=True)  # (it appeared while we wrote: join it entry by entry)
        entries = sorted(stage.iterdir())
        written = {entry.name for entry in entries}
        old = [folder / name for name in stale if name not in written and (folder / name).exists()]
        check_writable(old, force)
        _commit([folder / entry.name for entry in entries], entries, force, old)
    finally:
        _LIVE.pop(stage, None)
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
