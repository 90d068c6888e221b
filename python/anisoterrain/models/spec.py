r"""Which model classes can be fitted, and how: each class's :class:`FitSpec`.

A model class takes part by a :class:`FitSpec`: either a class attribute ``fit_spec`` or a call
to :func:`register`. The spec says which parameters are held fixed (those the increments cannot
identify), which are scale parameters (fitted as logarithms; the increment variance must scale
as their square when all are multiplied together, as for every sigma of FBS, CFBS and sums of
bands), which are angles (fitted without bounds, wrapped into their period and started from
several values), and how to put a fitted model into a canonical form. Every other parameter in
the class's ``bounds`` is fitted within its bounds, from the midpoint of a finite interval (or
the spec's ``start``). The fitting itself only calls :meth:`~anisoterrain.models.Model.increment_variance`,
so a new model class needs nothing else (after GSTools' ``CovModel.fit_variogram``, which
fits any covariance model from its variogram and its declared ``arg_bounds``). A class whose
parameters are not scalars in ``bounds`` (the per-band tuples of
:class:`~anisoterrain.band_models.Bands`) gives the spec a ``flat`` hook instead: the
:class:`FlatParameters` of a model of a given shape (named scalars, their bounds, and the maps
from a model to their values and back), so that Bands are fitted band by band along directions
held from a starting instance.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

__all__ = ["FitSpec", "FlatParameters"]


@dataclass(frozen=True)
class FitSpec:
    """How :func:`fit` fits a model class.

    Attributes
    ----------
    fixed : dict
        Parameters held at these values (not identifiable from the increments).
    scale : tuple of str
        Scale parameters, fitted as their logarithm. Multiplying all of them by ``s`` must
        multiply the increment variance by ``s**2`` (used to start them at the data's level).
    angles : dict
        Angle parameters (degrees) and their period: fitted without bounds, wrapped into
        ``[0, period)``, each started at ``starts`` values spread over its period.
    starts : int
        Starting values per angle.
    start : dict
        Starting values of other parameters (default: the middle of their finite bounds).
    canonical : callable, optional
        ``model -> model``: the canonical one of the models that give the same variance.
    note : str
        One sentence on what the fitted parameters mean (printed in the report).
    flat : callable, optional
        ``shape -> FlatParameters``, for a class whose parameters are not scalar fields of
        ``bounds`` (the per-band tuples of :class:`~anisoterrain.band_models.Bands`): the flat
        parameters of models shaped like ``shape`` (an instance, or None for the default
        shape), their bounds, and the maps between a model and their values. ``fixed``,
        ``start`` and ``angles`` then name flat parameters; ``scale`` is taken from it.
    surrogate : callable, optional
        ``model -> model``: an equivalent model that is cheaper to evaluate, used inside the
        optimiser's residuals only (the fitted model, its residuals and the report use the model
        itself), e.g. an AFBF with fewer quadrature cells.
    fit_reference_length : bool
        The model's family is not closed under a change of L (an AFBF's constant topothesy at
        one L is a direction-dependent one at another): without a given ``reference_length``,
        :func:`fit` takes the L of the smallest cost (:func:`_fitted_reference_length`).
    """

    fixed: dict = field(default_factory=dict)
    scale: tuple = ()
    angles: dict = field(default_factory=dict)
    starts: int = 6
    start: dict = field(default_factory=dict)
    canonical: Callable | None = None
    note: str = ""
    flat: Callable | None = None
    surrogate: Callable | None = None
    fit_reference_length: bool = False


@dataclass(frozen=True)
class FlatParameters:
    """A model's parameters as named scalars, for a :class:`FitSpec`'s ``flat`` hook.

    Attributes
    ----------
    bounds : dict
        Flat parameter name -> :class:`~anisoterrain.models.Bounds`, in the optimiser's order.
    scale : tuple of str
        The flat scale parameters (as :attr:`FitSpec.scale`).
    values : callable
        ``model -> {name: float}``, the flat values of a model of this shape.
    build : callable
        ``{name: float} -> model``, the model of this shape with those values.
    variance_scale : tuple of str
        Parameters that multiply the increment variance itself (a topothesy): fitted as their
        logarithm like ``scale``, but multiplying them by ``s**2`` multiplies the variance by ``s**2``.
    """

    bounds: dict
    scale: tuple
    values: Callable
    build: Callable
    variance_scale: tuple = ()
