"""The package's architecture as properties of its sources (issue 18, items 1, 7, 9): no import circles, the
engine never imports a catalogue by name, no import-time copy of a registry, a root that shows the groups."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "fxtsym"


def _modules() -> dict:
    out = {}
    for f in PKG.rglob("*.py"):
        parts = list(f.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = f
    return out


def import_graph() -> dict:
    """``module -> modules of fxtsym it imports`` (module-level and function-level imports alike; the root
    package ``fxtsym`` is the public facade and not counted as a target)."""
    mods = _modules()

    def resolve(name):
        while name and name not in mods:
            name = name.rsplit(".", 1)[0] if "." in name else ""
        return name

    edges = {m: set() for m in mods}
    for m, f in mods.items():
        is_pkg = f.name == "__init__.py"
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.Import):
                edges[m] |= {resolve(a.name) for a in node.names if a.name.startswith("fxtsym.")}
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = m.split(".") if is_pkg else m.split(".")[:-1]
                    base = base[:len(base) - node.level + 1]
                    name = ".".join(base + ([node.module] if node.module else []))
                else:
                    name = node.module or ""
                if name == "fxtsym" or name.startswith("fxtsym."):
                    edges[m] |= {resolve(f"{name}.{a.name}") if f"{name}.{a.name}" in mods else resolve(name)
                                 for a in node.names}
    for m in edges:
        edges[m] -= {m, "", "fxtsym"}
    return edges


def cycles(edges: dict) -> list:
    """The strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(edges[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return out


def test_no_import_circles_in_the_engine():
    assert cycles(import_graph()) == []


def test_the_cycle_finder_finds_a_planted_circle():
    g = import_graph()
    g["fxtsym.config"] = g["fxtsym.config"] | {"fxtsym.laws.controllers"}  # controllers imports config
    assert any("fxtsym.config" in c and "fxtsym.laws.controllers" in c for c in cycles(g))


def test_the_engine_never_imports_a_plugin_by_name():
    """The paper is a plugin like a user's: no module of fxtsym imports ``fxtsym_fxttviblf``."""
    bad = []
    for m, f in _modules().items():
        for node in ast.walk(ast.parse(f.read_text())):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                     else [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            bad += [f"{m}: {n}" for n in names if n.split(".")[0].startswith("fxtsym_")]
            if isinstance(node, ast.Constant) and isinstance(node.value, str) and node.value.startswith("fxtsym_fxttviblf"):
                bad.append(f"{m}: string {node.value!r}")
    assert bad == []


def test_no_module_keeps_an_import_time_copy_of_the_law_registry():
    """A module-level ``X = names()`` / ``tuple(REGISTRY)`` would freeze the registry before plugins load."""
    bad = []
    for m, f in _modules().items():
        for node in ast.parse(f.read_text()).body:
            if isinstance(node, (ast.Assign, ast.AnnAssign)) and node.value is not None:
                src = ast.unparse(node.value)
                if any(k in src for k in ("names()", "specs()", "tuple(REGISTRY)", "list(REGISTRY)")):
                    bad.append(f"{m}: {src}")
    assert bad == []


@pytest.mark.parametrize("group", ["models", "laws", "sim", "reproduction", "config", "blf", "bounds", "certify",
                                   "claims", "verify", "tuning", "codegen", "campaign"])
def test_each_group_is_a_subpackage(group):
    assert (PKG / group / "__init__.py").is_file()


def test_the_package_root_holds_only_the_facade_and_the_infrastructure():
    root = sorted(p.name for p in PKG.glob("*.py"))
    assert root == ["__init__.py", "_io.py", "_lazy.py", "_preflight.py", "cli.py", "plugins.py"]
