"""The documentation site's sources (docs/conf.py; the build itself runs in .ci/run): every page
is reachable from the index, every tutorial uses only the public API and checks what it shows,
and the API reference covers every public package with everything it exports."""

from __future__ import annotations

import ast
import importlib
import importlib.util
import re
from pathlib import Path

import pytest

DOCS = Path(__file__).parents[1] / "docs"
TUTORIALS = DOCS / "tutorials"
FENCE = re.compile(r"^```\{(?P<name>[\w-]+)\}(?P<arg>[^\n]*)\n(?P<body>.*?)^```", re.M | re.S)


def blocks(path: Path, name: str) -> list[str]:
    """The bodies of the ``{name}`` fenced directives of a MyST page."""
    return [m["body"] for m in FENCE.finditer(path.read_text()) if m["name"] == name]


def toctree_entries(path: Path) -> set[str]:
    """The documents a page's toctrees name (relative to docs/), options skipped."""
    out = set()
    for body in blocks(path, "toctree"):
        for line in body.splitlines():
            line = line.strip()
            if line and not line.startswith(":"):
                out.add(str((path.parent / line).relative_to(DOCS)))
    return out


def reachable() -> set[str]:
    """Every document reachable from docs/index.md through toctrees."""
    seen, todo = {"index"}, ["index"]
    while todo:
        page = DOCS / f"{todo.pop()}.md"
        for entry in toctree_entries(page) - seen:
            seen.add(entry)
            if (DOCS / f"{entry}.md").exists():
                todo.append(entry)
    return seen


def test_every_page_is_in_the_site() -> None:
    """A page under docs/ that no toctree names fails the -W build ('document isn't included
    in any toctree'); this says which one, and where to add it (docs/index.md)."""
    pages = {str(p.relative_to(DOCS).with_suffix("")) for suffix in ("*.md", "*.rst")
             for p in DOCS.rglob(suffix) if not {"_build", "jupyter_execute"} & set(p.parts)}
    assert pages - reachable() == set()


def test_the_index_names_every_capability_page() -> None:
    """One page per capability (issue 15, item 5), each in the index's toctrees."""
    capabilities = {"equilibria", "continuation", "dynamics", "macro", "sweeps", "results",
                    "studies", "units", "fitting", "explorer"}
    assert capabilities <= toctree_entries(DOCS / "index.md")
    assert all((DOCS / f"{page}.md").exists() for page in capabilities)


def tutorial_code(path: Path) -> str:
    """A tutorial's code cells as one Python source (IPython magics dropped)."""
    cells = blocks(path, "code-cell")
    return "\n".join(line for cell in cells for line in cell.splitlines()
                     if not line.lstrip().startswith("%"))


TUTORIAL_FILES = sorted(p for p in TUTORIALS.glob("*.md") if p.stem != "index")


def test_there_are_tutorials_and_the_index_lists_them() -> None:
    assert len(TUTORIAL_FILES) >= 4
    assert {f"tutorials/{p.stem}" for p in TUTORIAL_FILES} <= toctree_entries(TUTORIALS / "index.md")


@pytest.mark.parametrize("path", TUTORIAL_FILES, ids=lambda p: p.stem)
def test_tutorials_use_the_public_api_and_check_what_they_show(path: Path) -> None:
    """As tests/test_examples.py for examples/: notebooks use the package-level API only, and
    each asserts numbers that theory fixes, so a wrong result fails the site's build."""
    PUBLIC = public_packages()
    tree = ast.parse(tutorial_code(path))
    names = [n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)]
    names += [a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names]
    ours = [n for n in names if n and n.split(".")[0] == "softwet"]
    assert ours and set(ours) <= PUBLIC, ours
    assert any(isinstance(n, ast.Assert) for n in ast.walk(tree))
    assert path.read_text().startswith("---\njupytext:"), "a MyST notebook needs its header"


def load(name: str, path: Path):
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def public_packages() -> set[str]:
    """The public API's packages, as tests/test_examples.py enforces them for examples/."""
    return load("test_examples", Path(__file__).with_name("test_examples.py")).PUBLIC


def load_api_extension():
    pytest.importorskip("sphinx")
    return load("softwet_api", DOCS / "_ext" / "softwet_api.py")


def test_the_api_reference_covers_the_public_packages() -> None:
    """One page per public package (docs/architecture.md), each the softwet-api directive of
    that package."""
    PUBLIC = public_packages()
    # reST pages: the directive's autodoc output must be parsed as reST, not markdown
    documented = {m[1] for page in (DOCS / "api").glob("*.rst")
                  for m in re.finditer(r"^\.\. softwet-api:: (\S+)$", page.read_text(), re.M)}
    assert PUBLIC <= documented
    assert toctree_entries(DOCS / "api" / "index.md") == {
        f"api/{p.stem}" for p in (DOCS / "api").glob("*.rst")}


def test_the_api_directive_documents_every_exported_name() -> None:
    """softwet.io's lazy names (not in dir() before first use) are all documented, and each
    name gets the autodoc directive of its kind (light packages only: the meso and macro pages
    are checked by the site's build)."""
    api = load_api_extension()
    io = importlib.import_module("softwet.io")
    assert "read_netcdf" in io.__all__
    lines = api.api_lines("softwet.io")
    assert [line for line in lines if line.startswith(".. auto")] == [
        ".. automodule:: softwet.io"] + [f".. autofunction:: softwet.io.{n}" for n in io.__all__]
    kinds = {m[2]: m[1] for line in api.api_lines("softwet.physics") + api.api_lines("softwet")
             if (m := re.match(r"\.\. (?:auto|py:)(\w+):: (\S+)", line))}
    assert kinds["softwet.ParameterError"] == "exception"
    assert kinds["softwet.physics.SurfaceEnergies"] == "class"
    assert kinds["softwet.physics.GEOMETRIES"] == "data"
    assert kinds["softwet.physics.g"] == "function"
    # a constant with the #: comment of the module that defines it, not its type's docstring
    lines = api.api_lines("softwet.physics")
    at = lines.index(".. py:data:: softwet.physics.GEOMETRIES")
    assert lines[at + 1:at + 4] == [
        "   :type: dict", "", "   the geometries by name (``geometry=`` in both models)"]
    # a module without __all__: the functions defined in it, not the ones it imports
    assert api.public_names(importlib.import_module("softwet.compare")) == ["soft_limit_pair"]
