"""A run's figures drawn in a second process while the run goes on.

Drawing a run's PNGs needs nothing of the co-simulation until the figures'
data exist, and the parent has the results to write meanwhile.
:class:`FigureWorker` forks at the start of a run: the child imports
:mod:`~rotorcosim.cosim.figures` and the renderer's modules (Pillow, or
matplotlib with ``renderer="matplotlib"``) while the parent sets up and runs
the co-simulation, then draws each job the parent hands it
(:meth:`FigureWorker.submit`, a function of :mod:`.figures` and its keyword
arguments) while the parent writes the results and computes the summary.
Where two cores are free the child forks a second drawer as soon as it has
imported them (sharing its pages): both take jobs from one queue as they
become free, so that two figures are drawn at a time once the data exist.
Each PNG is written atomically (a temporary file renamed into place);
:meth:`FigureWorker.finish` returns only when every job submitted is complete
or has failed (their answers in the order submitted), so no figure is written
after it.

The arguments of a job go through a temporary file (a pipe could fill and
block the parent while the child still imports), named on the job pipe in a
fixed-size record that enters the pipe whole, so that each drawer's read takes
one job; a run hands over its results as a view of the rows on disk
(:class:`~rotorcosim.cosim.stored.SpooledResults`), and the drawers read the
columns each figure needs a block at a time, not the whole run. Each drawer
answers each job it took on its own pipe with the files it wrote or its error.
The drawers ignore SIGINT (an interrupt stops the run, the parent decides what
to keep) and end on SIGTERM (:meth:`FigureWorker.abort`, which the child
passes on to the second drawer and waits for) leaving no temporary file
behind. Where ``fork`` is not available, or other threads run in the process,
jobs are drawn in the calling process at :meth:`submit`.

Example
-------
>>> import tempfile, pathlib, numpy as np
>>> out = pathlib.Path(tempfile.mkdtemp())
>>> with FigureWorker() as fw:                                       # doctest: +SKIP
...     fw.submit("spectrum_figures", time=np.linspace(0, 1, 101),
...               force=np.ones(101), out_dir=out)
...     files, errors = fw.finish()
"""

from __future__ import annotations

import contextlib
import os
import pickle
import signal
import tempfile
import threading
from pathlib import Path
from typing import Any

__all__ = ["FigureWorker"]


def _can_fork() -> bool:
    return hasattr(os, "fork") and os.name == "posix" and threading.active_count() == 1


class FigureWorker:
    """A forked process that imports the figure code now and draws figures when asked.

    Parameters
    ----------
    enabled:
        ``False``: no process; every job is drawn in the calling process (as
        where fork is not available).
    drawers:
        Drawing processes (default: 2 where this process may run on two or
        more cores, else 1).
    renderer:
        The renderer the jobs will use (one of
        :data:`~rotorcosim.cosim.figures.RENDERERS`): what the child imports
        before the first job comes.
    """

    def __init__(self, enabled: bool = True, drawers: int | None = None,
                 renderer: str = "pillow"):
        self._pid: int | None = None
        self._jobs = 0                      # jobs handed over
        self._local: list[tuple[str, Any]] = []
        self._spool: str | None = None
        if enabled and _can_fork():
            self._start(_drawers() if drawers is None else max(1, int(drawers)), renderer)

    @property
    def forked(self) -> bool:
        """Whether the jobs are drawn in a second process."""
        return self._pid is not None

    def _start(self, drawers: int, renderer: str) -> None:
        job_r, job_w = os.pipe()                          # one queue for every drawer
        answers = [os.pipe() for _ in range(drawers)]     # one answer pipe each
        self._spool = tempfile.mkdtemp(prefix="rotorcosim-figures-")
        pid = os.fork()
        if pid == 0:  # the child: never returns into the parent's code
            code = 1
            try:
                os.close(job_w)
                for ans_r, _ in answers:
                    os.close(ans_r)
                code = _serve_all(job_r, [ans_w for _, ans_w in answers], renderer)
            finally:
                os._exit(code)
        os.close(job_r)
        for _, ans_w in answers:
            os.close(ans_w)
        self._pid, self._job_fd = pid, job_w
        self._ans_fds = [ans_r for ans_r, _ in answers]

    def submit(self, function: str, **kwargs: Any) -> None:
        """Draw ``figures.<function>(**kwargs)`` (which returns ``{name: Path}``)."""
        if self._pid is None:
            self._local.append(_draw(function, kwargs))
            return
        try:
            fd, path = tempfile.mkstemp(dir=self._spool, suffix=".pickle")
            with os.fdopen(fd, "wb") as fh:
                pickle.dump((function, kwargs), fh, protocol=pickle.HIGHEST_PROTOCOL)
            os.write(self._job_fd, _record(self._jobs, path))
        except OSError as exc:  # the disk is full, or the process is gone (a closed pipe)
            self._local.append(("error", f"{function}: cannot hand it to the figure "
                                         f"process ({exc})"))
            return
        self._jobs += 1

    def finish(self) -> tuple[dict[str, Path], list[str]]:
        """Wait for every job; ``(files written, error messages)``.

        On an interrupt while waiting the child is ended (:meth:`abort`) first.
        """
        answers = self._local
        if self._pid is not None:
            os.close(self._job_fd)
            try:
                answers += self._answers()
            except BaseException:
                self.abort()
                raise
            self._reap()
        files: dict[str, Path] = {}
        errors: list[str] = []
        for kind, value in answers:
            if kind == "ok":
                files.update(value)
            else:
                errors.append(value)
        self._local = []
        return files, errors

    def abort(self) -> None:
        """End the child (its temporary files are removed) and wait for it."""
        if self._pid is None:
            return
        with contextlib.suppress(ProcessLookupError):
            os.kill(self._pid, signal.SIGTERM)
        for fd in (self._job_fd, *self._ans_fds):
            with contextlib.suppress(OSError):
                os.close(fd)
        self._reap()

    def _answers(self) -> list[tuple[str, Any]]:
        """The answers of the jobs handed over, in the order they were submitted."""
        got: dict[int, tuple[str, Any]] = {}
        for fd in self._ans_fds:  # each to its end: the drawer has left
            with os.fdopen(fd, "rb") as fh:
                while True:
                    try:
                        index, answer = pickle.load(fh)
                    except (EOFError, pickle.UnpicklingError):
                        break
                    got[index] = answer
        missing = ("error", "the figure process ended before drawing every figure")
        return [got.get(i, missing) for i in range(self._jobs)]

    def _reap(self) -> None:
        pid, self._pid = self._pid, None
        if pid is not None:
            _wait(pid)
        if self._spool is not None:
            import shutil

            shutil.rmtree(self._spool, ignore_errors=True)
            self._spool = None

    def __enter__(self) -> "FigureWorker":
        return self

    def __exit__(self, *exc) -> None:
        self.abort()


def _draw(function: str, kwargs: dict[str, Any]) -> tuple[str, Any]:
    """``("ok", files)`` or ``("error", message)`` of one job."""
    try:
        from . import figures

        return "ok", getattr(figures, function)(**kwargs)
    except Exception as exc:  # a figure must not lose the results
        return "error", f"{type(exc).__name__}: {exc}"


def _terminate(signum, frame):
    raise SystemExit(1)


def _wait(pid: int) -> None:
    """Wait for child ``pid`` to end (at once if it was reaped already)."""
    with contextlib.suppress(ChildProcessError):
        os.waitpid(pid, 0)


def _drawers() -> int:
    """Drawing processes for this machine: two where two cores are free to run them."""
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        cores = os.cpu_count() or 1
    return 2 if cores >= 2 else 1


#: bytes of a job on the queue: a write of at most PIPE_BUF bytes (4096 on Linux,
#: 512 by POSIX) enters a pipe whole, so each read of a drawer takes one whole job
RECORD = 512


def _record(index: int, path: str) -> bytes:
    data = f"{index}\t{path}".encode()
    if len(data) > RECORD:
        raise OSError(f"the temporary file name {path!r} is longer than {RECORD - 8} bytes")
    return data.ljust(RECORD, b"\0")


def _next_job(job_fd: int) -> tuple[int, str] | None:
    """``(index, path)`` of the next job on the queue, ``None`` once it is closed and empty."""
    data = os.read(job_fd, RECORD)
    if not data:
        return None
    index, _, path = data.rstrip(b"\0").decode().partition("\t")
    return int(index), path


def _serve_all(job_fd: int, ans_fds: list[int], renderer: str) -> int:
    """The child: import the figure code, fork a drawer per further answer pipe, draw.

    Every drawer takes its jobs from the one queue ``job_fd`` as it becomes free.
    The drawers forked after the import share its pages; each is ended with this
    process (SIGTERM) and waited for before it exits.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _terminate)
    with contextlib.suppress(Exception):  # an import error is reported by each job
        from . import figures, scenario, stored  # noqa: F401  (what a run's jobs unpickle to)

        figures.load_renderer(renderer)  # Pillow or matplotlib, while the parent runs
    drawers = []
    try:
        for i, ans_fd in enumerate(ans_fds[1:], start=1):
            pid = os.fork()
            if pid == 0:
                code = 1
                try:
                    for other in (ans_fds[0], *ans_fds[i + 1:]):  # the earlier are closed
                        os.close(other)
                    code = _serve(job_fd, ans_fd)
                finally:
                    os._exit(code)
            drawers.append(pid)
            os.close(ans_fd)
        return _serve(job_fd, ans_fds[0])
    except BaseException:
        for pid in drawers:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGTERM)
        raise
    finally:
        for pid in drawers:
            _wait(pid)


def _serve(job_fd: int, ans_fd: int) -> int:
    """A drawer's loop: draw each job it takes from the queue, answer on ``ans_fd``."""
    with os.fdopen(ans_fd, "wb") as answers:
        while (job := _next_job(job_fd)) is not None:
            index, path = job
            function = kwargs = None  # the last job's data go before the next job's come
            try:
                with open(path, "rb") as fh:
                    function, kwargs = pickle.load(fh)
                os.unlink(path)
            except Exception as exc:  # noqa: BLE001 - reported to the parent
                answer: tuple[str, Any] = ("error", f"{type(exc).__name__}: {exc}")
            else:
                answer = _draw(function, kwargs)
            pickle.dump((index, answer), answers, protocol=pickle.HIGHEST_PROTOCOL)
            answers.flush()
    return 0
