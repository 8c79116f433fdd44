"""The Python package's layers stay visible: no module imports a private name of another, and
no import cycle, lazy imports inside functions included (issue 20's rule, kept by this test)."""

import ast
from pathlib import Path

import offshore_crane

PACKAGE = Path(offshore_crane.__file__).parent
# Private modules meant to be shared: the compiled core and the validation helpers. Their names
# are public within the package; everything else private stays in its module.
SHARED_PRIVATE = {"offshore_crane._core", "offshore_crane._checks"}


def modules() -> dict[str, Path]:
    out = {}
    for path in PACKAGE.rglob("*.py"):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = path
    return out


def imports(name: str, path: Path, known: set[str]):
    """(target module, imported names, line) of every import in a module, at any depth."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom):
            base = package.split(".")[: len(package.split(".")) - (node.level - 1)] if node.level else []
            target = ".".join(base + ([node.module] if node.module else []))
            if target.split(".")[0] != "offshore_crane":
                continue
            names = [a.name for a in node.names]
            # `from . import portable` imports the module offshore_crane.portable, not the package.
            submodules = [f"{target}.{n}" for n in names if f"{target}.{n}" in known]
            if submodules and len(submodules) == len(names):
                for m in submodules:
                    yield m, [], node.lineno
            else:
                yield target, names, node.lineno
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] == "offshore_crane":
                    yield alias.name, [], node.lineno


def test_no_module_imports_a_private_name_of_another():
    found = modules()
    known = set(found) | SHARED_PRIVATE
    wrong = []
    for name, path in found.items():
        for target, names, line in imports(name, path, known):
            if target in SHARED_PRIVATE or target == name:
                continue
            # The package's own __init__ may load its private registration module.
            if name == "offshore_crane" and target == "offshore_crane._gym_registration":
                continue
            private = [n for n in names if n.startswith("_") and not n.startswith("__")]
            if private or target.rpartition(".")[2].startswith("_"):
                wrong.append(
                    f"{path.relative_to(PACKAGE.parent)}:{line} imports {private or target} from {target}"
                )
    assert not wrong, "\n".join(wrong)


def test_there_is_no_import_cycle():
    found = modules()
    known = set(found) | SHARED_PRIVATE
    graph = {
        name: {t for t, _, _ in imports(name, path, known) if t in found and t != name}
        for name, path in found.items()
    }
    cycles = []
    state: dict[str, int] = {}

    def visit(node: str, trail: list[str]) -> None:
        state[node] = 1
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                cycles.append(" -> ".join([*trail[trail.index(nxt) :], nxt]))
            elif nxt not in state:
                visit(nxt, [*trail, nxt])
        state[node] = 2

    for start in sorted(graph):
        if start not in state:
            visit(start, [start])
    assert not cycles, "\n".join(cycles)


def test_the_modules_old_paths_are_the_moved_modules():
    # Issue 20 moved the studies, the output writers and the figures into studies/, io/ and
    # viz/; the old paths stay importable, and are the same module objects (so a monkeypatch
    # or an isinstance through either path agrees).
    import importlib

    for old, new in {
        "reproduce": "studies.reproduce",
        "tuning": "studies.tuning",
        "robustness": "studies.robustness",
        "files": "io.files",
        "animation": "viz.animation",
        "plotting": "viz.plotting",
    }.items():
        assert importlib.import_module(f"offshore_crane.{old}") is importlib.import_module(
            f"offshore_crane.{new}"
        )
        assert getattr(offshore_crane, old) is importlib.import_module(f"offshore_crane.{new}")
