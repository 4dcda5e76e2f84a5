"""Streaming outputs: chunks appended to temporary files, renamed at the end; flat memory."""

from __future__ import annotations

import gc
import json
import tracemalloc
from collections import deque

import numpy as np
import pytest

from rotorcosim.cosim.master.algorithms import GaussSeidel
from rotorcosim.cosim.observers import Observer, StreamingObserver, TimeSeriesObserver
from rotorcosim.cosim.results import CsvStream, Hdf5Stream, read_csv, read_hdf5
from rotorcosim.cosim.run import Execution, run_scenario
from rotorcosim.cosim.scenario import parse_scenario
from mock_slave import MockSlave
from rotorcosim.cosim.system import System

SCENARIO = """
[experiment]
stop_time = 0.05
step = 1e-4

[components.rotor]
fmu = "builtin:rotor_mock"

[[events]]
time = 0.02
set = { "rotor.rate" = -1.0 }

[outputs]
variables = ["rotor.y", "rotor.z"]
{extra}
"""


def mock_rotor(fail_at=None):
    """y' = rate (tunable), z = y^2: exact values to compare files against."""
    return MockSlave("rotor", outputs=["y", "z"], parameters={"rate": 2.0}, tunable=["rate"],
                     states={"y": 0.0}, step=lambda t, h, x, u, p: x.update(y=x["y"] + p["rate"] * h),
                     output=lambda t, x, u, p: {"y": x["y"], "z": x["y"] ** 2},
                     fail_at=fail_at, fail_message="rotor mock failed")


def resolver(fail_at=None):
    return lambda name, **kw: mock_rotor(fail_at)


def scenario(tmp_path, extra):
    text = SCENARIO.replace("{extra}", extra)
    return parse_scenario(text, origin=str(tmp_path / "s.toml"), base_dir=tmp_path)


def test_streamed_files_equal_the_in_memory_files(tmp_path):
    mem = run_scenario(scenario(tmp_path, ""), out_dir=tmp_path / "mem", quiet=True,
                       fmu_resolver=resolver())
    st = run_scenario(scenario(tmp_path, "stream = true\nchunk = 64"), out_dir=tmp_path / "st",
                      quiet=True, fmu_resolver=resolver())
    assert st.streamed and not mem.streamed
    assert len(st.results) == 0  # nothing kept in memory
    for kind, reader in (("csv", read_csv), ("hdf5", read_hdf5)):
        a, b = reader(mem.files[kind]), reader(st.files[kind])
        assert a.names == b.names
        np.testing.assert_array_equal(a.time, b.time)
        np.testing.assert_array_equal(a.values, b.values)
    assert len(read_hdf5(st.files["hdf5"])) == 501
    loaded = st.load()
    assert loaded.units == ("", "") and not loaded.partial
    assert loaded.metadata["streamed_rows"] == 501
    s_mem = json.loads(mem.files["summary"].read_text())
    s_st = json.loads(st.files["summary"].read_text())
    assert s_st["status"] == "complete" and s_st["reached_time"] == s_mem["reached_time"]
    for name, stats in s_mem["signals"].items():
        for key, v in stats.items():
            assert s_st["signals"][name][key] == pytest.approx(v, rel=1e-12, abs=1e-15)
    assert not list((tmp_path / "st").glob(".*.tmp"))


def test_a_failed_streamed_run_keeps_its_rows_marked_partial(tmp_path):
    r = run_scenario(scenario(tmp_path, "stream = true\nchunk = 16"), out_dir=tmp_path / "o",
                     quiet=True, fmu_resolver=resolver(fail_at=0.0305))
    assert r.partial and "rotor mock failed" in r.error
    h5 = read_hdf5(r.files["hdf5"])
    assert h5.partial and "rotor mock failed" in h5.error
    assert h5.time[-1] == pytest.approx(0.0305, abs=1e-4)
    csv = read_csv(r.files["csv"])
    np.testing.assert_array_equal(csv.values, h5.values)
    assert json.loads(r.files["summary"].read_text())["status"] == "partial"


class Peek(Observer):
    """Looks at the output folder once, in the middle of the run."""

    def __init__(self, folder, at, writer):
        self.folder, self.at, self.writer, self.seen = folder, at, writer, None
        self.every = at

    def observe(self, k):
        if k == self.at:
            self.seen = sorted(p.name for p in self.folder.iterdir())
            self.rows = self.writer.rows


def test_files_appear_under_their_final_names_only_at_the_end(tmp_path):
    out = tmp_path / "out"
    writers = [CsvStream(out / "results.csv", chunk=8), Hdf5Stream(out / "results.h5", chunk=8)]
    rec = StreamingObserver(["clock.y"], writers=writers, chunk=8)
    peek = Peek(out, 50, writers[0])
    clock = MockSlave("clock", outputs=["y"], states={"y": 0.0},
                      step=lambda t, h, x, u, p: x.update(y=t + h))
    ex = Execution(System({"clock": clock}), GaussSeidel(step=0.01), stop_time=1.0,
                   observers=[rec, peek])
    report = ex.run()
    assert report.completed
    assert "results.csv" not in peek.seen and "results.h5" not in peek.seen
    assert any(n.startswith(".results.csv.") and n.endswith(".tmp") for n in peek.seen)
    assert any(n.startswith(".results.h5.") for n in peek.seen)
    assert peek.rows == 48  # six full chunks of 8 had been appended at point 50
    for w in writers:
        w.close(metadata={"step": 0.01})
    assert sorted(p.name for p in out.iterdir()) == ["results.csv", "results.h5"]
    np.testing.assert_allclose(read_hdf5(out / "results.h5")["clock.y"], np.arange(101) * 0.01,
                               rtol=0, atol=1e-15)


def test_aborted_stream_leaves_no_file(tmp_path):
    w = Hdf5Stream(tmp_path / "results.h5")
    w.open(("a",), ("m",))
    w.append(np.array([0.0]), np.array([[1.0]]))
    w.abort()
    assert list(tmp_path.iterdir()) == []


def peak_memory(observer_factory, n_steps):
    clock = MockSlave("clock", outputs=["a", "b", "c", "d"], states={"a": 0.0},
                      step=lambda t, h, x, u, p: x.update(a=t + h),
                      output=lambda t, x, u, p: {"a": x["a"], "b": 1.0, "c": 2.0, "d": 3.0})
    clock.step_times = deque(maxlen=1)  # the mock's own step log would grow with the run
    obs = observer_factory()
    ex = Execution(System({"clock": clock}), GaussSeidel(step=1e-3), stop_time=n_steps * 1e-3,
                   observers=[obs])
    gc.collect()  # garbage of earlier runs must not be freed (or counted) during this one
    tracemalloc.start()
    tracemalloc.reset_peak()
    report = ex.run()
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert report.completed
    for w in getattr(obs, "writers", ()):
        w.abort()
    return peak


@pytest.mark.slow
def test_streaming_memory_does_not_grow_with_the_run(tmp_path):
    def streaming():
        return StreamingObserver(None, writers=[CsvStream(tmp_path / "r.csv", chunk=128)],
                                 chunk=128)

    def in_memory():
        return TimeSeriesObserver(None)

    peak_memory(streaming, 2_000)  # first use: imports and caches
    short = peak_memory(streaming, 2_000)
    grow_stream = peak_memory(streaming, 10_000) - short
    short = peak_memory(in_memory, 2_000)
    grow_memory = peak_memory(in_memory, 10_000) - short
    print(f"peak memory growth from 2000 to 10000 rows: streaming {grow_stream / 1e3:.1f} kB, "
          f"in memory {grow_memory / 1e3:.0f} kB")
    assert grow_memory >= 0.95 * 8_000 * 5 * 8  # the in-memory rows (time + 4 signals)
    assert grow_stream < 0.02 * grow_memory


def test_hdf5_stream_memory_saturates(tmp_path):
    """h5py keeps a bounded cache of selection objects (full after a few hundred appends);
    beyond it, appending more chunks leaves no Python objects behind."""
    import sys

    w = Hdf5Stream(tmp_path / "r.h5", chunk=16)
    w.open(("a", "b", "c", "d"), ("",) * 4)
    t, v = np.zeros(16), np.zeros((16, 4))
    counts = []
    for _ in range(4):
        for _ in range(400):
            w.append(t, v)
        gc.collect()
        counts.append(sys.getallocatedblocks())
    w.abort()
    print(f"allocated Python memory blocks after 400, 800, 1200, 1600 chunks: {counts}")
    assert max(counts[1:]) - min(counts[1:]) < 200  # 800 more chunks, 4000 more writes
