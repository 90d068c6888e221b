"""The module paths of earlier releases, kept importable: ``anisoterrain.plot`` is
``anisoterrain.viz.plot``, and so on (:data:`MOVED`).

A finder on ``sys.meta_path`` answers for the old names only, by handing out the new module
itself (the same object, so ``isinstance`` checks and monkeypatches agree). Nothing inside the
package imports an old name; ``tests/test_compat.py`` checks that every old path still resolves.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import sys

__all__ = ["MOVED", "install"]

#: Old module path -> the module that holds its contents now.
MOVED = {
    "anisoterrain._validate": "anisoterrain._shared.validate",
    "anisoterrain._dask": "anisoterrain._shared.dask",
    "anisoterrain._lattice": "anisoterrain.analysis.lattice",
    "anisoterrain.directions": "anisoterrain._shared.directions",
    "anisoterrain.band_models": "anisoterrain.models.bands",
    "anisoterrain.generate": "anisoterrain.generation.terrain",
    "anisoterrain.generators": "anisoterrain.generation",
    "anisoterrain.generators.mpd": "anisoterrain.generation.mpd",
    "anisoterrain.generators.exact": "anisoterrain.generation.exact",
    "anisoterrain.generators.bands": "anisoterrain.generation.bands",
    "anisoterrain.generators.geometry": "anisoterrain.generation.geometry",
    "anisoterrain.generators.cfbs_lattice": "anisoterrain.generation.cfbs_lattice",
    "anisoterrain.generators.histopolation": "anisoterrain.refine.histopolation",
    "anisoterrain.chunked": "anisoterrain.generation.chunked",
    "anisoterrain.stream": "anisoterrain.generation.stream",
    "anisoterrain.tiles": "anisoterrain.generation.tiles",
    "anisoterrain.scale": "anisoterrain.analysis.scale",
    "anisoterrain.hurst_function": "anisoterrain.analysis.hurst_function",
    "anisoterrain.like": "anisoterrain.workflows.like",
    "anisoterrain.reproduce": "anisoterrain.workflows.reproduce",
    "anisoterrain.report": "anisoterrain.workflows.report",
    "anisoterrain.plot": "anisoterrain.viz.plot",
    "anisoterrain.view": "anisoterrain.viz.view",
}

#: Old names that were also attributes of the package (``anisoterrain.generate`` the function):
#: registered at import, so that a later ``import anisoterrain.generate`` does not rebind them.
_SHADOWED = ("anisoterrain.generate",)


class _Alias(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Finds an old module name and loads it as the new module, whose own ``__spec__`` it keeps
    (the import system writes the alias's spec onto the module between the two calls below)."""

    def __init__(self) -> None:
        self._specs: dict[str, importlib.machinery.ModuleSpec] = {}

    def find_spec(self, fullname, path=None, target=None):
        if fullname not in MOVED:
            return None
        return importlib.machinery.ModuleSpec(fullname, self)

    def create_module(self, spec):
        module = importlib.import_module(MOVED[spec.name])
        self._specs[spec.name] = module.__spec__
        return module

    def exec_module(self, module):
        module.__spec__ = self._specs.pop(module.__spec__.name)


def install() -> None:
    """Put the finder on ``sys.meta_path`` once, and register the shadowed names."""
    if not any(isinstance(finder, _Alias) for finder in sys.meta_path):
        sys.meta_path.insert(0, _Alias())  # before the path finder, which would load a second copy
    for name in _SHADOWED:
        sys.modules.setdefault(name, importlib.import_module(MOVED[name]))
