"""The packages' import direction: common below every stage, then the stages in pipeline order.

Read from the source (every ``import`` statement, also those inside functions), so a stage that
imports a later one only where it is needed is caught too.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
# lowest first: a package may import those before it, never those after it
LAYERS = ("common", "synthesis", "meshing", "fea", "postprocess", "cases")


def _imported_packages(path: Path) -> set[tuple[int, str]]:
    """(line, top-level swg package) of every absolute import in ``path``."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), filename=str(path))):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names = [node.module]
        else:
            continue
        found |= {(node.lineno, n.split(".")[0]) for n in names if n.split(".")[0] in LAYERS}
    return found


@pytest.mark.parametrize("package", LAYERS)
def test_a_package_imports_no_later_one(package):
    later = set(LAYERS[LAYERS.index(package) + 1:])
    bad = [f"{p.relative_to(ROOT)}:{line} imports {top}"
           for p in sorted((ROOT / package).rglob("*.py"))
           for line, top in sorted(_imported_packages(p)) if top in later]
    assert not bad, "\n".join(bad)
