"""The docstring examples are tests too."""

import doctest
import importlib

import pytest

MODULES = [
    "anisoterrain.models",
    "anisoterrain.generate",
    "anisoterrain.chunked",
    "anisoterrain._validate",
    "anisoterrain.fit",
    "anisoterrain.like",
]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0
