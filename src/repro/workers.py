"""Worker processes for the experiments: how many, and a spawned pool that maps jobs in order.

The target machine has two cores and most of the experiments' work (our RANSAC, the
grasp trials) is single-threaded Python, so two processes halve its wall time. Jobs must
not depend on the order they run in (each carries its own seed), which makes a table the
same for any number of workers.
"""

from __future__ import annotations

import os


def default_workers() -> int:
    """Worker processes: one per core, at most 2 (the target machine has 2 cores).

    Examples
    --------
    >>> 1 <= default_workers() <= 2
    True
    """
    return max(1, min(2, os.cpu_count() or 1))


def _single_thread_torch() -> None:
    try:
        import torch
    except ImportError:               # a worker that never needs torch
        return
    torch.set_num_threads(1)          # one core per worker: the workers share the machine


def imap(func, jobs, workers: int | None = None, initializer=None, initargs=()):
    """``func(job)`` for every job, in the jobs' order, in ``workers`` spawned processes.

    With one worker (or fewer than two jobs) everything runs here, without a pool.
    ``func`` and ``initializer`` must be importable module-level functions. Spawned, not
    forked: torch and pybullet in the parent are not fork-safe.
    """
    import multiprocessing as mp

    jobs = list(jobs)
    workers = default_workers() if workers is None else int(workers)
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    if workers == 1 or len(jobs) < 2:
        if initializer is not None:
            initializer(*initargs)
        yield from map(func, jobs)
        return

    with mp.get_context("spawn").Pool(min(workers, len(jobs)), _start, (initializer, initargs)) as pool:
        yield from pool.imap(func, jobs)


def _start(initializer, initargs) -> None:
    _single_thread_torch()
    if initializer is not None:
        initializer(*initargs)
