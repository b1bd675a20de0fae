"""The ``softwet-api`` directive: the reference of one public package, generated from its
``__all__`` so that a new package-level name is documented without touching docs/.

``softwet.meso`` and ``softwet.macro`` serve their names lazily (softwet.lazy), so autodoc's own
member discovery (``dir(module)``) would not see them; the directive asks ``__all__`` and emits
one autodoc directive per name, under the package's own dotted name (the API users write).
"""

from __future__ import annotations

import importlib
import inspect
from types import ModuleType

from docutils import nodes
from docutils.statemachine import StringList
from sphinx.application import Sphinx
from sphinx.util.docutils import SphinxDirective
from sphinx.util.nodes import nested_parse_with_titles


def _kind(obj: object) -> str:
    """The autodoc directive that documents ``obj``."""
    if inspect.isclass(obj):
        return "exception" if issubclass(obj, BaseException) else "class"
    if inspect.isroutine(obj):
        return "function"
    return "data"


def public_names(module: ModuleType) -> list[str]:
    """``__all__``, or (a module without it, e.g. softwet.compare) the public functions and
    classes defined in the module itself."""
    if hasattr(module, "__all__"):
        return list(module.__all__)
    return [name for name, obj in vars(module).items()
            if not name.startswith("_") and (inspect.isclass(obj) or inspect.isroutine(obj))
            and getattr(obj, "__module__", None) == module.__name__]


def api_lines(package: str) -> list[str]:
    """The reST of the reference of ``package``: its docstring, then each public name."""
    module = importlib.import_module(package)
    lines = [f".. automodule:: {package}", "   :no-members:", ""]
    for name in public_names(module):
        kind = _kind(getattr(module, name))
        lines.append(f".. auto{kind}:: {package}.{name}")
        if kind in ("class", "exception"):
            lines += ["   :members:", "   :undoc-members:"]
        if kind == "data":
            lines.append("   :no-value:")
        lines.append("")
    return lines


class SoftwetApi(SphinxDirective):
    """``.. softwet-api:: softwet.meso``: the reference of that package."""

    required_arguments = 1

    def run(self) -> list[nodes.Node]:
        content = StringList(api_lines(self.arguments[0]), source=self.get_location())
        node = nodes.section()
        node.document = self.state.document
        nested_parse_with_titles(self.state, content, node)
        return node.children


def setup(app: Sphinx) -> dict[str, bool]:
    app.add_directive("softwet-api", SoftwetApi)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
