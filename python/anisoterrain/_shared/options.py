"""Option objects: the parameters of a call that belong together, in one checked, frozen dataclass.

An option object (:class:`anisoterrain.sar.Sensor`, :class:`anisoterrain.sar.ImageSpec`,
:class:`anisoterrain.generation.GenerationSpec`, ...) is a frozen dataclass that subclasses
:class:`Options`. Each class declares the rule of its fields once, as class data
(:attr:`Options.rules`: field name -> :class:`Real`, :class:`Integer`, :class:`Choice`,
:class:`Pair` or :class:`Seed`), in the style of the declared parameter bounds of GSTools'
covariance models and of :class:`anisoterrain.models.Bounds`; ``__post_init__`` runs every rule
through the shared checks of :mod:`anisoterrain._shared.validate` and stores the normalised value,
then the checks across fields (:meth:`Options._check_together`). A bad value therefore fails when
the object is made, as one line naming the field, its range and the value::

    looks must be an integer >= 1, got 0

A function that takes an option object keeps the keywords it took before: :func:`take` builds
the object from them in one place, and refuses the object and its keywords in the same call
(an error naming both); :func:`refuse_unknown` refuses a keyword that belongs to none.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Mapping
from typing import Any, ClassVar, NamedTuple, Protocol, TypeVar

from .errors import AnisoterrainError
from .validate import LENGTH_MAX, LENGTH_MIN, check_choice, check_int, check_number, check_pair, check_seed

__all__ = [
    "ANY",
    "AZIMUTH",
    "COORDINATE",
    "LENGTH",
    "POSITIVE",
    "Bounds",
    "Choice",
    "Integer",
    "Options",
    "Pair",
    "Real",
    "Rule",
    "Seed",
    "refuse_unknown",
    "take",
]


class Bounds(NamedTuple):
    """The interval a number must lie in (``lo_open``/``hi_open`` exclude the ends)."""

    lo: float = -math.inf
    hi: float = math.inf
    lo_open: bool = False
    hi_open: bool = False


#: Every finite number.
ANY = Bounds()
#: The numbers > 0.
POSITIVE = Bounds(0.0, math.inf, lo_open=True)
#: A length in meters (a pixel size, a reference length, a relief, an altitude, a spacing):
#: [1e-9, 1e9], the package's one range of lengths
#: (:data:`~anisoterrain._shared.validate.LENGTH_MIN`, ``LENGTH_MAX``).
LENGTH = Bounds(LENGTH_MIN, LENGTH_MAX)
#: A signed height or offset in meters: [-1e9, 1e9].
COORDINATE = Bounds(-LENGTH_MAX, LENGTH_MAX)
#: An azimuth or bearing in degrees: [-360, 360].
AZIMUTH = Bounds(-360.0, 360.0)


class Rule(Protocol):
    """The declared check of one field: ``check(name, value)`` returns the normalised value or
    raises :class:`~anisoterrain.AnisoterrainError`; an ``optional`` field may also be None."""

    @property
    def optional(self) -> bool: ...

    def check(self, name: str, value: Any) -> Any: ...


@dataclasses.dataclass(frozen=True)
class Real:
    """A finite float within ``bounds`` (:func:`~anisoterrain._shared.validate.check_number`);
    ``unit`` is appended to the message, e.g. ``" (meters)"``."""

    bounds: Bounds = ANY
    unit: str = ""
    optional: bool = False

    def check(self, name: str, value: Any) -> float:
        b = self.bounds
        return check_number(name, value, b.lo, b.hi, lo_open=b.lo_open, hi_open=b.hi_open, unit=self.unit)


@dataclasses.dataclass(frozen=True)
class Integer:
    """An ``int`` in ``[minimum, maximum]`` (:func:`~anisoterrain._shared.validate.check_int`)."""

    minimum: int | None = None
    maximum: int | None = None
    optional: bool = False

    def check(self, name: str, value: Any) -> int:
        return check_int(name, value, minimum=self.minimum, maximum=self.maximum)


@dataclasses.dataclass(frozen=True)
class Choice:
    """One of ``choices`` (:func:`~anisoterrain._shared.validate.check_choice`)."""

    choices: tuple[Any, ...]
    optional: bool = False

    def check(self, name: str, value: Any) -> Any:
        return check_choice(name, value, self.choices)


@dataclasses.dataclass(frozen=True)
class Pair:
    """A scalar or a pair as two floats (> 0 when ``positive``;
    :func:`~anisoterrain._shared.validate.check_pair`)."""

    positive: bool = True
    unit: str = ""
    optional: bool = False
    #: Bounds of each member, when they have some (a pair of lengths: :data:`LENGTH`).
    bounds: Bounds | None = None

    def check(self, name: str, value: Any) -> tuple[float, float]:
        pair = check_pair(name, value, positive=self.positive, unit=self.unit)
        if self.bounds is None:
            return pair
        b = self.bounds
        first, second = (
            check_number(name, v, b.lo, b.hi, lo_open=b.lo_open, hi_open=b.hi_open, unit=self.unit) for v in pair
        )
        return first, second


@dataclasses.dataclass(frozen=True)
class Seed:
    """An integer seed in [0, 2^64) (:func:`~anisoterrain._shared.validate.check_seed`)."""

    optional: bool = False

    def check(self, name: str, value: Any) -> int:
        return check_seed(value)


class Options:
    """Base of the package's option objects (frozen dataclasses).

    Every field named in :attr:`rules` is checked after ``__init__`` and stored normalised (a
    None passes an ``optional`` rule unchanged); :meth:`_check_together` then checks what
    depends on several fields.
    """

    #: Field name -> its rule; declared once per class.
    rules: ClassVar[Mapping[str, Rule]] = {}

    def __post_init__(self) -> None:
        for name, rule in self.rules.items():
            value = getattr(self, name)
            if value is None and rule.optional:
                continue
            object.__setattr__(self, name, rule.check(name, value))
        self._check_together()

    def _check_together(self) -> None:
        """Checks across fields, after each field's own (none by default)."""

    @classmethod
    def keywords(cls) -> tuple[str, ...]:
        """The fields' names, which are the keywords that build the object."""
        return tuple(f.name for f in dataclasses.fields(cls))  # type: ignore[arg-type]

    @classmethod
    def required(cls) -> tuple[str, ...]:
        """The fields without a default."""
        missing = dataclasses.MISSING
        return tuple(
            f.name
            for f in dataclasses.fields(cls)  # type: ignore[arg-type]
            if f.default is missing and f.default_factory is missing
        )

    def replace(self, **changes: Any) -> Any:
        """A copy with ``changes`` (checked again)."""
        return dataclasses.replace(self, **changes)  # type: ignore[type-var]


O = TypeVar("O", bound=Options)


def take(
    cls: type[O],
    given: O | None,
    keywords: dict[str, Any],
    *,
    name: str,
    function: str,
    only: Iterable[str] | None = None,
) -> O:
    """The ``cls`` option object of a call to ``function``: ``given``, or one built from the
    keywords of ``keywords`` that are fields of ``cls`` (removed from ``keywords``).

    ``name`` is the parameter that takes the object; ``only``, when given, the fields that
    ``function`` takes as keywords (the others stay in ``keywords``, for :func:`refuse_unknown`).

    Raises
    ------
    AnisoterrainError
        ``given`` is not a ``cls``, or it comes with keywords of ``cls`` (naming both).
    TypeError
        A field without a default that neither ``given`` nor the keywords give.

    Examples
    --------
    >>> import dataclasses
    >>> @dataclasses.dataclass(frozen=True)
    ... class Spec(Options):
    ...     looks: int = 1
    ...     rules = {"looks": Integer(minimum=1)}
    >>> take(Spec, None, {"looks": 4}, name="spec", function="f")
    Spec(looks=4)
    >>> take(Spec, Spec(2), {"looks": 4}, name="spec", function="f")
    Traceback (most recent call last):
    ...
    anisoterrain.AnisoterrainError: f() takes spec (a Spec) or its keywords looks, not both: got spec and looks
    """
    fields = cls.keywords() if only is None else tuple(k for k in cls.keywords() if k in set(only))
    mine = {key: keywords.pop(key) for key in fields if key in keywords}
    kind = ("an " if cls.__name__[0] in "AEIOU" else "a ") + cls.__name__
    if given is not None:
        if mine:
            raise AnisoterrainError(
                f"{function}() takes {name} ({kind}) or its keywords {', '.join(fields)}, not both: "
                f"got {name} and {', '.join(mine)}"
            )
        if not isinstance(given, cls):
            raise AnisoterrainError(f"{name} must be {kind}, got {type(given).__name__}")
        return given
    missing = [key for key in cls.required() if key not in mine]
    if missing:
        listed = ", ".join(repr(key) for key in missing)
        raise TypeError(
            f"{function}() missing required keyword argument(s) {listed} (or give {name}={cls.__name__}(...))"
        )
    return cls(**mine)


def refuse_unknown(function: str, keywords: Mapping[str, Any]) -> None:
    """A :class:`TypeError` for the first keyword left over, as Python words it."""
    for key in keywords:
        raise TypeError(f"{function}() got an unexpected keyword argument {key!r}")
