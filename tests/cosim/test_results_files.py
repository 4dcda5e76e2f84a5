"""Result files: content, metadata, partial marking, atomic writes; plots and progress."""

from __future__ import annotations

import io
import json
import os
import signal
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from rotorcosim.cosim import results as results_mod
from rotorcosim.cosim.plots import (contact_force_figure, orbit_figure, rotating_frame,
                                    save_figure, spectrum_figure)
from rotorcosim.cosim.progress import ProgressBar, format_line
from rotorcosim.cosim.results import (Results, amplitude_spectrum, atomic_write, read_csv,
                                      read_hdf5, write_csv, write_hdf5)
from rotorcosim.cosim.run import run_scenario
from mock_slave import MockSlave

SCENARIO = """
[experiment]
stop_time = 1.0
step = 0.1
algorithm = "jacobi"

[components.src]
fmu = "builtin:mock_clock"

[components.sink]
fmu = "builtin:mock_hold"

[[connections]]
from = "src.y"
to = "sink.u"

[outputs]
variables = ["src.y", "sink.y"]
"""


def resolver_factory(fail_at=None):
    def resolver(name):
        if name == "mock_clock":
            return MockSlave("src", outputs={"y": "s"}, states={"y": 0.0},
                             step=lambda t, h, x, u, p: x.update(y=t + h),
                             fail_at=fail_at, fail_message="solver failed to converge")
        return MockSlave("sink", inputs={"u": "s"}, outputs={"y": "s"}, states={"y": 0.0},
                         step=lambda t, h, x, u, p: x.update(y=u["u"]), feedthrough={})
    return resolver


def run(tmp_path, fail_at=None, text=SCENARIO):
    path = tmp_path / "scenario.toml"
    path.write_text(text)
    return run_scenario(path, out_dir=tmp_path / "out", quiet=True,
                        fmu_resolver=resolver_factory(fail_at))


def test_complete_run_writes_csv_h5_and_summary(tmp_path):
    r = run(tmp_path)
    out = tmp_path / "out"
    assert sorted(os.listdir(out)) == ["results.csv", "results.h5", "summary.json"]
    header = (out / "results.csv").read_text().splitlines()[0]
    assert header == "time,src.y,sink.y"
    csv = read_csv(out / "results.csv")
    assert csv.time == pytest.approx(np.arange(11) * 0.1)
    assert csv["src.y"] == pytest.approx(np.arange(11) * 0.1)
    assert (csv.values == r.results.values).all()  # full precision round trip
    h5 = read_hdf5(out / "results.h5")
    assert not h5.partial and h5.error is None
    assert h5.units == ("s", "s")
    assert h5.metadata["scenario_text"] == SCENARIO
    assert h5.metadata["algorithm"] == "jacobi" and h5.metadata["step"] == 0.1
    assert h5.metadata["package_version"]
    assert h5.metadata["fmus"]["src"]["guid"] == "mock-src"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "complete" and summary["reached_time"] == 1.0
    assert summary["signals"]["src.y"]["max"] == pytest.approx(1.0)
    assert summary["us_per_step"] > 0


def test_failed_run_keeps_results_and_marks_them_partial(tmp_path):
    r = run(tmp_path, fail_at=0.5)
    assert r.partial
    assert r.error.startswith("component src: fmi2DoStep at t = 0.5 s returned fmi2Error")
    assert "solver failed to converge" in r.error
    out = tmp_path / "out"
    h5 = read_hdf5(out / "results.h5")
    assert h5.partial and "fmi2Error" in h5.error
    assert h5.time == pytest.approx([0.0, 0.1, 0.2, 0.3, 0.4, 0.5])
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "partial" and summary["reached_time"] == 0.5
    assert "solver failed to converge" in summary["error"]


def test_summary_hook_is_called_with_results_and_options(tmp_path):
    text = SCENARIO + ('\n[summary]\nfunction = "tests_summary_hook:summarize"\n'
                       'options = { scale = 2.0 }\n')
    (tmp_path / "tests_summary_hook.py").write_text(textwrap.dedent("""
        def summarize(results, scale):
            return {"final_sink": scale * float(results["sink.y"][-1])}
    """))
    sys.path.insert(0, str(tmp_path))
    try:
        r = run(tmp_path, text=text)
    finally:
        sys.path.remove(str(tmp_path))
    assert r.summary["final_sink"] == pytest.approx(2 * 0.9)


def test_bad_summary_hook_is_a_scenario_error_before_anything_runs(tmp_path):
    from rotorcosim.cosim.scenario import ScenarioError

    text = SCENARIO + '\n[summary]\nfunction = "no_such_module_xyz:f"\n'
    with pytest.raises(ScenarioError, match=r"summary\.function: cannot import"):
        run(tmp_path, text=text)
    assert not (tmp_path / "out").exists()


# -- atomic writes ---------------------------------------------------------------------

def big_results(n=2000):
    t = np.arange(n) * 1e-3
    return Results(time=t, names=("a.x", "a.y"), values=np.column_stack([t, 2 * t]))


def test_interrupted_csv_write_leaves_no_file(tmp_path, monkeypatch):
    path = tmp_path / "results.csv"
    calls = {"n": 0}
    real_write_rows = results_mod._write_rows

    def flaky(fh, time, values):  # blocks written, then an interrupt
        calls["n"] += 1
        if calls["n"] > 2:
            raise KeyboardInterrupt
        real_write_rows(fh, time, values)
    monkeypatch.setattr(results_mod, "CSV_BLOCK", 500)
    monkeypatch.setattr(results_mod, "_write_rows", flaky)
    with pytest.raises(KeyboardInterrupt):
        write_csv(big_results(), path)
    assert not path.exists()
    assert os.listdir(tmp_path) == []  # no stray temporary either


def test_interrupted_write_keeps_the_previous_complete_file(tmp_path):
    path = tmp_path / "summary.json"
    path.write_text('{"status": "complete"}')
    with pytest.raises(RuntimeError):
        with atomic_write(path) as fh:
            fh.write('{"status": "par')
            raise RuntimeError("disk full")
    assert json.loads(path.read_text()) == {"status": "complete"}


def test_killed_writer_leaves_no_file_under_the_final_name(tmp_path):
    """SIGKILL in the middle of a write: nothing under the final name."""
    path = tmp_path / "results.csv"
    code = textwrap.dedent(f"""
        import os, signal
        from rotorcosim.cosim.results import atomic_write
        with atomic_write({str(path)!r}) as fh:
            fh.write("time,a.x\\n" + "0.0,1.0\\n" * 1000)
            fh.flush()
            os.kill(os.getpid(), signal.SIGKILL)
    """)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True)
    assert proc.returncode == -signal.SIGKILL
    assert not path.exists()
    leftovers = os.listdir(tmp_path)
    assert all(n.startswith(".results.csv.") and n.endswith(".tmp") for n in leftovers)


def test_hdf5_write_is_atomic_too(tmp_path, monkeypatch):
    import h5py

    path = tmp_path / "results.h5"

    class Boom(Exception):
        pass

    real = h5py.Group.create_dataset

    def flaky(self, name, *a, **kw):
        if name == "a.y":
            raise Boom
        return real(self, name, *a, **kw)
    monkeypatch.setattr(h5py.Group, "create_dataset", flaky)
    with pytest.raises(Boom):
        write_hdf5(big_results(10), path)
    assert not path.exists() and os.listdir(tmp_path) == []


# -- spectra, plots, progress --------------------------------------------------------------

def test_amplitude_spectrum_recovers_harmonics():
    W = 1000.0
    t = np.arange(50_000) * (2 * np.pi / W / 500)  # 100 revolutions: harmonics on the grid
    f = 1650 + 1000 * np.cos(4 * W * t) + 200 * np.sin(W * t)
    freq, amp = amplitude_spectrum(t, f)
    order = 2 * np.pi * freq / W
    assert amp[np.argmin(abs(order - 4))] == pytest.approx(1000.0, rel=1e-6)
    assert amp[np.argmin(abs(order - 1))] == pytest.approx(200.0, rel=1e-6)


def test_rotating_frame_freezes_a_synchronous_orbit():
    W, phase = 1000.0, 0.7
    t = np.linspace(0, 0.05, 500)
    x, y = 3e-4 * np.cos(W * t - phase), 3e-4 * np.sin(W * t - phase)
    u, v = rotating_frame(x, y, W * t)
    assert u == pytest.approx(3e-4 * np.cos(-phase)) and v == pytest.approx(3e-4 * np.sin(-phase))


def test_figures_are_drawn_and_saved(tmp_path):
    t = np.arange(0, 0.05, 1e-5)
    W = 1000.0
    x, y = 5.2e-4 * np.cos(W * t), 5.2e-4 * np.sin(W * t)
    fig = orbit_figure(x, y, angle=W * t, clearance=5e-4, x_b=2e-5 * np.cos(W * t),
                       y_b=2e-5 * np.sin(W * t))
    assert len(fig.axes) == 2
    force = 1650 + 1000 * np.cos(4 * W * t)
    fig2 = contact_force_figure(t, force, x_b=x / 10, y_b=y / 10)
    assert fig2.axes[0].get_ylabel() == "contact force (N)"
    fig3 = spectrum_figure(t, force, speed=W)
    line = fig3.axes[0].get_lines()[0]
    peak = line.get_xdata()[np.argmax(line.get_ydata())]
    assert peak == pytest.approx(4.0, abs=0.1)
    for name, f in (("orbit", fig), ("force", fig2), ("spectrum", fig3)):
        p = save_figure(f, tmp_path / f"{name}.png")
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_scenario_plots_are_written(tmp_path):
    text = SCENARIO + '\n[plots]\norbit = ["src.y", "sink.y"]\nforce = "sink.y"\n'
    r = run(tmp_path, text=text)
    for key in ("orbit", "contact_force", "contact_spectrum"):
        assert r.files[key].exists(), key


def test_no_plots_writes_no_figure_and_keeps_the_hooks_numbers(tmp_path):
    text = (SCENARIO + '\n[plots]\norbit = ["src.y", "sink.y"]\nforce = "sink.y"\n'
            + '\n[summary]\nfunction = "tests_plotting_hook:summarize"\n')
    (tmp_path / "tests_plotting_hook.py").write_text(textwrap.dedent("""
        from pathlib import Path

        def summarize(results, out_dir=None):
            out = {"final_sink": float(results["sink.y"][-1])}
            if out_dir is not None:
                (Path(out_dir) / "hook.png").write_bytes(b"not a figure")
                out["plots"] = {"hook": str(Path(out_dir) / "hook.png")}
            return out
    """))
    path = tmp_path / "scenario.toml"
    path.write_text(text)
    sys.path.insert(0, str(tmp_path))
    try:
        r = run_scenario(path, out_dir=tmp_path / "out", quiet=True,
                         fmu_resolver=resolver_factory(None), plots=False)
        drawn = run_scenario(path, out_dir=tmp_path / "drawn", quiet=True,
                             fmu_resolver=resolver_factory(None))
    finally:
        sys.path.remove(str(tmp_path))
    assert sorted(os.listdir(tmp_path / "out")) == ["results.csv", "results.h5", "summary.json"]
    assert r.summary["final_sink"] == pytest.approx(0.9) and "plots" not in r.summary
    assert {"orbit.png", "contact_force.png", "hook.png"} <= set(os.listdir(tmp_path / "drawn"))
    assert drawn.summary["final_sink"] == r.summary["final_sink"]


def test_progress_line_and_quiet_when_not_a_tty():
    assert format_line(0.3, 0.3, elapsed=1.0).startswith("100.0%")
    assert "ETA --" in format_line(0.0, 0.3, elapsed=0.0)
    assert not ProgressBar(stream=io.StringIO()).enabled
    buf = io.StringIO()
    bar = ProgressBar(stream=buf, enabled=True, min_interval=0.0)

    class Ctx:
        n_steps = 100

        @staticmethod
        def time(k):
            return k * 0.01

    bar.start(Ctx())
    bar.observe(50)
    bar.finish(100, partial=False)
    text = buf.getvalue()
    assert "50.0%" in text and "100.0%" in text and text.endswith("\n")
