"""Options and helpers shared by the subcommands (after rasterio's ``rio/options.py``)."""

from __future__ import annotations

import contextlib
import re
import sys

import click

#: Terrain sizes by name: Unreal Engine's recommended landscape sizes.
NAMED_SIZES = {"unreal-1009": 1009, "unreal-2017": 2017, "unreal-4033": 4033, "unreal-8129": 8129}


def parse_size(value, param_hint="--size"):
    """``N`` or ``ROWSxCOLS`` -> (rows, cols)."""
    text = str(value).strip().lower()
    if text in NAMED_SIZES:
        n = NAMED_SIZES[text]
        return n, n
    match = re.fullmatch(r"(\d+)(?:x(\d+))?", text)
    if not match:
        raise click.BadParameter(f"expected N or ROWSxCOLS, got {value!r}", param_hint=param_hint)
    rows = int(match.group(1))
    cols = int(match.group(2) or rows)
    if rows < 2 or cols < 2:
        raise click.BadParameter(f"must be at least 2x2, got {value!r}", param_hint=param_hint)
    return rows, cols


def output_option(required=True):
    return click.option(
        "-o",
        "--output",
        "output",
        required=required,
        type=click.Path(dir_okay=True, writable=True),
        help="Output file; its extension picks the format.",
    )


force_option = click.option("--force", is_flag=True, help="Overwrite an existing output.")
quiet_option = click.option("-q", "--quiet", is_flag=True, help="No progress bar.")
seed_option = click.option("--seed", type=click.IntRange(0, 2**64 - 1), default=0, show_default=True, help="Random seed.")


def check_output(path, force):
    """Refuse to overwrite an existing output unless --force."""
    from pathlib import Path

    if Path(path).exists() and not force:
        raise click.BadParameter(f"{path} exists (use --force to overwrite)", param_hint="--output")


@contextlib.contextmanager
def progress(total, desc, quiet=False, unit="it"):
    """A tqdm progress bar on stderr, or a silent stand-in when quiet."""
    from tqdm.auto import tqdm

    bar = tqdm(total=total, desc=desc, unit=unit, disable=quiet or None, file=sys.stderr, leave=False)
    try:
        yield bar
    finally:
        bar.close()
