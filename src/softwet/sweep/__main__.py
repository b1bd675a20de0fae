"""``python -m softwet.sweep SPEC.json --out DIR``: run a sweep from a JSON list of cases.

SPEC.json is a list of {"name", "task", "kwargs"}; a task is a public function of softwet's task
modules (softwet.sweep.engine.TASK_MODULES) or of a module named with --allow-module. Exit
status 0 if every case succeeded, 1 if some failed (the summary lists them), 2 for a bad spec or
arguments, 130 when interrupted (SIGINT or SIGTERM; --resume goes on).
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
    try:
        spec = json.loads(Path(path).read_text())
    except (OSError, UnicodeDecodeError, ValueError) as err:
        raise ParameterError("spec", str(path), "a readable JSON file", str(err)) from None
    if not isinstance(spec, list):
        raise ParameterError("spec", type(spec).__name__, 'a JSON list of {"name", "task", "kwargs"}')
    return [Case.from_dict(item) for item in spec]


def main(argv: list[str] | None = None) -> int:
    """Parse arguments, run, print the summary; returns the exit status."""
    ap = argparse.ArgumentParser(prog="python -m softwet.sweep", description=__doc__.splitlines()[0])
    ap.add_argument("spec", help="JSON list of cases {name, task, kwargs}")
    ap.add_argument("--out", required=True, help="output directory (cases/<name>.nc, index.json)")
    ap.add_argument("--workers", type=int, default=2, help="local worker processes (1: in-process)")
    ap.add_argument("--scheduler", default=None,
                    help="address tcp://HOST:PORT of a trusted Dask scheduler (it exchanges pickles)")
    ap.add_argument("--scheduler-security", default=None, metavar="FILE",
                    help="Dask configuration file (YAML) with the TLS settings of the scheduler "
                    "(distributed.comm.tls.ca-file, client.cert, client.key, ...)")
    ap.add_argument("--allow-module", action="append", default=[], metavar="MODULE",
                    help="also allow the public functions of MODULE as tasks (repeatable)")
    ap.add_argument("--resume", action="store_true", help="skip the cases already complete")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    args = ap.parse_args(argv)
    try:
        cases = load_spec(args.spec)
        report = run_sweep(cases, args.out, workers=args.workers, scheduler=args.scheduler,
                           resume=args.resume, progress=not args.no_progress,
                           allow_modules=args.allow_module, security=args.scheduler_security)
    except (ParameterError, OSError, ValueError) as err:
        print(f"Error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"Error: interrupted; the finished cases are in {args.out}, --resume runs the rest",
              file=sys.stderr)
        return 130
    print(report.summary())
    return 0 if report.ok else 1


if __name__ == "__main__":
    sys.exit(main())
