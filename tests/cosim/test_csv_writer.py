"""results.csv in row blocks and on another core: the same bytes as value-by-value repr."""

import csv
import io
import os
import signal

import numpy as np
import pytest

from rotorcosim.cosim import results as results_mod
from rotorcosim.cosim.results import CsvStream, Results, read_csv, write_csv, write_csv_aside


def reference_text(r: Results) -> str:
    """The format as specified: ``csv.writer`` rows of ``repr(float(v))``."""
    fh = io.StringIO()
    w = csv.writer(fh, lineterminator="\n")
    w.writerow(("time",) + r.names)
    for i, t in enumerate(r.time):
        w.writerow([repr(float(t))] + [repr(float(v)) for v in r.values[i]])
    return fh.getvalue()


def awkward_results(n=20_000):
    rng = np.random.default_rng(3)
    t = np.arange(n) * 1e-5
    vals = np.column_stack([
        rng.normal(size=n) * 10.0 ** rng.integers(-30, 30, n),   # every exponent range
        np.where(rng.random(n) < 0.1, -0.0, rng.random(n)),       # signed zeros
        np.round(rng.normal(size=n) * 1e4),                       # whole numbers
        rng.choice([np.nan, np.inf, -np.inf, 1e16, 1e-5, 1e-4, 0.1], n),
    ])
    return Results(time=t, names=("a.x", "b.y", "c.z", "d.w"), values=vals)


def test_block_writer_gives_the_bytes_of_the_value_by_value_writer(tmp_path, monkeypatch):
    r = awkward_results()
    monkeypatch.setattr(results_mod, "CSV_BLOCK", 777)   # blocks that do not divide the rows
    write_csv(r, tmp_path / "a.csv")
    assert (tmp_path / "a.csv").read_text() == reference_text(r)
    back = read_csv(tmp_path / "a.csv")
    assert np.array_equal(back.values, r.values, equal_nan=True)


def test_stream_writer_gives_the_same_bytes(tmp_path):
    r = awkward_results(3000)
    s = CsvStream(tmp_path / "s.csv", chunk=500)
    s.open(r.names, ("",) * len(r.names))
    for i in range(0, 3000, 1000):
        s.append(r.time[i:i + 1000], r.values[i:i + 1000])
    s.close()
    assert (tmp_path / "s.csv").read_text() == reference_text(r)


def test_empty_and_signal_free_results(tmp_path):
    for r in (Results(time=np.zeros(0), names=("a",), values=np.zeros((0, 1))),
              Results(time=np.arange(3.0), names=(), values=np.zeros((3, 0)))):
        write_csv(r, tmp_path / "e.csv")
        assert (tmp_path / "e.csv").read_text() == reference_text(r)


def test_written_aside_is_the_same_file(tmp_path):
    r = awkward_results()
    job = write_csv_aside(r, tmp_path / "results.csv")
    job.wait()
    job.wait()  # idempotent
    assert (tmp_path / "results.csv").read_text() == reference_text(r)


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork")
def test_a_failure_aside_names_the_file(tmp_path):
    job = write_csv_aside(awkward_results(10), tmp_path / "missing" / "results.csv")
    with pytest.raises(OSError, match="results.csv: writing the CSV failed"):
        job.wait()


@pytest.mark.slow
@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork")
def test_an_interrupt_does_not_stop_the_writing_aside(tmp_path):
    r = awkward_results(200_000)
    job = write_csv_aside(r, tmp_path / "results.csv")
    os.kill(job._pid, signal.SIGINT)
    job.wait()
    assert len(read_csv(tmp_path / "results.csv")) == len(r)
