"""Worker processes for the experiments: how many, and one interface that maps jobs in order.

The target machine has two cores and most of the experiments' work (our RANSAC, the
grasp trials) is single-threaded Python, so two processes halve its wall time. Jobs must
not depend on the order they run in (each carries its own seed), which makes a table the
same for any number of workers and for either backend:

* **local** (the default): a pool of spawned processes on this machine;
* **Dask** (:data:`CLUSTER_ENV` set): the workers of a Dask cluster (``distributed``), for
  users who outgrow one machine. ``REPRO_CLUSTER=tcp://host:8786`` connects to a running
  scheduler (``dask scheduler`` on one machine, ``dask worker tcp://host:8786
  --nthreads 1`` on each of the others, every one with this project installed);
  ``REPRO_CLUSTER=local:4`` starts a local cluster of 4 single-threaded worker processes.

Dask rather than Ray: the jobs are plain functions of picklable arguments, which Dask's
``Client.map`` runs as they are, its scheduler and workers are pip packages with no
daemon or object store to set up, and its wheels are small; nothing in the default path
imports it.
"""

from __future__ import annotations

import contextlib
import os
import uuid

CLUSTER_ENV = "REPRO_CLUSTER"
"""Environment variable that sends the experiments' jobs to a Dask cluster (see above)."""


def default_workers() -> int:
    """Worker processes: one per core, at most 2 (the target machine has 2 cores).

    Examples
    --------
    >>> 1 <= default_workers() <= 2
    True
    """
    return max(1, min(2, os.cpu_count() or 1))


def cluster_address() -> str:
    """The Dask cluster the jobs go to (:data:`CLUSTER_ENV`), ``""`` for the local pool.

    Raises
    ------
    ValueError
        A value that is neither ``tcp://host:port`` (or another Dask address) nor ``local:N``.
    """
    value = os.environ.get(CLUSTER_ENV, "").strip()
    if value.startswith("local:") and not value[6:].isdigit():
        raise ValueError(f"{CLUSTER_ENV}={value!r}: local:N needs a number of workers, e.g. local:2")
    if value and "://" not in value and not value.startswith("local:"):
        raise ValueError(f"{CLUSTER_ENV}={value!r}: give a Dask scheduler address (tcp://host:8786) or local:N")
    return value


def _single_thread_torch() -> None:
    try:
        import torch
    except ImportError:               # a worker that never needs torch
        return
    torch.set_num_threads(1)          # one core per worker: the workers share the machine


def imap(func, jobs, workers: int | None = None, initializer=None, initargs=(), pool_from: int = 2):
    """``func(job)`` for every job, in the jobs' order, in worker processes.

    ``initializer(*initargs)`` runs once in every worker before its first job (e.g. to
    build a pybullet world). With the local pool: ``workers`` spawned processes (default
    :func:`default_workers`), and with one worker (or fewer than two jobs, or, when
    ``workers`` is not given, fewer than ``pool_from`` jobs: too few to pay for starting
    the pool) everything runs here, without a pool. On a Dask cluster (:func:`cluster_address`) the cluster's
    workers run them and ``workers`` is ignored. ``func`` and ``initializer`` must be
    importable module-level functions. Spawned, not forked: torch and pybullet in the
    parent are not fork-safe. Called inside a worker (a job that maps jobs of its own),
    it runs them there, one after the other.
    """
    import multiprocessing as mp

    jobs = list(jobs)
    if _IN_WORKER:                    # a job that maps jobs itself: a worker starts no pool of its own
        workers = 1
    address = "" if _IN_WORKER else cluster_address()
    if address:
        yield from _dask_imap(address, func, jobs, initializer, initargs)
        return
    if workers is None and len(jobs) < pool_from:
        workers = 1
    workers = default_workers() if workers is None else int(workers)
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    if workers == 1 or len(jobs) < 2:
        if initializer is not None:
            initializer(*initargs)
        yield from map(func, jobs)
        return
    with _one_thread_each():
        pool = mp.get_context("spawn").Pool(min(workers, len(jobs)), _start, (initializer, initargs))
    with pool:
        yield from pool.imap(func, jobs)


ONE_THREAD_ENV = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS")
"""Thread-pool sizes a worker process starts with set to 1: the workers already fill the cores,
and two workers with two BLAS threads each ran a scan in twice the time of one."""


@contextlib.contextmanager
def _one_thread_each():
    """Spawn worker processes with one BLAS/OpenMP/numba thread each (the parent's setting is restored)."""
    saved = {k: os.environ.get(k) for k in ONE_THREAD_ENV}
    os.environ.update({k: "1" for k in ONE_THREAD_ENV})
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


_IN_WORKER = False
"""True in a worker process of :func:`imap` (local pool or Dask), where it runs nested maps inline."""


def _start(initializer, initargs) -> None:
    global _IN_WORKER
    _IN_WORKER = True
    _single_thread_torch()
    if initializer is not None:
        initializer(*initargs)


_STARTED: set = set()
"""Tokens of the :func:`imap` calls whose initializer has run in this (Dask worker) process."""


def _dask_job(func, job, token, initializer, initargs):
    if token not in _STARTED:
        _start(initializer, initargs)
        _STARTED.add(token)
    return func(job)


def _dask_imap(address, func, jobs, initializer, initargs):
    try:
        from distributed import Client, LocalCluster
    except ImportError as e:          # pragma: no cover - distributed is in environment.txt
        raise ValueError(f"{CLUSTER_ENV} is set but Dask's 'distributed' package is not installed") from e
    cluster = None
    if address.startswith("local:"):
        cluster = LocalCluster(n_workers=int(address[6:]), threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=40)
        address = cluster.scheduler_address
    try:
        with Client(address, set_as_default=False) as client:
            shared = client.scatter(tuple(initargs), broadcast=True) if initargs else ()  # sent once per worker
            token = uuid.uuid4().hex
            futures = client.map(_dask_job, [func] * len(jobs), jobs, token=token, initializer=initializer,
                                 initargs=shared, pure=False)
            for f in futures:
                yield f.result()
    finally:
        if cluster is not None:
            cluster.close()
