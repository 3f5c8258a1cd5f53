"""The import structure of the contact mechanics and the step's layer (docs/architecture.md,
"Import structure of the mechanics"): no import circle among the modules of
``wheelrail_mj/mechanics``, ``wheelrail_mj/kernels`` and ``wheelrail_mj/layer`` (imports inside
functions count: they are the ones that made the circle), and none of them takes another
module's ``_private`` name (``from m import _x`` or ``m._x`` of an imported module ``m``).

A structural rule, read from the source with ``ast``: it fails on the first import that breaks
it, naming the files.
"""

from __future__ import annotations

import ast
from pathlib import Path

PKG = Path(__file__).resolve().parents[1] / "wheelrail_mj"
SCOPE = ("mechanics", "kernels", "layer")


def _module_name(path: Path) -> str:
    rel = path.relative_to(PKG.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    out = {}
    for sub in SCOPE:
        for p in sorted((PKG / sub).glob("*.py")):
            out[_module_name(p)] = p
    return out


def _imports(path: Path, package: str) -> tuple[set[str], list[str]]:
    """(modules of wheelrail_mj this file imports, its uses of other modules' private names)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    deps: set[str] = set()
    private: list[str] = []
    aliases: dict[str, str] = {}  # local name -> wheelrail_mj module
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("wheelrail_mj"):
                    deps.add(a.name)
                    aliases[(a.asname or a.name).split(".")[0]] = a.name
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:  # relative import
                up = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(up + ([base] if base else []))
            if not base.startswith("wheelrail_mj"):
                continue
            for a in node.names:
                full = f"{base}.{a.name}"
                if (PKG.parent / (full.replace(".", "/") + ".py")).exists():
                    deps.add(full)  # a submodule
                    aliases[a.asname or a.name] = full
                else:
                    deps.add(base)
                    if a.name.startswith("_") and not a.name.startswith("__"):
                        private.append(f"from {base} import {a.name}")
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                and node.value.id in aliases and node.attr.startswith("_")
                and not node.attr.startswith("__")):
            private.append(f"{aliases[node.value.id]}.{node.attr}")
    return deps, private


def _graph() -> tuple[dict[str, set[str]], dict[str, list[str]]]:
    mods = _modules()
    graph, private = {}, {}
    for name, path in mods.items():
        package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
        deps, priv = _imports(path, package)
        # a package's __init__ is not an edge: importing a submodule is what a file depends on
        graph[name] = {d for d in deps if d in mods and d != name
                       and not mods[d].name == "__init__.py"}
        if priv:
            private[name] = priv
    return graph, private


def test_no_import_circle() -> None:
    graph, _ = _graph()
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(u: str) -> None:
        state[u] = 1
        stack.append(u)
        for v in sorted(graph[u]):
            if state.get(v) == 1:
                circle = stack[stack.index(v):] + [v]
                raise AssertionError("import circle: " + " -> ".join(circle))
            if v not in state:
                visit(v)
        stack.pop()
        state[u] = 2

    for u in sorted(graph):
        if u not in state:
            visit(u)
    # the rule is checked on the real graph: the mechanics' twins are imported by the readable
    # modules, and the twins by the fused entry points (else this test checks nothing)
    assert "wheelrail_mj.kernels.mechanics_twins" in graph["wheelrail_mj.mechanics.hertz"]
    assert "wheelrail_mj.kernels.mechanics_twins" in graph["wheelrail_mj.kernels.mechanics"]


def test_no_private_names_of_other_modules() -> None:
    _, private = _graph()
    assert not private, "private names taken from other modules: " + "; ".join(
        f"{m}: {', '.join(v)}" for m, v in sorted(private.items()))
