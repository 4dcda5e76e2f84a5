"""The compiled engine on the Fig. 9 system: the very same bits as the Python loop.

Short runs of the Fig. 9 scenario (rotor, AMB and TDB FMUs) with the
scenario's own master (Jacobi with linear input extrapolation), with
Gauss-Seidel and a zero-order hold, and across the actuation event at
0.15 s; every recorded column must be identical (``np.array_equal``) between
``engine="compiled"`` and ``engine="python"`` (the check of the two-rotor
system in tests/cosim/test_engine.py, on the paper's system).
"""

from __future__ import annotations

import dataclasses
import io

import numpy as np
import pytest

from rotorcosim.cosim.progress import ProgressBar
from rotorcosim.cosim.run import execute_scenario
from rotorcosim.cosim.loading import load_scenario


def fig9(stop: float, *, events: bool = True, **experiment):
    scn = load_scenario("fig9")
    ex = dataclasses.replace(scn.experiment, stop_time=stop, **experiment)
    kept = tuple(e for e in scn.events if e.time <= stop) if events else ()
    return dataclasses.replace(scn, experiment=ex, events=kept)


def both(scn, **kw):
    return {e: execute_scenario(scn, quiet=True, engine=e, **kw) for e in ("compiled", "python")}


def _initial_impact(runs):
    assert runs["compiled"].metadata["algorithm_options"]["extrapolation"] == "linear"
    f = runs["compiled"]["tdb.f_normal"]
    assert len(f) == 2001 and f.max() > 100.0          # the initial impact happened


def _another_master_differs(runs):
    # a different master really gives different numbers (the test compares something)
    other = execute_scenario(fig9(0.02), quiet=True)
    assert not np.array_equal(other["rotor.x_tdb"], runs["compiled"]["rotor.x_tdb"])


def _event_on_its_tick(runs):
    # the actuation changes nothing before its tick and something after it
    quiet = execute_scenario(fig9(0.16, events=False), quiet=True)
    k = 15000
    with_event = runs["compiled"]
    assert with_event.time[k] == 0.15
    assert np.array_equal(with_event.values[:k], quiet.values[:k])
    assert not np.array_equal(with_event.values[k + 1:], quiet.values[k + 1:])


#: (stop time, experiment options, events expected in the run, the case's own check)
CASES = [
    pytest.param(0.02, {}, [], _initial_impact, id="scenario-master-jacobi-linear"),
    pytest.param(0.02, {"algorithm": "gauss-seidel", "extrapolation": "none"}, [],
                 _another_master_differs, id="gauss-seidel-zero-order-hold"),
    pytest.param(0.16, {}, [0.15], _event_on_its_tick, id="event-inside-the-run"),
]


@pytest.mark.parametrize("stop, experiment, event_times, check", CASES)
def test_compiled_engine_gives_the_same_bits(assert_same_bits, stop, experiment, event_times,
                                             check):
    scn = fig9(stop, **experiment)
    assert [e.time for e in scn.events] == event_times
    runs = both(scn)
    assert_same_bits(runs["compiled"], runs["python"])
    check(runs)


def test_progress_bar_and_output_interval_with_the_compiled_engine():
    scn = fig9(0.01)
    scn = dataclasses.replace(scn, outputs=dataclasses.replace(scn.outputs, interval=3e-5))
    bar_out = io.StringIO()
    bar = ProgressBar(stream=bar_out, enabled=True, min_interval=0.0)
    rc = execute_scenario(scn, quiet=True, engine="compiled", extra_observers=[bar])
    rp = execute_scenario(scn, quiet=True, engine="python")
    assert rc.metadata["engine"] == "compiled"
    assert np.array_equal(rc.values, rp.values) and len(rc) == 1000 // 3 + 1
    np.testing.assert_allclose(np.diff(rc.time), 3e-5, rtol=0, atol=1e-15)
    assert "100.0%" in bar_out.getvalue() and bar_out.getvalue().count("\r") > 100
