import logging

import pytest


@pytest.fixture(scope="session")
def cluster():
    """One 2-worker Dask LocalCluster (processes, one thread each) for the whole run: its start-up
    costs seconds, so test_sweep.py and test_engine_commands.py share it. Under pytest-xdist a session
    fixture is per worker: the tests that use it carry ``@pytest.mark.xdist_group("dask_cluster")``
    (``--dist loadgroup``), so one worker starts it, once."""
    distributed = pytest.importorskip("distributed")
    lc = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                                  silence_logs=logging.CRITICAL)
    client = distributed.Client(lc)
    yield client
    client.close()
    lc.close()
