import logging

import pytest

#: The xdist group of the tests that use ``cluster`` (``--dist loadgroup`` runs a group's tests on one
#: worker, one after the other).
CLUSTER_GROUP = "dask_cluster"
_cluster: dict = {}


def _stop_cluster() -> None:
    if _cluster:
        _cluster.pop("client").close()
        _cluster.pop("lc").close()


def _in_cluster_group(item) -> bool:
    if item is None:
        return False
    return any(m.args[:1] == (CLUSTER_GROUP,) for m in item.iter_markers("xdist_group"))


@pytest.fixture
def cluster():
    """One 2-worker Dask LocalCluster (processes, one thread each), shared by the tests of the
    ``dask_cluster`` xdist group (test_sweep.py, the cluster test of test_engine_commands.py): its
    start-up costs seconds. It is started by the first of them and closed after the last
    (:func:`pytest_runtest_teardown`), not at the end of the session: an idle cluster still burns
    about 0.1 s of CPU per second (heartbeats of the workers, nannies and the scheduler), which
    the rest of the run would pay for. A later test that asks for it starts it again."""
    if not _cluster:
        distributed = pytest.importorskip("distributed")
        lc = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                                      silence_logs=logging.CRITICAL)
        _cluster.update(lc=lc, client=distributed.Client(lc))
    return _cluster["client"]


def pytest_runtest_teardown(item, nextitem):
    if _cluster and not _in_cluster_group(nextitem):
        _stop_cluster()


def pytest_sessionfinish(session):
    _stop_cluster()
