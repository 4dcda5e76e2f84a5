"""Figures drawn in a forked process: complete when finish() returns, errors reported, abort clean."""

import os
import time

import numpy as np
import pytest

from rotorcosim.cosim import figures
from rotorcosim.cosim.figure_worker import FigureWorker
from rotorcosim.cosim.scenario import PlotSpec

SPEC = PlotSpec(orbit=("x", "y"), tdb=("xb", "yb"), clearance=5e-4, angle="angle", force="f")


def _columns(n=3001):
    t = np.linspace(0.0, 0.03, n)
    w = 1000.0
    cols = {"x": 3e-4 * np.cos(w * t), "y": 3e-4 * np.sin(w * t), "angle": w * t,
            "xb": 1e-5 * np.cos(w * t), "yb": 1e-5 * np.sin(w * t),
            "f": np.maximum(0.0, 100.0 * np.sin(4 * w * t))}
    return t, cols


def _pid_job(out_dir, delay=0.0):
    time.sleep(delay)
    path = out_dir / f"pid-{os.getpid()}.txt"
    path.write_text("done")
    return {"pid": path}


def test_the_figures_are_drawn_in_another_process_and_complete_on_finish(tmp_path, monkeypatch):
    monkeypatch.setattr(figures, "pid_job", _pid_job, raising=False)
    t, cols = _columns()
    with FigureWorker() as fw:
        if not fw.forked:
            pytest.skip("fork is not available here")
        fw.submit("pid_job", out_dir=tmp_path, delay=0.5)   # still running when finish waits
        fw.submit("run_figures", time=t, columns=cols, spec=SPEC, out_dir=tmp_path)
        fw.submit("spectrum_figures", time=t, columns=cols, spec=SPEC, out_dir=tmp_path)
        files, errors = fw.finish()
    assert errors == []
    assert sorted(files) == ["contact_force", "contact_spectrum", "orbit", "pid"]
    assert files["pid"].name != f"pid-{os.getpid()}.txt"   # not this process
    for name in ("orbit", "contact_force", "contact_spectrum"):
        assert files[name].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # nothing but the figures: no temporary file left in the folder
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        ["orbit.png", "contact_force.png", "contact_spectrum.png", files["pid"].name])


def test_the_same_figures_as_drawn_in_this_process(tmp_path):
    t, cols = _columns()
    here, there = tmp_path / "here", tmp_path / "there"
    here.mkdir()
    there.mkdir()
    figures.run_figures(t, cols, SPEC, here)
    with FigureWorker() as fw:
        fw.submit("run_figures", time=t, columns=cols, spec=SPEC, out_dir=there)
        fw.finish()
    from PIL import Image

    for name in ("orbit.png", "contact_force.png"):
        assert np.array_equal(np.asarray(Image.open(here / name)),
                              np.asarray(Image.open(there / name)))


def test_a_failing_figure_is_reported_and_the_others_are_drawn(tmp_path):
    t, cols = _columns()
    broken = dict(cols)
    del broken["f"]
    with FigureWorker() as fw:
        fw.submit("spectrum_figures", time=t, columns=broken, spec=SPEC, out_dir=tmp_path)
        fw.submit("no_such_figure", out_dir=tmp_path)
        fw.submit("run_figures", time=t, columns=cols, spec=SPEC, out_dir=tmp_path)
        files, errors = fw.finish()
    assert sorted(files) == ["contact_force", "orbit"]
    assert len(errors) == 2
    assert errors[0].startswith("KeyError") and "'f'" in errors[0]
    assert errors[1].startswith("AttributeError") and "no_such_figure" in errors[1]


def test_abort_ends_the_process_and_leaves_no_temporary_file(tmp_path, monkeypatch):
    def endless(out_dir):
        from rotorcosim.cosim.results import atomic_write

        with atomic_write(out_dir / "never.png", "wb"):
            time.sleep(60)
        return {}

    monkeypatch.setattr(figures, "endless", endless, raising=False)
    fw = FigureWorker()
    if not fw.forked:
        pytest.skip("fork is not available here")
    pid = fw._pid
    fw.submit("endless", out_dir=tmp_path)
    deadline = time.monotonic() + 30
    while not any(tmp_path.iterdir()) and time.monotonic() < deadline:
        time.sleep(0.02)   # the child has opened its temporary file
    assert any(tmp_path.iterdir())
    t0 = time.monotonic()
    fw.abort()
    assert time.monotonic() - t0 < 10
    with pytest.raises(ChildProcessError):
        os.waitpid(pid, os.WNOHANG)      # reaped
    assert list(tmp_path.iterdir()) == []   # the temporary PNG was removed


def test_disabled_draws_in_this_process(tmp_path, monkeypatch):
    monkeypatch.setattr(figures, "pid_job", _pid_job, raising=False)
    with FigureWorker(enabled=False) as fw:
        assert not fw.forked
        fw.submit("pid_job", out_dir=tmp_path)
        files, errors = fw.finish()
    assert errors == [] and files["pid"].name == f"pid-{os.getpid()}.txt"


@pytest.mark.slow
def test_an_interrupt_while_the_figures_are_drawn_ends_the_figure_process(tmp_path, monkeypatch):
    """The run returns partial at once; no figure, no temporary file, no process is left."""
    import signal

    from rotorcosim.cosim.figure_worker import _can_fork
    from rotorcosim.cosim.run import RunInterrupted, run_scenario

    if not _can_fork():
        pytest.skip("fork is not available here")

    def slow(results, spec, out_dir, **figures):
        from rotorcosim.cosim.results import atomic_write

        with atomic_write(out_dir / "orbit.png", "wb"):
            (out_dir.parent / "drawing").write_text("")
            import time as _time

            _time.sleep(60)
        return {}

    monkeypatch.setattr(figures, "run_figures_of", slow)
    previous = signal.signal(signal.SIGALRM, lambda *a: (_ for _ in ()).throw(KeyboardInterrupt))
    t0 = time.monotonic()
    try:
        monkeypatch.setattr(FigureWorker, "finish", _finish_when_drawing(FigureWorker.finish,
                                                                         tmp_path))
        with pytest.raises(RunInterrupted) as info:
            run_scenario("jeffcott", out_dir=tmp_path / "out", quiet=True)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0, 0)
        signal.signal(signal.SIGALRM, previous)
    assert time.monotonic() - t0 < 30
    assert info.value.written
    out = tmp_path / "out"
    summary = info.value.result.summary
    assert summary["status"] == "partial" and "figures" in summary["error"]
    assert sorted(p.name for p in out.iterdir()) == sorted(summary["manifest"])
    assert not (out / "orbit.png").exists()
    assert not [p for p in tmp_path.rglob("*") if p.name.endswith(".tmp")]
    with pytest.raises(ChildProcessError):
        os.waitpid(-1, os.WNOHANG)  # every child of this process was reaped


def _finish_when_drawing(finish, tmp_path):
    """``FigureWorker.finish`` interrupted (an alarm) while the figure is being drawn."""
    import signal

    def wrapped(self):
        if self.forked:
            deadline = time.monotonic() + 30
            while not (tmp_path / "drawing").exists() and time.monotonic() < deadline:
                time.sleep(0.02)
            signal.setitimer(signal.ITIMER_REAL, 0.3, 0.3)
        return finish(self)

    return wrapped


def test_a_figure_process_that_died_is_reported_not_raised(tmp_path):
    import signal

    t, cols = _columns()
    fw = FigureWorker()
    if not fw.forked:
        pytest.skip("fork is not available here")
    os.kill(fw._pid, signal.SIGKILL)
    os.waitpid(fw._pid, 0)  # gone: its end of the job pipe is closed
    fw.submit("run_figures", time=t, columns=cols, spec=SPEC, out_dir=tmp_path)
    files, errors = fw.finish()
    assert files == {} and len(errors) == 1 and "figure process" in errors[0]


def test_two_drawers_draw_side_by_side_and_answer_in_submission_order(tmp_path, monkeypatch):
    monkeypatch.setattr(figures, "pid_job", _pid_job, raising=False)
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    with FigureWorker(drawers=2) as fw:
        if not fw.forked:
            pytest.skip("fork is not available here")
        t0 = time.monotonic()
        fw.submit("pid_job", out_dir=tmp_path / "a", delay=1.0)
        fw.submit("pid_job", out_dir=tmp_path / "b", delay=1.0)
        fw.submit("no_such_figure", out_dir=tmp_path)
        files, errors = fw.finish()
        elapsed = time.monotonic() - t0
    pids = {p.name for p in tmp_path.rglob("pid-*.txt")}
    assert len(pids) == 2 and f"pid-{os.getpid()}.txt" not in pids   # two other processes
    assert elapsed < 1.9   # the two 1 s jobs ran at the same time
    assert len(errors) == 1 and "no_such_figure" in errors[0]


def test_abort_ends_the_second_drawer_too(tmp_path, monkeypatch):
    def endless(out_dir):
        from rotorcosim.cosim.results import atomic_write

        with atomic_write(out_dir / f"never-{os.getpid()}.png", "wb"):
            time.sleep(60)
        return {}

    monkeypatch.setattr(figures, "endless", endless, raising=False)
    fw = FigureWorker(drawers=2)
    if not fw.forked:
        pytest.skip("fork is not available here")
    fw.submit("endless", out_dir=tmp_path)   # one for each drawer: the first is busy
    fw.submit("endless", out_dir=tmp_path)
    deadline = time.monotonic() + 30
    while len(list(tmp_path.iterdir())) < 2 and time.monotonic() < deadline:
        time.sleep(0.02)
    pids = {int(p.name.split("-")[1].split(".")[0]) for p in tmp_path.iterdir()}
    assert len(pids) == 2 and fw._pid in pids
    (second,) = pids - {fw._pid}
    fw.abort()
    with pytest.raises(ProcessLookupError):
        os.kill(second, 0)                                   # ended and reaped
    assert list(tmp_path.iterdir()) == []                    # both temporary PNGs removed


def test_one_drawer_where_one_core_is_free(monkeypatch):
    from rotorcosim.cosim import figure_worker

    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0}, raising=False)
    assert figure_worker._drawers() == 1
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 1, 2}, raising=False)
    assert figure_worker._drawers() == 2
