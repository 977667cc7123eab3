"""Running independent jobs: on Ray, or in local processes that end with their parent.

Ray (``tscenv[distributed]``) runs sweep cells and evaluation episodes; the local pool runs the
enumerator's verifiers.
"""

from __future__ import annotations

import multiprocessing
import os
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from typing import TypeVar

from tscenv.errors import TscenvError

J = TypeVar("J")
R = TypeVar("R")


def ray_map(
    fn: Callable[[J], R],
    jobs: Sequence[J],
    *,
    workers: int,
    address: str | None,
    done: Callable[[R], None],
) -> None:
    """Run ``fn`` on every job as a Ray task; call ``done`` with each result as it arrives.

    Uses a running Ray instance if there is one, else starts one on ``address`` (a cluster:
    ``auto`` or ``ray://host:port``) or, without an address, a local one with ``workers`` CPUs,
    and shuts down what it started.

    Raises:
        TscenvError: Ray is not installed.
    """
    try:
        import ray
    except ImportError:
        raise TscenvError(
            "the ray backend needs Ray: pip install 'tscenv[distributed]' "
            "(or use --backend process)"
        ) from None
    started = False
    if not ray.is_initialized():
        if address:
            ray.init(address=address, log_to_driver=False)
        else:
            ray.init(num_cpus=max(1, workers), include_dashboard=False, log_to_driver=False)
        started = True
    try:
        remote = ray.remote(fn)
        pending = [remote.remote(job) for job in jobs]
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            for ref in ready:
                done(ray.get(ref))
    finally:
        if started:
            ray.shutdown()


def process_pool(workers: int) -> ProcessPoolExecutor | None:
    """A pool of ``workers`` processes that end with this one, or None (0 workers, or a daemon).

    Forked where available (no re-import): the enumerator's verifier processes. Each worker ends
    when this process does, even on SIGKILL (``PR_SET_PDEATHSIG`` on Linux, and a watcher thread).
    """
    if workers <= 0 or multiprocessing.current_process().daemon:
        return None  # daemonic processes (e.g. vector-env workers) may not have children
    methods = multiprocessing.get_all_start_methods()
    ctx = multiprocessing.get_context("fork" if "fork" in methods else None)
    return ProcessPoolExecutor(
        max_workers=workers, mp_context=ctx, initializer=_die_with_parent, initargs=(os.getpid(),)
    )


def _die_with_parent(parent: int) -> None:
    """Make a worker process end when its parent does, even on SIGKILL."""
    import signal
    import sys
    import threading

    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent:  # the parent died before prctl took effect
        os._exit(0)

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(1.0)
        os._exit(0)

    threading.Thread(target=watch, daemon=True).start()
