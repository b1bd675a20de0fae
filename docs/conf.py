"""Sphinx configuration of softwet's documentation site (docs/index.md; build command in README.md).

Sphinx with myst-nb: the existing markdown pages in docs/ are the site's pages as they are
(myst-parser), the tutorials in docs/tutorials/ are MyST-markdown notebooks that myst-nb executes
at every build, and the API reference is autodoc on the package-level names (``__all__``) of the
public packages (docs/_ext/softwet_api.py).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE / "_ext"))

project = "softwet"
author = "the softwet authors"
copyright = "the softwet authors, MIT licence"
try:
    from softwet import __version__ as release
except ImportError:  # the site documents the installed package; say so instead of a traceback
    raise SystemExit("docs/conf.py: install softwet first: pip install -e '.[docs]'") from None
version = release

extensions = [
    "myst_nb",               # markdown pages (myst-parser) and executed MyST notebooks
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "softwet_api",
]

source_suffix = {".rst": "restructuredtext", ".md": "myst-nb"}
root_doc = "index"
exclude_patterns = ["_build", "jupyter_execute", "**/.ipynb_checkpoints", "_ext", "README.md"]

# -- markdown --------------------------------------------------------------------------------
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
# the existing pages link to each other's sections (results.md#time): anchors for ## and ###
myst_heading_anchors = 3

# -- notebooks -------------------------------------------------------------------------------
# Every tutorial is executed at every build ("force"); SOFTWET_DOCS_EXECUTE=cache keeps the
# outputs of unchanged notebooks between local rebuilds (jupyter-cache in _build/.jupyter_cache).
nb_execution_mode = os.environ.get("SOFTWET_DOCS_EXECUTE", "force")
nb_execution_timeout = 600          # per cell; the tutorials take well under a minute each
nb_execution_raise_on_error = True  # a failing tutorial fails the build
nb_execution_in_temp = True         # whatever a tutorial writes stays out of the source tree
nb_execution_show_tb = True
nb_merge_streams = True

# -- API reference ---------------------------------------------------------------------------
#: the public API (docs/architecture.md), one page each in docs/api/; an object exported by
#: several of them is indexed on one page only (softwet_api.owner)
softwet_api_packages = ("softwet", "softwet.meso", "softwet.macro", "softwet.physics",
                        "softwet.plots", "softwet.compare", "softwet.analysis", "softwet.io",
                        "softwet.sweep", "softwet.units", "softwet.fit", "softwet.explore")
autodoc_member_order = "bysource"
autodoc_typehints = "signature"
autodoc_preserve_defaults = True
autodoc_default_options = {"show-inheritance": False}

# -- HTML ------------------------------------------------------------------------------------
html_theme = "furo"
html_title = f"softwet {release}"
html_static_path: list[str] = []
