"""The engine's import graph has no circle: data types below, strategies above them,
`network` on top as the only importer of `spreading` (issue 10, item 5)."""

import ast
from pathlib import Path

ENGINE = Path(__file__).resolve().parents[2] / "app" / "engine"


def runtime_imports(path: Path) -> set[str]:
    """Modules of app.engine imported by `path`, leaving out `if TYPE_CHECKING:` blocks."""
    tree = ast.parse(path.read_text())
    typing_only = {
        id(node)
        for block in ast.walk(tree)
        if isinstance(block, ast.If) and getattr(block.test, "id", None) == "TYPE_CHECKING"
        for node in ast.walk(block)
    }
    return {
        node.module.removeprefix("app.engine.")
        for node in ast.walk(tree)
        if isinstance(node, ast.ImportFrom)
        and node.module
        and node.module.startswith("app.engine")
        and id(node) not in typing_only
    }


def test_engine_imports_when_read_then_no_module_reaches_itself() -> None:
    graph = {
        str(p.relative_to(ENGINE).with_suffix(""))
        .replace("/", ".")
        .removesuffix(".__init__"): runtime_imports(p)
        for p in ENGINE.rglob("*.py")
    }

    def reaches(start: str, goal: str, seen: set[str]) -> bool:
        for nxt in graph.get(start, set()):
            if nxt == goal or (nxt not in seen and reaches(nxt, goal, seen | {nxt})):
                return True
        return False

    assert [name for name in graph if reaches(name, name, {name})] == []


def test_engine_imports_when_read_then_only_network_imports_spreading() -> None:
    importers = {
        str(p.relative_to(ENGINE))
        for p in ENGINE.rglob("*.py")
        if "spreading" not in p.parts and "spreading" in runtime_imports(p)
    }
    assert importers == {"network.py"}
    assert runtime_imports(ENGINE / "view.py") <= {"links", "model", "vocabulary"}
