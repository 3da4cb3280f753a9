"""The robustness campaign: the filter cuts spin-outs on fixed-seed episodes, and the same seed
gives the same numbers serially, on processes and on Dask."""
from __future__ import annotations

import pytest

from slipguard.campaign import run_campaign, summary_table

N, SEED = 48, 5  # 48 episodes serially: ~4 s on one core
N_EXECUTORS = 6  # the executor comparisons rerun the first few of them


@pytest.fixture(scope="module")
def serial():
    return run_campaign(N, SEED)


@pytest.mark.slow
def test_process_pool_matches_serial(serial):
    assert run_campaign(N_EXECUTORS, SEED, executor="process", workers=2) == serial[:N_EXECUTORS]


@pytest.mark.slow
def test_dask_cluster_matches_serial(serial):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        assert (run_campaign(N_EXECUTORS, SEED, executor=cluster.scheduler_address)
                == serial[:N_EXECUTORS])


def test_summary_counts(serial):
    table = summary_table(serial)
    assert table["episodes"] == N
    assert 0 <= table["spun_filtered"] <= table["episodes"]
    assert table["spun_unfiltered"] >= 1  # the random drivers are aggressive


def test_filter_cuts_spins_to_a_third(serial):
    """The README's claim in kind (full campaign: 182 filtered against 977 unfiltered spins of
    1000): on these 48 fixed-seed episodes the filtered spins are at most a third of the
    unfiltered ones (measured: 9 against 46)."""
    table = summary_table(serial)
    assert table["spun_unfiltered"] >= N // 2  # the drivers do spin the car alone
    assert 3 * table["spun_filtered"] <= table["spun_unfiltered"], table
