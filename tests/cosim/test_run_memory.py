"""The memory of ``run_scenario`` does not grow with simulated time.

A run of 2N rows must peak no higher than a run of N rows (beyond a small
allowance), counting everything ``run_scenario`` does in its own process:
recording, results.csv and results.h5, the signal statistics, a summary hook
(Fig. 9's) and the figures (drawn in this process here, so that they are
measured too). Keeping the rows of the run in memory anywhere adds at least
one column of N rows to the difference and fails the test.
"""

from __future__ import annotations

import gc
import json
import math
import threading
import tracemalloc

import numpy as np
import pytest

from rotorcosim.cosim.results import ROW_BLOCK, read_csv, read_hdf5
from rotorcosim.cosim.run import run_scenario
from rotorcosim.cosim.scenario import parse_scenario
from mock_slave import MockSlave

OMEGA = 1000.0

SCENARIO = """
[experiment]
stop_time = {stop}
step = 1e-4

[components.rotor]
fmu = "builtin:m_rotor"

[components.tdb]
fmu = "builtin:m_tdb"

[outputs]
variables = ["rotor.x_tdb", "rotor.y_tdb", "rotor.angle", "tdb.f_normal", "tdb.x_b", "tdb.y_b"]

[summary]
function = "rotorcosim.studies.fig9:summarize"
options = {{ passive_end = 0.15, mean_window = 0.05, final_window = 0.05 }}

[plots]
orbit = ["rotor.x_tdb", "rotor.y_tdb"]
tdb = ["tdb.x_b", "tdb.y_b"]
clearance = 5e-4
angle = "rotor.angle"
force = "tdb.f_normal"
"""


def _mocks(name, **build):
    """A whirling rotor and a TDB force pulsing at 4x (what fig9's summary reads)."""
    if name == "m_rotor":
        return MockSlave("rotor", outputs=["x_tdb", "y_tdb", "angle"],
                         parameters={"mass": 3.25, "unbalance_eccentricity": 1.5e-4,
                                     "speed": OMEGA},
                         states={"t": 0.0}, step=lambda t, h, x, u, p: x.update(t=t + h),
                         output=lambda t, x, u, p: {
                             "x_tdb": 4e-4 * math.cos(OMEGA * x["t"]),
                             "y_tdb": 4e-4 * math.sin(OMEGA * x["t"]),
                             "angle": OMEGA * x["t"]})
    return MockSlave("tdb", outputs=["f_normal", "x_b", "y_b"], parameters={"whirl_phase": 0.0},
                     states={"t": 0.0}, step=lambda t, h, x, u, p: x.update(t=t + h),
                     output=lambda t, x, u, p: {
                         "f_normal": max(0.0, 1000.0 * math.cos(4 * OMEGA * x["t"])),
                         "x_b": 1e-5 * math.cos(OMEGA * x["t"]),
                         "y_b": 1e-5 * math.sin(OMEGA * x["t"])})


def _peak(tmp_path, rows: int) -> tuple[int, object]:
    """Peak traced memory (bytes) of run_scenario recording ``rows`` rows."""
    scn = parse_scenario(SCENARIO.format(stop=(rows - 1) * 1e-4),
                         origin=str(tmp_path / f"m{rows}.toml"), base_dir=tmp_path)
    gc.collect()
    tracemalloc.start()
    tracemalloc.reset_peak()
    try:
        r = run_scenario(scn, out_dir=tmp_path / f"run{rows}", quiet=True, fmu_resolver=_logless)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    return peak, r


def _logless(name, **build):
    from collections import deque

    slave = _mocks(name, **build)
    slave.step_times = deque(maxlen=1)  # the mock's log of steps would grow with the run
    return slave


def test_run_memory_does_not_grow_with_simulated_time(tmp_path, monkeypatch):
    # one process: results.csv and the figures are written here, not in forked processes
    monkeypatch.setattr(threading, "active_count", lambda: 2)
    n = 33_001
    assert n > ROW_BLOCK  # both runs are longer than a block of rows
    _peak(tmp_path / "warm", 2_001)  # imports and caches
    short, r1 = _peak(tmp_path, n)
    long, r2 = _peak(tmp_path, 2 * n - 1)
    column = 8 * (n - 1)  # one column of the extra rows
    print(f"peak traced memory: {short / 1e6:.2f} MB ({n} rows), {long / 1e6:.2f} MB "
          f"({2 * n - 1} rows); growth {(long - short) / 1e3:.0f} kB (one column of the "
          f"extra rows: {column / 1e3:.0f} kB)")
    assert long - short < 0.25 * column
    # the long run is whole: every row in both files, the summary and the figures made
    assert len(read_hdf5(r2.files["hdf5"])) == 2 * n - 1
    csv = read_csv(r2.files["csv"])
    np.testing.assert_array_equal(csv["tdb.f_normal"], r2.results["tdb.f_normal"])
    summary = json.loads(r2.files["summary"].read_text())
    assert summary["status"] == "complete" and "plot_error" not in summary
    assert summary["passive"]["contact_fraction"] == pytest.approx(0.5, abs=0.01)
    assert {"orbit", "contact_force", "contact_spectrum"} <= set(r2.files)
