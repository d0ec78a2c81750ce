"""Every Examples section in the two packages runs and prints what it says."""

import doctest
import importlib
import pkgutil

import pytest

import pliss
import simworld


def _modules() -> list[str]:
    names = []
    for package in (pliss, simworld):
        names.append(package.__name__)
        for info in pkgutil.walk_packages(package.__path__, package.__name__ + "."):
            if not info.name.endswith("__main__"):  # runs the CLI when imported
                names.append(info.name)
    return names


MODULES = _modules()
FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples_run(name):
    result = doctest.testmod(importlib.import_module(name), optionflags=FLAGS, report=False)
    assert result.failed == 0


def test_the_documented_modules_have_examples():
    # A module whose examples vanish (renamed, or its docstring rewritten) is noticed here.
    documented = {"simworld", "pliss.changepoint.exact", "pliss.features.census",
                  "pliss.io.run", "pliss.io.sequence_writer", "pliss.maps.coverage"}
    attempted = {name for name in documented
                 if doctest.testmod(importlib.import_module(name), optionflags=FLAGS,
                                    report=False).attempted > 0}
    assert attempted == documented
