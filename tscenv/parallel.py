"""Running independent jobs on Ray (``tscenv[distributed]``): sweep cells, evaluation episodes."""

from __future__ import annotations

from collections.abc import Callable, Sequence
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
