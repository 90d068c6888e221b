"""The model classes by name: rebuilding a model from its parameters (:func:`model_from_dict`),
and which classes :func:`anisoterrain.fit` can fit and how (the :class:`~anisoterrain.models.spec.FitSpec`
registry)."""

from __future__ import annotations

import dataclasses
from dataclasses import fields

from .._shared.errors import AnisoterrainError
from .bands import AFBF, Bands
from .base import CFBS, FBS, Model, canonical_axis
from .scale_break import AnisotropicScaleBreak, CFBSScaleBreak, ScaleBreakFBS
from .spec import FitSpec

__all__ = ["fit_spec", "fittable_models", "model_class", "model_from_dict", "register"]


def _canonical_cfbs(model: CFBS) -> CFBS:
    """The smaller H on the model's x axis, the azimuth in [0, 180).

    (hx, hy, sx, sy, a) and (hy, hx, sy, sx, a + 90) have the same increment variance (the
    model's axes swapped; |l| is blind to the sign), as do a and a + 180."""
    if model.hx > model.hy:
        model = dataclasses.replace(
            model, hx=model.hy, hy=model.hx, sigma_x=model.sigma_y, sigma_y=model.sigma_x, azimuth=model.azimuth + 90.0
        )
    return dataclasses.replace(model, azimuth=canonical_axis(model.azimuth))


_REGISTRY: dict[type, FitSpec] = {
    FBS: FitSpec(scale=("sigma",), note="sigma is the increment deviation at lag L"),
    CFBS: FitSpec(
        fixed={"p": 0.5, "rho": 0.0},
        scale=("sigma_x", "sigma_y"),
        angles={"azimuth": 180.0},
        start={"hx": 0.4, "hy": 0.6},
        canonical=_canonical_cfbs,
        note=(
            "p is folded into the sigmas (p = 1/2 held, so sigma_x = 2 p sigma_x and sigma_y = 2 (1 - p) sigma_y of "
            "any equivalent CFBS) and rho = 0 (eq 13's cross term is not a variogram, "
            "docs/theory.md#rho-and-the-cross-term); hx <= hy, azimuth (of the rough x axis) in [0, 180)"
        ),
    ),
}


def register(cls: type, spec: FitSpec) -> None:
    """Make ``cls`` (a :class:`~anisoterrain.models.Model` subclass) fittable by :func:`fit`."""
    if not (isinstance(cls, type) and issubclass(cls, Model)):
        raise AnisoterrainError(f"cls must be a Model subclass, got {cls!r}")
    if not isinstance(spec, FitSpec):
        raise AnisoterrainError(f"spec must be a FitSpec, got {type(spec).__name__}")
    _REGISTRY[cls] = spec


def fit_spec(cls: type) -> FitSpec:
    """The :class:`FitSpec` of a model class: its ``fit_spec`` attribute, else the registered one."""
    own = getattr(cls, "fit_spec", None)
    if isinstance(own, FitSpec):
        return own
    if cls in _REGISTRY:
        return _REGISTRY[cls]
    raise AnisoterrainError(f"model {getattr(cls, 'name', cls)!r} cannot be fitted: it declares no fit_spec")


def _subclasses(cls):
    for sub in cls.__subclasses__():
        yield sub
        yield from _subclasses(sub)


def fittable_models() -> dict[str, type]:
    """Lower-case model name -> class, for every model class with a :class:`FitSpec`
    (registered, or declared as a ``fit_spec`` class attribute in :data:`MODEL_MODULES`)."""
    classes = list(_REGISTRY) + [c for c in _subclasses(Model) if isinstance(getattr(c, "fit_spec", None), FitSpec)]
    return {c.name.lower(): c for c in classes if hasattr(c, "name")}


def model_class(model):
    """The fittable class of ``model`` (a name, a Model class or instance) and the instance, or None."""
    if isinstance(model, type) and issubclass(model, Model):
        fit_spec(model)
        return model, None
    if isinstance(model, Model):
        fit_spec(type(model))
        return type(model), model
    known = fittable_models()
    key = str(model).lower()
    if key not in known:
        raise AnisoterrainError(f"model must be one of {sorted(known)}, a Model class or instance, got {model!r}")
    return known[key], None


def _registered_models() -> dict:
    """``{name: class}`` of the models ``model_from_dict`` reads."""
    return {cls.name: cls for cls in (FBS, CFBS, Bands, AFBF, ScaleBreakFBS, AnisotropicScaleBreak, CFBSScaleBreak)}


def model_from_dict(params: dict) -> Model:
    """Rebuild a model from :meth:`Model.params` output.

    >>> model_from_dict(FBS(0.35).params())
    FBS(hurst=0.35, sigma=1.0)
    """
    params = dict(params)
    name = params.pop("model", None)
    models = _registered_models()
    if name not in models:
        raise AnisoterrainError(f"model must be one of {sorted(models)}, got {name!r}")
    cls = models[name]
    allowed = {f.name for f in fields(cls)}
    unknown = set(params) - allowed
    if unknown:
        raise AnisoterrainError(f"unknown parameters for {name}: {sorted(unknown)}")
    return cls(**params)
