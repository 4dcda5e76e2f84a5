"""Sweeps on a real Dask cluster that shares nothing with the client but the scheduler.

A ``dask scheduler`` and two ``dask worker`` processes are started from the
command line on 127.0.0.1, each worker with an empty ``ROTORCOSIM_CACHE`` of
its own and a working directory of its own. The client's scenario, its FMU
file and the client's build cache live in one temporary folder that is
deleted as soon as the sweep's first task is on the scheduler, so a worker
that used a path of the client would fail its points. The rows must equal
those of the same sweep run serially in this process, every FMU must have
reached each worker's own cache by content hash, and no worker may build one.

Faults: a worker killed (SIGKILL) while it runs a point, a client killed
(SIGKILL) mid-sweep and resumed from the journal, points whose FMU fails or
whose summary raises.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import pytest

from rotorcosim.cosim.loading import load_scenario
from rotorcosim.cosim.sweep import read_journal, read_sweep_csv, sweep
from rotorcosim.cosim.sweep.points import ship_scenario_fmus
from rotorcosim.cosim.sweep.ship import Shipment

DASK = Path(sys.executable).with_name("dask")
FAIL_C = 88.0
pytestmark = pytest.mark.skipif(not DASK.exists(), reason="the dask command is not installed")

HOOK = '''
import numpy as np

def orbit(results, *, settle=0.0):
    p = results.metadata["fmus"]["rotor"]["parameters"]
    if p.get("c") == {fail}:
        raise ValueError("damping value marked to fail")
    r = np.hypot(results["rotor.x"], results["rotor.y"])[results.time >= settle]
    return {{"amplitude_m": float(np.mean(r)), "ripple_m": float(np.ptp(r))}}
'''.format(fail=FAIL_C)

PROBE = '''
def read_shipped(ref):
    """On a worker: the shipped file's path, its first bytes and this worker's cache."""
    from rotorcosim.cosim.sweep.ship import fetch, worker_cache

    path = fetch(ref)
    return str(path), path.read_bytes()[:2], str(worker_cache())
'''


def scenario_text(*, stop: float, step: float) -> str:
    """Two unconnected Jeffcott rotors: one ``builtin:``, one an FMU file named by path."""
    return textwrap.dedent(f"""\
        name = "cluster_sweep"
        [experiment]
        stop_time = {stop!r}
        step = {step!r}
        [components.rotor]
        fmu = "builtin:jeffcott"
        parameters = {{ e = 1.5e-4, speed = 1000.0 }}
        [components.twin]
        fmu = "fmus/twin.fmu"
        parameters = {{ e = 1e-4, speed = 700.0 }}
        [outputs]
        variables = ["rotor.x", "rotor.y", "twin.x"]
        [summary]
        function = "sweep_cluster_hook:orbit"
        options = {{ settle = 0.0 }}
        """)


def _start(cmd, *, cwd, env, log):
    fh = open(log, "wb")
    proc = subprocess.Popen(cmd, cwd=cwd, env=env, stdout=fh, stderr=subprocess.STDOUT,
                            start_new_session=True)
    proc._log = fh
    return proc


def _stop(proc, timeout=10.0):
    if proc.poll() is None:
        try:
            os.killpg(proc.pid, signal.SIGTERM)
            proc.wait(timeout)
        except (subprocess.TimeoutExpired, ProcessLookupError):
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            proc.wait(timeout)
    proc._log.close()


class Cluster:
    """A scheduler and its workers as processes of their own, on the loopback address."""

    def __init__(self, root: Path, site: Path):
        self.root, self.site = root, site
        self.procs: list[subprocess.Popen] = []
        self.workers: dict[str, Path] = {}
        self.file = root / "scheduler.json"
        env = self._env(root / "scheduler-cache")
        self.scheduler = self._run([str(DASK), "scheduler", "--host", "127.0.0.1", "--port", "0",
                                    "--no-dashboard", "--scheduler-file", str(self.file)],
                                   cwd=root, env=env, log=root / "scheduler.log")
        deadline = time.monotonic() + 30
        while not self.file.exists():
            assert self.scheduler.poll() is None, (root / "scheduler.log").read_text()
            assert time.monotonic() < deadline, "the scheduler did not start in 30 s"
            time.sleep(0.05)
        time.sleep(0.1)   # the file is written whole before the name appears? be safe
        self.address = json.loads(self.file.read_text())["address"]
        assert self.address.startswith("tcp://127.0.0.1:")

    def _env(self, cache: Path) -> dict[str, str]:
        env = {k: v for k, v in os.environ.items() if k not in ("ROTORCOSIM_CACHE",)}
        env.update(ROTORCOSIM_CACHE=str(cache), PYTHONPATH=str(self.site),
                   OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
        return env

    def _run(self, cmd, *, cwd, env, log):
        proc = _start(cmd, cwd=cwd, env=env, log=log)
        self.procs.append(proc)
        return proc

    def add_worker(self, name: str) -> subprocess.Popen:
        home = self.root / name
        (home / "cwd").mkdir(parents=True)
        (home / "cache").mkdir()
        self.workers[name] = home / "cache"
        return self._run([str(DASK), "worker", "--scheduler-file", str(self.file),
                          "--host", "127.0.0.1", "--nthreads", "1", "--no-nanny",
                          "--no-dashboard", "--name", name,
                          "--local-directory", str(home / "dask")],
                         cwd=home / "cwd", env=self._env(home / "cache"),
                         log=home / "worker.log")

    def close(self):
        for p in reversed(self.procs):
            _stop(p)


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    """The summary hook and a task function as installed code (workers' PYTHONPATH, here)."""
    d = tmp_path_factory.mktemp("site")
    (d / "sweep_cluster_hook.py").write_text(HOOK)
    (d / "sweep_cluster_probe.py").write_text(PROBE)     # a task function of a user
    sys.path.insert(0, str(d))
    yield d
    sys.path.remove(str(d))


@pytest.fixture(scope="module")
def cluster(tmp_path_factory, site):
    c = Cluster(tmp_path_factory.mktemp("cluster"), site)
    try:
        c.add_worker("w1")
        c.add_worker("w2")
        yield c
    finally:
        c.close()


@pytest.fixture(scope="module")
def client(cluster):
    from distributed import Client

    cl = Client(cluster.address, timeout=30)
    try:
        cl.wait_for_workers(2, timeout=60)
        yield cl
    finally:
        cl.close()


@pytest.fixture(scope="module")
def client_cache(tmp_path_factory):
    """A build cache of the client holding the two FMUs (built once for this module)."""
    from rotorcosim.cosim.system import resolve_builtin_fmu
    from rotorcosim.fmus import build_fmu
    from rotorcosim.models.jeffcott import jeffcott

    cache = tmp_path_factory.mktemp("client-cache")
    old = os.environ.get("ROTORCOSIM_CACHE")
    os.environ["ROTORCOSIM_CACHE"] = str(cache)
    try:
        resolve_builtin_fmu("jeffcott")
        build_fmu(jeffcott(), n_substeps=20)
    finally:
        os.environ["ROTORCOSIM_CACHE"] = old
    return cache


def _client_copies(root: Path, client_cache: Path, monkeypatch, *, stop=0.05, step=1e-4):
    """The scenario, its FMU file and a build cache of the client, all under ``root``."""
    from rotorcosim.fmus import build_fmu
    from rotorcosim.models.jeffcott import jeffcott

    cache = root / "cache"
    shutil.copytree(client_cache, cache)
    monkeypatch.setenv("ROTORCOSIM_CACHE", str(cache))
    (root / "fmus").mkdir(parents=True)
    shutil.copy(build_fmu(jeffcott(), n_substeps=20), root / "fmus" / "twin.fmu")
    scn = root / "cluster_sweep.toml"
    scn.write_text(scenario_text(stop=stop, step=step))
    return scn


def _delete_when_submitted(client, folder: Path) -> threading.Thread:
    """Delete ``folder`` as soon as the scheduler holds a task of the sweep."""
    def n_tasks(dask_scheduler):
        return sum(str(k).startswith("rotorcosim-point-") for k in dask_scheduler.tasks)

    def watch():
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not client.run_on_scheduler(n_tasks):
            time.sleep(0.005)
        shutil.rmtree(folder)

    t = threading.Thread(target=watch, daemon=True)
    t.start()
    return t


def _comparable(rows):
    return [{k: v for k, v in r.items() if not k.endswith("wall_time_s")} for r in rows]


@pytest.mark.slow
def test_sweep_on_a_cluster_sharing_nothing_equals_the_serial_sweep(tmp_path, cluster, client,
                                                                   client_cache, monkeypatch):
    root = tmp_path / "client"
    scn = _client_copies(root, client_cache, monkeypatch)
    params = {"rotor.speed": [200.0, 300.0, 600.0], "twin.c": [390.0, 780.0],
              "rotor.c": [390.0, FAIL_C]}
    serial = sweep(scn, params, out_dir=tmp_path / "serial", workers=0, signal_stats=True,
                   progress=False, plot=False)
    refs = ship_scenario_fmus(load_scenario(scn), Shipment())
    expected = sorted({f"{r.sha256}/{r.name}" for r in refs.values()})
    assert len(expected) == 2                    # the builtin FMU and the FMU file
    watcher = _delete_when_submitted(client, root)
    res = sweep(scn, params, out_dir=tmp_path / "cluster", client=client, signal_stats=True,
                keep_runs=True, progress=False, plot=False)
    watcher.join(10)
    assert not root.exists()                     # deleted while the sweep ran
    assert res.complete and res.n_run == 12
    assert _comparable(res.rows) == _comparable(serial.rows)
    assert [r["status"] for r in res.rows].count("complete") == 6
    for r in res.rows:
        if r["rotor.c"] == FAIL_C:               # the summary raised on the worker
            assert r["status"] == "failed"
            assert r["error"] == ("summary hook sweep_cluster_hook:orbit failed: ValueError: "
                                  "damping value marked to fail")
    cols, rows = read_sweep_csv(res.files["csv"])
    assert _comparable(rows) == _comparable(read_sweep_csv(serial.files["csv"])[1])
    # the points ran on both workers, none here
    pids = {rec["pid"] for rec in read_journal(res.files["journal"]).values()}
    assert len(pids) == 2 and os.getpid() not in pids
    # each worker holds the FMUs in its own cache, by content hash; it built none
    for name, cache in cluster.workers.items():
        shipped = sorted(p.relative_to(cache / "shipped").as_posix()
                         for p in (cache / "shipped").rglob("*.fmu"))
        assert shipped == expected, name
        assert not [p for p in cache.rglob("*.fmu") if "shipped" not in p.parts], name
    # --keep-runs: each run's files came back from its worker
    for r in res.rows:
        d = res.out_dir / "points" / r["point"]
        summary = json.loads((d / "summary.json").read_text())
        assert summary["status"] == r["status"]
        assert f"speed = {r['rotor.speed']!r}" in (d / "scenario.toml").read_text()
        assert (d / "results.csv").stat().st_size > 0 and (d / "results.h5").exists()
    # nothing is left on the scheduler once the sweep is done (a Variable's delete is a
    # message the scheduler handles after the sweep returns: wait for it, briefly)
    def left():
        return client.run_on_scheduler(
            lambda dask_scheduler: [k for k in dask_scheduler.extensions["variables"].variables
                                    if k.startswith("rotorcosim-file-")])

    deadline = time.monotonic() + 10.0
    while left() and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not left()


def _slow_copies(root: Path, cache: Path, monkeypatch) -> Path:
    """The scenario with points of about 0.2 s each (10 000 steps)."""
    return _client_copies(root, cache, monkeypatch, stop=0.1, step=1e-5)


def test_a_worker_killed_mid_point_loses_no_point(tmp_path, cluster, client, client_cache,
                                                  monkeypatch):
    scn = _slow_copies(tmp_path / "client", client_cache, monkeypatch)
    params = {"rotor.speed": [200.0, 300.0, 400.0, 500.0, 600.0, 700.0], "twin.c": [390.0, 780.0]}
    serial = sweep(scn, params, out_dir=tmp_path / "serial", workers=0, progress=False,
                   plot=False)
    victim = cluster.add_worker(f"victim-{tmp_path.name}")
    client.wait_for_workers(3, timeout=60)
    addr = next(a for a, w in client.scheduler_info()["workers"].items()
                if w["name"].startswith("victim"))
    assert client.run(os.getpid, workers=[addr])[addr] == victim.pid
    killed: list[str] = []

    def kill_while_running():
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            running = [k for k in client.processing(workers=[addr]).get(addr, ())
                       if str(k).startswith("rotorcosim-point-")]
            if running:
                os.kill(victim.pid, signal.SIGKILL)
                killed.append(str(running[0]))
                return
            time.sleep(0.005)

    t = threading.Thread(target=kill_while_running, daemon=True)
    t.start()
    res = sweep(scn, params, out_dir=tmp_path / "cluster", client=client, progress=False,
                plot=False)
    t.join(10)
    assert killed, "the extra worker never ran a point"
    assert victim.wait(10) == -signal.SIGKILL
    assert res.complete and not res.failed
    assert _comparable(res.rows) == _comparable(serial.rows)
    point = killed[0][len("rotorcosim-point-"):].rsplit("-", 1)[0]
    rec = read_journal(res.files["journal"])[point]
    assert rec["status"] == "complete" and rec["pid"] != victim.pid    # run again elsewhere


def test_a_killed_client_resumes_from_the_journal(tmp_path, cluster, client, client_cache,
                                                  monkeypatch):
    scn = _slow_copies(tmp_path / "client", client_cache, monkeypatch)
    speeds = "200:1000:6"
    params = {"rotor.speed": speeds, "rotor.m": [3.25, 1e-9]}
    serial = sweep(scn, params, out_dir=tmp_path / "serial", workers=0, progress=False,
                   plot=False)
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=str(cluster.site))
    proc = subprocess.Popen(
        [sys.executable, "-m", "rotorcosim.cosim.sweep", str(scn), "--param",
         f"rotor.speed={speeds}", "--param", "rotor.m=3.25,1e-9",
         "--scheduler", cluster.address, "--out", str(out), "-q"],
        env=env, start_new_session=True, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    journal = out / "sweep.jsonl"
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            if journal.exists() and len(journal.read_text().splitlines()) >= 2:
                break
            assert proc.poll() is None, proc.communicate()[0].decode()[-2000:]
            time.sleep(0.01)
        else:
            pytest.fail("no point finished in 60 s")
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
    before = read_journal(journal)
    assert 2 <= len(before) < 12, "the sweep finished before its client was killed"
    res = sweep(scn, params, out_dir=out, client=client, progress=False, plot=False)
    assert res.complete and res.n_resumed == len(before) and res.n_run == 12 - len(before)
    after = read_journal(journal)
    for key, rec in before.items():
        assert after[key] == rec                                   # not run again
    assert _comparable(res.rows) == _comparable(serial.rows)
    # the FMU fails at m = 1e-9 kg (RK4 unstable at this step): recorded with the FMU's message
    for r in res.rows:
        if r["rotor.m"] == 1e-9:
            assert r["status"] == "partial" and "fmi2Error" in r["error"], r
            assert "non-finite" in r["error"] and r["reached_time"] < 0.1
        else:
            assert r["status"] == "complete"


def test_the_shipping_layer_serves_any_callable(tmp_path, cluster, client):
    """``run_on_cluster`` + ``Shipment``: what a multi-start optimization would use."""
    from sweep_cluster_probe import read_shipped

    from rotorcosim.cosim.sweep.ship import FileRef, ShipError, fetch, run_on_cluster

    f = tmp_path / "model.fmu"
    f.write_bytes(b"PK" + os.urandom(1000))
    shipment = Shipment()
    ref = shipment.add(f)
    out = list(run_on_cluster(client, read_shipped, [ref] * 6, shipment=shipment, window=2,
                              key=lambda r: "rotorcosim-test-read"))
    assert [e for _, _, e in out] == [None] * 6
    for _, (path, head, cache), _ in out:
        assert head == b"PK" and path == f"{cache}/{ref.sha256}/model.fmu"
        assert not path.startswith(str(tmp_path))
    assert {Path(c).parent for _, (_, _, c), _ in out} <= set(cluster.workers.values())
    # withdrawn at the end: a worker that has not seen a file cannot get it any more
    other = FileRef("0" * 64, "gone.fmu", 3, shipment.channel)
    with pytest.raises(ShipError, match=r"gone.fmu \(000000000000\): expected it on the "
                                        r"scheduler as rotorcosim-file-"):
        client.submit(fetch, other, timeout=1.0, pure=False).result()
