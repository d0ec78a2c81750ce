"""The package docstring's example runs."""

import doctest

import simworld


def test_package_example_runs():
    result = doctest.testmod(simworld, raise_on_error=False)
    assert result.attempted >= 6 and result.failed == 0
