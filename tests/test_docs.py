"""The manuals cannot drift from the code: run the doctests in the environments' docstrings."""

import doctest
import importlib

import pytest


@pytest.mark.parametrize("module", ["envs.push_orient", "envs.nh_unicycle"])
def test_docstring_examples(module):
    try:
        mod = importlib.import_module(module)
    except ModuleNotFoundError:
        pytest.skip(f"{module} not present")
    result = doctest.testmod(mod, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0
