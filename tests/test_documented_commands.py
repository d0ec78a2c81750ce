"""The command lines the README and ``docs/`` show name options the commands have.

Every ``pliss SUBCOMMAND ...`` or ``simworld SUBCOMMAND ...`` in a code block or an inline
code span is split into words; each ``--option`` it names must be one of that subcommand's,
spelled out (not an abbreviation argparse would also take), and a literal value given to an
option with choices must be one of them.
"""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

from pliss.cli import build_parser as pliss_parser
from simworld.cli import build_parser as simworld_parser

ROOT = Path(__file__).resolve().parents[1]
DOCUMENTS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")),
             ROOT / "benchmarks" / "RESULTS.md"]
_SPAN = re.compile(r"`([^`\n]+)`")
_PROGRAM = re.compile(r"(?:^|[\s(])(?:\.venv/bin/)?(pliss|simworld) ([a-z][a-z-]*)")


def code_texts(markdown: str) -> list[str]:
    """Each code block's lines (a line ending in ``\\`` joined to the next) and each inline
    code span outside the blocks (a span may run across a line break)."""
    texts, block, prose, fenced = [], [], [], False
    for line in [*markdown.splitlines(), ""]:
        if line.startswith("```"):
            fenced = not fenced
        elif fenced:
            block.append(line)
            if not line.rstrip().endswith("\\"):
                texts.append(" ".join(part.rstrip().rstrip("\\") for part in block))
                block = []
            continue
        else:
            prose.append(line)
        if not line.strip() or line.startswith("```"):
            texts.extend(_SPAN.findall(" ".join(prose)))
            prose = []
    return texts


def invocations(text: str) -> list[tuple[str, str, list[str]]]:
    """``(program, subcommand, words after it)`` of each command in ``text``, the words up to
    a comment, a shell operator or the next command."""
    found = []
    for match in _PROGRAM.finditer(text):
        rest = text[match.end():].split("#")[0]
        rest = re.split(r"\s(?:pliss|simworld|\.venv/bin/\S+)\s|[;|&]", rest)[0]
        try:
            words = shlex.split(rest)
        except ValueError:  # an unbalanced quote in prose: the plain words
            words = rest.split()
        found.append((match.group(1), match.group(2), words))
    return found


def subcommands(parser) -> dict:
    """Subcommand name -> its parser."""
    (action,) = [a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction"]
    return dict(action.choices)


PARSERS = {"pliss": subcommands(pliss_parser()), "simworld": subcommands(simworld_parser())}


def problems(program: str, name: str, words: list[str]) -> list[str]:
    """What is wrong with ``program name words`` (empty when nothing)."""
    commands = PARSERS[program]
    if name not in commands:
        # Prose ("pliss never imports ...") names no subcommand; options after one would.
        if words and words[0].startswith("-"):
            return [f"{program} has no subcommand {name!r}"]
        return []
    options = commands[name]._option_string_actions
    found = []
    for k, word in enumerate(words):
        if not word.startswith("--"):
            continue
        option, _, value = word.partition("=")
        if option not in options:
            found.append(f"{program} {name}: no option {option}")
            continue
        choices = options[option].choices
        if not value and k + 1 < len(words):
            value = words[k + 1]
        if (choices is not None and re.fullmatch(r"[a-z][a-z0-9-]*", value or "")
                and value not in choices):
            found.append(f"{program} {name} {option}: {value!r} is not one of "
                         f"{sorted(choices)}")
    return found


def test_code_texts_and_invocations_read_markdown():
    markdown = ("Run `pliss run SEQ --model M\n--out R` or\n```\n.venv/bin/pliss map SEQ RUN \\\n"
                "    --sensor vslam --out MAPDIR   # --not-read\n```\n")
    texts = code_texts(markdown)
    assert texts == ["pliss run SEQ --model M --out R",
                     ".venv/bin/pliss map SEQ RUN      --sensor vslam --out MAPDIR   # --not-read"]
    assert invocations(texts[1]) == [("pliss", "map", ["SEQ", "RUN", "--sensor", "vslam",
                                                       "--out", "MAPDIR"])]


def test_problems_finds_what_a_reader_would_trip_on():
    assert problems("pliss", "run", ["SEQ", "--model", "M"]) == []
    assert problems("pliss", "run", ["SEQ", "--modle", "M"]) == ["pliss run: no option --modle"]
    assert problems("pliss", "run", ["--mod", "M"]) == ["pliss run: no option --mod"]
    assert problems("pliss", "map", ["S", "R", "--sensor", "sonar"]) == [
        "pliss map --sensor: 'sonar' is not one of ['laser', 'vslam', 'vslam-fan']"]
    assert problems("pliss", "map", ["S", "R", "--sensor=vslam"]) == []
    assert problems("simworld", "generate", ["--rooms", "4", "--preset", "hard"]) == []


@pytest.mark.parametrize("document", DOCUMENTS, ids=lambda p: p.name)
def test_documented_commands_exist(document):
    found = []
    for text in code_texts(document.read_text()):
        for program, name, words in invocations(text):
            found += [f"{document.name}: `{text}`: {p}" for p in problems(program, name, words)]
    assert not found, "\n".join(found)


def test_the_readme_shows_every_pliss_subcommand_it_needs():
    # The commands a user meets first are shown with their options.
    shown = {name for text in code_texts((ROOT / "README.md").read_text())
             for program, name, _ in invocations(text) if program == "pliss"}
    assert {"train", "run", "map", "eval", "report", "import"} <= shown


_SCRIPT = re.compile(r"(?:^|\s)python (benchmarks/[a-z_]+\.py)")


def script_options(script: str) -> set[str]:
    """The options ``script`` takes, read from its ``--help``."""
    import subprocess
    import sys

    shown = subprocess.run([sys.executable, str(ROOT / script), "--help"], capture_output=True,
                           text=True, check=True, cwd=ROOT).stdout
    return set(re.findall(r"(?<![\w-])--[a-z][a-z0-9-]*", shown))


def test_documented_benchmark_commands_exist():
    # RESULTS.md gives the command beside each table: each option it names must exist.
    texts = code_texts((ROOT / "benchmarks" / "RESULTS.md").read_text())
    commands = [(match.group(1), re.split(r"[#;|&]", text[match.end():])[0].split())
                for text in texts for match in _SCRIPT.finditer(text)]
    assert len({script for script, _ in commands}) >= 8
    known = {script: script_options(script) for script in {s for s, _ in commands}}
    found = [f"{script}: no option {word.partition('=')[0]}"
             for script, words in commands for word in words
             if word.startswith("--") and word.partition("=")[0] not in known[script]]
    assert not found, "\n".join(sorted(set(found)))
