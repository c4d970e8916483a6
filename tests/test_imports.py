"""The package's imports flow one way (cli -> sweep -> atlas -> scene -> analysis -> integrators
-> systems): no module imports, directly or through others, a module that imports it, and every
import of a package module is at the top of its module, where the dependency is seen (the command
line's lazy imports excepted, ``LAZY``).

Read from the sources (``ast``), nothing is imported. A module's imports of package modules are
its edges, those inside functions too (a cycle deferred to call time is still a cycle);
importing ``a.b.c`` also runs the ``__init__`` of ``a`` and ``a.b``, so those are edges too,
except the importer's own packages, which are already being imported. Cycles are the strongly
connected components of that graph (Tarjan's algorithm).
"""
import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = "stickslip_core"


def _modules(root=ROOT):
    """{module name: (path relative to ``root``, is package)} of every module of the package."""
    out = {}
    for path in sorted((root / PACKAGE).rglob("*.py")):
        parts = list(path.relative_to(root).with_suffix("").parts)
        is_pkg = parts[-1] == "__init__"
        if is_pkg:
            parts = parts[:-1]
        out[".".join(parts)] = (path.relative_to(root), is_pkg)
    return out


def _targets(node, module, is_pkg, modules):
    """Package modules an import statement in ``module`` loads (none for other packages)."""
    if isinstance(node, ast.Import):
        names = [a.name for a in node.names]
    else:
        if node.level:
            base = module.split(".") if is_pkg else module.split(".")[:-1]
            base = base[:len(base) - (node.level - 1)]
            if node.module:
                base = base + node.module.split(".")
            prefix = ".".join(base)
        else:
            prefix = node.module
        names = [prefix] + [f"{prefix}.{a.name}" for a in node.names]
    return [n for n in names if n in modules and n.split(".")[0] == PACKAGE]


def _ancestors(name):
    parts = name.split(".")
    return [".".join(parts[:i]) for i in range(1, len(parts))]


def _imports(modules, root=ROOT):
    """({module: set of package modules its imports load}, [imports of package modules inside functions])."""
    graph, nested = {}, []
    for module, (path, is_pkg) in modules.items():
        tree = ast.parse((root / path).read_text(), str(path))
        edges = set()
        own = set(_ancestors(module)) | {module}

        def visit(node, in_function):
            for child in ast.iter_child_nodes(node):
                if isinstance(child, (ast.Import, ast.ImportFrom)):
                    hits = _targets(child, module, is_pkg, modules)
                    if in_function and hits:
                        nested.append(f"{path.as_posix()}:{child.lineno}: {ast.unparse(child)}")
                    for t in hits:
                        edges.update(a for a in [*_ancestors(t), t] if a not in own)
                visit(child, in_function or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)))
        visit(tree, False)
        graph[module] = edges
    return graph, nested


def _cycles(graph):
    """Strongly connected components of more than one module (Tarjan 1972), each sorted."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def strong(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                strong(w)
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
            if len(comp) > 1 or v in graph.get(v, ()):
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            strong(v)
    return sorted(out)


def _path_in(graph, comp):
    """One cycle through a component's first module, for the message: a -> b -> ... -> a."""
    start = comp[0]
    members = set(comp)
    prev, frontier = {start: None}, [start]
    while frontier:
        nxt = []
        for v in frontier:
            for w in sorted(graph[v] & members):
                if w == start:
                    path = [v]
                    while prev[path[-1]] is not None:
                        path.append(prev[path[-1]])
                    return " -> ".join([*reversed(path), start])
                if w not in prev:
                    prev[w] = v
                    nxt.append(w)
        frontier = nxt
    return " -> ".join(comp)


def test_the_package_has_no_import_cycle():
    graph, _ = _imports(_modules())
    cycles = _cycles(graph)
    assert not cycles, "import cycles:\n" + "\n".join(f"{', '.join(c)} (e.g. {_path_in(graph, c)})" for c in cycles)


# Where an import inside a function is the design: the command line answers ``--help`` and a usage
# error without loading numba, scipy and the kernels (0.1 s instead of 2 s), so each subcommand
# imports the library in its ``run``; ``import stickslip_core`` stays as light (``open_atlas``).
# The cycle test above still counts these imports as edges.
LAZY = (f"{PACKAGE}/cli/", f"{PACKAGE}/__init__.py")


def test_package_modules_are_imported_at_the_top_of_a_module():
    _, nested = _imports(_modules())
    nested = [line for line in nested if not line.startswith(LAZY)]
    assert not nested, "imports of package modules inside functions:\n" + "\n".join(nested)


def test_the_walker_sees_a_cycle_and_a_nested_import(tmp_path):
    """The checks themselves: a two-module cycle through a package ``__init__``, and an import
    inside a function, in a throwaway package."""
    pkg = tmp_path / PACKAGE
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sub" / "__init__.py").write_text("from .inner import x\n")
    (pkg / "sub" / "inner.py").write_text("from ..top import y\nx = 1\n")
    (pkg / "top.py").write_text("from .sub.inner import x\ny = 2\n\ndef f():\n    from . import sub\n")
    graph, nested = _imports(_modules(tmp_path), tmp_path)
    assert _cycles(graph) == [[f"{PACKAGE}.sub", f"{PACKAGE}.sub.inner", f"{PACKAGE}.top"]]
    assert nested == [f"{PACKAGE}/top.py:5: from . import sub"]


def test_every_module_says_what_it_is_for():
    """Each module of the package opens with a docstring whose first line says what it is for."""
    missing = []
    for module, (path, _) in _modules().items():
        doc = ast.get_docstring(ast.parse((ROOT / path).read_text()))
        if not doc or len(doc.splitlines()[0].split()) < 3:
            missing.append(path.as_posix())
    assert not missing, "modules without a docstring saying what they are for: " + ", ".join(missing)
