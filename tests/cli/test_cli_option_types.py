"""Every typed option of every ``pliss`` and ``simworld`` subcommand is checked when parsed.

The options are found by walking the parsers, so an option added later with ``type=int`` or
``type=float`` (which take ``nan``, ``inf`` and negative counts) fails here.
"""

import argparse

import pytest

from pliss.cli import build_parser as pliss_parser
from simworld.cli import build_parser as simworld_parser

ODD_VALUES = ["nan", "inf", "-inf", "x", "", "1e400"]


def _typed_options():
    """``(program, subcommand, parser, action)`` of every option with a ``type``."""
    found = []
    for program, build in (("pliss", pliss_parser), ("simworld", simworld_parser)):
        parser = build()
        commands = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        for name, command in commands.choices.items():
            for action in command._actions:
                if action.option_strings and action.type is not None:
                    found.append((program, name, command, action))
    return found


TYPED = _typed_options()
IDS = [f"{program} {name} {action.option_strings[0]}" for program, name, _, action in TYPED]


def test_the_walk_finds_the_options():
    options = {(program, name, action.option_strings[0]) for program, name, _, action in TYPED}
    assert len(TYPED) >= 70
    for expected in [("pliss", "run", "--hazard"), ("pliss", "map", "--resolution"),
                     ("pliss", "import", "--frame-rate"), ("simworld", "generate", "--fov")]:
        assert expected in options


@pytest.mark.parametrize("program, name, command, action", TYPED, ids=IDS)
def test_every_typed_option_is_checked(program, name, command, action):
    assert action.type not in (int, float), "a bare int or float takes nan, inf, -1"
    assert hasattr(action.type, "expects"), "use a type from pliss.cli.types"
    for text in ODD_VALUES:
        with pytest.raises(argparse.ArgumentTypeError, match="expected"):
            action.type(text)
    if action.default is not None and not isinstance(action.default, str):
        assert action.type(repr(action.default)) == action.default  # the default is in range


@pytest.mark.parametrize("program, name, command, action", TYPED, ids=IDS)
def test_the_parser_names_the_option(program, name, command, action, capsys):
    positionals = [a for a in command._actions if not a.option_strings and a.dest != "help"]
    argv = ["P"] * len(positionals) + [action.option_strings[0], "nan"]
    with pytest.raises(SystemExit) as raised:
        command.parse_args(argv)
    assert raised.value.code == 2
    error = capsys.readouterr().err
    assert f"argument {'/'.join(action.option_strings)}: expected" in error
    assert "got nan" in error or "got 'nan'" in error
