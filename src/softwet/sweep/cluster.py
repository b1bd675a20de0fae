"""Cases on a Dask cluster: a trusted scheduler, TLS from Dask's own configuration, fail fast."""

from __future__ import annotations

import os
import uuid
from pathlib import Path
from typing import Any

from softwet.errors import ParameterError
from softwet.sweep.engine import Case, Tracker, describe, failure, run_case


def load_security(security: Any) -> Any:
    """A ``distributed.Security``: as given, or from a Dask configuration file (YAML, the format
    of ~/.config/dask/*.yaml) with the TLS settings under ``distributed.comm.tls`` (``ca-file``,
    ``client.cert``, ``client.key``, ...) and ``distributed.comm.require-encryption``."""
    import dask
    import distributed
    import yaml

    if security is None or isinstance(security, distributed.Security):
        return security
    path = Path(security)
    try:
        config = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as err:
        raise ParameterError("scheduler_security", os.fspath(path),
                             "a readable Dask configuration file (YAML)", str(err)) from None
    if not isinstance(config, dict):
        raise ParameterError("scheduler_security", os.fspath(path),
                             "a Dask configuration file (a YAML mapping)")

    def dotted(d: dict, prefix: str = "") -> dict[str, Any]:
        out: dict[str, Any] = {}
        for k, v in d.items():
            out |= dotted(v, f"{prefix}{k}.") if isinstance(v, dict) else {prefix + k: v}
        return out

    with dask.config.set(dotted(config)):
        return distributed.Security()


#: seconds to wait for a Dask scheduler to answer
CONNECT_TIMEOUT = 10.0


def connect(scheduler: str, security: Any = None) -> Any:
    """A ``distributed.Client`` of the scheduler at ``scheduler``, or a ParameterError at once
    when it cannot be reached (no half-made client left behind to hang on exit)."""
    import distributed

    try:
        return distributed.Client(scheduler, set_as_default=False, timeout=CONNECT_TIMEOUT,
                                  security=load_security(security))
    except (OSError, TimeoutError, ValueError, TypeError) as err:
        raise ParameterError("scheduler", scheduler, "the address of a running, trusted Dask "
                             "scheduler, e.g. tcp://host:8786",
                             f"{type(err).__name__}: {err}") from None


def run_dask(todo: list[Case], out: str, client: Any, tracker: Tracker,
              allowed: tuple[str, ...]) -> None:
    """On a Dask cluster; ``out`` must be a directory the workers share with this process."""
    import distributed

    tag = uuid.uuid4().hex[:8]
    futures = {client.submit(run_case, case, out, allowed, pure=False,
                             key=f"softwet-sweep-{case.name}-{tag}"): case for case in todo}
    for case in todo:
        tracker.start(case)
    left = len(futures)

    def busy() -> int:
        try:
            threads = sum(client.nthreads().values())
        except Exception:  # noqa: BLE001 - only for the progress display
            threads = left
        return min(left, threads)

    tracker.running = busy()
    tracker.show()
    try:
        # the client's own loop: an address makes a client that is not the default one
        for fut in distributed.as_completed(list(futures), loop=client.loop):
            case = futures[fut]
            try:
                res = fut.result()
            except Exception as err:  # noqa: BLE001 - e.g. KilledWorker, cancelled
                res = failure(case, describe(err))
            fut.release()
            left -= 1
            tracker.running = busy()
            tracker.finish(res)
    except BaseException:
        client.cancel(list(futures))
        raise
