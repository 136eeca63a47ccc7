"""The one parallel interface (repro.workers): the local pool and a Dask cluster give the same tables."""

import pytest

from repro import workers


@pytest.mark.parametrize("value, message", [("local:two", "local:N needs a number"),
                                            ("myhost:8786", "scheduler address")])
def test_a_wrong_cluster_address_is_named(monkeypatch, value, message):
    monkeypatch.setenv(workers.CLUSTER_ENV, value)
    with pytest.raises(ValueError, match=message):
        workers.cluster_address()


def test_no_cluster_by_default(monkeypatch):
    monkeypatch.delenv(workers.CLUSTER_ENV, raising=False)
    assert workers.cluster_address() == ""
    assert list(workers.imap(abs, [-3, 2, -1], workers=1)) == [3, 2, 1]


def test_figure_11_smoke_table_on_a_local_dask_cluster_is_the_local_ones(monkeypatch):
    """(test_grasping checks that the local pool's table is the one-process table.)"""
    pytest.importorskip("distributed")
    from repro.sim import experiment, settings

    cfg = settings.TrialConfig(perception="ground_truth")
    monkeypatch.delenv(workers.CLUSTER_ENV, raising=False)
    pool, _ = experiment.run_experiment(1, cfg=cfg, seed0=7, progress=False, workers=1, cache=False)
    monkeypatch.setenv(workers.CLUSTER_ENV, "local:2")
    dask, _ = experiment.run_experiment(1, cfg=cfg, seed0=7, progress=False, cache=False)
    cols = [c for c in pool.columns if c != "wall_time"]
    assert len(pool) == 3 and pool[cols].astype(str).equals(dask[cols].astype(str))
    assert experiment.fig11_table(pool).equals(experiment.fig11_table(dask))


def test_a_job_that_maps_jobs_runs_them_inline_in_its_worker(monkeypatch):
    """A worker starts no pool of its own (a lambda cannot be sent to one, so this runs here)."""
    monkeypatch.setattr(workers, "_IN_WORKER", True)
    monkeypatch.setenv(workers.CLUSTER_ENV, "local:2")
    assert list(workers.imap(lambda x: x + 1, [1, 2, 3], workers=2)) == [2, 3, 4]


def test_pool_workers_start_with_one_thread_each_and_the_parent_keeps_its_setting(monkeypatch):
    import os

    monkeypatch.delenv(workers.CLUSTER_ENV, raising=False)
    monkeypatch.setenv("OMP_NUM_THREADS", "7")
    monkeypatch.delenv("NUMBA_NUM_THREADS", raising=False)
    assert list(workers.imap(os.getenv, ["OMP_NUM_THREADS", "NUMBA_NUM_THREADS"], workers=2)) == ["1", "1"]
    assert os.environ["OMP_NUM_THREADS"] == "7" and "NUMBA_NUM_THREADS" not in os.environ


def _pid(_job):
    import os

    return os.getpid()


def _fail_on(job):
    if job == 2:
        raise RuntimeError("job 2 fails")
    return job


def test_a_local_pool_is_kept_for_the_next_call_with_the_same_initializer(monkeypatch):
    """Starting a pool costs seconds (chapter 8 paid it once per grasp setting); the next
    call with the same initializer and initargs finds its processes; a failing job ends them."""
    monkeypatch.delenv(workers.CLUSTER_ENV, raising=False)
    workers.close_pools()
    first = set(workers.imap(_pid, range(6), workers=2))
    assert set(workers.imap(_pid, range(6), workers=2)) <= first and len(workers._POOLS) == 1
    other = set(workers.imap(_pid, range(6), workers=2, initializer=abs, initargs=(-1,)))
    assert not other & first and len(workers._POOLS) == 2
    with pytest.raises(RuntimeError, match="job 2 fails"):
        list(workers.imap(_fail_on, range(4), workers=2))
    assert len(workers._POOLS) == 1                            # the failed call's pool is gone
    assert not set(workers.imap(_pid, range(6), workers=2)) & first
    workers.close_pools()
    assert not workers._POOLS
