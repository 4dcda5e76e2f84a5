"""Spooled rows read back a column at a time; their metadata-free view for the drawers."""

import pickle
import subprocess
import sys

import numpy as np

from rotorcosim.cosim.stored import ColumnSpool, SpooledResults


def _spooled(tmp_path):
    spool = ColumnSpool(tmp_path / "spool")
    spool.open(("a", "b"), ("m", "N"))
    t = np.arange(10.0)
    spool.append(t[:4], np.column_stack((t[:4], -t[:4])))
    spool.append(t[4:], np.column_stack((t[4:], -t[4:])))
    spool.finish()
    r = SpooledResults(spool, partial=True, error="stopped",
                       metadata={"scenario_text": "x" * 100_000})
    r.report = object()  # what run_scenario attaches (an execution report)
    return r


def test_rows_only_reads_the_same_rows_without_the_metadata(tmp_path):
    r = _spooled(tmp_path)
    v = r.rows_only()
    assert len(v) == 10 and v.names == ("a", "b") and v.units == ("m", "N")
    assert v.partial and v.error == "stopped"
    assert v.metadata == {} and not hasattr(v, "report")
    np.testing.assert_array_equal(v.column("b", slice(2, 7)), -np.arange(2.0, 7.0))
    np.testing.assert_array_equal(v.column("time"), np.arange(10.0))


def test_rows_only_unpickles_without_the_engine(tmp_path):
    data = pickle.dumps(_spooled(tmp_path).rows_only())
    assert len(data) < 2000
    code = ("import pickle, sys\n"
            f"r = pickle.loads({data!r})\n"
            "print(len(r), r.column('a', slice(8, 10)).tolist(),\n"
            "      [m for m in ('rotorcosim.cosim.execution', 'fmpy', 'h5py', 'casadi')\n"
            "       if m in sys.modules])\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split(maxsplit=1)
    assert out == ["10", "[8.0, 9.0] []\n"]
