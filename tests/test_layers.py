"""The layering docs/architecture.md states: pliss never imports simworld (they meet in the
Sequence format on disk); what a plain install (no extras) imports is what it declares; the
command line imports a command's module only when that command runs."""

from __future__ import annotations

import ast
import re
import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PLISS = ROOT / "pliss"
# Import name -> distribution, where they differ.
DISTRIBUTIONS = {"cv2": "opencv-python-headless", "skimage": "scikit-image",
                 "sklearn": "scikit-learn", "yaml": "pyyaml", "OpenGL": "pyopengl",
                 "maxflow": "pymaxflow", "pyrender": "pyrender2"}


def _imported(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names |= {alias.name.split(".")[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module.split(".")[0])
    return names


def test_pliss_never_imports_simworld():
    files = sorted(PLISS.rglob("*.py"))
    assert len(files) > 50
    offenders = [str(p.relative_to(PLISS)) for p in files if "simworld" in _imported(p)]
    assert offenders == []


def _requirements(entries) -> set[str]:
    return {re.match(r"[A-Za-z0-9_.-]+", entry).group().lower() for entry in entries}


def _third_party_imports(module_level: bool) -> dict[str, set[str]]:
    """Distribution -> files importing it (at module level only, or anywhere)."""
    found: dict[str, set[str]] = {}

    def imports(nodes):
        for node in nodes:
            if module_level and isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef,
                                                  ast.ClassDef)):
                continue  # imported when called: an extra may be
            if isinstance(node, ast.Import):
                yield from (alias.name.split(".")[0] for alias in node.names)
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                yield node.module.split(".")[0]
            yield from imports(ast.iter_child_nodes(node))

    for path in sorted([*PLISS.rglob("*.py"), *(ROOT / "simworld").rglob("*.py")]):
        for name in imports(ast.parse(path.read_text(encoding="utf-8")).body):
            if name not in sys.stdlib_module_names and name not in (
                    "pliss", "simworld", "__future__"):
                found.setdefault(DISTRIBUTIONS.get(name, name).lower(), set()).add(
                    str(path.relative_to(ROOT)))
    return found


def test_a_plain_install_declares_what_its_modules_import():
    """A module imported with the package (its module-level imports) needs only the core
    dependencies; an extra's package is imported inside the function that needs it, and
    every one is declared somewhere. (scikit-image, imported by simworld's planner at module
    level, was declared only with the render extra: a plain install could not make a tour.)"""
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    core = _requirements(project["dependencies"])
    extras = _requirements(entry for entries in project["optional-dependencies"].values()
                           for entry in entries if not entry.startswith("pliss["))
    module_level = _third_party_imports(module_level=True)
    assert {"numpy", "scikit-image", "opencv-python-headless"} <= set(module_level)
    assert {name: files for name, files in module_level.items() if name not in core} == {}
    anywhere = _third_party_imports(module_level=False)
    assert {"pyrender2", "rosbags", "pymaxflow"} <= set(anywhere) - core
    assert set(anywhere) - core - extras == set()


def _modules_loaded(entry: str, argv: list[str], prefixes: tuple[str, ...]) -> list[str]:
    """The modules of ``prefixes`` a fresh interpreter holds after ``entry``'s ``main(argv)``
    (a help exits), sorted."""
    probe = (f"import sys\nfrom {entry} import main\n"
             "try:\n    main(sys.argv[1:])\nexcept SystemExit:\n    pass\n"
             f"print(sorted(m for m in sys.modules if m.startswith({prefixes!r})), "
             "file=sys.stderr)")
    done = subprocess.run([sys.executable, "-c", probe, *argv], capture_output=True, text=True,
                          timeout=120, check=True)
    return eval(done.stderr.strip().splitlines()[-1])


def test_the_command_line_imports_a_command_only_to_run_it():
    for argv, expected in ((["--help"], []), (["run", "--help"], ["pliss.cli.run"])):
        loaded = _modules_loaded("pliss.cli", argv, ("pliss.cli.", "pliss.places", "scipy"))
        commands = [m for m in loaded if m.startswith("pliss.cli.") and m.count(".") == 2
                    and not m.split(".")[-1].startswith("_") and m != "pliss.cli.types"]
        assert commands == expected, loaded
        if not expected:
            assert not any(m.startswith(("pliss.places", "scipy")) for m in loaded), loaded


def test_simworld_help_imports_no_renderer():
    for argv in (["--help"], ["generate", "--help"], ["contact-sheet", "--help"]):
        loaded = _modules_loaded("simworld.cli", argv,
                                 ("simworld.render", "trimesh", "pyrender", "OpenGL"))
        assert set(loaded) <= {"simworld.render", "simworld.render.options",
                               "simworld.render.platform", "simworld.render.materials",
                               "simworld.render.textures", "simworld.render.contact_sheet"}, (
            argv, loaded)
