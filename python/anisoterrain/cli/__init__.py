"""The ``anisoterrain`` command line: a click group with one module per subcommand.

Errors follow one rule everywhere: a user's mistake (a usage error, an
:class:`~anisoterrain.AnisoterrainError`, a missing or unreadable file, too little memory) is one
line on stderr (``anisoterrain: error: ...``) that names the option, exit status 2, no traceback,
and no output file left behind; anything else is a bug and keeps its traceback.
"""

from __future__ import annotations

import contextlib
import importlib
import sys

import click

from .._shared.errors import AnisoterrainError

# (module, attribute) of each subcommand; a module is imported only when its command runs
# or when --help lists the commands, so `anisoterrain generate` never imports matplotlib.
_COMMANDS = {
    "generate": ("anisoterrain.cli.generate", "generate"),
    "analyze": ("anisoterrain.cli.analyze", "analyze"),
    "fit": ("anisoterrain.cli.fit", "fit"),
    "reproduce": ("anisoterrain.cli.reproduce", "reproduce"),
    "tiles": ("anisoterrain.cli.tiles", "tiles"),
    "sar": ("anisoterrain.cli.sar", "sar"),
    "insar": ("anisoterrain.cli.insar", "insar"),
    "view": ("anisoterrain.cli.view", "view"),
    "refine": ("anisoterrain.cli.refine", "refine"),
    "convert": ("anisoterrain.cli.convert", "convert"),
    "landforms": ("anisoterrain.cli.landforms", "landforms"),
    "erode": ("anisoterrain.cli.erode", "erode"),
    "sample": ("anisoterrain.cli.sample", "sample"),
}


class LazyGroup(click.Group):
    """A group whose subcommands live in their own modules, imported on first use."""

    def list_commands(self, ctx):
        return sorted(name for name in _COMMANDS if self._load(name) is not None)

    def get_command(self, ctx, name):
        return self._load(name)

    @staticmethod
    def _load(name):
        if name not in _COMMANDS:
            return None
        module_name, attr = _COMMANDS[name]
        try:
            module = importlib.import_module(module_name)
        except ModuleNotFoundError as err:
            if err.name == module_name:  # that subcommand is not part of this build
                return None
            raise
        return getattr(module, attr)


@click.group(cls=LazyGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="anisoterrain")
def cli():
    """Anisotropic fractal terrain: generate, measure, and see it with a SAR.

    \b
    Examples:
      anisoterrain generate fbs --hurst 0.35 --size 1025 --seed 1 -o dem1.tif
      anisoterrain generate cfbs --hx 0.3 --hy 0.6 --rho 0.8 --size 1025 -o dem3.tif
      anisoterrain analyze dem3.tif --plot polar.png
      anisoterrain reproduce --out paper/
    """


def fail(message: str) -> None:
    """Print one error line (in the words of the command line, :func:`for_the_command_line`) and
    exit with status 2."""
    click.echo(f"anisoterrain: error: {for_the_command_line(message)}", err=True)
    sys.exit(2)


#: The signals that stop a command cleanly: its temporary files removed, exit status 128 + signal.
STOP_SIGNALS = ("SIGTERM", "SIGINT", "SIGHUP")


class Stopped(BaseException):
    """Raised by the signal handler in the main thread: unwinds every writer (each removes its
    temporaries) up to :func:`main`, which exits with 128 + the signal's number."""

    def __init__(self, signum):
        super().__init__(signum)
        self.signum = signum


def _stop(signum, frame):
    """The handler of :data:`STOP_SIGNALS`: further signals are ignored while the writers unwind."""
    import signal

    for name in STOP_SIGNALS:
        if hasattr(signal, name):
            signal.signal(getattr(signal, name), signal.SIG_IGN)
    raise Stopped(signum)


@contextlib.contextmanager
def signal_handlers():
    """:func:`_stop` handles :data:`STOP_SIGNALS` inside the block (the main thread only; a
    signal ignored by the parent stays ignored); the previous handlers are restored after it."""
    import signal
    import threading

    previous = {}
    if threading.current_thread() is threading.main_thread():
        for name in STOP_SIGNALS:
            number = getattr(signal, name, None)
            if number is not None and signal.getsignal(number) is not signal.SIG_IGN:
                previous[number] = signal.signal(number, _stop)
    try:
        yield
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)


def _stopped(signum):
    """Remove what is left of the writes under way, say so in one line and exit 128 + ``signum``."""
    import signal

    from ..io._atomic import remove_temporaries

    remove_temporaries()
    click.echo(f"anisoterrain: error: stopped by {signal.Signals(signum).name}; temporary files removed", err=True)
    sys.exit(128 + signum)


def for_the_command_line(message: str) -> str:
    """An API message in the words of the command line: the library's ``force=True`` is the
    command's ``--force``.

    >>> for_the_command_line("d.tif exists; pass force=True (--force on the command line) to overwrite it")
    'd.tif exists; give --force to overwrite it'
    """
    import re

    return re.sub(r"pass force=True(?: \(--force on the command line\))?", "give --force", message)


def main(argv=None):
    """Entry point: run the group, turning every user error into one line and status 2 (other
    exceptions propagate with their traceback); SIGTERM, SIGINT and SIGHUP remove the temporary
    files of the writes under way and exit with 128 + the signal."""
    import warnings

    # A warning reaches the user as one line, like an error.
    warnings.formatwarning = lambda message, category, *args, **kwargs: f"anisoterrain: warning: {message}\n"
    try:
        with signal_handlers():
            _run(argv)
    except Stopped as stop:
        _stopped(stop.signum)
    sys.exit(0)


def _run(argv):
    """Run the group; a user's error becomes one line and exit status 2."""
    try:
        cli.main(args=argv, prog_name="anisoterrain", standalone_mode=False)
    except click.exceptions.Abort:
        fail("aborted")
    except click.exceptions.Exit as done:
        sys.exit(done.exit_code)
    except click.UsageError as err:
        hint = err.format_message().replace("\n", " ")
        fail(hint)
    except click.ClickException as err:
        fail(err.format_message().replace("\n", " "))
    except (AnisoterrainError, OSError, MemoryError) as err:
        # AnisoterrainError: a bad value or bad data, found by the package's own checks (and the
        # core's). OSError: missing, unreadable or corrupt files, full disks, unreachable
        # schedulers. Any other exception (a plain ValueError of NumPy, a TypeError) is a bug and
        # keeps its traceback.
        fail(str(err).replace("\n", " "))
    except ImportError as err:
        # An optional dependency (Zarr, NetCDF, Dask) that this installation lacks.
        fail(str(err).replace("\n", " "))
