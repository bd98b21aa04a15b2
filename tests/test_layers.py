"""The package's layers: no import cycles (lazy imports included), and no layer reaches up.

Every ``import`` statement of every module is read from its syntax tree, wherever it is
written (a function-level import is a dependency too), so a cycle cannot hide behind a
late import.  Imports under ``if TYPE_CHECKING:`` are left out: they name types for
hints and are never executed (the form hooks' hints name the compiler's pass objects).
"""
from __future__ import annotations

import ast
from pathlib import Path

import networkx as nx

ROOT = Path(__file__).resolve().parent.parent / "scarab"

#: lowest first, as docs/design.md ("Layout") has them; a module may import its own layer
#: and the layers before it
LAYERS = [
    {"errors", "limits", "files"},
    {"dsl"},
    {"forms", "robots", "lib"},
    {"runtime"},
    {"compiler", "khepera", "dashboard"},
    {"sim"},
    {"scenario"},
    {"sweep"},
    {"cli", "__init__", "__main__"},
]


def _module(path: Path) -> str:
    parts = list(path.relative_to(ROOT.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _imports(path: Path) -> set[str]:
    """Modules of ``scarab`` that ``path`` imports, resolved to module names."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    me = _module(path)
    package = me if path.name == "__init__.py" else me.rpartition(".")[0]
    out: set[str] = set()
    hints = {id(n) for block in ast.walk(tree) if isinstance(block, ast.If) and _type_checking(block.test)
             for stmt in block.body for n in ast.walk(stmt)}
    for node in ast.walk(tree):
        if id(node) in hints:
            continue
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.split(".")[0] == "scarab"}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] != "scarab":
                continue
            out.add(target)
            for a in node.names:  # `from . import protocol` imports a module
                candidate = f"{target}.{a.name}"
                if _exists(candidate):
                    out.add(candidate)
    # every import of scarab.x runs scarab/__init__ first: that is not a dependency on it
    return {m for m in out if _exists(m) and m not in (me, "scarab")}


def _type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _exists(module: str) -> bool:
    rel = Path(*module.split(".")[1:])
    return (ROOT / rel).with_suffix(".py").exists() or (ROOT / rel / "__init__.py").exists()


def _graph() -> nx.DiGraph:
    g = nx.DiGraph()
    for path in sorted(ROOT.rglob("*.py")):
        me = _module(path)
        g.add_node(me)
        for target in _imports(path):
            g.add_edge(me, target)
    return g


def _layer(module: str) -> int:
    top = module.split(".")[1] if "." in module else "__init__"
    for i, names in enumerate(LAYERS):
        if top in names:
            return i
    raise AssertionError(f"module {module} is in no layer: add its package to LAYERS")


def test_there_are_no_import_cycles_lazy_imports_included():
    g = _graph()
    # a package's __init__ re-exporting its own modules is not a cycle of meaning
    g.remove_edges_from([(a, b) for a, b in list(g.edges) if b.startswith(a + ".")])
    cycles = sorted(c[c.index(min(c)):] + c[:c.index(min(c))] for c in nx.simple_cycles(g))
    # expect: none; each cycle printed as the modules it goes through
    assert cycles == [], "\n".join(" -> ".join(c + c[:1]) for c in cycles)


def test_no_layer_imports_a_higher_one():
    g = _graph()
    bad = sorted(f"{a} imports {b}" for a, b in g.edges
                 if _layer(a) < _layer(b) and not b.startswith(a + "."))
    assert bad == []


def test_the_checker_sees_lazy_imports(tmp_path):
    # expect: an import inside a function is found like one at the top
    src = ROOT / "cli" / "main.py"
    assert "scarab.compiler" in _imports(src)


def test_the_readme_layout_names_every_part_of_the_package():
    import re

    readme = (ROOT.parent / "README.md").read_text(encoding="utf-8")
    layout = readme[readme.index("## Layout"):]
    layout = layout.split("\n## ")[0]
    named = {m.rstrip("/") for m in re.findall(r"`([a-z_]+(?:\.py|/))`", layout)}
    parts = {p.name.removesuffix(".py") if p.suffix == ".py" else p.name for p in ROOT.iterdir()
             if (p.suffix == ".py" or (p.is_dir() and (p / "__init__.py").exists()))
             and p.name not in ("__init__.py", "__main__.py")}
    named = {n.removesuffix(".py") for n in named}
    # expect: each module and package of scarab/ is in the README's layout paragraph
    assert sorted(parts - named) == []
