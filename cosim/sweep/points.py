"""One sweep point: what travels to a worker, how the worker runs it, what comes back.

A :class:`PointTask` carries only values: the point's scenario text, the
FMUs as :class:`~rotorcosim.cosim.sweep.ship.FileRef` (content hashes, for
``builtin:`` components built once on the client as for FMU files named by
path), the parameter values and what to return. The worker gets the FMUs
with :func:`~rotorcosim.cosim.sweep.ship.fetch` (its own cache, or the
scheduler the first time) and returns the journal record; with
``--keep-runs`` the record also holds the run's files as bytes, which the
client writes under ``points/<point>/``. Nothing on the worker refers to
a path of the client.

Example
-------
>>> from rotorcosim.cosim.sweep.points import ship_scenario_fmus
>>> from rotorcosim.cosim.sweep.ship import Shipment
>>> from rotorcosim.cosim.loading import load_scenario
>>> refs = ship_scenario_fmus(load_scenario("jeffcott"), Shipment())  # doctest: +SKIP
>>> sorted(refs)                                                      # doctest: +SKIP
['builtin:["jeffcott", {}]']
"""

from __future__ import annotations

import dataclasses
import json
import os
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from ..results import Results, atomic_write, signal_statistics
from ..scenario import Scenario, ScenarioError, parse_scenario
from .ship import FileRef, Shipment, fetch
from .store import GENERIC_COLUMNS

__all__ = ["PointTask", "run_point", "ship_scenario_fmus", "builtin_tag", "write_point_files",
           "ShippedResolver", "localize"]

_STAT_ORDER = ("max", "min", "rms", "mean", "final")

#: the files a kept run returns, in this order
RUN_FILES = ("scenario.toml", "results.csv", "results.h5", "summary.json")


def flatten_metrics(data: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested tables to ``"a.b.c"`` keys; lists become JSON text, numpy scalars Python numbers.

    Example
    -------
    >>> flatten_metrics({"passive": {"mean_N": 1650.0, "window_s": [0.1, 0.15]}, "ok": True})
    {'passive.mean_N': 1650.0, 'passive.window_s': '[0.1, 0.15]', 'ok': True}
    """
    import numpy as np

    out: dict[str, Any] = {}
    for k, v in data.items():
        name = f"{prefix}{k}"
        if isinstance(v, Mapping):
            out.update(flatten_metrics(v, name + "."))
        elif isinstance(v, np.ndarray) and v.ndim == 0:
            out[name] = v.item()
        elif isinstance(v, (np.bool_, np.integer, np.floating)):
            out[name] = v.item()
        elif isinstance(v, (list, tuple, np.ndarray)):
            out[name] = json.dumps(np.asarray(v).tolist() if isinstance(v, np.ndarray)
                                   else list(v), default=str)
        elif v is None or isinstance(v, (bool, int, float, str)):
            out[name] = v
        else:
            out[name] = str(v)
    return out


def _signal_metrics(results: Results) -> dict[str, float]:
    stats = signal_statistics(results)
    return {f"signals.{name}.{s}": st[s] for name, st in stats.items() for s in _STAT_ORDER
            if s in st}


def builtin_tag(name: str, build: Mapping[str, Any]) -> str:
    """The key of a builtin FMU: its name and build options."""
    return "builtin:" + json.dumps([name, dict(build)], sort_keys=True, default=str)


def ship_scenario_fmus(scenario: Scenario, shipment: Shipment) -> dict[str, FileRef]:
    """Build the scenario's builtin FMUs here, register every FMU; return the refs.

    Keys: :func:`builtin_tag` for ``builtin:`` components, ``"path:COMPONENT"``
    for FMU files. Raises the scenario's error for an FMU that cannot be built
    or a file that does not exist.
    """
    from ..system import resolve_builtin_fmu

    refs: dict[str, FileRef] = {}
    for cname, spec in scenario.components.items():
        key = f"components.{cname}.fmu"
        if spec.builtin is None:
            path = scenario.resolve_path(spec.fmu)
            if not path.is_file():
                raise scenario.error(key, f"FMU file '{spec.fmu}' not found (looked at "
                                          f"'{path}')")
            refs[f"path:{cname}"] = shipment.add(path)
            continue
        tag = builtin_tag(spec.builtin, spec.build)
        if tag in refs:
            continue
        try:
            refs[tag] = shipment.add(resolve_builtin_fmu(spec.builtin, **dict(spec.build)))
        except ImportError as exc:
            raise scenario.error(key, f"cannot build builtin FMUs here ({exc})") from None
        except TypeError as exc:
            raise scenario.error(f"components.{cname}.build",
                                 f"invalid build option ({exc})") from None
        except (ValueError, RuntimeError) as exc:
            raise scenario.error(key, str(exc).splitlines()[0]) from None
    return refs


@dataclass(frozen=True)
class ShippedResolver:
    """``builtin:NAME`` -> the shipped FMU (a worker never builds one)."""

    refs: Mapping[str, FileRef]

    def __call__(self, name: str, **build) -> Path:
        ref = self.refs.get(builtin_tag(name, build))
        if ref is None:
            raise RuntimeError(f"builtin:{name} with build options {build}: expected an FMU "
                               "shipped with the point, found none")
        return fetch(ref)


def localize(scn: Scenario, refs: Mapping[str, FileRef]) -> Scenario:
    """The scenario with its FMU files replaced by this process's copies (text unchanged)."""
    comps = dict(scn.components)
    for cname, spec in scn.components.items():
        ref = refs.get(f"path:{cname}")
        if ref is not None:
            comps[cname] = dataclasses.replace(spec, fmu=str(fetch(ref)))
    return dataclasses.replace(scn, components=comps)


@dataclass(frozen=True)
class PointTask:
    """Everything a worker needs to run one point (values only, no client paths).

    ``cache`` is the ``ROTORCOSIM_CACHE`` the run uses: set for workers on
    the client's machine (a local cluster), ``None`` for the worker's own.
    """

    key: str
    index: int
    point: Mapping[str, float]
    text: str
    origin: str
    name: str
    fmus: Mapping[str, FileRef]
    cache: str | None
    keep_run: bool
    signal_stats: bool


def run_point(task: PointTask) -> dict[str, Any]:
    """Run one point and reduce it to a journal record (runs on a worker).

    Every exception is caught and recorded; a dying worker is seen by the
    caller as a failed future.
    """
    if task.cache is not None:
        os.environ["ROTORCOSIM_CACHE"] = task.cache
    t0, cpu0 = time.perf_counter(), time.process_time()
    rec: dict[str, Any] = {"key": task.key, "index": task.index, "point": dict(task.point),
                           "status": "failed", "error": None, "reached_time": None,
                           "wall_time_s": None, "metrics": {}, "pid": os.getpid()}
    try:
        rec.update(_execute_point(task))
    except KeyboardInterrupt:
        raise
    except ScenarioError as exc:
        rec["error"] = str(exc)
    except Exception as exc:
        rec["error"] = f"{type(exc).__name__}: {exc}"
    rec["wall_time_s"] = time.perf_counter() - t0
    rec["cpu_time_s"] = time.process_time() - cpu0    # journal only: below wall on busy cores
    rec["finished"] = time.strftime("%Y-%m-%dT%H:%M:%S")
    return rec


def _execute_point(task: PointTask) -> dict[str, Any]:
    from ..run import _summary_hook, execute_scenario

    scn = parse_scenario(task.text, origin=task.origin, name=task.name)
    hook = _summary_hook(scn)
    results = execute_scenario(localize(scn, task.fmus), quiet=True,
                               fmu_resolver=ShippedResolver(task.fmus))
    report = getattr(results, "report", None)
    if report is not None and report.interrupted:
        raise KeyboardInterrupt
    out: dict[str, Any] = {
        "status": "partial" if results.partial else "complete",
        "error": results.error,
        "reached_time": float(results.time[-1]) if len(results) else None,
    }
    hook_out: dict[str, Any] = {}
    if hook is not None:
        try:
            hook_out = dict(hook(results, **dict(scn.summary.options)))
        except Exception as exc:
            out["status"] = "failed"
            msg = f"summary hook {scn.summary.function} failed: {type(exc).__name__}: {exc}"
            out["error"] = f"{out['error']}; {msg}" if out["error"] else msg
    metrics = flatten_metrics(hook_out)
    for k in list(metrics):
        if k in GENERIC_COLUMNS or k in ("index", "point"):
            metrics[f"summary.{k}"] = metrics.pop(k)
    if task.signal_stats:
        metrics.update(_signal_metrics(results))
    out["metrics"] = metrics
    if task.keep_run:
        out["files"] = _run_files(scn, results, out, hook_out)
    return out


def _run_files(scn: Scenario, results: Results, out: Mapping[str, Any],
               hook_out: Mapping[str, Any]) -> dict[str, bytes]:
    """The run's files, written in a temporary folder here and returned as bytes."""
    from ..results import write_csv, write_hdf5, write_summary

    with tempfile.TemporaryDirectory(prefix="rotorcosim-point-") as tmp:
        folder = Path(tmp)
        (folder / "scenario.toml").write_text(scn.text, encoding="utf-8")
        write_csv(results, folder / "results.csv")
        write_hdf5(results, folder / "results.h5")
        summary: dict[str, Any] = {"scenario": scn.name, "origin": scn.origin,
                                   "status": out["status"], "error": out["error"],
                                   "reached_time": out["reached_time"]}
        summary.update({k: v for k, v in results.metadata.items()
                        if k not in ("scenario_text", "fmus", "connections")})
        summary["fmus"] = results.metadata.get("fmus", {})
        summary["signals"] = signal_statistics(results)
        summary.update(hook_out)
        write_summary(summary, folder / "summary.json")
        return {name: (folder / name).read_bytes() for name in RUN_FILES}


def write_point_files(folder: Path, files: Mapping[str, bytes]) -> None:
    """Write a kept run's files (as returned by a worker) into ``folder``, each atomically."""
    folder.mkdir(parents=True, exist_ok=True)
    for name, data in files.items():
        if name not in RUN_FILES:
            raise ValueError(f"point files: expected names among {RUN_FILES}, found {name!r}")
        with atomic_write(folder / name, mode="wb") as fh:
            fh.write(data)
