"""One input check per condition, shared by every public entry point.

Every check raises the same exception type for the same condition, with one message shape,
``"<name> must be <what>, got <value>"``:

- :class:`~anisoterrain.AnisoterrainError` (a :class:`ValueError`) for a bad value, including a
  non-integer where an integer is needed, a non-finite number, a value out of its range and an
  unknown choice;
- :class:`MemoryError` for a job that does not fit in the memory available now
  (:func:`check_memory`, measured by :func:`available_memory`, the one rule of the package).

Checks return the normalised value (a Python ``int``, ``float`` or tuple), so callers write
``seed = check_seed(seed)`` once at the top of a function and use the result.

The machine rules live here too, so that every module counts cores and memory the same way:
:func:`cpu_count` (affinity-aware), :func:`check_threads` (a worker count capped at a few per core) and
:func:`available_memory` (the tightest of the RAM available now, the rlimits and the memory cgroup).
"""

from __future__ import annotations

import math
import operator
import os
from collections.abc import Iterable
from typing import Any

from .errors import AnisoterrainError

__all__ = [
    "CGROUP_ROOT",
    "LENGTH_MAX",
    "LENGTH_MIN",
    "MEMORY_HEADROOM",
    "THREADS_PER_CORE",
    "available_memory",
    "check_array",
    "check_choice",
    "check_finite_result",
    "check_int",
    "check_length",
    "check_memory",
    "check_number",
    "check_pair",
    "check_positive",
    "check_seed",
    "check_threads",
    "cpu_count",
    "memory_limits",
]

#: Share of the available memory a job may plan to use (the rest is headroom for the
#: interpreter, the libraries and whatever else the machine runs).
MEMORY_HEADROOM = 0.85


def _fail(name: str, what: str, value: Any) -> AnisoterrainError:
    return AnisoterrainError(f"{name} must be {what}, got {value!r}")


def check_int(name: str, value: Any, *, minimum: int | None = None, maximum: int | None = None) -> int:
    """``value`` as an ``int`` within ``[minimum, maximum]``.

    Booleans and floats are refused (``2.0`` is not an integer index); NumPy integers pass.

    >>> check_int("size", 5, minimum=2)
    5
    >>> check_int("size", 1.5)
    Traceback (most recent call last):
    ...
    anisoterrain.AnisoterrainError: size must be an integer, got 1.5
    """
    bounds = _int_bounds_text(minimum, maximum)
    if isinstance(value, bool):
        raise _fail(name, f"an integer{bounds}", value)
    try:
        number = operator.index(value)
    except TypeError:
        raise _fail(name, f"an integer{bounds}", value) from None
    if (minimum is not None and number < minimum) or (maximum is not None and number > maximum):
        raise _fail(name, f"an integer{bounds}", value)
    return number


def _int_bounds_text(minimum: int | None, maximum: int | None) -> str:
    if minimum is not None and maximum is not None:
        return f" in [{minimum}, {maximum}]"
    if minimum is not None:
        return f" >= {minimum}"
    if maximum is not None:
        return f" <= {maximum}"
    return ""


def check_seed(seed: Any) -> int:
    """An integer seed in [0, 2^64).

    >>> check_seed(7)
    7
    """
    if isinstance(seed, bool):
        raise _fail("seed", "an integer in [0, 2^64)", seed)
    try:
        value = operator.index(seed)
    except TypeError:
        raise _fail("seed", "an integer in [0, 2^64)", seed) from None
    if not 0 <= value < 1 << 64:
        raise _fail("seed", "an integer in [0, 2^64)", seed)
    return value


def check_number(
    name: str,
    value: Any,
    lo: float = -math.inf,
    hi: float = math.inf,
    *,
    lo_open: bool = False,
    hi_open: bool = False,
    unit: str = "",
) -> float:
    """``value`` as a finite ``float`` in the interval from ``lo`` to ``hi``.

    ``lo_open``/``hi_open`` exclude the end points; ``unit`` is appended to the message
    (e.g. ``" (meters)"``).

    >>> check_number("hurst", 0.5, 0.0, 1.0, lo_open=True, hi_open=True)
    0.5
    >>> check_number("hurst", 1.0, 0.0, 1.0, lo_open=True, hi_open=True)
    Traceback (most recent call last):
    ...
    anisoterrain.AnisoterrainError: hurst must be a finite number in (0, 1), got 1.0
    """
    try:
        number = float(value)
    except (TypeError, ValueError):
        number = math.nan
    above = number > lo if lo_open else number >= lo
    below = number < hi if hi_open else number <= hi
    if not (math.isfinite(number) and above and below):
        raise _fail(name, f"a finite number{_interval_text(lo, hi, lo_open, hi_open)}{unit}", value)
    return number


def _interval_text(lo: float, hi: float, lo_open: bool, hi_open: bool) -> str:
    if lo == -math.inf and hi == math.inf:
        return ""
    if hi == math.inf:
        return f" {'>' if lo_open else '>='} {lo:g}"
    if lo == -math.inf:
        return f" {'<' if hi_open else '<='} {hi:g}"
    return f" in {'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"


def check_positive(name: str, value: Any, unit: str = "") -> float:
    """A finite number > 0.

    >>> check_positive("pixel_size", 2, " (meters)")
    2.0
    """
    return check_number(name, value, 0.0, math.inf, lo_open=True, unit=unit)


#: The lengths every length parameter in meters (pixel sizes, reference lengths, relief,
#: altitudes, spacings) must lie in: a nanometre to a million kilometres, so that coordinates,
#: squared lags and their powers stay far inside the floating-point range.
LENGTH_MIN, LENGTH_MAX = 1e-9, 1e9


def check_length(name: str, value: Any, unit: str = " (meters)") -> float:
    """A finite length in [:data:`LENGTH_MIN`, :data:`LENGTH_MAX`].

    >>> check_length("pixel_size", 2)
    2.0
    >>> check_length("pixel_size", 1e308)
    Traceback (most recent call last):
    ...
    anisoterrain.AnisoterrainError: pixel_size must be a finite number in [1e-09, 1e+09] (meters), got 1e+308
    """
    return check_number(name, value, LENGTH_MIN, LENGTH_MAX, unit=unit)


def check_finite_result(name: str, values: Any, cause: str) -> Any:
    """``values`` (an array computed from finite, bounded inputs) if none of it is infinite or NaN.

    The one check of results: a computation whose inputs each lie within their bounds can still
    overflow in combination (a huge ``sigma`` with a lag far beyond the reference length);
    ``cause`` names the combination. A contiguous float32/float64 array is read once in parallel
    by the core (NumPy's ``min`` and ``max`` are two single-threaded passes, as costly as writing
    the array again); any other array by ``min``/``max``, which propagate NaN. No temporary is made.

    >>> import numpy as np
    >>> check_finite_result("heights", np.array([1.0, np.inf]), "sigma (pixel_size / L)^H is too large")
    Traceback (most recent call last):
    ...
    anisoterrain.AnisoterrainError: heights must be finite, got values that overflow; sigma (pixel_size / L)^H is too large
    """
    import numpy as np

    array = np.asarray(values)
    if array.size and array.dtype.kind in "fc" and not _all_finite(array):
        raise AnisoterrainError(f"{name} must be finite, got values that overflow; {cause}")
    return values


def _all_finite(array: Any) -> bool:
    """No NaN or infinity in ``array`` (float or complex), in one parallel pass where the core can read it."""
    import numpy as np

    from . import _core

    if array.dtype in (np.float32, np.float64) and array.flags.c_contiguous:
        return bool(_core.all_finite(array))
    low, high = np.min(array), np.max(array)
    return bool(np.isfinite(low) and np.isfinite(high))


def check_pair(name: str, value: Any, *, positive: bool = True, unit: str = "") -> tuple[float, float]:
    """A scalar or a pair as two finite floats (each > 0 when ``positive``).

    A scalar stands for both members: ``check_pair("pixel_size", 2.0) == (2.0, 2.0)``.
    The order is the caller's convention; the package's pixel-size pair is ``(dx, dy)``
    (x first, along columns; y second, along rows).

    >>> check_pair("pixel_size", (2, 3))
    (2.0, 3.0)
    """
    members = _as_pair(name, value)
    check = check_positive if positive else (lambda n, v, u="": check_number(n, v, unit=u))
    what = "a number > 0 or a pair of them" if positive else "a finite number or a pair of them"
    try:
        return check(name, members[0], unit), check(name, members[1], unit)
    except ValueError:
        raise _fail(name, what + unit, value) from None


def _as_pair(name: str, value: Any) -> tuple[Any, Any]:
    if isinstance(value, (str, bytes)):
        raise _fail(name, "a number or a pair of numbers", value)
    if isinstance(value, Iterable):
        members = tuple(value)
        if len(members) != 2:
            raise _fail(name, "a number or a pair of numbers", value)
        return members[0], members[1]
    return value, value


def check_choice(name: str, value: Any, choices: Iterable[Any]) -> Any:
    """``value`` if it is one of ``choices``.

    >>> check_choice("net", "quad", ("triangle", "quad"))
    'quad'
    >>> check_choice("net", "hex", ("triangle", "quad"))
    Traceback (most recent call last):
    ...
    anisoterrain.AnisoterrainError: net must be one of 'quad', 'triangle', got 'hex'
    """
    options = tuple(choices)
    try:
        known = value in options
    except TypeError:  # unhashable or incomparable
        known = False
    if not known:
        listed = ", ".join(repr(c) for c in sorted(options, key=str))
        raise _fail(name, f"one of {listed}", value)
    return value


def check_array(
    name: str,
    value: Any,
    *,
    shape: tuple | None = None,
    dtype: Any = float,
    lo: float = -math.inf,
    lo_open: bool = False,
) -> Any:
    """``value`` as a NumPy array of ``dtype`` whose entries are all finite (and ``>= lo``, or
    ``> lo`` when ``lo_open``), of ``shape`` when given (``None`` in ``shape`` matches any size).

    >>> check_array("strength", [[1.0, 2.0]], shape=(1, 2), lo=0.0).tolist()
    [[1.0, 2.0]]
    >>> check_array("strength", [1.0, -1.0], lo=0.0)
    Traceback (most recent call last):
    ...
    anisoterrain.AnisoterrainError: strength must be finite and >= 0 everywhere, got a minimum of -1
    """
    import numpy as np

    array = np.asarray(value, dtype=dtype)
    if shape is not None and (
        array.ndim != len(shape) or any(want is not None and got != want for got, want in zip(array.shape, shape))
    ):
        wanted = "(" + ", ".join("N" if n is None else str(n) for n in shape) + ("," if len(shape) == 1 else "") + ")"
        raise AnisoterrainError(f"{name} must have shape {wanted}, got shape {array.shape}")
    bound = "" if lo == -math.inf else f" and {'>' if lo_open else '>='} {lo:g}"
    finite = np.isfinite(array)
    if not finite.all():
        bad = int((~finite).sum())
        raise AnisoterrainError(f"{name} must be finite{bound} everywhere, got {bad} entries that are not finite")
    if bound and array.size:
        low = array.real.min() if np.iscomplexobj(array) else array.min()
        if (low <= lo) if lo_open else (low < lo):
            raise AnisoterrainError(f"{name} must be finite{bound} everywhere, got a minimum of {float(low):g}")
    return array


# --- the machine ----------------------------------------------------------------------------

#: Worker threads per core above which a request is capped (with a warning): more threads than
#: this only add scheduling overhead, and a mistyped ``--threads 100000`` would spend minutes
#: starting threads.
THREADS_PER_CORE = 4

#: Where the cgroup file systems are mounted on Linux (v2 unified, or v1 with a ``memory``
#: controller folder).
CGROUP_ROOT = "/sys/fs/cgroup"


def cpu_count() -> int:
    """Cores this process may run on (its CPU affinity where the OS has one)."""
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return os.cpu_count() or 1


def check_threads(threads: Any, name: str = "threads") -> int | None:
    """``threads`` as a worker count: None (all cores) or an integer >= 1, capped at
    :data:`THREADS_PER_CORE` times :func:`cpu_count` with a warning.

    >>> check_threads(None) is None
    True
    >>> check_threads(2)
    2
    >>> check_threads(0)
    Traceback (most recent call last):
    ...
    anisoterrain.AnisoterrainError: threads must be an integer >= 1, got 0
    """
    if threads is None:
        return None
    count = check_int(name, threads, minimum=1)
    bound = THREADS_PER_CORE * cpu_count()
    if count > bound:
        import warnings

        warnings.warn(
            f"{name} {count} is more than {THREADS_PER_CORE} per core; using {bound} ({cpu_count()} cores)",
            stacklevel=2,
        )
        return bound
    return count


def _read_text(path: str) -> str | None:
    try:
        with open(path) as handle:
            return handle.read().strip()
    except OSError:
        return None


def _cgroup_room(root: str) -> tuple[str, int] | None:
    """Bytes the memory cgroup of this process may still take, from the v2 files
    (``memory.max`` - ``memory.current``) or the v1 files (``memory/memory.limit_in_bytes`` -
    ``memory/memory.usage_in_bytes``) under ``root``; None when neither sets a limit."""
    candidates = (
        ("memory.max", "memory.current"),
        ("memory/memory.limit_in_bytes", "memory/memory.usage_in_bytes"),
    )
    for limit_name, usage_name in candidates:
        limit = _read_text(os.path.join(root, limit_name))
        if limit is None or not limit.isdigit():  # absent, or "max" (no limit)
            continue
        if int(limit) >= 1 << 60:  # v1 writes "no limit" as a page-rounded 2^63
            continue
        usage = _read_text(os.path.join(root, usage_name))
        used = int(usage) if usage is not None and usage.isdigit() else 0
        return f"the memory cgroup limit ({root}/{limit_name})", max(0, int(limit) - used)
    return None


def _process_kib(field: str) -> int:
    """A ``Vm...`` field of ``/proc/self/status`` in bytes (0 where there is none)."""
    status = _read_text("/proc/self/status") or ""
    for line in status.splitlines():
        if line.startswith(field + ":"):
            return int(line.split()[1]) * 1024
    return 0


def _rlimit_room() -> list[tuple[str, int]]:
    """Bytes the address-space and data-segment rlimits leave this process (soft limits minus
    what it maps now)."""
    try:
        import resource
    except ImportError:  # not a POSIX system
        return []
    rooms = []
    for limit_name, field, label in (
        ("RLIMIT_AS", "VmSize", "the address-space limit (ulimit -v)"),
        ("RLIMIT_DATA", "VmData", "the data-segment limit (ulimit -d)"),
    ):
        soft = resource.getrlimit(getattr(resource, limit_name))[0]
        if soft != resource.RLIM_INFINITY and soft >= 0:
            rooms.append((label, max(0, soft - _process_kib(field))))
    return rooms


def _ram_room() -> int:
    """Bytes of RAM available now (``MemAvailable`` on Linux, free physical pages elsewhere)."""
    meminfo = _read_text("/proc/meminfo") or ""
    for line in meminfo.splitlines():
        if line.startswith("MemAvailable:"):
            return int(line.split()[1]) * 1024
    return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")


def memory_limits(cgroup_root: str = CGROUP_ROOT) -> list[tuple[str, int]]:
    """Every limit on the memory this process may still allocate, as ``(what, bytes)``: the RAM
    available now, the room the rlimits ``RLIMIT_AS`` and ``RLIMIT_DATA`` leave, and the room in
    the memory cgroup whose files are under ``cgroup_root`` (a parameter so a test can point it
    at files of its own)."""
    limits = [("the memory available now", _ram_room()), *_rlimit_room()]
    cgroup = _cgroup_room(cgroup_root)
    if cgroup is not None:
        limits.append(cgroup)
    return limits


def available_memory(cgroup_root: str = CGROUP_ROOT) -> int:
    """Bytes this process may allocate now: the smallest of :func:`memory_limits`."""
    return min(room for _, room in memory_limits(cgroup_root))


def check_memory(nbytes: float, what: str, advice: str = "", *, cgroup_root: str = CGROUP_ROOT) -> None:
    """Refuse, before allocating anything, a job of ``nbytes`` that does not fit.

    The job may use :data:`MEMORY_HEADROOM` of the tightest of :func:`memory_limits` (RAM,
    ``ulimit -v``/``-d``, the memory cgroup). ``what`` names the job (``"a 65537 x 65537 float32
    terrain"``), ``advice`` says what to do instead.

    Raises
    ------
    MemoryError
        ``"<what> needs about X GiB in memory and Y GiB can be used (<the limit>); <advice>"``.
    """
    label, room = min(memory_limits(cgroup_root), key=lambda limit: limit[1])
    have = room * MEMORY_HEADROOM
    if nbytes > have:
        tail = f"; {advice}" if advice else ""
        raise MemoryError(
            f"{what} needs about {nbytes / 2**30:.1f} GiB in memory and {have / 2**30:.1f} GiB can be used "
            f"({label}){tail}"
        )
