"""The ``softwet-api`` directive: the reference of one public package, generated from its
``__all__`` so that a new package-level name is documented without touching docs/.

``softwet.meso`` and ``softwet.macro`` serve their names lazily (softwet.lazy), so autodoc's own
member discovery (``dir(module)``) would not see them; the directive asks ``__all__`` and emits
one autodoc directive per name, under the package's own dotted name (the API users write).
"""

from __future__ import annotations

import importlib
import inspect
import re
import sys
from collections.abc import Sequence
from dataclasses import is_dataclass
from types import ModuleType

from docutils import nodes
from docutils.statemachine import StringList
from sphinx.application import Sphinx
from sphinx.errors import PycodeError
from sphinx.pycode import ModuleAnalyzer
from sphinx.util.docutils import SphinxDirective
from sphinx.util.nodes import nested_parse_with_titles

from softwet.parameters import specs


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


def _data_doc(package: str, name: str, obj: object) -> list[str]:
    """The ``#:`` comment of a package-level constant, read from the module that defines it
    (autodoc on ``softwet.meso.NEWTON`` would show the docstring of its type instead)."""
    for modname, mod in list(sys.modules.items()):
        if (modname == package or modname.startswith(package + ".")) and \
                vars(mod).get(name) is obj:
            try:
                docs = ModuleAnalyzer.for_module(modname).find_attr_docs().get(("", name))
            except PycodeError:
                continue
            if docs:
                return [line for line in docs if line]
    return []


def owner(obj: object, packages: Sequence[str]) -> str | None:
    """The page that indexes ``obj`` (one description per object, so no duplicate warnings):
    among the documented packages that export it, the one whose name is the longest prefix of
    its module (softwet.physics for SurfaceEnergies, not softwet), else the first of them
    (softwet.solvers.NewtonOptions: softwet.meso)."""
    exporters = [p for p in packages if any(
        getattr(importlib.import_module(p), n, None) is obj
        for n in public_names(importlib.import_module(p)))]
    module = getattr(obj, "__module__", "") or ""
    prefixed = [p for p in exporters if module == p or module.startswith(p + ".")]
    if prefixed:
        return max(prefixed, key=len)
    return exporters[0] if exporters else None


def api_lines(package: str, packages: Sequence[str] = ()) -> list[str]:
    """The reST of the reference of ``package``: its docstring, then each public name; a name
    that another page of ``packages`` owns is described here too, without an index entry."""
    module = importlib.import_module(package)
    lines = [f".. automodule:: {package}", "   :no-members:", ""]
    for name in public_names(module):
        obj = getattr(module, name)
        kind = _kind(obj)
        indexed = not packages or owner(obj, packages) in (package, None) or kind == "data"
        if kind == "data":
            lines += [f".. py:data:: {package}.{name}", f"   :type: {type(obj).__name__}", ""]
            lines += ["   " + line for line in _data_doc(package, name, obj)]
        else:
            lines.append(f".. auto{kind}:: {package}.{name}")
            if kind in ("class", "exception"):
                lines += ["   :members:", "   :undoc-members:"]
        if not indexed:
            lines.append("   :no-index:")
        lines.append("")
    return lines


def _plain(text: str) -> str:
    """Help text as reST that shows it as written: markup characters and a word-final ``_``
    (a reference in reST) escaped."""
    return re.sub(r"_(?=\W|$)", r"\\_", re.sub(r"([\\*|`])", r"\\\1", text))


def parameter_doc(app: Sphinx, what: str, name: str, obj: object, options: object,
                  lines: list[str]) -> None:
    """A parameter dataclass's fields are declared with ``param(...)``, whose Spec holds their
    help and range (the text of ``--help``): the class's reference lists them as its
    parameters."""
    if what != "class" or not (inspect.isclass(obj) and is_dataclass(obj)):
        return
    fields = specs(obj)
    if fields:
        lines.append("")
        lines += [f":param {name}: {_plain(spec.help)}; {_plain(spec.allowed(name))}."
                  for name, spec in fields.items()]
        lines.append("")


class SoftwetApi(SphinxDirective):
    """``.. softwet-api:: softwet.meso``: the reference of that package."""

    required_arguments = 1

    def run(self) -> list[nodes.Node]:
        packages = self.config.softwet_api_packages
        content = StringList(api_lines(self.arguments[0], packages), source=self.get_location())
        node = nodes.section()
        node.document = self.state.document
        nested_parse_with_titles(self.state, content, node)
        return node.children


def setup(app: Sphinx) -> dict[str, bool]:
    app.add_config_value("softwet_api_packages", (), "env")
    app.add_directive("softwet-api", SoftwetApi)
    app.connect("autodoc-process-docstring", parameter_doc)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
