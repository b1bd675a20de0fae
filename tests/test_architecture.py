"""The layers of docs/architecture.md hold: imports go down the layers only, the two models never
import each other, module-level imports have no cycles, and the light entry points (``import
softwet``, ``softwet --help``) do not load NGSolve or the solvers."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

from softwet import vocabulary

SRC = Path(__file__).parents[1] / "src" / "softwet"
DOCS = Path(__file__).parents[1] / "docs"
#: bottom to top; a module may import its own package and the layers below (docs/architecture.md)
LAYERS = (("errors", "lazy", "signals"), ("parameters", "vocabulary"), ("solvers", "units"),
          ("physics",), ("io", "analysis"), ("meso", "macro"), ("compare",),
          ("sweep", "plots", "explore"), ("reproduce", "fit"), ("cli",))


def _unit(module: str) -> str:
    """The layer unit of a module: its subpackage, or the top-level module itself."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "softwet"


def _layer(unit: str) -> int:
    for i, units in enumerate(LAYERS):
        if unit in units:
            return i
    raise AssertionError(f"softwet.{unit} is in no layer of LAYERS (docs/architecture.md)")


def _modules() -> dict[str, Path]:
    out = {}
    for path in SRC.rglob("*.py"):
        rel = path.relative_to(SRC.parent).with_suffix("")
        name = ".".join(rel.parts)
        out[name.removesuffix(".__init__")] = path
    return out


def _imports(path: Path, top_level_only: bool) -> set[str]:
    tree = ast.parse(path.read_text())
    nodes = tree.body if top_level_only else list(ast.walk(tree))
    found = set()
    for node in nodes:
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.add(node.module)
            found |= {f"{node.module}.{a.name}" for a in node.names}
        elif isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
    return {n for n in found if n.split(".")[0] == "softwet"}


def test_imports_go_down_the_layers() -> None:
    modules = _modules()
    bad = []
    for name, path in modules.items():
        if name == "softwet":
            continue
        unit = _unit(name)
        for target in _imports(path, top_level_only=False):
            while target not in modules and "." in target:  # 'pkg.mod.Name' -> 'pkg.mod'
                target = target.rsplit(".", 1)[0]
            t_unit = _unit(target)
            if target == "softwet" or t_unit == unit:
                continue
            if _layer(t_unit) >= _layer(unit):
                bad.append(f"{name} imports {target}")
    assert not bad, bad


def test_no_import_cycles() -> None:
    modules = _modules()
    graph = {}
    for name, path in modules.items():
        deps = set()
        for target in _imports(path, top_level_only=True):
            while target not in modules and "." in target:
                target = target.rsplit(".", 1)[0]
            if target != name and target in modules:
                deps.add(target)
        graph[name] = deps
    state: dict[str, int] = {}

    def visit(n: str, stack: list[str]) -> None:
        state[n] = 1
        for d in graph[n]:
            if d == "softwet" or d.startswith(n + "."):  # a package importing its submodule
                continue
            if state.get(d) == 1:
                raise AssertionError("import cycle: " + " -> ".join([*stack, n, d]))
            if not state.get(d):
                visit(d, [*stack, n])
        state[n] = 2

    for n in graph:
        if not state.get(n):
            visit(n, [])


@pytest.mark.parametrize("code", [
    "import softwet",
    "import softwet.meso, softwet.macro",
    "from softwet.cli import main; main(['--help'])",
    "from softwet.cli import main; main(['macro', 'equilibrium', '--help'])",
])
def test_light_entry_points_do_not_load_the_solvers(code: str) -> None:
    probe = (f"import sys\ntry:\n    {code}\nexcept SystemExit:\n    pass\n"
             "heavy = [m for m in ('ngsolve', 'sympy', 'scipy', 'xarray', 'sksundae', 'distributed',"
             " 'pint') if m in sys.modules]\nprint('HEAVY:' + ','.join(heavy))")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    assert "HEAVY:\n" in out.stdout + "\n" and out.stdout.rstrip().endswith("HEAVY:"), out.stdout


def test_the_vocabulary_table_in_the_docs_is_current() -> None:
    """docs/architecture.md lists the shared results as vocabulary.markdown_table() makes it."""
    assert vocabulary.markdown_table() in (DOCS / "architecture.md").read_text()
