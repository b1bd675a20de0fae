"""The live explorer (``softwet explore``): mesoscopic equilibria under sliders, in a browser.

``Engine`` and ``Controls`` (softwet.explore.engine) compute without any web code; ``app``
builds the Panel page (in a notebook: ``pn.extension(); softwet.explore.app()``) and ``serve``
serves it on 127.0.0.1 (docs/explorer.md). Panel loads on first use of ``app`` or ``serve``.
"""

from softwet.lazy import lazy_exports

_EXPORTS = {"Engine": "engine", "Controls": "engine", "View": "engine", "app": "page",
            "serve": "page"}
__all__ = list(_EXPORTS)
__getattr__ = lazy_exports(__name__, _EXPORTS)
