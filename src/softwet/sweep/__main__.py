"""``python -m softwet.sweep SPEC.json --out DIR``: run a sweep from a JSON list of cases.

SPEC.json is a list of {"name", "task", "kwargs"}. Exit status 0 if every case succeeded, 1 if
some failed (the summary lists them), 2 for a bad spec or arguments.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from softwet.errors import ParameterError
from softwet.sweep.engine import Case, run_sweep


def load_spec(path: str | Path) -> list[Case]:
    """The cases of a JSON spec file."""
    spec = json.loads(Path(path).read_text())
    if not isinstance(spec, list):
        raise ParameterError("spec", type(spec).__name__, 'a JSON list of {"name", "task", "kwargs"}')
    return [Case.from_dict(item) for item in spec]


def main(argv: list[str] | None = None) -> int:
    """Parse arguments, run, print the summary; returns the exit status."""
    ap = argparse.ArgumentParser(prog="python -m softwet.sweep", description=__doc__.splitlines()[0])
    ap.add_argument("spec", help="JSON list of cases {name, task, kwargs}")
    ap.add_argument("--out", required=True, help="output directory (cases/<name>.nc, index.json)")
    ap.add_argument("--workers", type=int, default=2, help="local worker processes (1: in-process)")
    ap.add_argument("--scheduler", default=None, help="Dask scheduler address tcp://HOST:PORT")
    ap.add_argument("--resume", action="store_true", help="skip the cases already complete")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    args = ap.parse_args(argv)
    try:
        cases = load_spec(args.spec)
        report = run_sweep(cases, args.out, workers=args.workers, scheduler=args.scheduler,
                           resume=args.resume, progress=not args.no_progress)
    except (ParameterError, OSError, ValueError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    print(report.summary())
    return 0 if report.ok else 1


if __name__ == "__main__":
    sys.exit(main())
