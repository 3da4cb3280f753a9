"""The robustness campaign gives the same numbers serially, on processes and on Dask."""
from __future__ import annotations

import pytest

from slipguard.campaign import run_campaign, summary_table

N, SEED = 6, 5


@pytest.fixture(scope="module")
def serial():
    return run_campaign(N, SEED)


def test_process_pool_matches_serial(serial):
    assert run_campaign(N, SEED, executor="process", workers=2) == serial


def test_dask_cluster_matches_serial(serial):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        assert run_campaign(N, SEED, executor=cluster.scheduler_address) == serial


def test_summary_counts(serial):
    table = summary_table(serial)
    assert table["episodes"] == N
    assert 0 <= table["spun_filtered"] <= table["episodes"]
    assert table["spun_unfiltered"] >= 1  # the random drivers are aggressive
