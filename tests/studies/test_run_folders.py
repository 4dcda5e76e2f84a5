"""``rotorcosim run`` and its run folders: one run per folder, locks, interrupts, errors."""

from __future__ import annotations

import json
import os
import signal
import stat
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from rotorcosim.cosim.loading import load_scenario
from rotorcosim.cosim.runfolder import RunFolder, RunFolderError, is_run_folder
from rotorcosim.studies.cli import main

ROOT = Path(__file__).resolve().parents[2]


def short_fig9(tmp_path: Path, stop: str = "0.16") -> Path:
    """fig9 run to just after the actuation event (the same files as the full run)."""
    text = load_scenario("fig9").text.replace("stop_time = 0.3", f"stop_time = {stop}")
    path = tmp_path / "fig9.toml"
    path.write_text(text)
    return path


def files(folder: Path) -> set[str]:
    return {p.name for p in folder.iterdir()}


def no_leftovers(parent: Path) -> list[str]:
    """Temporary folders, temporary files and locks left next to or inside run folders."""
    return [str(p) for p in parent.rglob("*") if p.name.endswith((".tmp", ".lock"))]


def test_second_run_replaces_the_first_whole(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", "jeffcott", "--out", str(out), "-q"]) == 0
    first = files(out)
    assert first == {"results.csv", "results.h5", "summary.json", "orbit.png"}
    assert main(["run", str(short_fig9(tmp_path)), "--out", str(out), "-q"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["scenario"] == "fig9"
    # only fig9's files: its manifest lists exactly what is in the folder
    assert files(out) == set(summary["manifest"])
    assert files(out) == {"results.csv", "results.h5", "summary.json", "orbit.png",
                          "contact_force.png", "contact_spectrum.png"}
    assert summary["manifest"]["results.csv"] == (out / "results.csv").stat().st_size
    assert "tdb.f_normal" in (out / "results.csv").read_text().splitlines()[0]
    assert not no_leftovers(tmp_path)


def test_a_folder_that_is_not_a_run_is_refused_unless_forced(tmp_path, capsys):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "thesis.tex").write_text("precious")
    assert main(["run", "jeffcott", "--out", str(out), "-q"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and str(out) in err and "--force" in err, err
    assert files(out) == {"thesis.tex"}
    assert main(["run", "jeffcott", "--out", str(out), "-q", "--force"]) == 0
    assert "thesis.tex" not in files(out) and is_run_folder(out)


def test_a_run_folder_with_a_foreign_file_is_not_a_run(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", "jeffcott", "--out", str(out), "-q"]) == 0
    (out / "notes.txt").write_text("mine")
    assert not is_run_folder(out)
    assert main(["run", "jeffcott", "--out", str(out), "-q"]) == 2
    assert "not a run's" in capsys.readouterr().err


def test_force_never_replaces_the_current_folder(tmp_path, monkeypatch, capsys):
    (tmp_path / "x.txt").write_text("x")
    monkeypatch.chdir(tmp_path)
    assert main(["run", "jeffcott", "--out", ".", "-q", "--force"]) == 2
    assert (tmp_path / "x.txt").is_file()


def test_out_naming_a_file_is_one_line_before_simulating(tmp_path, capsys):
    target = tmp_path / "taken"
    target.write_text("a file")
    t0 = time.perf_counter()
    assert main(["run", "jeffcott", "--out", str(target), "-q"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == (f"error: {target}: the output folder is an existing file; expected a "
                   "folder (give another --out)")
    assert target.read_text() == "a file"
    assert time.perf_counter() - t0 < 5.0  # refused before any FMU was built or run


def test_read_only_out_is_refused_before_simulating(tmp_path, capsys, monkeypatch):
    out = tmp_path / "ro"
    out.mkdir()
    out.chmod(stat.S_IRUSR | stat.S_IXUSR)
    if os.access(out, os.W_OK):  # root writes anywhere: see what a user would
        real = os.access
        monkeypatch.setattr(os, "access", lambda p, m, **kw: False if Path(p) == out
                            else real(p, m, **kw))
    called = []
    monkeypatch.setattr("rotorcosim.cosim.run.execute_scenario",
                        lambda *a, **k: called.append(1))
    try:
        assert main(["run", "jeffcott", "--out", str(out), "-q"]) == 2
    finally:
        out.chmod(0o755)
    err = capsys.readouterr().err.strip()
    assert err == f"error: {out}: the output folder is not writable"
    assert not called


@pytest.mark.parametrize("step, message", [
    ("-1", "error: --step: expected a positive communication step in seconds, found -1.0"),
    ("0", "error: --step: expected a positive communication step in seconds, found 0.0"),
    ("nan", "error: --step: expected a positive communication step in seconds, found nan"),
    ("3e-5", "error: jeffcott.toml (with --step 3e-05): experiment.stop_time: expected a "
             "whole number of steps of 3e-05 s after start_time, found 0.2"),
])
def test_step_is_validated(tmp_path, capsys, step, message):
    out = tmp_path / "out"
    assert main(["run", "jeffcott", "--out", str(out), "-q", "--step", step]) == 2
    assert capsys.readouterr().err.strip() == message
    assert not out.exists()


def test_step_is_applied(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", "jeffcott", "--out", str(out), "-q", "--step", "5e-5"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["step"] == 5e-5 and summary["steps_done"] == 4000


def test_default_folders_differ_per_mode(tmp_path):
    from rotorcosim.studies.run_command import default_out_dir

    scn = load_scenario("fig9")
    assert default_out_dir("fig9", scn, reference=False) == Path("runs/fig9")
    assert default_out_dir("fig9", scn, reference=True) == Path("runs/fig9-reference")
    assert default_out_dir("x.ssp", scn, reference=False) == Path("runs/x-ssp")
    assert default_out_dir("dir/fig9.ssp", scn, reference=False) == Path("runs/fig9-ssp")


def test_files_get_the_umask(tmp_path, capsys):
    old = os.umask(0o022)
    try:
        out = tmp_path / "out"
        assert main(["run", "jeffcott", "--out", str(out), "-q"]) == 0
    finally:
        os.umask(old)
    assert stat.S_IMODE(out.stat().st_mode) == 0o755
    for p in out.iterdir():
        assert stat.S_IMODE(p.stat().st_mode) == 0o644, p


def test_info_survives_a_closed_pipe(jeffcott_fmu):
    proc = subprocess.run(f"'{sys.executable}' -m rotorcosim info '{jeffcott_fmu}' | head -1",
                          shell=True, capture_output=True, text=True, timeout=120)
    assert proc.stdout.startswith("model ")
    assert proc.stderr == "", proc.stderr


# ---------------------------------------------------------------------------
# concurrent runs and signals, in subprocesses

#: runs the command line; with PAUSE set, the run stops at that point (set-up:
#: instantiating the FMUs; loop: the first step) after touching MARKER
DRIVER = textwrap.dedent("""
    import os, sys, time
    from pathlib import Path
    from rotorcosim.cosim import execution, system
    pause, marker = os.environ.get("PAUSE"), Path(os.environ["MARKER"])
    def wait(real):
        def wrapped(*a, **k):
            marker.touch()
            if pause == "setup":
                time.sleep(60)
            return real(*a, **k)
        return wrapped
    if pause == "setup":
        system.System.instantiate = wait(system.System.instantiate)
    elif pause == "loop":
        execution.Execution._loop = wait(execution.Execution._loop)
    from rotorcosim.studies.cli import main
    sys.exit(main(sys.argv[1:]))
""")


def start(tmp_path, args, *, pause=None, marker="marker"):
    env = dict(os.environ, MARKER=str(tmp_path / marker), PAUSE=pause or "")
    return subprocess.Popen([sys.executable, "-c", DRIVER, *args], env=env, cwd=tmp_path,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def wait_for(path: Path, proc, timeout=300.0):
    t0 = time.monotonic()
    while not path.exists():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() - t0 < timeout
        time.sleep(0.05)


def long_jeffcott(tmp_path: Path) -> Path:
    """jeffcott for 2000 s of simulated time (minutes of wall time) on the Python loop."""
    text = load_scenario("jeffcott").text.replace("stop_time = 0.2", "stop_time = 2000.0")
    text = text.replace('algorithm = "gauss-seidel"', 'algorithm = "gauss-seidel"\n'
                        'engine = "python"')
    path = tmp_path / "long.toml"
    path.write_text(text)
    return path


def test_a_second_concurrent_run_is_refused(tmp_path):
    out = tmp_path / "out"
    first = start(tmp_path, ["run", "jeffcott", "--out", str(out), "-q"], pause="setup")
    try:
        wait_for(tmp_path / "marker", first)
        t0 = time.monotonic()
        second = subprocess.run([sys.executable, "-m", "rotorcosim", "run", "jeffcott",
                                 "--out", str(out), "-q"], capture_output=True, text=True,
                                timeout=120)
        assert time.monotonic() - t0 < 30
        assert second.returncode == 2
        assert second.stderr.strip() == (f"error: {out}: another run is writing this "
                                          "folder; wait for it to end or give another --out")
    finally:
        first.send_signal(signal.SIGINT)
        first.communicate(timeout=60)
    assert not out.exists() and not no_leftovers(tmp_path)


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_interrupt_during_setup_writes_nothing(tmp_path, sig, code):
    out = tmp_path / "out"
    assert main(["run", "jeffcott", "--out", str(out), "-q"]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    proc = start(tmp_path, ["run", str(short_fig9(tmp_path)), "--out", str(out), "-q"],
                 pause="setup")
    wait_for(tmp_path / "marker", proc)
    proc.send_signal(sig)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == code, stderr
    name = signal.Signals(sig).name
    assert stderr.strip() == (f"interrupted ({name}) before the run wrote anything: nothing "
                              f"written; {out} is unchanged")
    assert "Traceback" not in stderr
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before  # the earlier run
    assert not no_leftovers(tmp_path)


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_interrupt_mid_loop_keeps_partial_results(tmp_path, sig, code):
    out = tmp_path / "out"
    proc = start(tmp_path, ["run", str(long_jeffcott(tmp_path)), "--out", str(out), "-q"],
                 pause="loop")
    wait_for(tmp_path / "marker", proc)
    time.sleep(1.5)  # well inside the loop
    proc.send_signal(sig)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == code, stderr
    name = signal.Signals(sig).name
    assert stderr.startswith(f"interrupted ({name}): partial results (up to t = "), stderr
    assert stderr.strip().endswith(f"written to {out}, marked partial in summary.json")
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "partial"
    assert summary["error"] == f"interrupted by {name}"
    assert 0.0 < summary["reached_time"] < 2000.0
    assert files(out) == set(summary["manifest"])
    rows = (out / "results.csv").read_text().splitlines()
    assert len(rows) > 10 and float(rows[-1].split(",")[0]) == summary["reached_time"]
    assert not no_leftovers(tmp_path)


# ---------------------------------------------------------------------------
# RunFolder itself


def test_run_folder_left_without_commit_leaves_nothing(tmp_path):
    target = tmp_path / "a" / "b" / "run"
    with RunFolder(target) as rf:
        (rf.path / "results.csv").write_text("x")
    assert not (tmp_path / "a").exists()


def test_run_folder_sweeps_folders_of_killed_runs(tmp_path):
    target = tmp_path / "run"
    stale = tmp_path / ".run.abc123_z.tmp"
    stale.mkdir()
    (stale / "results.csv").write_text("half")
    other = tmp_path / ".run.x.abc123_z.tmp"  # the temporary folder of target "run.x"
    other.mkdir()
    with RunFolder(target) as rf:
        rf.commit({"status": "complete"})
    assert not stale.exists() and files(target) == {"summary.json"}
    assert other.is_dir()


def test_run_folder_lock_is_exclusive(tmp_path):
    target = tmp_path / "run"
    with RunFolder(target):
        with pytest.raises(RunFolderError, match="another run is writing this folder"):
            RunFolder(target).__enter__()
    with RunFolder(target):  # released
        pass


def test_figures_of_an_earlier_run_do_not_stay(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", str(short_fig9(tmp_path)), "--out", str(out), "-q"]) == 0
    assert {"contact_force.png", "contact_spectrum.png"} <= files(out)
    assert main(["run", "jeffcott", "--out", str(out), "-q"]) == 0
    assert files(out) == {"results.csv", "results.h5", "summary.json", "orbit.png"}


def test_a_killed_run_leaves_the_earlier_run_whole(tmp_path):
    out = tmp_path / "out"
    assert main(["run", "jeffcott", "--out", str(out), "-q"]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    proc = start(tmp_path, ["run", str(long_jeffcott(tmp_path)), "--out", str(out), "-q"],
                 pause="loop")
    wait_for(tmp_path / "marker", proc)
    time.sleep(0.5)
    proc.kill()
    proc.communicate(timeout=60)
    # the earlier run is still there, whole and consistent; the killed one left only
    # its temporary folder (and lock file), which the next run into the folder removes
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before and is_run_folder(out)
    assert main(["run", "jeffcott", "--out", str(out), "-q"]) == 0
    assert not no_leftovers(tmp_path)


def test_export_ssp_to_a_folder_is_one_line(tmp_path, capsys):
    assert main(["export-ssp", "jeffcott", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"rotorcosim: error: {tmp_path}: is a folder; expected the path of an .ssp " \
                  "or .ssd file"
