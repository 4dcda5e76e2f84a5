"""Run a callable on Dask workers that share nothing with the client but the scheduler.

The layer under :func:`rotorcosim.cosim.sweep.sweep`, usable by anything that
maps a function over many inputs on a cluster (a multi-start optimization, a
batch of verification runs):

* :class:`Shipment` (client side) registers the files the tasks need (FMUs)
  by content: SHA-256, file name and size, a :class:`FileRef`. Only refs go
  into the task arguments, never the client's paths.
* :meth:`Shipment.publish` puts each file's bytes once on the scheduler (a
  ``distributed.Variable`` named ``rotorcosim-file-<shipment>-<sha256>``);
  :meth:`Shipment.withdraw` removes them when the work is done.
* :func:`fetch` (worker side) turns a ref into a local path: the worker's own
  cache ``$ROTORCOSIM_CACHE/shipped/<sha256>/<name>`` if the file is there,
  else it asks the scheduler for the bytes (once per worker cache), checks
  the hash and writes the file atomically. In the client's own process (a
  serial run) the registered path is used as it is.
* :func:`open_client` gives a client: of a new local cluster, of a scheduler
  address, or the one passed in, and says whether its workers are local.
* :func:`run_on_cluster` maps a callable over an iterator of task arguments
  with a bounded number of tasks in flight, submitted in batches, and yields
  each ``(argument, result, exception)`` as it finishes; the client never
  holds the whole task graph.

Example
-------
>>> import tempfile, pathlib
>>> p = pathlib.Path(tempfile.mkdtemp()) / "a.fmu"
>>> _ = p.write_bytes(b"not really an FMU")
>>> s = Shipment()
>>> ref = s.add(p)
>>> ref.name, ref.size, ref.sha256[:12]
('a.fmu', 17, 'e2b8e5776a6a')
>>> fetch(ref) == p          # in the client's process: the registered file itself
True
"""

from __future__ import annotations

import hashlib
import logging
import os
import tempfile
import uuid
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator, Mapping

from ..cores import usable_cores

__all__ = ["FileRef", "Shipment", "ShipError", "fetch", "run_on_cluster", "worker_cache",
           "open_client", "LOCAL_CLUSTER_CONFIG", "DEFAULT_WINDOW"]

log = logging.getLogger("rotorcosim.cosim.sweep")

#: tasks in flight per worker thread when :func:`run_on_cluster` is not told otherwise
#: (tasks beyond the workers' threads wait on the scheduler, which hands them out as
#: threads free up; a deep window hides the client's round trip for cheap tasks)
DEFAULT_WINDOW = 64

# files registered in this process: sha256 -> path (the client's own copies)
_LOCAL: dict[str, Path] = {}


class ShipError(RuntimeError):
    """A shipped file cannot be had on this worker (not published, wrong content)."""


@dataclass(frozen=True)
class FileRef:
    """A file by content: what a task carries instead of a path.

    Attributes
    ----------
    sha256:
        Hex SHA-256 of the content.
    name:
        The file's name (kept: a worker's copy has the same name).
    size:
        Bytes.
    channel:
        The shipment the file was published with (the scheduler variable's prefix).
    """

    sha256: str
    name: str
    size: int
    channel: str

    @property
    def variable(self) -> str:
        """Name of the scheduler variable that holds the bytes."""
        return f"rotorcosim-file-{self.channel}-{self.sha256}"


def _sha256(path: Path) -> tuple[str, int]:
    h = hashlib.sha256()
    n = 0
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
            n += len(chunk)
    return h.hexdigest(), n


class Shipment:
    """The files a set of tasks needs, registered by content on the client.

    Parameters
    ----------
    channel:
        Prefix of the scheduler variables (default: a new random one, so that
        two shipments on one scheduler never remove each other's files).
    """

    def __init__(self, channel: str | None = None):
        self.channel = channel or uuid.uuid4().hex[:12]
        self._paths: dict[str, Path] = {}
        self._refs: dict[str, FileRef] = {}
        self._published: set[str] = set()

    def add(self, path: str | os.PathLike) -> FileRef:
        """Register a file; return its ref (the same ref for the same content)."""
        p = Path(path).resolve()
        if not p.is_file():
            raise ShipError(f"{p}: expected a file to ship, found none")
        sha, size = _sha256(p)
        ref = self._refs.get(sha)
        if ref is None:
            ref = self._refs[sha] = FileRef(sha, p.name, size, self.channel)
            self._paths[sha] = p
        _LOCAL[sha] = p          # the latest copy registered here (an older one may be gone)
        return ref

    @property
    def refs(self) -> list[FileRef]:
        return list(self._refs.values())

    @property
    def nbytes(self) -> int:
        """Bytes the shipment puts on the scheduler."""
        return sum(r.size for r in self._refs.values())

    def publish(self, client) -> None:
        """Put every file not yet published on the scheduler (one transfer per file)."""
        from distributed import Variable

        for sha, ref in self._refs.items():
            if sha in self._published:
                continue
            Variable(ref.variable, client=client).set(self._paths[sha].read_bytes())
            self._published.add(sha)

    def withdraw(self, client) -> None:
        """Remove the published files from the scheduler (workers keep their copies)."""
        from distributed import Variable

        for sha in list(self._published):
            try:
                Variable(self._refs[sha].variable, client=client).delete()
            except Exception as exc:  # pragma: no cover - scheduler gone: nothing to free
                log.debug("withdraw %s: %s", sha, exc)
            self._published.discard(sha)


def worker_cache() -> Path:
    """Where this process keeps shipped files: ``cache_dir() / "shipped"``."""
    from ...fmus import cache_dir

    return cache_dir() / "shipped"


def fetch(ref: FileRef, *, timeout: float = 120.0) -> Path:
    """A local path holding the content of ``ref`` (asked from the scheduler once).

    Raises
    ------
    ShipError
        The file is not published (its shipment was withdrawn) or the bytes
        received do not have the ref's hash.
    """
    local = _LOCAL.get(ref.sha256)
    if local is not None and local.is_file():
        return local
    target = worker_cache() / ref.sha256 / ref.name
    if target.is_file() and target.stat().st_size == ref.size:
        return target
    data = _ask(ref, timeout)
    if hashlib.sha256(data).hexdigest() != ref.sha256:
        raise ShipError(f"shipped file {ref.name}: expected SHA-256 {ref.sha256}, received "
                        f"{len(data)} bytes of another content")
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{ref.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, target)      # two workers writing the same file: either one wins
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return target


def _ask(ref: FileRef, timeout: float) -> bytes:
    from distributed import Variable, get_client

    try:
        client = get_client()
    except ValueError:
        raise ShipError(f"shipped file {ref.name} ({ref.sha256[:12]}): not in this "
                        f"process's cache {worker_cache()} and no Dask scheduler to ask") from None
    try:
        data = Variable(ref.variable, client=client).get(timeout=timeout)
    except TimeoutError:
        raise ShipError(f"shipped file {ref.name} ({ref.sha256[:12]}): expected it on the "
                        f"scheduler as {ref.variable}, found nothing in {timeout:g} s (the "
                        "client that shipped it has withdrawn it or gone)") from None
    if not isinstance(data, (bytes, bytearray, memoryview)):
        raise ShipError(f"shipped file {ref.name}: expected bytes from {ref.variable}, "
                        f"found {type(data).__name__}")
    return bytes(data)


#: Dask settings of the local cluster. One task per worker at a time (a worker that
#: dies takes no queued task with it); a task whose worker dies is tried on one more
#: worker (a task that was merely on the same worker then completes), then reported
#: as failed (``KilledWorker``). No dashboard (its HTTP endpoints get a free port).
#: The workers' housekeeping wakes less often: the statistical profiler (every 10 ms)
#: is off, the event-loop tick (20 ms), system monitor (0.5 s) and the nannies' memory
#: monitor (0.1 s) run every second. On a machine whose cores are all busy solving, each
#: wake-up preempts a solve: with the defaults fig9's 72 first-pass IPOPT starts took
#: 23-24 % longer on two local workers than on a plain 2-process pool, with these
#: settings 12-22 % (pairs measured one after the other; docs/optimization.md).
LOCAL_CLUSTER_CONFIG: dict[str, Any] = {"distributed.scheduler.allowed-failures": 1,
                                        "distributed.scheduler.worker-saturation": 1.0,
                                        "distributed.worker.profile.enabled": False,
                                        "distributed.admin.tick.interval": "1s",
                                        "distributed.admin.system-monitor.interval": "1s",
                                        "distributed.worker.memory.monitor-interval": "1s"}


def _default_workers() -> int:
    """One worker process per core this process may use (2 on a 2-core machine)."""
    return usable_cores()


@contextmanager
def open_client(client=None, workers: int | None = None, *,
                env: Mapping[str, str] | None = None) -> Iterator[tuple[Any, bool]]:
    """``(client, local)`` for the duration of a ``with`` block.

    Parameters
    ----------
    client:
        ``None``: a new ``LocalCluster`` of ``workers`` processes (default one
        per core), one thread each, :data:`LOCAL_CLUSTER_CONFIG`, ``env`` set in
        the workers, closed at the end; a scheduler address: a new client of
        it, closed at the end; a ``distributed.Client``: used as it is.
    local:
        True when the workers are processes of this machine started here (a
        ``LocalCluster``): they may share this process's folders.
    """
    import dask
    from distributed import Client, LocalCluster

    cluster = own = None
    try:
        if client is None:
            n = workers if workers is not None else _default_workers()
            with dask.config.set(LOCAL_CLUSTER_CONFIG):
                cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                       dashboard_address=None, silence_logs=logging.CRITICAL,
                                       scheduler_kwargs={"dashboard_address": ":0"},
                                       env=dict(env or {}))
            client = own = Client(cluster)
        elif isinstance(client, str):
            client = own = Client(client)
        yield client, isinstance(getattr(client, "cluster", None), LocalCluster)
    finally:
        if own is not None:
            own.close()
        if cluster is not None:
            cluster.close()


def _threads(client) -> int:
    try:
        return max(1, sum(client.nthreads().values()))
    except Exception:  # pragma: no cover - scheduler unreachable: submit anyway
        return 1


def _exception(fut) -> BaseException:
    try:
        exc = fut.exception()
    except BaseException as e:   # a cancelled future raises instead of returning it
        exc = e
    return exc if isinstance(exc, BaseException) else RuntimeError(f"task failed: {exc!r}")


def run_on_cluster(client, fn: Callable[[Any], Any], args: Iterable[Any], *,
                   shipment: Shipment | None = None, key: Callable[[Any], str] | None = None,
                   window: int | None = None, cancel: list | None = None
                   ) -> Iterator[tuple[Any, Any, BaseException | None]]:
    """Map ``fn`` over ``args`` on ``client``'s workers; yield results as they finish.

    Parameters
    ----------
    client:
        A ``distributed.Client``.
    fn:
        A picklable callable of one argument (importable on the workers).
    args:
        The arguments, consumed lazily: at most ``window`` tasks are in flight,
        new ones are submitted in batches of about ``window / 2`` as results
        come back.
    shipment:
        Files the arguments refer to (:class:`FileRef`); published before the
        first task, withdrawn after the last result or on any exit.
    key:
        ``key(arg)`` -> a readable prefix of the task's Dask key.
    window:
        Tasks in flight (default :data:`DEFAULT_WINDOW` per worker thread,
        at least 256).
    cancel:
        A list that gets a callable cancelling everything in flight (for a
        caller that is interrupted between two results).

    Yields
    ------
    (arg, result, None) or (arg, None, exception)
        ``exception`` is what the task raised, or ``KilledWorker`` when its
        worker died more often than the scheduler's ``allowed-failures``.
    """
    from distributed import as_completed

    if window is None:
        window = max(256, DEFAULT_WINDOW * _threads(client))
    batch = max(1, window // 2)
    it = iter(args)
    pending: dict[Any, Any] = {}
    done_input = False

    def submit(n: int) -> list:
        nonlocal done_input
        chunk = []
        for _ in range(n):
            try:
                chunk.append(next(it))
            except StopIteration:
                done_input = True
                break
        if not chunk:
            return []
        prefix = [key(a) if key else "rotorcosim-task" for a in chunk]
        keys = [f"{p}-{uuid.uuid4().hex[:8]}" for p in prefix]
        futs = client.map(fn, chunk, key=keys, pure=False)
        pending.update(zip(futs, chunk))
        return futs

    if cancel is not None:
        cancel.append(lambda: client.cancel(list(pending)))
    try:
        if shipment is not None:
            shipment.publish(client)
        # results are gathered by as_completed itself, in the client's event loop: one
        # synchronous call per batch of finished tasks, not one per task
        ac = as_completed(submit(window), with_results=True, raise_errors=False)
        for finished in ac.batches():
            for fut, value in finished:
                arg = pending.pop(fut)
                if fut.status == "finished":
                    result, error = value, None
                else:   # erred (rare): ask for the exception itself
                    result, error = None, _exception(fut)
                fut.release()
                if not done_input and len(pending) <= window - batch:
                    ac.update(submit(batch))
                yield arg, result, error
    finally:
        if pending:
            client.cancel(list(pending))
        if shipment is not None:
            shipment.withdraw(client)
