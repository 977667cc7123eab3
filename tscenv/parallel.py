"""Running independent jobs: on Ray, or in local processes that end with their parent.

Ray (``tscenv[distributed]``) runs sweep cells and evaluation episodes; the local pool runs the
enumerator's verifiers. :func:`workers` makes processes (local or Ray actors) that keep their
state between calls: a parallel enumeration's solvers, one per cube, each staying with the worker
that opened it.
"""

from __future__ import annotations

import multiprocessing
import os
import time
from collections.abc import Callable, Sequence
from concurrent.futures import Future, ProcessPoolExecutor
from typing import Any, Literal, Protocol, TypeVar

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
    ray = _ray()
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


Backend = Literal["process", "ray"]
""" Where parallel work runs: local processes, or Ray (a local instance or a cluster) """


def _ray() -> Any:
    """The ``ray`` module, or a clear error if it is not installed."""
    try:
        import ray
    except ImportError:
        raise TscenvError(
            "the ray backend needs Ray: pip install 'tscenv[distributed]' "
            "(or use --backend process)"
        ) from None
    return ray


def ray_available() -> bool:
    """Whether Ray can be imported (checked before work starts, not after it)."""
    try:
        _ray()
    except TscenvError:
        return False
    return True


class Worker(Protocol):
    """A process that runs calls one at a time, in order, keeping its module state between them."""

    def submit(self, fn: Callable[[J], R], job: J) -> Future[R]:
        """Run ``fn(job)`` in the worker; the future holds its result or its exception."""
        ...


class _LocalWorker:
    """A local worker: a one-process pool (forked, ends with its parent)."""

    def __init__(self) -> None:
        pool = process_pool(1)
        if pool is None:
            raise TscenvError("parallel workers cannot start here (a daemon process); use 1")
        self.pool = pool

    def submit(self, fn: Callable[[J], R], job: J) -> Future[R]:
        return self.pool.submit(fn, job)

    def close(self) -> None:
        self.pool.shutdown(wait=False, cancel_futures=True)


class _RayWorker:
    """A Ray actor: its calls run in order in one process of the Ray instance."""

    def __init__(self, actor: Any) -> None:
        self.actor = actor

    def submit(self, fn: Callable[[J], R], job: J) -> Future[R]:
        future: Future[R] = self.actor.call.remote(fn, job).future()
        return future


class _Caller:
    """The class of a Ray actor that calls what it is sent (its module state stays)."""

    def call(self, fn: Callable[[J], R], job: J) -> R:
        return fn(job)


class Workers:
    """``count`` workers on ``backend`` (a context manager that ends them).

    Ray uses a running instance if there is one, else starts one on ``address`` (a cluster:
    ``auto`` or ``ray://host:port``) or, without an address, a local one with ``count`` CPUs, and
    shuts down what it started.
    """

    def __init__(self, count: int, backend: Backend = "process", address: str | None = None):
        self.count = count
        self.backend = backend
        self.address = address
        self.workers: list[Worker] = []
        self._started = False

    def __enter__(self) -> list[Worker]:
        if self.backend == "process":
            self.workers = [_LocalWorker() for _ in range(self.count)]
            return self.workers
        ray = _ray()
        if not ray.is_initialized():
            if self.address:
                ray.init(address=self.address, log_to_driver=False)
            else:
                ray.init(num_cpus=self.count, include_dashboard=False, log_to_driver=False)
            self._started = True
        actor = ray.remote(num_cpus=1)(_Caller)
        self.workers = [_RayWorker(actor.remote()) for _ in range(self.count)]
        return self.workers

    def __exit__(self, *exc: object) -> None:
        for worker in self.workers:
            if isinstance(worker, _LocalWorker):
                worker.close()
            elif isinstance(worker, _RayWorker):
                _ray().kill(worker.actor)
        self.workers = []
        if self._started:
            _ray().shutdown()
            self._started = False


VERIFIERS = 4
""" Verifier processes of a single-solver run at most (:func:`verifier_processes`) """


def verifier_processes() -> int:
    """Verifier processes for a single-solver enumeration: one per usable core, 1 to VERIFIERS.

    A model takes the verifier and the monitor about 20 ms (an overtaking, N = 20), the solver
    as little as 10 ms when it draws siblings and blends: one verifier then holds the solver up.
    On the 2-core machine, 300 overtakings at ``--siblings 29 --blends 300`` took 8.2 and 8.3 s
    with two verifiers against 11.8 and 10.7 s with one; without siblings, 16.0 and 15.2 s
    against 18.2 and 16.1 s (the solver's own checks then take the time). The results are
    taken in model order, so the library does not depend on the count.
    """
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        cores = os.cpu_count() or 1
    return max(1, min(VERIFIERS, cores))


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


def forked_pool(workers: int, setup: Callable[..., None], *args: Any) -> ProcessPoolExecutor | None:
    """A pool of ``workers`` forked processes that run ``setup(*args)`` first, or None.

    ``setup`` and ``args`` are inherited through the fork, not pickled (a closure or an agent
    factory may be handed over). None where processes cannot fork (no ``fork`` on the
    platform, or this process is a daemon): the caller then does the work itself. The
    processes end with this one, as :func:`process_pool`'s do.
    """
    if workers <= 0 or multiprocessing.current_process().daemon:
        return None
    if "fork" not in multiprocessing.get_all_start_methods():
        return None
    return ProcessPoolExecutor(
        max_workers=workers,
        mp_context=multiprocessing.get_context("fork"),
        initializer=_set_up,
        initargs=(os.getpid(), setup, args),
    )


def _set_up(parent: int, setup: Callable[..., None], args: tuple[Any, ...]) -> None:
    """A forked worker's start: end with the parent, then ``setup(*args)``."""
    _die_with_parent(parent)
    setup(*args)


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
