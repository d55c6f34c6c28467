"""The house's shape: plugins import only ``pdmission``, no module reaches into a layer above its own,
and no import circle exists anywhere in the core."""

import ast
import re
from pathlib import Path

import pytest

import pdmission

ROOT = Path(__file__).resolve().parent.parent
CORE = ROOT / "pdmission"

LAYERS = [
    "records",
    "seeds",
    "errors",
    "storage",
    "kinematics",
    "model",
    "energy",
    "roles",
    "hookspecs",
    "plugins",
    "planner",
    "studies",
    "output",
    "api",
    "cli",
]
"""Bottom to top: a module may import its own layer and those below it. The solver roles (the contract a
solver plugin fulfils) sit below the plugin manager, which sits below the planner that uses it."""


def _module(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path) -> list[tuple[str, int]]:
    """Every pdmission module ``path`` imports (module level or inside a function), with its line."""
    here = _module(path)
    package = here if path.name == "__init__.py" else here.rpartition(".")[0]
    found = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.startswith("pdmission"):
                submodules = [
                    f"{target}.{a.name}"
                    for a in node.names
                    if (CORE.parent / f"{target}.{a.name}".replace(".", "/"))
                    .with_suffix(".py")
                    .exists()
                ]
                found += [(m, node.lineno) for m in submodules or [target]]
        elif isinstance(node, ast.Import):
            found += [
                (a.name, node.lineno)
                for a in node.names
                if a.name.startswith("pdmission")
            ]
    modules = {_module(p) for p in CORE.rglob("*.py")}
    return [(t, line) for t, line in found if t in modules]


def _layer(module: str) -> int:
    inner = module.removeprefix("pdmission.")
    matches = [
        layer for layer in LAYERS if inner == layer or inner.startswith(layer + ".")
    ]
    return LAYERS.index(max(matches, key=len))


PLUGIN_FILES = sorted((ROOT / "plugins").rglob("*.py"))


@pytest.mark.parametrize("path", PLUGIN_FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_plugins_import_only_the_public_surface(path):
    for node in ast.walk(ast.parse(path.read_text())):
        names = []
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names = [node.module]
        elif isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        for name in names:
            assert not name.startswith("pdmission."), (
                f"{path.name}:{node.lineno} imports {name}"
            )
            if name == "pdmission" and isinstance(node, ast.ImportFrom):
                missing = [
                    a.name for a in node.names if a.name not in pdmission.__all__
                ]
                assert not missing, (
                    f"{path.name}:{node.lineno}: {missing} not in pdmission.__all__"
                )


def test_every_public_name_exists():
    assert all(hasattr(pdmission, name) for name in pdmission.__all__)


CORE_FILES = [
    p
    for p in sorted(CORE.rglob("*.py"))
    if p.name not in ("__init__.py", "__main__.py") or p.parent != CORE
]


@pytest.mark.parametrize("path", CORE_FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_no_module_reaches_into_a_layer_above_its_own(path):
    mine = _layer(_module(path))
    for target, line in _imports(path):
        assert _layer(target) <= mine, (
            f"{path.relative_to(ROOT)}:{line} imports {target} from a higher layer"
        )


def test_no_import_circle():
    graph = {
        _module(p): {t for t, _ in _imports(p)}
        for p in CORE.rglob("*.py")
        if p.name != "__init__.py"
    }
    graph = {m: {t for t in deps if t in graph and t != m} for m, deps in graph.items()}
    state: dict[str, int] = {}

    def visit(module: str, trail: list[str]) -> None:
        state[module] = 1
        for dep in sorted(graph[module]):
            if state.get(dep) == 1:
                raise AssertionError(
                    "import circle: " + " → ".join([*trail[trail.index(dep) :], dep])
                )
            if dep not in state:
                visit(dep, [*trail, dep])
        state[module] = 2

    for module in sorted(graph):
        if module not in state:
            visit(module, [module])


def test_no_module_shadows_the_standard_library():
    import sys

    clashes = [p for p in CORE.rglob("*.py") if p.stem in sys.stdlib_module_names]
    assert not clashes, clashes


def _required(requirements: Path) -> set[str]:
    """The distributions a requirements file names, with those of the files it includes (``-r``)."""
    names: set[str] = set()
    for line in requirements.read_text().splitlines():
        line = line.split("#")[0].strip()
        if line.startswith("-r "):
            names |= _required(requirements.parent / line[3:].strip())
        elif line and not line.startswith("-"):
            names.add(re.split(r"[<>=!~\[; ]", line)[0].lower())
    return names


def test_a_required_test_dependency_is_imported_never_skipped():
    """A test of a required dependency fails where it is missing: ``pytest.importorskip`` would pass it silently."""
    from importlib.metadata import PackageNotFoundError, files

    provided: dict[str, str] = {}
    for distribution in _required(ROOT / "requirements-test.txt"):
        try:
            paths = files(distribution) or []
        except PackageNotFoundError:
            continue
        for path in paths:
            parts = path.parts  # a top-level package: 'name/__init__.py', or under a bundled site-packages
            if parts[-1] == "__init__.py" and (len(parts) == 2 or parts[-3:-2] == ("site-packages",)):
                provided.setdefault(parts[-2], distribution)
    skipped = [
        (test.name, node.args[0].value, provided[node.args[0].value])
        for test in sorted((ROOT / "tests").glob("*.py"))
        for node in ast.walk(ast.parse(test.read_text()))
        if isinstance(node, ast.Call)
        and getattr(node.func, "attr", "") == "importorskip"
        and node.args
        and isinstance(node.args[0], ast.Constant)
        and node.args[0].value in provided
    ]
    assert not skipped, skipped
