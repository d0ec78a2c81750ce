"""The layering docs/architecture.md states: pliss never imports simworld (they meet in the
Sequence format on disk)."""

from __future__ import annotations

import ast
from pathlib import Path

PLISS = Path(__file__).resolve().parents[1] / "pliss"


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
