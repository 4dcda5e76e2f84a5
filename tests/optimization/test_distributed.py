"""The multi-start and the verification on worker processes: the same answer as serial.

Both back-ends: a :class:`LocalPool` (``--workers``) and the workers of a
Dask cluster (``--scheduler``).
"""

import os
import signal

import numpy as np
import pytest

from rotorcosim.cosim.sweep.ship import open_client
from rotorcosim.models.component import ComponentError
from rotorcosim.optimization.actuation import ActuationOptions, optimize_actuation
from rotorcosim.optimization.distributed import ClusterMap, ClusterRunner, LocalPool
from rotorcosim.optimization.verify import (Actuation, fig9_actuation_problem,
                                            verify_actuation)

FAST = ActuationOptions(phase_starts=3, refinements=1)


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    # the workers' own cache: the FMUs of the verification must arrive by content
    cache = str(tmp_path_factory.mktemp("worker-cache"))
    with open_client(workers=2, env={"ROTORCOSIM_CACHE": cache}) as (c, _local):
        yield c


@pytest.fixture(scope="module")
def pool():
    with LocalPool(2) as p:
        yield p


@pytest.fixture(params=["pool", "dask"])
def where(request):
    """``(starts_map, run)`` of each back-end."""
    if request.param == "pool":
        p = request.getfixturevalue("pool")
        return p, p.run
    c = request.getfixturevalue("client")
    return ClusterMap(c), ClusterRunner(c)


@pytest.fixture(scope="module")
def ap():
    return fig9_actuation_problem()


def _same(a, b):
    assert a.actuation == b.actuation and a.effort == b.effort
    assert a.angles_rad == b.angles_rad
    assert [(s.start, s.return_status, s.iterations, s.effort, s.actuation) for s in a.starts] \
        == [(s.start, s.return_status, s.iterations, s.effort, s.actuation) for s in b.starts]


@pytest.mark.slow
def test_multistart_on_two_workers_equals_serial(ap, where):
    serial = optimize_actuation(ap, actuators="both", options=FAST)
    spread = optimize_actuation(ap, actuators="both", options=FAST, starts_map=where[0])
    _same(serial, spread)
    assert len(serial.starts) > 2


def test_the_starts_ran_on_both_workers(ap, where):
    pids = where[0](_pid_after_solve, [ap] * 4)
    assert len(set(pids)) == 2 and os.getpid() not in pids


def _pid_after_solve(_ap):
    import time

    time.sleep(0.3)       # long enough that one worker cannot take all four
    return os.getpid()


def test_a_failing_start_raises_its_error(where):
    with pytest.raises(ZeroDivisionError):
        where[0](_divide, [1, 0])


def _divide(x):
    return 1 / x


def test_a_pool_worker_that_dies_is_reported_with_the_option():
    with LocalPool(2) as p, pytest.raises(ComponentError,
                                          match=r"--workers 2: a worker process ended"):
        p(_die, [0.0, 0.5])


def _die(delay):
    import time

    time.sleep(delay)
    os.kill(os.getpid(), signal.SIGKILL)


def test_bad_pool_size_is_refused():
    with pytest.raises(ComponentError, match=r"--workers: expected an integer >= 1, found 0"):
        LocalPool(0)


def test_verification_on_a_worker_equals_the_local_one(where):
    act = Actuation(1e-4, 3.6651914291880923)
    here = verify_actuation(act)
    there = verify_actuation(act, run=where[1])
    assert here.recovered and there.recovered
    assert (here.last_contact_s, here.contact_impulse_Ns, here.peak_force_after_N) == \
        (there.last_contact_s, there.contact_impulse_Ns, there.peak_force_after_N)
    assert np.isfinite(there.contact_impulse_Ns)


def _report(path):
    import json

    r = json.loads((path / "optimization.json").read_text())
    v = {k: x for k, x in r["verification"].items() if k != "wall_time_s"}
    starts = [{k: x for k, x in s.items() if k != "wall_time_s"} for s in r["optimizer"]["starts"]]
    return r["actuation"], v, starts, (path / "optimized.toml").read_text()


@pytest.mark.slow
@pytest.mark.parametrize("option", ["--scheduler", "--workers"])
def test_command_on_workers_gives_the_serial_report(client, tmp_path, option):
    from rotorcosim.studies.cli import main

    serial, spread = tmp_path / "serial", tmp_path / "spread"
    value = client.scheduler.address if option == "--scheduler" else "2"
    assert main(["optimize", "trapped-mode", "--quiet", "--out", str(serial)]) == 0
    assert main(["optimize", "trapped-mode", "--quiet", "--out", str(spread),
                 option, value]) == 0
    assert _report(serial) == _report(spread)


def test_bad_worker_count_exits_with_2(tmp_path, capsys):
    from rotorcosim.studies.cli import main

    assert main(["optimize", "trapped-mode", "--workers", "0", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "--workers" in err and "found 0" in err
