"""The optimizer's solves and co-simulations on worker processes: local, or a Dask cluster.

Two back-ends plug into the serial code, which stays the default. On this
machine (``--workers N``), :class:`LocalPool` is a plain pool of worker
processes: it is both a ``starts_map`` and (:meth:`LocalPool.run`) a ``run``.
Its workers do nothing but solve, while a Dask worker runs its tasks beside an
event loop, heartbeats and the deserialization of each task, which made the
multi-start 9-27 % slower on 2 cores than on the pool (docs/optimization.md). On the
workers of a Dask scheduler (``--scheduler``), which share nothing with the
client but the scheduler, two strategies do the same:

* :class:`ClusterMap` is a ``starts_map`` of
  :func:`~rotorcosim.optimization.actuation.optimize_actuation`: the
  independent IPOPT starts of its first pass are solved on the workers
  (:func:`~rotorcosim.optimization.actuation.solve_start`, each task carrying
  the problem by value), the results come back in the order of the starts, so
  the optimum is the serial one.
* :class:`ClusterRunner` is a ``run`` of
  :func:`~rotorcosim.optimization.verify.verify_events`: the verification
  co-simulation runs on a worker. The scenario text travels; its FMUs (the
  builtin ones built once here) travel by content hash through
  :mod:`rotorcosim.cosim.sweep.ship`; the worker returns the results.

Example
-------
>>> from rotorcosim.cosim.sweep.ship import open_client            # doctest: +SKIP
>>> with open_client(workers=2) as (client, _local):                # doctest: +SKIP
...     r = optimize_actuation(ap, starts_map=ClusterMap(client))
"""

from __future__ import annotations

import multiprocessing
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from typing import Any, Callable, Iterable, Mapping

from ..cosim.sweep.points import ShippedResolver, localize, ship_scenario_fmus
from ..cosim.sweep.ship import FileRef, Shipment, run_on_cluster

__all__ = ["ClusterMap", "ClusterRunner", "LocalPool", "RunTask", "run_task"]


class ClusterMap:
    """``map`` on a ``distributed.Client``: results in the order of the arguments.

    A task that raises (or whose worker died more often than the scheduler
    allows) raises here, as the builtin ``map`` would.
    """

    def __init__(self, client):
        self.client = client

    def __call__(self, fn: Callable[[Any], Any], args: Iterable[Any]) -> list:
        items = list(enumerate(args))
        out: dict[int, Any] = {}
        for (i, _a), result, error in run_on_cluster(
                self.client, _Indexed(fn), items, key=lambda _ia: "rotorcosim-optimize"):
            if error is not None:
                raise error
            out[i] = result
        return [out[i] for i, _a in items]


@dataclass(frozen=True)
class _Indexed:
    """``fn`` applied to the argument of an ``(index, argument)`` pair (picklable)."""

    fn: Callable[[Any], Any]

    def __call__(self, item):
        return self.fn(item[1])


@dataclass(frozen=True)
class RunTask:
    """One co-simulation on a worker: the scenario text and its FMUs by ref."""

    text: str
    origin: str
    name: str
    fmus: Mapping[str, FileRef]


def run_task(task: RunTask):
    """Co-simulate a shipped scenario (runs on a worker); return its ``Results``."""
    from ..cosim.run import execute_scenario
    from ..cosim.scenario import parse_scenario

    scn = parse_scenario(task.text, origin=task.origin, name=task.name)
    return execute_scenario(localize(scn, task.fmus), quiet=True,
                            fmu_resolver=ShippedResolver(task.fmus))


class ClusterRunner:
    """``run(scenario) -> Results`` on a worker of ``client`` (FMUs shipped by content)."""

    def __init__(self, client):
        self.client = client

    def __call__(self, scn):
        shipment = Shipment()
        refs = ship_scenario_fmus(scn, shipment)
        task = RunTask(scn.text, scn.origin, scn.name, refs)
        for _t, result, error in run_on_cluster(self.client, run_task, [task],
                                                shipment=shipment,
                                                key=lambda _t: "rotorcosim-verify"):
            if error is not None:
                raise error
            return result
        raise RuntimeError("verification co-simulation: expected one result, found none")


def _ready() -> None:
    """Worker initializer: import the solver's modules before the first task arrives."""
    from . import actuation, verify  # noqa: F401


class LocalPool:
    """``workers`` processes of this machine for the optimizer (a ``with`` block).

    ``pool(fn, args)`` is a ``starts_map`` (results in the order of ``args``);
    ``pool.run(scenario)`` co-simulates a parsed scenario in a worker and returns
    its ``Results``. The workers are forked from a server process
    (``forkserver``: this process's threads and state are not inherited) and
    start at once, so they import the solver while this process sets the
    problem up. A task that raises raises here; a worker that dies ends the
    pool with a :class:`~rotorcosim.models.component.ComponentError` naming
    ``--workers``.
    """

    def __init__(self, workers: int):
        from ..models.component import ComponentError

        if not (isinstance(workers, int) and workers >= 1):
            raise ComponentError(f"--workers: expected an integer >= 1, found {workers!r}")
        self.workers = workers
        ctx = multiprocessing.get_context("forkserver")
        self._pool = ProcessPoolExecutor(workers, mp_context=ctx, initializer=_ready)
        for _ in range(workers):           # the pool starts a process per waiting task
            self._pool.submit(int)

    def __call__(self, fn: Callable[[Any], Any], args: Iterable[Any]) -> list:
        return self._result(lambda: list(self._pool.map(fn, args)))

    def run(self, scn):
        """``run_scenario(scn)`` (:mod:`.verify`) in a worker."""
        from .verify import run_scenario

        return self._result(lambda: self._pool.submit(run_scenario, scn).result())

    def _result(self, wait):
        from ..models.component import ComponentError

        try:
            return wait()
        except BrokenProcessPool as exc:
            raise ComponentError(f"--workers {self.workers}: a worker process ended before "
                                 f"its task was done ({exc})") from None

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)

    def __enter__(self) -> LocalPool:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
