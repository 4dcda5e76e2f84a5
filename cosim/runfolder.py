"""Run folders: one run per folder, written aside and moved into place whole.

A run writes its files into a fresh temporary folder next to the target
(``.<name>.<random>.tmp``); :meth:`RunFolder.commit` writes the manifest into
``summary.json`` and moves the folder into place, replacing an earlier run
whole. The target is checked before anything runs (:meth:`RunFolder.check`):

- it must not be a file, and its parent (and the target, if it exists) must be
  writable;
- an existing folder must be empty or hold one earlier run: a ``summary.json``
  whose ``manifest`` lists every file in the folder (or, for folders of earlier
  releases, a ``summary.json`` beside ``results.*`` and PNGs only). Any other
  content is refused unless ``force=True``, which replaces the folder whole;
- a lock (``.<name>.lock`` next to the target, held with ``flock`` for the
  whole run) makes a second concurrent run into the same target fail at once.

Every failure is a :class:`RunFolderError` with a one-line message naming the
folder. Files and folders get the user's umask.

Example
-------
>>> import pathlib, tempfile
>>> from rotorcosim.cosim.runfolder import RunFolder
>>> target = pathlib.Path(tempfile.mkdtemp()) / "run"
>>> with RunFolder(target) as rf:
...     _ = (rf.path / "results.csv").write_text("time\\n0.0\\n")
...     _ = rf.commit({"status": "complete"})
>>> sorted(p.name for p in target.iterdir())
['results.csv', 'summary.json']
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import re
import shutil
import tempfile
from pathlib import Path
from typing import Any, Mapping

from .results import umask_mode, write_summary

__all__ = ["RunFolder", "RunFolderError", "MANIFEST_KEY", "is_run_folder", "interrupt_signals",
           "blocked_signals"]

#: the key of ``summary.json`` that lists the run's files
MANIFEST_KEY = "manifest"
#: files a run of an earlier release (no manifest) may hold
_LEGACY = re.compile(r"^(results\.(csv|h5)|summary\.json|[A-Za-z0-9_.-]+\.png)$")


class RunFolderError(OSError):
    """The output folder cannot take this run; ``str`` is one line naming the folder."""

    def __init__(self, message: str):
        super().__init__(message)
        self.message = message

    def __str__(self) -> str:
        return self.message


def _files(folder: Path) -> list[str]:
    """Every file under ``folder``, as POSIX paths relative to it (sorted)."""
    return sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*")
                  if not p.is_dir())


def is_run_folder(folder: str | os.PathLike) -> bool:
    """Whether ``folder`` holds exactly one run (and nothing else)."""
    folder = Path(folder)
    summary = folder / "summary.json"
    try:
        data = json.loads(summary.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    if not isinstance(data, dict):
        return False
    present = _files(folder)
    listed = data.get(MANIFEST_KEY)
    if isinstance(listed, Mapping):
        return set(present) <= set(listed) | {"summary.json"}
    # a folder of an earlier release: a summary beside result files and figures only
    return "status" in data and all(_LEGACY.match(f) for f in present)


class RunFolder:
    """The output folder of one run (see the module docstring).

    Parameters
    ----------
    target:
        The folder the run ends up in.
    force:
        Replace a folder whose content is not a run's (deleted whole).

    Use as a context manager: entering checks the target and takes the lock,
    leaving without :meth:`commit` removes the temporary folder (the target is
    then as it was) and releases the lock.
    """

    def __init__(self, target: str | os.PathLike, *, force: bool = False):
        self.target = Path(target)
        self.force = force
        self._tmp: Path | None = None
        self._lock_fd: int | None = None
        self._lock_path = self.target.parent / f".{self.target.name}.lock"
        #: parent folders this run created (removed again if it writes nothing)
        self._created: list[Path] = []
        self.committed = False

    # -- checks and lock -------------------------------------------------------
    def check(self) -> None:
        """Raise :class:`RunFolderError` if the run could not be written to the target."""
        t = self.target
        if t.name in ("", ".", ".."):
            raise RunFolderError(f"{t}: expected a folder name for the run, found {str(t)!r}")
        if t.exists() and not t.is_dir():
            raise RunFolderError(f"{t}: the output folder is an existing file; expected a "
                                 "folder (give another --out)")
        parent = self._existing_parent()
        if not parent.is_dir():
            raise RunFolderError(f"{t}: cannot create the output folder: {parent} is a file")
        if not os.access(parent, os.W_OK | os.X_OK):
            raise RunFolderError(f"{t}: cannot write the output folder: {parent} is not "
                                 "writable")
        if t.is_dir():
            if not os.access(t, os.W_OK | os.X_OK):
                raise RunFolderError(f"{t}: the output folder is not writable")
            if any(t.iterdir()) and not is_run_folder(t):
                if not self.force:
                    raise RunFolderError(f"{t}: the output folder holds files that are not "
                                         "a run's; give an empty or new folder, or --force "
                                         "to replace it")
                self._check_forced(t)

    @staticmethod
    def _check_forced(t: Path) -> None:
        here = Path.cwd().resolve()
        real = t.resolve()
        if real == here or real in here.parents or real == Path.home().resolve():
            raise RunFolderError(f"{t}: refusing to replace the current folder, one of its "
                                 "parents or the home folder, even with --force")

    def _existing_parent(self) -> Path:
        p = self.target.parent if str(self.target.parent) else Path(".")
        while not p.exists() and p != p.parent:
            p = p.parent
        return p

    def _lock(self) -> None:
        missing = []
        p = self.target.parent
        while not p.exists() and p != p.parent:
            missing.append(p)
            p = p.parent
        self.target.parent.mkdir(parents=True, exist_ok=True)
        self._created = missing or self._created
        try:
            import fcntl
        except ImportError:  # pragma: no cover - no flock: exclusive creation instead
            fcntl = None
        flags = os.O_RDWR | os.O_CREAT | (0 if fcntl else os.O_EXCL)
        try:
            fd = os.open(self._lock_path, flags, 0o666)
        except FileExistsError:  # pragma: no cover - platforms without flock
            raise RunFolderError(f"{self.target}: another run is writing this folder "
                                 f"(lock {self._lock_path})") from None
        if fcntl is not None:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as exc:
                os.close(fd)
                if exc.errno in (errno.EAGAIN, errno.EACCES, errno.EWOULDBLOCK):
                    raise RunFolderError(f"{self.target}: another run is writing this "
                                         "folder; wait for it to end or give another "
                                         "--out") from None
                raise
            try:  # the lock file of a run that just ended may have been unlinked
                same = os.stat(self._lock_path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if not same:
                os.close(fd)
                return self._lock()
        self._lock_fd = fd

    def _unlock(self) -> None:
        if self._lock_fd is None:
            return
        with contextlib.suppress(OSError):
            os.unlink(self._lock_path)
        os.close(self._lock_fd)
        self._lock_fd = None

    def _sweep_stale(self) -> None:
        """Remove temporary folders of runs into this target that were killed."""
        # exactly the names mkdtemp gave this target's folders (not another target's
        # ".<name>.x.<random>.tmp", whose run may be going on)
        mine = re.compile(rf"^\.{re.escape(self.target.name)}\.[a-z0-9_]{{8}}(\.old)?\.tmp$")
        for p in self.target.parent.iterdir():
            if mine.match(p.name) and p.is_dir() and p != self._tmp:
                shutil.rmtree(p, ignore_errors=True)

    # -- the temporary folder ------------------------------------------------
    @property
    def path(self) -> Path:
        """The temporary folder the run writes into (created on first use)."""
        if self._tmp is None:
            tmp = Path(tempfile.mkdtemp(dir=self.target.parent,
                                        prefix=f".{self.target.name}.", suffix=".tmp"))
            os.chmod(tmp, umask_mode(0o777))
            self._tmp = tmp
        return self._tmp

    def commit(self, summary: Mapping[str, Any]) -> dict[str, Any]:
        """Write ``summary.json`` with the manifest, then move the folder into place.

        Returns the summary as written (with ``manifest``: file -> size in bytes).
        """
        folder = self.path
        manifest = {f: (folder / f).stat().st_size for f in _files(folder)
                    if f != "summary.json"}
        data = dict(summary)
        data[MANIFEST_KEY] = {**manifest, "summary.json": None}
        write_summary(data, folder / "summary.json")
        old = None
        if self.target.exists():
            old = Path(tempfile.mkdtemp(dir=self.target.parent,
                                        prefix=f".{self.target.name}.", suffix=".old.tmp"))
            os.replace(self.target, old / "run")
        os.replace(folder, self.target)
        self._tmp = None
        self.committed = True
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
        return data

    def discard(self) -> None:
        """Remove the temporary folder (the target stays as it was)."""
        if self._tmp is not None:
            shutil.rmtree(self._tmp, ignore_errors=True)
            self._tmp = None

    def __enter__(self) -> "RunFolder":
        self.check()
        self._lock()
        try:
            self.check()  # again under the lock: another run may have just finished
            self._sweep_stale()
        except BaseException:
            self._unlock()
            raise
        return self

    def __exit__(self, *exc) -> None:
        try:
            if not self.committed:
                self.discard()
        finally:
            self._unlock()
            if not self.committed:
                for p in self._created:  # innermost first
                    with contextlib.suppress(OSError):
                        p.rmdir()


# ---------------------------------------------------------------------------
# signals

#: the signal that ended the run, set by :func:`interrupt_signals` (``None``: none)
last_signal: int | None = None


@contextlib.contextmanager
def interrupt_signals():
    """Turn SIGTERM (and SIGINT) into ``KeyboardInterrupt`` while the block runs.

    The number of the first signal is kept in :data:`last_signal`, so that the
    caller can exit with ``128 + signal`` (130 for SIGINT, 143 for SIGTERM); a
    second signal interrupts again (e.g. the writing of partial results). Only
    the main thread can install handlers; elsewhere this does nothing.
    """
    import signal
    import threading

    global last_signal
    last_signal = None
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        global last_signal
        if last_signal is None:
            last_signal = signum  # the first one says how the run ended
        raise KeyboardInterrupt  # a second one stops the writing of partial results too

    old = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)


@contextlib.contextmanager
def blocked_signals():
    """Hold SIGINT and SIGTERM back while the block runs (delivered after it)."""
    import signal
    import threading

    if (not hasattr(signal, "pthread_sigmask")
            or threading.current_thread() is not threading.main_thread()):
        yield
        return
    sigs = {signal.SIGINT, signal.SIGTERM}
    old = signal.pthread_sigmask(signal.SIG_BLOCK, sigs)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)
