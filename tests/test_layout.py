"""The package structure: nothing climbs back up to the CLI, the library neither prints nor exits, no import circle."""
from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CLI = ("host/commands/", "host/cli.py")


def _modules():
    """(dotted name, path, tree) of every module of host/ and sim_device/."""
    for path in sorted([*ROOT.glob("host/**/*.py"), *ROOT.glob("sim_device/**/*.py")]):
        rel = path.relative_to(ROOT).as_posix()
        name = rel[:-3].replace("/", ".").removesuffix(".__init__")
        yield name, rel, ast.parse(path.read_text(), rel)


def _imports(tree, module: str):
    """Every module a file imports, at module level or inside a function."""
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: from .x import y
                base = module.rsplit(".", node.level)[0]
                yield f"{base}.{node.module}" if node.module else base
            else:
                yield node.module


def test_nothing_below_the_commands_imports_them_or_argparse():
    offenders = [f"{rel} imports {name}" for module, rel, tree in _modules() if not rel.startswith(CLI)
                 for name in _imports(tree, module)
                 if name == "argparse" or name == "host.commands" or name.startswith(("host.commands.", "host.cli"))]
    assert offenders == []


def test_the_library_neither_prints_nor_exits():
    offenders = []
    for _module, rel, tree in _modules():
        if rel.startswith(CLI):
            continue
        for node in ast.walk(tree):
            if isinstance(node, ast.Call):
                f = node.func
                name = f.id if isinstance(f, ast.Name) else (f"{getattr(f.value, 'id', '')}.{f.attr}"
                                                              if isinstance(f, ast.Attribute) else "")
                if name in ("print", "exit", "quit", "sys.exit"):
                    offenders.append(f"{rel}:{node.lineno} calls {name}")
    assert offenders == []


def test_no_import_circle():
    """Between the project's modules, counting imports inside functions too."""
    modules = {module: (rel, tree) for module, rel, tree in _modules()}
    graph = {}
    for module, (_rel, tree) in modules.items():
        targets = set()
        for name in _imports(tree, module):
            # `from host.x import y` may name a module host.x.y or a value of host.x.
            while name and name not in modules:
                name = name.rpartition(".")[0]
            if name and name != module and not module.startswith(name + "."):
                targets.add(name)
        graph[module] = targets
    # A package's __init__ that re-exports its own modules is not a circle with them.
    for module in graph:
        graph[module] = {t for t in graph[module] if not (t.startswith(module + ".") and
                                                          modules[module][0].endswith("__init__.py"))}
    circles, state = [], {}

    def visit(node, stack):
        state[node] = "open"
        stack.append(node)
        for nxt in sorted(graph[node]):
            if state.get(nxt) == "open":
                circles.append(" -> ".join(stack[stack.index(nxt):] + [nxt]))
            elif nxt not in state:
                visit(nxt, stack)
        stack.pop()
        state[node] = "done"

    for module in sorted(graph):
        if module not in state:
            visit(module, [])
    assert circles == []
