"""Files that a kill cannot corrupt, and JSON that every reader accepts.

``atomic_write`` is the one way softwet writes a file: the data go to a fresh temporary file in
the same directory, which is flushed to disk and then renamed over the target (os.replace is
atomic on POSIX), so a reader or a kill sees the old file or the new one, never half of one.
``jsonable`` is the one JSON encoding: numpy scalars and arrays as Python numbers and lists,
non-finite floats as null (strict JSON), tuples as lists.
"""

from __future__ import annotations

import json
import math
import os
import uuid
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np


def temporary_path(path: Path) -> Path:
    """A fresh hidden name beside ``path`` (not mkstemp: the file gets the usual permissions)."""
    return path.with_name(f".{path.name}.{uuid.uuid4().hex}.tmp")


def atomic_write(path: str | os.PathLike[str], write: Callable[[Path], None]) -> Path:
    """Call ``write(tmp)`` on a temporary file beside ``path``, sync it, rename it to ``path``."""
    path = Path(path)
    tmp = temporary_path(path)
    try:
        write(tmp)
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def jsonable(v: Any) -> Any:
    """A copy of ``v`` that json.dumps(..., allow_nan=False) accepts (see the module docstring)."""
    if isinstance(v, dict):
        return {str(k): jsonable(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [jsonable(x) for x in v]
    if isinstance(v, np.ndarray):
        return jsonable(v.tolist())
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, Path):
        return str(v)
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def dumps(v: Any, **kw: Any) -> str:
    """Strict JSON of ``v`` (jsonable)."""
    return json.dumps(jsonable(v), allow_nan=False, **kw)


def write_json(obj: Any, path: str | os.PathLike[str]) -> Path:
    """``obj`` as indented strict JSON, written atomically."""
    text = dumps(obj, indent=1, sort_keys=True) + "\n"
    return atomic_write(path, lambda tmp: tmp.write_text(text))
