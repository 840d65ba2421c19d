import logging
import multiprocessing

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
    the rest of the run would pay for. A later test that asks for it starts it again.

    Its worker processes are forked from this one (Dask's ``multiprocessing-method``; railsym's own
    LocalCluster keeps Dask's default, spawn): a spawned worker imports numpy, scipy, casadi and
    railsym anew, about 4 s of CPU each, which halved the cluster tests' CPU time on 2 shared
    cores. The tasks still travel pickled to separate processes. The spawn path is exercised by
    ``railsym reproduce`` (its Sect. 5 ensembles, the slow full-report test) and by a worker the
    slow kill test makes the nanny restart."""
    if not _cluster:
        distributed = pytest.importorskip("distributed")
        import dask

        method = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
        with dask.config.set({"distributed.worker.multiprocessing-method": method}):
            lc = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                                          silence_logs=logging.CRITICAL)
        _cluster.update(lc=lc, client=distributed.Client(lc))
    return _cluster["client"]


def pytest_runtest_teardown(item, nextitem):
    if _cluster and not _in_cluster_group(nextitem):
        _stop_cluster()


def pytest_sessionfinish(session):
    _stop_cluster()
