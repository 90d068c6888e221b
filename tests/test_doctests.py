"""The docstring examples are tests too: every module of the package is run through doctest."""

import doctest
import importlib
import pkgutil

import pytest

import anisoterrain

#: Modules that must carry examples (the entry points a reader starts from).
WITH_EXAMPLES = {
    "anisoterrain.models.base",
    "anisoterrain.generation.terrain",
    "anisoterrain.generation.chunked",
    "anisoterrain._shared.validate",
    "anisoterrain._shared.directions",
    "anisoterrain.models.ridges",
    "anisoterrain.fit.engine",
    "anisoterrain.workflows.like",
}
ALL = sorted(
    m.name
    for m in pkgutil.walk_packages(anisoterrain.__path__, "anisoterrain.")
    if not m.name.startswith("anisoterrain.cli")
)


@pytest.mark.parametrize("name", ALL)
def test_docstring_examples(name):
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert result.failed == 0
    if name in WITH_EXAMPLES:
        assert result.attempted > 0
