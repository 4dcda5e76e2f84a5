"""Parameter sweeps on dask.distributed: grid, names, serial agreement, failures, resume.

A small summary hook (written into a temporary module) reduces each Jeffcott
run to its steady orbit radius, which has the closed form
``e r^2 / sqrt((1 - r^2)^2 + (2 zeta r)^2)``; the same hook kills its worker
process or raises for marked damping values, and can log every call to a
marker file (to count how often each point really ran).
"""

from __future__ import annotations

import argparse
import io
import json
import math
import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

from rotorcosim.cosim.run import run_scenario
from rotorcosim.cosim.sweep import (LOCAL_CLUSTER_CONFIG, SweepError, SweepGrid,
                                    add_sweep_parser, default_metric, main_sweep, parse_param,
                                    point_key, read_journal, read_sweep_csv, sweep,
                                    write_sweep_csv)

M, K, C, E = 3.25, 2.925e5, 390.0, 1.5e-4     # builtin jeffcott defaults (c from the scenario)
DIE_C, RAISE_C = 77.0, 88.0

HOOK = '''
import json, os
import numpy as np

def steady(results, *, settle, marker=None):
    p = results.metadata["fmus"]["rotor"]["parameters"]
    if p.get("c") == {die}:
        os._exit(7)                       # the worker process dies
    if p.get("c") == {raise_}:
        raise ValueError("damping value marked to fail")
    if marker:
        with open(marker, "a") as fh:
            fh.write(json.dumps(p, sort_keys=True) + "\\n")
    t = results.time
    r = np.hypot(results["rotor.x"], results["rotor.y"])[t >= settle]
    return {{"speed_rad_s": p["speed"],   # echoes a swept parameter
             "steady": {{"amplitude_m": float(np.mean(r)), "ripple_m": float(np.ptp(r))}},
             "samples": int(r.size), "cache": os.environ.get("ROTORCOSIM_CACHE")}}
'''.format(die=DIE_C, raise_=RAISE_C)


def scenario_text(*, stop=0.3, step=1e-4, settle=0.2, marker=None, speed=1000.0, c=C):
    opts = f'settle = {settle!r}' + (f', marker = "{marker}"' if marker else "")
    return textwrap.dedent(f"""\
        name = "jeffcott_sweep"
        [experiment]
        stop_time = {stop!r}
        step = {step!r}
        [components.rotor]
        fmu = "builtin:jeffcott"
        parameters = {{ e = {E!r}, speed = {speed!r}, c = {c!r} }}
        [outputs]
        variables = ["rotor.x", "rotor.y"]
        [summary]
        function = "sweep_test_hook:steady"
        options = {{ {opts} }}
        """)


def steady_amplitude(speed, c):
    wn = math.sqrt(K / M)
    zeta = c / (2 * math.sqrt(K * M))
    r = speed / wn
    return E * r**2 / math.sqrt((1 - r**2) ** 2 + (2 * zeta * r) ** 2)


@pytest.fixture(scope="module")
def hook_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("sweephook")
    (d / "sweep_test_hook.py").write_text(HOOK)
    old_pp = os.environ.get("PYTHONPATH")
    os.environ["PYTHONPATH"] = os.pathsep.join([str(d)] + ([old_pp] if old_pp else []))
    sys.path.insert(0, str(d))
    yield d
    sys.path.remove(str(d))
    if old_pp is None:
        os.environ.pop("PYTHONPATH", None)
    else:
        os.environ["PYTHONPATH"] = old_pp


@pytest.fixture(scope="module")
def client(hook_dir):
    import dask
    from distributed import Client, LocalCluster

    with dask.config.set(LOCAL_CLUSTER_CONFIG):
        cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=50,
                               scheduler_kwargs={"dashboard_address": ":0"})
    cl = Client(cluster)
    yield cl
    cl.close()
    cluster.close()


# ---------------------------------------------------------------------------
# grid and names (nothing runs)


def test_grid_construction():
    assert parse_param("rotor.speed=500:1500:5") == (
        "rotor.speed", (500.0, 750.0, 1000.0, 1250.0, 1500.0))
    assert parse_param("rotor.c=0:0.3:4")[1] == (0.0, 0.1, 0.2, 0.3)   # no 0.30000000000000004
    assert parse_param("events[0].rotor.beta=1.5,-2e-1")[1] == (1.5, -0.2)
    assert parse_param("rotor.k=7")[1] == (7.0,)
    g = SweepGrid.from_specs(["rotor.speed=1,2,3", "rotor.c=10,20"])
    assert g.shape == (3, 2) and g.size == 6
    pts = g.points()
    assert pts[0] == {"rotor.speed": 1.0, "rotor.c": 10.0}
    assert pts[1] == {"rotor.speed": 1.0, "rotor.c": 20.0}       # last name varies fastest
    assert pts[5] == {"rotor.speed": 3.0, "rotor.c": 20.0}
    kinds = SweepGrid.from_mapping({"rotor.k": [1.0], "components.rotor.m": [2.0],
                                    "events[2].rotor.beta": [0.0], "events[0].time": [0.1],
                                    "initial.rotor.x_pos": [1e-4],
                                    "experiment.stop_time": [0.2]}).parameters
    assert [(p.kind, p.target) for p in kinds] == [
        ("parameter", ("rotor", "k")), ("parameter", ("rotor", "m")),
        ("event", (2, "rotor.beta")), ("event-time", (0,)),
        ("initial", ("rotor.x_pos",)), ("experiment", ("stop_time",))]
    # the key depends on the values and the scenario text, not on the order of names
    k = point_key("text", pts[1])
    assert k == point_key("text", dict(reversed(list(pts[1].items()))))
    assert k != point_key("text", pts[0]) and k != point_key("text ", pts[1])


@pytest.mark.parametrize("spec, message", [
    ("rotor.speed=1:2", "expected START:STOP:N or v1,v2,..., found '1:2'"),
    ("rotor.speed=1:2:0", "expected N >= 1 points, found 0"),
    ("rotor.speed=1:2:1", "one point (N = 1) needs START == STOP"),
    ("rotor.speed=1,x", "('x' is not a number)"),
    ("rotor.speed=1,1", "expected distinct values, found [1.0] more than once"),
    ("rotor.speed=1,nan", "expected finite values"),
    ("rotor.speed", "expected NAME=START:STOP:N or NAME=v1,v2,..."),
    ("speed=1,2", "expected 'component.parameter'"),
    ("events[x].rotor.beta=1", "expected 'events[K].component.variable'"),
    ("experiment.algorithm=1", "expected one of ['experiment.start_time'"),
])
def test_bad_param_specs(spec, message):
    with pytest.raises(SweepError) as exc:
        SweepGrid.from_specs([spec])
    assert message in str(exc.value)
    assert str(exc.value).startswith(f"--param {spec.split('=')[0]}")


def test_param_given_twice():
    with pytest.raises(SweepError, match=r"rotor.c is already swept"):
        SweepGrid.from_specs(["rotor.c=1,2", "rotor.c=3"])
    with pytest.raises(SweepError, match="expected at least one"):
        SweepGrid.from_specs([])


@pytest.mark.parametrize("name, message", [
    ("rotr.k", "unknown component 'rotr'; expected one of ['rotor']; did you mean 'rotor'?"),
    ("rotor.stiffness", "component rotor has no parameter 'stiffness'"),
    ("rotor.x", "rotor.x has causality 'output', expected 'parameter'"),
    ("events[1].rotor.beta", "expected an event index < 1 (the scenario has 1 [[events]]), "
                             "found 1"),
    ("events[0].rotor.vx", "rotor.vx has causality 'output'; events can set only"),
    ("events[0].rotor.m", "variability 'fixed'; events can set only tunable parameters"),
    ("initial.rotor.nosuch", "component rotor"),
    ("initial.rotor.y", "has no settable start value"),
])
def test_unknown_names_fail_before_anything_runs(tmp_path, name, message):
    out = tmp_path / "out"
    with pytest.raises(SweepError) as exc:
        sweep("jeffcott", {name: [1.0, 2.0]}, out_dir=out, workers=0)
    assert message in str(exc.value)
    assert str(exc.value).startswith(f"parameter {name} (scenario jeffcott.toml)")
    assert not out.exists()                            # nothing was written


def test_same_value_twice_and_bad_options(tmp_path):
    with pytest.raises(SweepError, match="addresses the same value as rotor.k"):
        sweep("jeffcott", {"rotor.k": [1.0], "components.rotor.k": [2.0]},
              out_dir=tmp_path, workers=0)
    with pytest.raises(SweepError, match="workers: expected an integer >= 0, found -1"):
        sweep("jeffcott", {"rotor.k": [1.0]}, out_dir=tmp_path, workers=-1)
    assert not any(tmp_path.iterdir())


def test_cli_parser_and_errors(tmp_path, capsys):
    p = argparse.ArgumentParser(prog="rotorcosim")
    add_sweep_parser(p.add_subparsers(dest="command"))
    args = p.parse_args(["sweep", "jeffcott", "--param", "rotor.speed=500:1500:3",
                         "--param", "rotor.c=100,200", "--workers", "0",
                         "--out", str(tmp_path / "o"), "--keep-runs", "-q"])
    assert args.func is main_sweep and args.param == ["rotor.speed=500:1500:3",
                                                      "rotor.c=100,200"]
    assert args.workers == 0 and args.keep_runs and args.scheduler is None
    bad = p.parse_args(["sweep", "jeffcott", "--param", "rotor.nosuch=1,2",
                        "--out", str(tmp_path / "bad"), "-q"])
    assert main_sweep(bad) == 2
    assert "component rotor has no parameter 'nosuch'" in capsys.readouterr().err
    assert not (tmp_path / "bad").exists()


# ---------------------------------------------------------------------------
# runs


def _refuse_builds_on_this_worker():
    """Make a worker fail any FMU build and forget the build cache."""
    import rotorcosim.cosim.system as system

    def refuse(name, **options):
        raise RuntimeError(f"a worker tried to build the FMU of {name}")

    system._resolve_builtin_fmu_saved = system.resolve_builtin_fmu
    system.resolve_builtin_fmu = refuse
    os.environ["ROTORCOSIM_CACHE"] = "/nonexistent/rotorcosim-cache"


def _allow_builds_on_this_worker(cache):
    import rotorcosim.cosim.system as system

    system.resolve_builtin_fmu = system._resolve_builtin_fmu_saved
    os.environ["ROTORCOSIM_CACHE"] = cache


def test_workers_use_the_prebuilt_fmus_and_the_callers_cache(tmp_path, hook_dir, client,
                                                             fmu_cache):
    scn = tmp_path / "s.toml"
    scn.write_text(scenario_text(stop=0.02, settle=0.0))
    client.run(_refuse_builds_on_this_worker)
    try:
        res = sweep(scn, {"rotor.speed": [500.0, 600.0, 700.0, 800.0]},
                    out_dir=tmp_path / "out", client=client, progress=False, plot=False)
    finally:
        client.run(_allow_builds_on_this_worker, os.environ["ROTORCOSIM_CACHE"])
    assert [r["status"] for r in res.rows] == ["complete"] * 4, res.failed
    assert {r["cache"] for r in res.rows} == {str(fmu_cache)}


def test_sweep_on_dask_matches_serial_runs_and_analytic_orbit(tmp_path, hook_dir, client):
    scn = tmp_path / "jeffcott_sweep.toml"
    scn.write_text(scenario_text())
    speeds, dampings = [200.0, 300.0, 600.0], [390.0, 780.0]
    res = sweep(scn, {"rotor.speed": speeds, "rotor.c": dampings}, out_dir=tmp_path / "out",
                client=client, signal_stats=True, progress=False)
    assert res.complete and not res.failed and res.n_run == 6 and res.n_resumed == 0
    assert [r["index"] for r in res.rows] == list(range(6))
    # the plot metric: the first varying metric that does not echo a parameter
    assert res.metric == "steady.amplitude_m"
    assert res.files["plot"].name == "sweep_steady.amplitude_m.png"
    assert res.files["plot"].stat().st_size > 10_000
    cols = list(res.columns)
    assert cols[:8] == ["index", "point", "rotor.speed", "rotor.c", "status", "error",
                        "reached_time", "wall_time_s"]
    assert cols[8:11] == ["speed_rad_s", "steady.amplitude_m", "steady.ripple_m"]
    assert "signals.rotor.x.max" in cols
    # the points ran on the worker processes, not here
    pids = {r["pid"] for r in read_journal(res.files["journal"]).values()}
    assert os.getpid() not in pids
    # sweep.csv holds the same table
    csv_cols, csv_rows = read_sweep_csv(res.files["csv"])
    assert csv_cols == cols and csv_rows == res.rows
    for row in res.rows:
        speed, c = row["rotor.speed"], row["rotor.c"]
        # the swept values really reached the FMU: closed-form steady orbit radius
        exact = steady_amplitude(speed, c)
        assert row["steady.amplitude_m"] == pytest.approx(exact, rel=1e-4)
        assert row["steady.ripple_m"] < 1e-4 * exact                  # a circular orbit
        assert row["reached_time"] == 0.3 and row["samples"] == 1001
        # an independent serial run of the same point, through a scenario file of its own
        one = tmp_path / f"point_{speed}_{c}.toml"
        one.write_text(scenario_text(speed=speed, c=c))
        summary = run_scenario(one, out_dir=tmp_path / one.stem, quiet=True, plots=False).summary
        assert row["steady.amplitude_m"] == summary["steady"]["amplitude_m"]
        assert row["steady.ripple_m"] == summary["steady"]["ripple_m"]
        for sig in ("rotor.x", "rotor.y"):
            for stat in ("max", "min", "rms", "mean", "final"):
                assert row[f"signals.{sig}.{stat}"] == summary["signals"][sig][stat]
    amp = res.grid_values("steady.amplitude_m")
    assert amp.shape == (3, 2)
    assert np.argmax(amp[:, 0]) == 1       # resonance at wn = 300 rad/s, lightly damped
    assert amp[1, 0] > amp[1, 1]           # more damping, smaller resonant orbit


def test_event_time_and_experiment_sweeps_serial(tmp_path):
    bar = io.StringIO()
    res = sweep("jeffcott", {"experiment.stop_time": [0.1, 0.15, 0.2]},
                out_dir=tmp_path / "a", workers=0, progress=True, progress_stream=bar)
    assert [r["reached_time"] for r in res.rows] == [0.1, 0.15, 0.2]
    lines = bar.getvalue().split("\r")
    assert lines[1].startswith("[------------------------] 0/3 points | 0 failed")
    assert lines[-1].startswith("[########################] 3/3 points | 0 failed")
    assert res.files["plot"].exists()                                   # a line plot
    # the phase event: a later event leaves the orbit as it was for longer
    ev = sweep("jeffcott", {"events[0].rotor.beta": [0.0, 1.5707963267948966]},
               out_dir=tmp_path / "b", workers=0, progress=False, plot=False)
    base = sweep("jeffcott", {"events[0].time": [0.2]}, out_dir=tmp_path / "c", workers=0,
                 progress=False, plot=False)
    # beta = 0 at 0.1 s is the same as no phase change, i.e. the event at the very end
    f0, f90 = (r["signals.rotor.x.final"] for r in ev.rows)
    assert f0 == pytest.approx(base.rows[0]["signals.rotor.x.final"], rel=1e-9)
    assert abs(f90 - f0) > 1e-5


@pytest.mark.slow
def test_failed_points_are_recorded_and_the_sweep_goes_on(tmp_path, hook_dir):
    """Out-of-bounds value, FMU error, exception in a worker, dying worker; own local cluster."""
    scn = tmp_path / "s.toml"
    scn.write_text(scenario_text(stop=0.05, settle=0.0))
    res = sweep(scn, {"rotor.k": [K, 1e12], "rotor.c": [C, DIE_C, RAISE_C]},
                out_dir=tmp_path / "out", workers=2, progress=False)
    assert res.complete and res.n_run == 6
    by = {(r["rotor.k"], r["rotor.c"]): r for r in res.rows}
    assert by[K, C]["status"] == "complete" and by[K, C]["error"] is None
    assert by[K, C]["steady.amplitude_m"] > 0
    fmu = by[1e12, C]                       # RK4 unstable at this stiffness: the FMU fails
    assert fmu["status"] == "partial" and "fmi2Error" in fmu["error"]
    assert "non-finite" in fmu["error"] and fmu["reached_time"] < 0.05
    for k in (K, 1e12):
        died = by[k, DIE_C]
        assert died["status"] == "failed"
        assert "the worker process died while running this point (KilledWorker" in died["error"]
        raised = by[k, RAISE_C]
        assert raised["status"] == "failed"
        assert ("summary hook sweep_test_hook:steady failed: ValueError: damping value marked "
                "to fail") in raised["error"]
    grid = res.grid_values("steady.amplitude_m")
    assert np.isfinite(grid[0, 0]) and np.isnan(grid).sum() == 5
    assert res.files["plot"].exists()
    # a value outside the parameter's bounds, serially in this process
    res = sweep(scn, {"rotor.m": [M, -1.0]}, out_dir=tmp_path / "m", workers=0, progress=False)
    ok, bad = res.rows
    assert ok["status"] == "complete"
    assert bad["status"] == "failed" and bad["reached_time"] is None
    assert bad["error"] == (f"{scn}: components.rotor.parameters.m: rotor.m: expected a value "
                            "in [1e-09, 1000000000.0] kg, found -1.0")


def test_kill_and_resume(tmp_path, hook_dir, client, fmu_cache):
    marker = tmp_path / "runs.txt"
    scn = tmp_path / "s.toml"
    scn.write_text(scenario_text(stop=0.25, step=1e-5, settle=0.2, marker=marker))
    out = tmp_path / "out"
    speeds = "200:1100:10"
    env = dict(os.environ, ROTORCOSIM_CACHE=str(fmu_cache))
    proc = subprocess.Popen(
        [sys.executable, "-m", "rotorcosim.cosim.sweep", str(scn), "--param",
         f"rotor.speed={speeds}", "--workers", "1", "--out", str(out), "-q"],
        env=env, start_new_session=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    journal = out / "sweep.jsonl"
    reads = 0
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            if (out / "sweep.csv").exists():
                cols, rows = read_sweep_csv(out / "sweep.csv")   # always a whole table
                assert cols[:3] == ["index", "point", "rotor.speed"]
                reads += 1
            if journal.exists() and len(journal.read_text().splitlines()) >= 2:
                break
            assert proc.poll() is None, proc.communicate()
            time.sleep(0.02)
        else:
            pytest.fail("no point finished in 120 s")
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    assert reads > 0
    before = read_journal(journal)
    assert 2 <= len(before) < 10, "the sweep finished before it was killed"
    res = sweep(scn, {"rotor.speed": speeds}, out_dir=out, client=client, progress=False)
    assert res.complete and not res.failed
    assert res.n_resumed == len(before) and res.n_run == 10 - len(before)
    after = read_journal(journal)
    assert set(after) == {r["point"] for r in res.rows} and len(after) == 10
    for key, rec in before.items():
        assert after[key] == rec                                 # not run again
    runs: dict[float, int] = {}
    for line in marker.read_text().splitlines():
        speed = json.loads(line)["speed"]
        runs[speed] = runs.get(speed, 0) + 1
    for key, rec in before.items():
        assert runs[rec["point"]["rotor.speed"]] == 1
    assert sorted(runs) == [r["rotor.speed"] for r in res.rows]
    # a point in flight at the kill may have run twice, nothing else
    assert sum(runs.values()) <= 10 + 1
    cols, rows = read_sweep_csv(out / "sweep.csv")
    assert rows == res.rows
    for r in rows:
        assert r["steady.amplitude_m"] == pytest.approx(
            steady_amplitude(r["rotor.speed"], C), rel=1e-4)


def test_keep_runs_and_resume_without_rerun(tmp_path, client):
    out = tmp_path / "out"
    res = sweep("jeffcott", {"rotor.speed": [800.0, 900.0]}, out_dir=out, client=client,
                keep_runs=True, progress=False, plot=False)
    for r in res.rows:
        d = out / "points" / r["point"]
        summary = json.loads((d / "summary.json").read_text())
        assert summary["status"] == "complete"
        assert summary["signals"]["rotor.x"]["max"] == r["signals.rotor.x.max"]
        assert f"speed = {r['rotor.speed']!r}" in (d / "scenario.toml").read_text()
        assert (d / "results.csv").exists() and (d / "results.h5").exists()
    again = sweep("jeffcott", {"rotor.speed": [800.0, 900.0, 1000.0]}, out_dir=out,
                  client=client, progress=False, plot=False)
    assert again.n_resumed == 2 and again.n_run == 1 and len(again.rows) == 3
    assert again.rows[:2] == res.rows
    assert len((out / "sweep.jsonl").read_text().splitlines()) == 3


def test_torn_journal_line_is_ignored(tmp_path):
    out = tmp_path / "out"
    res = sweep("jeffcott", {"rotor.speed": [800.0, 900.0]}, out_dir=out, workers=0,
                progress=False, plot=False)
    j = out / "sweep.jsonl"
    lines = j.read_text().splitlines(keepends=True)
    j.write_text(lines[0] + lines[1][: len(lines[1]) // 2])      # killed mid-write
    again = sweep("jeffcott", {"rotor.speed": [800.0, 900.0]}, out_dir=out, workers=0,
                  progress=False, plot=False)
    assert again.n_resumed == 1 and again.n_run == 1
    assert [r["signals.rotor.x.max"] for r in again.rows] == \
        [r["signals.rotor.x.max"] for r in res.rows]
    assert len(read_journal(j)) == 2


def test_nothing_left_to_run_starts_no_cluster(tmp_path, monkeypatch):
    import distributed

    out = tmp_path / "out"
    first = sweep("jeffcott", {"rotor.speed": [800.0, 900.0]}, out_dir=out, workers=0,
                  progress=False, plot=False)

    def no_cluster(*args, **kwargs):
        raise AssertionError("a cluster was started with nothing to run")

    monkeypatch.setattr(distributed, "LocalCluster", no_cluster)
    again = sweep("jeffcott", {"rotor.speed": [900.0, 800.0]}, out_dir=out, workers=2,
                  progress=False, plot=False)
    assert again.n_run == 0 and again.n_resumed == 2
    assert [r["rotor.speed"] for r in again.rows] == [900.0, 800.0]     # the new grid order
    assert [r["signals.rotor.x.max"] for r in again.rows] == \
        [r["signals.rotor.x.max"] for r in reversed(first.rows)]


def test_sweep_csv_is_written_atomically(tmp_path):
    p = tmp_path / "sweep.csv"
    write_sweep_csv(p, ["index", "a", "ok"], [{"index": 0, "a": 0.1, "ok": True}])
    before = p.read_bytes()

    class Boom:
        def __str__(self):
            raise RuntimeError("disk full")

    rows = [{"index": i, "a": 0.5 * i} for i in range(1000)] + [{"index": 1000, "a": Boom()}]
    with pytest.raises(RuntimeError, match="disk full"):
        write_sweep_csv(p, ["index", "a", "ok"], rows)
    assert p.read_bytes() == before                        # the old table, whole
    assert sorted(x.name for x in tmp_path.iterdir()) == ["sweep.csv"]   # no temporary left
    assert read_sweep_csv(p) == (["index", "a", "ok"], [{"index": 0, "a": 0.1, "ok": True}])


def test_point_keys_read_back_as_text(tmp_path):
    """A point key is 16 hex digits: some are all decimal digits, some read as a float."""
    p = tmp_path / "sweep.csv"
    rows = [{"index": 0, "point": "55101141439400e0", "status": "complete", "a": 1.5},
            {"index": 1, "point": "0123456789012345", "status": "failed", "a": 2.0}]
    write_sweep_csv(p, ["index", "point", "status", "a"], rows)
    assert read_sweep_csv(p) == (["index", "point", "status", "a"], rows)


def test_default_metric_rules():
    rows = [{"status": "complete", "p": 1.0, "t.wall_time_s": 0.3, "same": 2.0, "echo": 1.0,
             "name": "x", "hit": True},
            {"status": "complete", "p": 2.0, "t.wall_time_s": 0.1, "same": 2.0, "echo": 2.0,
             "name": "y", "hit": False},
            {"status": "failed", "p": 3.0}]
    cols = ["index", "point", "p", "status", "t.wall_time_s", "same", "echo", "name", "hit"]
    assert default_metric(cols, rows, ["p"]) == "hit"
    assert default_metric(cols[:7], rows, ["p"]) == "same"     # nothing varies: first numeric
    assert default_metric(cols[:4], rows, ["p"]) is None
