import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# One BLAS thread per process. The run has 2 xdist workers on 2 cores; with OpenBLAS's default of a
# thread per core each, two processes in a large LAPACK call at once oversubscribe the cores and
# spin (a loop of 300x300 eigvals ran 16x slower in each of two such processes). Set here, before
# the workers start and import numpy; Dask's nanny does the same for its workers.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")


@pytest.fixture(autouse=True, scope="session")
def _isolated_cache(tmp_path_factory):
    """Models built from files go to a per-run cache, never to the user's."""
    os.environ["RAILSYM_CACHE"] = str(tmp_path_factory.mktemp("railsym-cache"))
    # the RK4 ride integrator would compile its blocks (seconds each) into that fresh cache:
    # tests run CasADi's VM instead (tests/railsym/test_ride_integrator.py checks the C path)
    os.environ.setdefault("RAILSYM_RK4_BACKEND", "vm")
    # The modal FRF sweep's reference numpy kernels: numba's import and cached-kernel load cost
    # ~0.4 s per process (~1.6 s with a cold cache, as on a fresh machine), more than it saves in a
    # test; tests/railsym/test_frf_kernels.py checks the numba kernels against these.
    os.environ.setdefault("RAILSYM_KERNELS", "numpy")
    yield


@pytest.fixture
def root():
    return ROOT


def run_cli(argv, capsys):
    """Run the CLI in-process; return (exit status, stdout, stderr)."""
    from railsym.cli import main

    try:
        code = main(argv)
    except SystemExit as exc:  # argparse usage errors
        code = exc.code
    out = capsys.readouterr()
    return code, out.out, out.err
