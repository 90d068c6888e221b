"""Where a terrain lies in its world: the window, the world scale and the reference length."""

from __future__ import annotations

from dataclasses import dataclass, replace

from .._shared.errors import AnisoterrainError
from .._shared.typing import Window
from .._shared.validate import check_int, check_length

__all__ = ["Geometry", "check_window", "check_world_scale", "default_world_scale", "resolve_geometry"]


@dataclass(frozen=True)
class Geometry:
    """A resolved terrain geometry, in pixels.

    Attributes
    ----------
    shape : (rows, cols)
        The terrain the caller asked for.
    window : (row0, col0, rows, cols)
        The part of it to compute (the whole shape by default). With an explicit world
        scale it may lie anywhere, negative offsets included.
    world_scale : int
        Spacing of the coarsest MPD lattice, a power of two.
    explicit_world : bool
        Whether the caller fixed ``world_scale`` (an unbounded, seed-stable world).
    reference_length : float
        The models' reference length L, in pixels.
    """

    shape: tuple[int, int]
    window: Window
    world_scale: int
    explicit_world: bool
    reference_length: float

    def part(self, row_offset, col_offset, rows, cols) -> Geometry:
        """The sub-window at these offsets from this window, as a geometry of the same world.

        Chunks, bands and probes are windows of one world: the flag only lifts the check that
        a window lies inside ``shape``; world scale and reference length stay the same.
        """
        row0, col0, _, _ = self.window
        return replace(self, window=(row0 + row_offset, col0 + col_offset, rows, cols), explicit_world=True)

    @property
    def rows(self) -> int:
        return self.window[2]

    @property
    def cols(self) -> int:
        return self.window[3]


def default_world_scale(shape) -> int:
    """The smallest power of two that covers ``shape``: one MPD square over the terrain."""
    span = max(int(shape[0]) - 1, int(shape[1]) - 1, 1)
    return 1 << (span - 1).bit_length()


def parse_shape(shape) -> tuple[int, int]:
    """``N`` or ``(rows, cols)`` -> (rows, cols), each >= 1."""
    if isinstance(shape, (int,)) or (hasattr(shape, "__index__") and not hasattr(shape, "__len__")):
        shape = (shape, shape)
    try:
        rows, cols = shape
    except (TypeError, ValueError):
        raise AnisoterrainError(f"shape must be N or (rows, cols), got {shape!r}") from None
    return check_int("shape rows", rows, minimum=1), check_int("shape cols", cols, minimum=1)


def check_world_scale(world_scale) -> int:
    """``world_scale`` as an int, a power of two from 1 to 2^40."""
    scale = check_int("world_scale", world_scale)
    if scale < 1 or scale & (scale - 1) or scale > 1 << 40:
        raise AnisoterrainError(f"world_scale must be a power of two from 1 to 2^40, got {world_scale!r}")
    return scale


def check_window(window) -> Window:
    """``window`` as ``(row, col, rows, cols)`` of ints with rows, cols >= 1 (anywhere: where it
    may lie depends on the terrain, :func:`resolve_geometry`)."""
    try:
        win = tuple(check_int("window", v) for v in window)
    except TypeError:  # not iterable
        raise AnisoterrainError(f"window must be (row, col, rows, cols), got {window!r}") from None
    if len(win) != 4 or win[2] < 1 or win[3] < 1:
        raise AnisoterrainError(f"window must be (row, col, rows, cols) with rows, cols >= 1, got {window!r}")
    return win[0], win[1], win[2], win[3]


def resolve_geometry(shape, *, window=None, world_scale=None, reference_length=None, pixel_size=1.0) -> Geometry:
    """Check the caller's geometry and fill in its defaults.

    ``reference_length`` is in meters (the unit of ``pixel_size``); it defaults to the world
    scale, i.e. the side of the coarsest MPD square.
    """
    rows, cols = parse_shape(shape)
    if world_scale is None:
        scale = default_world_scale((rows, cols))
        explicit = False
    else:
        scale = check_world_scale(world_scale)
        explicit = True
    win: Window
    if window is None:
        win = (0, 0, rows, cols)
    else:
        win = check_window(window)
        inside = win[0] >= 0 and win[1] >= 0 and win[0] + win[2] <= rows and win[1] + win[3] <= cols
        if not explicit and not inside:
            raise AnisoterrainError(
                f"window {win} lies outside the terrain of shape {(rows, cols)}; "
                "give world_scale to place windows anywhere in an unbounded world"
            )
    if reference_length is None:
        length_px = float(scale)
    else:
        length_px = check_length("reference_length", reference_length) / pixel_size
    return Geometry((rows, cols), win, scale, explicit, length_px)
