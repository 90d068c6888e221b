"""Workflows that chain the layers below: ``like`` (fit a model to a DEM, then generate a new terrain
from it), ``reproduce`` (the paper's experiments) and ``report`` (their written report)."""

from .like import generate_like

__all__ = ["generate_like"]
