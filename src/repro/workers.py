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

import atexit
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
    :func:`default_workers`; kept for the next call with the same initializer and
    ``initargs``, see :func:`_kept_pool`), and with one worker (or fewer than two jobs, or, when
    ``workers`` is not given, fewer than ``pool_from`` jobs: too few to pay for starting
    the pool) everything runs here, without a pool. On a Dask cluster (:func:`cluster_address`) the cluster's
    workers run them and ``workers`` is ignored. ``func`` and ``initializer`` must be
    importable module-level functions. Spawned, not forked: torch and pybullet in the
    parent are not fork-safe. Called inside a worker (a job that maps jobs of its own),
    it runs them there, one after the other.
    """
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
    pool, finished = _kept_pool(workers, initializer, initargs), False
    try:
        yield from pool.imap(func, jobs)
        finished = True
    finally:
        if not finished:              # a job failed or the caller stopped early: jobs may still run there
            _drop_pool(pool)


KEPT_POOLS = 2
"""Local pools kept alive between :func:`imap` calls (the most recently used ones)."""

_POOLS: dict = {}
"""The kept local pools, by ``(workers, initializer, digest of initargs)``, least recently used first."""


def _kept_pool(workers: int, initializer, initargs):
    """A local pool of ``workers`` spawned processes started with ``initializer(*initargs)``.

    Starting one costs seconds (every process imports torch, Open3D and pybullet, and
    unpickles what ``initargs`` holds: a network for the grasp trials), which chapter 8
    paid once per grasp setting. So a pool is kept for the next call with the same
    initializer and the same ``initargs`` (compared by a BLAKE2 digest of their pickle:
    a network trained further is another network); the :data:`KEPT_POOLS` most
    recently used are kept, and every kept pool is ended when the interpreter exits.
    Jobs must therefore not rely on a worker's state from before their call beyond what
    the initializer set up (the grasp trials keep a pybullet world per trial setting,
    and a trial does not depend on the trials before it).
    """
    import hashlib
    import multiprocessing as mp
    import pickle

    name = None if initializer is None else f"{initializer.__module__}.{initializer.__qualname__}"
    key = (workers, name, hashlib.blake2b(pickle.dumps(tuple(initargs), protocol=5), digest_size=16).hexdigest())
    pool = _POOLS.pop(key, None)
    if pool is None:
        if len(_POOLS) >= KEPT_POOLS:
            _POOLS.pop(next(iter(_POOLS))).terminate()
        with _one_thread_each():
            pool = mp.get_context("spawn").Pool(workers, _start_local, (initializer, initargs))
    _POOLS[key] = pool                  # now the most recently used
    return pool


def _drop_pool(pool) -> None:
    for k in [k for k, p in _POOLS.items() if p is pool]:
        del _POOLS[k]
    pool.terminate()


def close_pools() -> None:
    """End every kept pool's processes (they end with the interpreter anyway)."""
    while _POOLS:
        _POOLS.popitem()[1].terminate()


atexit.register(close_pools)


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


def _start_local(initializer, initargs) -> None:
    """Start a local pool's worker: as :func:`_start`, and deaf to Ctrl-C. An interrupt
    (or a Jupyter kernel's shutdown, which interrupts its process group) reaches the
    parent, which ends the pool's processes; a kept worker waiting for jobs would
    otherwise die with a traceback of its own."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _start(initializer, initargs)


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
