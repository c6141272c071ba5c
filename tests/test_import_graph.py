"""The floors of the package: no import circles, at most one arrow that runs back up.

The check is ``bench/import_graph.py`` (``python bench/import_graph.py`` prints the graph's
circles and upward arrows); this test fails on a new circle or a second upward arrow.
"""

from __future__ import annotations

import ast
import importlib.util
import sys
from pathlib import Path
from types import ModuleType

BENCH = Path(__file__).resolve().parents[1] / "bench" / "import_graph.py"


def _graph() -> ModuleType:
    spec = importlib.util.spec_from_file_location("import_graph", BENCH)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("import_graph", module)
    spec.loader.exec_module(module)
    return module


def test_no_import_circles_and_at_most_one_upward_arrow() -> None:
    graph = _graph()
    module_circles, package_circles, upward = graph.report()
    assert module_circles == []
    assert package_circles == []
    assert len(upward) <= graph.MAX_UPWARD, upward


def test_the_check_sees_a_circle_and_an_upward_arrow(tmp_path: Path) -> None:
    graph = _graph()
    package = tmp_path / "dmpjoin"
    (package / "handwriting").mkdir(parents=True)
    (package / "__init__.py").write_text("")
    (package / "a.py").write_text("from . import b\n")
    (package / "b.py").write_text("def f():\n    from .a import g\n")  # a lazy import counts
    (package / "handwriting" / "__init__.py").write_text("")
    (package / "c.py").write_text("from .handwriting import write\n")
    module_circles, package_circles, upward = graph.report(tmp_path)
    assert module_circles == [["dmpjoin.a", "dmpjoin.b"]]
    assert package_circles == [["dmpjoin.a", "dmpjoin.b"]]
    assert upward == [("dmpjoin.c", "dmpjoin.handwriting")]


def test_the_surface_stays_small() -> None:
    """Fewer than 200 names in all __all__ lists (issue 17: there were 463)."""
    graph = _graph()
    counts = graph.exports()
    assert counts["dmpjoin"] <= 25  # what a user calls (bench/import_graph.exports)
    largest = sorted(counts.items(), key=lambda c: -c[1])[:8]
    assert sum(counts.values()) < graph.MAX_EXPORTS, (
        "a package's __init__ exports what a user calls; private modules and the modules "
        f"inside a subpackage carry no __all__ (re-export with 'import x as x'): {largest}"
    )


#: The longest a module of src/ may grow (issue 17: seven were over 700 lines).
MAX_MODULE_LINES = 500


def test_no_module_is_longer_than_one_concept() -> None:
    """Each module of src/ stays under MAX_MODULE_LINES lines: split a longer one by concept."""
    src = Path(__file__).resolve().parents[1] / "src"
    lengths = {
        str(path.relative_to(src)): len(path.read_text(encoding="utf-8").splitlines())
        for path in src.rglob("*.py")
    }
    assert len(lengths) > 50  # the package is there
    long = {name: n for name, n in lengths.items() if n > MAX_MODULE_LINES}
    assert not long, f"modules over {MAX_MODULE_LINES} lines: {long}"


def _private_reads(source: str) -> list[str]:
    """``x._name`` and ``from .m import _name`` in ``source`` for names it does not define.

    Names the module defines itself (functions, classes, attributes it assigns) are its
    own; ``self._x`` and ``cls._x`` too. What is left reaches into another module.
    """
    tree = ast.parse(source)
    own: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
            own.add(node.name)
        elif isinstance(node, ast.Attribute) and isinstance(node.ctx, ast.Store):
            own.add(node.attr)
        elif isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
            own.add(node.id)
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level > 0 and node.module is not None:
            # ``from . import _native`` imports a private module, which the package may
            found += [f"import {a.name}" for a in node.names if a.name[:1] == "_" != a.name[1:2]]
        elif isinstance(node, ast.Attribute) and node.attr.startswith("_"):
            if node.attr.startswith("__") or node.attr in own:
                continue
            if isinstance(node.value, ast.Name) and node.value.id in ("self", "cls", "os"):
                continue  # os._exit is the documented exit of a forked child
            found.append(f"line {node.lineno}: .{node.attr}")
    return found


def test_no_module_reaches_into_another_modules_privates() -> None:
    """Issue 17: modules call each other's public names, never ``Primitive._x`` or ``_name``."""
    src = Path(__file__).resolve().parents[1] / "src"
    reads = {
        str(path.relative_to(src)): found
        for path in src.rglob("*.py")
        if (found := _private_reads(path.read_text(encoding="utf-8")))
    }
    assert not reads, reads


def test_the_private_check_sees_a_reach() -> None:
    assert _private_reads("from .primitive import _copied\n") == ["import _copied"]
    assert _private_reads("def f(p):\n    return p._trusted()\n") == ["line 2: ._trusted"]
    assert _private_reads("class A:\n    def _g(self):\n        return self._g()\n") == []
