"""The cloud folder's import rule: robot/ and service/ never import each other; shared/ imports neither (docs/cloud.md)."""
import ast
from pathlib import Path

import pytest

CLOUD = Path(__file__).resolve().parents[1] / "host" / "cloud"
# What each folder must not import, at module level or inside a function.
FORBIDDEN = {
    "robot": ("host.cloud.service",),
    "service": ("host.cloud.robot",),
    "shared": ("host.cloud.robot", "host.cloud.service", "host.cloud.study"),
}


def _module_of(path: Path) -> str:
    parts = path.relative_to(CLOUD.parents[1]).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imported(source: str, module: str, is_package: bool = False) -> list[tuple[int, str]]:
    """(line, dotted name) of everything the source imports, anywhere in it: import, from-import
    (relative ones resolved against `module`; `from a import b` counts as a and a.b) and
    importlib.import_module / __import__ of a literal or f-string prefix."""
    package = module if is_package else module.rpartition(".")[0]
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")
                anchor = anchor[:len(anchor) - (node.level - 1)]
                base = ".".join(anchor + ([base] if base else []))
            found.append((node.lineno, base))
            found += [(node.lineno, f"{base}.{alias.name}") for alias in node.names if alias.name != "*"]
        elif isinstance(node, ast.Call) and node.args:
            func = node.func
            name = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", None)
            if name not in ("import_module", "__import__"):
                continue
            arg = node.args[0]
            if isinstance(arg, ast.JoinedStr) and arg.values and isinstance(arg.values[0], ast.Constant):
                arg = arg.values[0]
            if isinstance(arg, ast.Constant) and isinstance(arg.value, str):
                found.append((node.lineno, arg.value.rstrip(".")))
    return found


def violations(folder: str) -> list[str]:
    out = []
    for path in sorted((CLOUD / folder).rglob("*.py")):
        module = _module_of(path)
        for line, name in imported(path.read_text(encoding="utf-8"), module, path.name == "__init__.py"):
            for banned in FORBIDDEN[folder]:
                if name == banned or name.startswith(banned + "."):
                    out.append(f"{path.relative_to(CLOUD.parents[1])}:{line} imports {name}")
    return out


@pytest.mark.parametrize("folder", sorted(FORBIDDEN))
def test_the_folder_keeps_to_its_side(folder):
    assert list((CLOUD / folder).rglob("*.py")), f"host/cloud/{folder} has no modules"
    assert violations(folder) == []


@pytest.mark.parametrize("source", [
    "import host.cloud.service.app",
    "from host.cloud.service.gains_math import validated",
    "from host.cloud import service",
    "from ..service import store",
    "def f():\n    from host.cloud.service import gains_math\n",
    "import importlib\nimportlib.import_module(f'host.cloud.service.routes.{name}')",
])
def test_every_kind_of_import_is_seen(source):
    names = [name for _, name in imported(source, "host.cloud.robot.client")]
    assert any(n == "host.cloud.service" or n.startswith("host.cloud.service.") for n in names), names


def test_imports_of_the_own_side_and_of_shared_are_allowed():
    source = "from host.cloud.shared.wire import decode_roadmap\nfrom . import transport\nfrom .planner import RoadmapPlanner"
    names = [name for _, name in imported(source, "host.cloud.robot.client")]
    assert names == ["host.cloud.shared.wire", "host.cloud.shared.wire.decode_roadmap", "host.cloud.robot",
                     "host.cloud.robot.transport", "host.cloud.robot.planner", "host.cloud.robot.planner.RoadmapPlanner"]
