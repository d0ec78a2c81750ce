import doctest
import importlib

import pytest

MODULES = ["census", "dense_sift", "filterbank", "registry"]  # the modules with examples


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples_run(name):
    module = importlib.import_module(f"pliss.features.{name}")
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0
