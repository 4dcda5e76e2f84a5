"""Results of a run and their files: results.csv, results.h5, summary.json.

Every file is written atomically: to a temporary file in the same folder,
flushed, then renamed over the final name with :func:`os.replace`. An
interrupted write leaves no file under the final name (and no stray
temporary). ``summary.json`` is written last; its ``status`` says whether
the run completed (``"complete"``) or stopped early (``"partial"``), as does
the ``partial`` attribute of ``results.h5``.

Long runs stream: :class:`CsvStream` and :class:`Hdf5Stream` append rows in
chunks to a temporary file during the run (the HDF5 datasets are resizable
and chunked) and rename it to the final name when closed, so memory stays
flat as simulated time grows and a final name never holds a truncated file.
:class:`RunningStatistics` gives the summary statistics without keeping the
rows.

Example
-------
>>> import numpy as np, tempfile, pathlib
>>> from rotorcosim.cosim.results import Results, write_csv, read_csv
>>> r = Results(time=np.array([0.0, 0.1]), names=("a.y",), units=("m",),
...             values=np.array([[1.0], [2.0]]))
>>> p = pathlib.Path(tempfile.mkdtemp()) / "results.csv"
>>> write_csv(r, p)
>>> p.read_text().splitlines()[0]
'time,a.y'
>>> read_csv(p)["a.y"].tolist()
[1.0, 2.0]
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import math
import os
import signal
import tempfile
import threading
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator, Mapping

import numpy as np

from .csvtext import write_rows as _write_rows

__all__ = ["Results", "atomic_write", "write_csv", "write_csv_aside", "write_hdf5", "write_summary",
           "read_csv", "read_hdf5", "signal_statistics", "amplitude_spectrum",
           "StreamWriter", "CsvStream", "Hdf5Stream", "RunningStatistics"]


@dataclass
class Results:
    """Recorded signals of one run.

    Attributes
    ----------
    time:
        Recorded times (s), shape ``(n,)``.
    names:
        Column names ``"component.variable"``.
    values:
        Shape ``(n, len(names))``.
    units:
        Unit of each column.
    partial:
        The run stopped before ``stop_time`` (error or interruption).
    error:
        Why it stopped early.
    metadata:
        Scenario text, FMU GUIDs and hashes, package version, algorithm, step...
    """

    time: np.ndarray
    names: tuple[str, ...]
    values: np.ndarray
    units: tuple[str, ...] = ()
    partial: bool = False
    error: str | None = None
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        self.time = np.asarray(self.time, dtype=float)
        self.values = np.asarray(self.values, dtype=float).reshape(len(self.time),
                                                                    len(self.names))
        self.names = tuple(self.names)
        if not self.units:
            self.units = ("",) * len(self.names)
        self._col = {n: i for i, n in enumerate(self.names)}

    def __getitem__(self, name: str) -> np.ndarray:
        """Column ``name`` (``"time"`` gives the time vector)."""
        if name == "time":
            return self.time
        if name not in self._col:
            raise KeyError(f"no recorded signal {name!r}; recorded: {list(self.names)}")
        return self.values[:, self._col[name]]

    def __contains__(self, name: str) -> bool:
        return name == "time" or name in self._col

    def __len__(self) -> int:
        return len(self.time)

    def unit(self, name: str) -> str:
        return self.units[self._col[name]]

    def column(self, name: str, rows: slice = slice(None)) -> np.ndarray:
        """Rows ``rows`` of column ``name`` (``"time"``: the times).

        For results kept on disk (:mod:`.stored`) only those rows are read.
        """
        return self[name][rows]

    def blocks(self, size: int = 8192) -> Iterator[tuple[np.ndarray, np.ndarray]]:
        """``(time, values)`` of consecutive row blocks of at most ``size`` rows."""
        for lo in range(0, len(self), size):
            yield self.time[lo:lo + size], self.values[lo:lo + size]

    def rows(self, span: tuple[float, float]) -> slice:
        """The rows of the samples in ``span`` (``span[0] <= t <= span[1]``, to rounding).

        The samples :func:`~rotorcosim.cosim.contact_metrics.window` selects, as
        a slice (times increase); read in blocks, so results on disk are not
        loaded whole.

        Example
        -------
        >>> r = Results(time=np.arange(5) * 0.1, names=("a",), values=np.arange(5.0))
        >>> r.rows((0.1, 0.3))
        slice(1, 4, None)
        """
        from .contact_metrics import window

        first = last = None
        n = len(self)
        for lo in range(0, n, ROW_BLOCK):
            hit = np.flatnonzero(window(self.column("time", slice(lo, lo + ROW_BLOCK)), span))
            if hit.size:
                first = lo + int(hit[0]) if first is None else first
                last = lo + int(hit[-1])
        return slice(0, 0) if first is None else slice(first, last + 1)


#: rows read at a time from results kept on disk (and written at a time to results.h5)
ROW_BLOCK = 32768


# ---------------------------------------------------------------------------
# atomic files


def umask_mode(mode: int = 0o666) -> int:
    """``mode`` with the process umask applied (what ``open`` would give a new file).

    Temporary files are created 0600 (:func:`tempfile.mkstemp`); result files
    renamed from them get this mode instead, so that they are as readable as
    any file the user creates.
    """
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return mode & ~int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mode & ~mask


def _mkstemp(path: Path) -> tuple[int, str]:
    """:func:`tempfile.mkstemp` next to ``path``, with the umask's mode (not 0600)."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.chmod(fd, umask_mode())
    return fd, tmp


@contextlib.contextmanager
def atomic_write(path: str | os.PathLike, mode: str = "w") -> Iterator[Any]:
    """Open a temporary file next to ``path``; rename it to ``path`` on success.

    On any exception (including KeyboardInterrupt) the temporary file is
    removed and ``path`` is left as it was.

    Example
    -------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "x.txt"
    >>> with atomic_write(p) as fh:
    ...     _ = fh.write("done")
    >>> p.read_text()
    'done'
    """
    path = Path(path)
    fd, tmp = _mkstemp(path)
    try:
        if "b" in mode:
            fh = os.fdopen(fd, mode)
        else:
            fh = os.fdopen(fd, mode, newline="", encoding="utf-8")
        with fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


@contextlib.contextmanager
def _atomic_path(path: Path) -> Iterator[Path]:
    """A temporary path next to ``path`` renamed on success (for libraries that open files)."""
    fd, tmp = _mkstemp(path)
    os.close(fd)
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


# ---------------------------------------------------------------------------
# writers


#: rows formatted and written at a time by the CSV writers
CSV_BLOCK = 8192


def _csv_header(names: tuple[str, ...]) -> bytes:
    """The header line of ``results.csv``: ``time`` and the names (``csv.writer``, UTF-8)."""
    fh = io.StringIO()
    csv.writer(fh, lineterminator="\n").writerow(("time",) + tuple(names))
    return fh.getvalue().encode("utf-8")


def _write_csv_blocks(fh, time, values) -> None:
    for i in range(0, len(time), CSV_BLOCK):
        _write_rows(fh, time[i:i + CSV_BLOCK], values[i:i + CSV_BLOCK])


def write_csv(results: Results, path: str | os.PathLike) -> None:
    """``time`` then one column per signal, full double precision (``repr``), in row blocks.

    The rows are taken block by block (:meth:`Results.blocks`): results kept
    on disk are never loaded whole. Each block is formatted in C with the
    bytes of ``repr`` (:mod:`.csvtext`).
    """
    with atomic_write(path, "wb") as fh:
        fh.write(_csv_header(results.names))
        for time, values in results.blocks(CSV_BLOCK):
            _write_rows(fh, time, values)


class CsvWrite:
    """A :func:`write_csv` started by :func:`write_csv_aside`; :meth:`wait` finishes it."""

    def __init__(self, path: Path, pid: int | None = None, pipe: int | None = None):
        self.path, self._pid, self._pipe = path, pid, pipe

    def wait(self) -> None:
        """Wait for the writer; raise ``OSError`` naming the file if it failed."""
        if self._pid is None:
            return
        pid, self._pid = self._pid, None
        with os.fdopen(self._pipe, "rb") as fh:
            message = fh.read().decode(errors="replace")
        _, status = os.waitpid(pid, 0)
        if os.waitstatus_to_exitcode(status) != 0:
            raise OSError(f"{self.path}: writing the CSV failed ({message or status})")


def write_csv_aside(results: Results, path: str | os.PathLike) -> CsvWrite:
    """Write ``results.csv`` in a forked process while the caller goes on; ``.wait()`` joins.

    Formatting every number as text is the costly part of writing results;
    on a second core it runs while the caller writes HDF5, the summary and
    the figures. The file is the same as :func:`write_csv`'s (that function
    writes it, atomically); an interrupt (SIGINT) does not stop it, and if the
    caller fails before :meth:`CsvWrite.wait` the file is still completed. Where
    ``fork`` is not available or other threads run in the process, it is
    written here and now.
    """
    path = Path(path)
    if not (hasattr(os, "fork") and os.name == "posix") or threading.active_count() > 1:
        write_csv(results, path)
        return CsvWrite(path)
    read_end, write_end = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: write, report, leave without running the parent's exit code
        code = 1
        try:
            # an interrupt stops the run, not the writing of the results it has
            signal.signal(signal.SIGINT, signal.SIG_IGN)
            os.close(read_end)
            write_csv(results, path)
            code = 0
        except BaseException as exc:  # noqa: BLE001 - reported to the parent
            with contextlib.suppress(Exception):
                os.write(write_end, f"{type(exc).__name__}: {exc}".encode()[:4000])
        finally:
            os._exit(code)
    os.close(write_end)
    return CsvWrite(path, pid, read_end)


def _json_default(o):
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serializable: {type(o).__name__}")


def write_hdf5(results: Results, path: str | os.PathLike) -> None:
    """HDF5: ``/time``, ``/signals/<name>`` (with ``unit``) and metadata attributes.

    Root attributes: ``partial``, ``error`` and every metadata entry (strings
    and numbers as they are, other values as JSON text).
    """
    import h5py

    path = Path(path)
    n = len(results)
    with _atomic_path(path) as tmp:
        with h5py.File(tmp, "w") as f:
            _column_dataset(f, "time", results, "time", n)
            g = f.create_group("signals")
            for j, name in enumerate(results.names):
                d = _column_dataset(g, name, results, name, n)
                d.attrs["unit"] = results.units[j]
            f.attrs["columns"] = json.dumps(list(results.names))
            f.attrs["partial"] = bool(results.partial)
            f.attrs["error"] = results.error or ""
            _metadata_attrs(f, results.metadata)


def _column_dataset(group, key: str, results: Results, name: str, n: int):
    """Dataset ``key`` of ``group`` holding column ``name``, written in row blocks.

    The file is byte for byte the one ``create_dataset(key, data=column)``
    writes (contiguous float64, allocated at the first write), but only a
    block of the column is in memory at a time.
    """
    d = group.create_dataset(key, shape=(n,), dtype="<f8")
    for lo in range(0, n, ROW_BLOCK):
        d[lo:lo + ROW_BLOCK] = results.column(name, slice(lo, lo + ROW_BLOCK))
    return d


def _metadata_attrs(f, metadata: Mapping[str, Any]) -> None:
    for k, v in metadata.items():
        if isinstance(v, (str, bool, int, float)) and not isinstance(v, np.ndarray):
            f.attrs[k] = v
        else:
            f.attrs[k] = json.dumps(v, default=_json_default)


# ---------------------------------------------------------------------------
# streaming


class StreamWriter:
    """Rows appended during a run to a temporary file, renamed to ``path`` on :meth:`close`.

    Subclasses implement :meth:`_open`, :meth:`_append` and :meth:`_finish`.
    The temporary file is created by :meth:`open` (the folder too, if
    needed) next to the final file, named ``.<name>.<random>.tmp``.
    """

    def __init__(self, path: str | os.PathLike, *, chunk: int = 4096):
        if isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1:
            raise ValueError(f"{type(self).__name__}: chunk: expected an integer >= 1, found "
                             f"{chunk!r}")
        self.path = Path(path)
        self.chunk = chunk
        self.tmp: Path | None = None
        self.rows = 0

    def open(self, names: tuple[str, ...], units: tuple[str, ...]) -> None:
        """Create the temporary file for signals ``names`` (with ``units``)."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = _mkstemp(self.path)
        os.close(fd)
        self.tmp = Path(tmp)
        self.names, self.units = tuple(names), tuple(units)
        try:
            self._open()
        except BaseException:
            self.abort()
            raise

    def append(self, time: np.ndarray, values: np.ndarray) -> None:
        """Append rows (``time`` shape ``(n,)``, ``values`` shape ``(n, len(names))``)."""
        if len(time):
            self._append(np.asarray(time, float), np.asarray(values, float))
            self.rows += len(time)

    def close(self, *, partial: bool = False, error: str | None = None,
              metadata: Mapping[str, Any] | None = None) -> Path:
        """Finish the file and rename it to :attr:`path` (atomic); returns the path."""
        if self.tmp is None:
            raise ValueError(f"{self.path}: the stream was not opened")
        try:
            self._finish(partial=partial, error=error, metadata=dict(metadata or {}))
            os.replace(self.tmp, self.path)
        except BaseException:
            self.abort()
            raise
        self.tmp = None
        return self.path

    def abort(self) -> None:
        """Remove the temporary file (the final name is left as it was)."""
        try:
            self._discard()
        finally:
            if self.tmp is not None:
                with contextlib.suppress(FileNotFoundError):
                    os.unlink(self.tmp)
                self.tmp = None

    def _open(self) -> None: ...

    def _append(self, time: np.ndarray, values: np.ndarray) -> None: ...

    def _finish(self, *, partial: bool, error: str | None, metadata: dict) -> None: ...

    def _discard(self) -> None:
        """Close handles without finishing (abort)."""


class CsvStream(StreamWriter):
    """``results.csv`` written row block by row block (same format as :func:`write_csv`).

    Example
    -------
    >>> import numpy as np, tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "results.csv"
    >>> s = CsvStream(p); s.open(("a.y",), ("m",))
    >>> s.append(np.array([0.0, 0.1]), np.array([[1.0], [2.0]])); _ = s.close()
    >>> read_csv(p)["a.y"].tolist()
    [1.0, 2.0]
    """

    def _open(self) -> None:
        self._fh = open(self.tmp, "wb")
        self._fh.write(_csv_header(self.names))

    def _append(self, time, values):
        _write_csv_blocks(self._fh, time, values)

    def _finish(self, *, partial, error, metadata):
        self._fh.flush()
        os.fsync(self._fh.fileno())
        self._fh.close()

    def _discard(self) -> None:
        fh = getattr(self, "_fh", None)
        if fh is not None and not fh.closed:
            fh.close()


class Hdf5Stream(StreamWriter):
    """``results.h5`` with resizable, chunked datasets (same layout as :func:`write_hdf5`).

    Example
    -------
    >>> import numpy as np, tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "results.h5"
    >>> s = Hdf5Stream(p, chunk=2); s.open(("a.y",), ("m",))
    >>> for k in range(3):
    ...     s.append(np.array([0.1 * k]), np.array([[float(k)]]))
    >>> _ = s.close(metadata={"step": 0.1})
    >>> r = read_hdf5(p); r["a.y"].tolist(), r.metadata["step"]
    ([0.0, 1.0, 2.0], 0.1)
    """

    def _open(self) -> None:
        import h5py

        # each append writes whole chunks: a chunk cache of two chunks per dataset is enough
        # (HDF5's default, 1 MiB per dataset, would only hold memory)
        self._f = h5py.File(self.tmp, "w", rdcc_nbytes=2 * 8 * self.chunk, rdcc_nslots=521)
        kw = dict(shape=(0,), maxshape=(None,), chunks=(self.chunk,), dtype="f8")
        self._time = self._f.create_dataset("time", **kw)
        g = self._f.create_group("signals")
        self._cols = []
        for name, unit in zip(self.names, self.units):
            d = g.create_dataset(name, **kw)
            d.attrs["unit"] = unit
            self._cols.append(d)
        self._f.attrs["columns"] = json.dumps(list(self.names))
        self._f.attrs["partial"] = True
        self._f.attrs["error"] = "the run is in progress"

    def _append(self, time, values):
        n0, n = self.rows, len(time)
        self._time.resize((n0 + n,))
        self._time[n0:] = time
        for j, d in enumerate(self._cols):
            d.resize((n0 + n,))
            d[n0:] = values[:, j]

    def _finish(self, *, partial, error, metadata):
        f = self._f
        f.attrs["partial"] = bool(partial)
        f.attrs["error"] = error or ""
        _metadata_attrs(f, metadata)
        f.flush()
        f.close()

    def _discard(self) -> None:
        f = getattr(self, "_f", None)
        if f is not None:
            with contextlib.suppress(Exception):
                f.close()


class RunningStatistics:
    """min/max/mean/rms/final of signals fed block by block (as :func:`signal_statistics`).

    Example
    -------
    >>> import numpy as np
    >>> rs = RunningStatistics(("a",))
    >>> rs.update(np.array([[1.0], [3.0]])); rs.update(np.array([[-2.0]]))
    >>> rs.result()["a"]["max"], rs.result()["a"]["final"]
    (3.0, -2.0)
    """

    def __init__(self, names: tuple[str, ...]):
        self.names = tuple(names)
        n = len(self.names)
        self.count = 0
        self.min = np.full(n, np.inf)
        self.max = np.full(n, -np.inf)
        self.sum = np.zeros(n)
        self.sumsq = np.zeros(n)
        self.final = np.full(n, np.nan)

    def update(self, block: np.ndarray) -> None:
        block = np.asarray(block, float)
        if not len(block):
            return
        with np.errstate(over="ignore", invalid="ignore"):
            self.min = np.minimum(self.min, block.min(axis=0))
            self.max = np.maximum(self.max, block.max(axis=0))
            self.sum += block.sum(axis=0)
            self.sumsq += (block ** 2).sum(axis=0)
        self.final = block[-1].copy()
        self.count += len(block)

    def result(self) -> dict[str, dict[str, float]]:
        if not self.count:
            return {}
        with np.errstate(over="ignore", invalid="ignore"):
            mean = self.sum / self.count
            rms = np.sqrt(self.sumsq / self.count)
        return {name: {"min": float(self.min[j]), "max": float(self.max[j]),
                       "mean": float(mean[j]), "rms": float(rms[j]),
                       "final": float(self.final[j])}
                for j, name in enumerate(self.names)}


def _pairwise_sum(read, lo: int, n: int) -> float:
    """``np.sum`` of rows ``lo:lo + n`` of a column, bit for bit, reading blocks of it.

    numpy sums a float64 array pairwise: halves (the first a multiple of 8
    long) summed apart, recursively, down to blocks of 128. Splitting the rows
    the same way down to :data:`ROW_BLOCK` and summing each piece with numpy
    gives the same floating-point result with one block in memory.
    """
    if n <= ROW_BLOCK:
        return np.add.reduce(read(lo, lo + n))
    half = n // 2
    half -= half % 8
    return _pairwise_sum(read, lo, half) + _pairwise_sum(read, lo + half, n - half)


def signal_statistics(results: Results) -> dict[str, dict[str, float]]:
    """min/max/mean/rms/final of each recorded signal (NaN-free columns).

    Equal, bit for bit, to numpy's ``min``, ``max``, ``mean``,
    ``sqrt(mean(col ** 2))`` of each whole column, computed a block of rows at
    a time (results kept on disk are never loaded whole).
    """
    out = {}
    n = len(results)
    if n == 0:
        return out
    for name in results.names:
        def read(a, b, name=name):
            return results.column(name, slice(a, b))

        with np.errstate(over="ignore", invalid="ignore"):
            lows, highs = [], []
            for lo in range(0, n, ROW_BLOCK):
                col = read(lo, lo + ROW_BLOCK)
                lows.append(np.min(col))
                highs.append(np.max(col))
            total = _pairwise_sum(read, 0, n)
            squares = _pairwise_sum(lambda a, b: read(a, b) ** 2, 0, n)
            out[name] = {"min": float(np.min(lows)), "max": float(np.max(highs)),
                         "mean": float(total / n), "rms": float(np.sqrt(squares / n)),
                         "final": float(read(n - 1, n)[0])}
    return out


def write_summary(summary: Mapping[str, Any], path: str | os.PathLike) -> None:
    """``summary.json`` (non-finite numbers written as ``null``)."""
    def clean(o):
        if isinstance(o, float) and not math.isfinite(o):
            return None
        if isinstance(o, Mapping):
            return {str(k): clean(v) for k, v in o.items()}
        if isinstance(o, (list, tuple)):
            return [clean(v) for v in o]
        return o

    with atomic_write(path) as fh:
        json.dump(clean(dict(summary)), fh, indent=2, default=_json_default)
        fh.write("\n")


# ---------------------------------------------------------------------------
# readers


def read_csv(path: str | os.PathLike) -> Results:
    """Read a ``results.csv`` back (units and metadata are not in the CSV)."""
    with open(path, newline="", encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    if not rows or rows[0][0] != "time":
        raise ValueError(f"{path}: expected a header starting with 'time'")
    names = tuple(rows[0][1:])
    data = np.array([[float(x) for x in r] for r in rows[1:]], dtype=float)
    data = data.reshape(len(rows) - 1, len(names) + 1)
    return Results(time=data[:, 0], names=names, values=data[:, 1:])


def read_hdf5(path: str | os.PathLike) -> Results:
    """Read a ``results.h5`` back, with units, partial flag and metadata."""
    import h5py

    with h5py.File(path, "r") as f:
        names = tuple(json.loads(f.attrs["columns"]))
        time = f["time"][()]
        values = np.column_stack([f["signals"][n][()] for n in names]) if names else \
            np.zeros((len(time), 0))
        units = tuple(str(f["signals"][n].attrs.get("unit", "")) for n in names)
        return Results(time=time, names=names, values=values, units=units,
                       partial=bool(f.attrs["partial"]), error=str(f.attrs["error"]) or None,
                       metadata=_file_metadata(f))


def _file_metadata(f) -> dict[str, Any]:
    """The metadata attributes of an open ``results.h5`` (JSON text decoded)."""
    meta = {}
    for k, v in f.attrs.items():
        if k in ("columns", "partial", "error"):
            continue
        if isinstance(v, bytes):
            v = v.decode()
        if isinstance(v, str) and v[:1] in "[{":
            with contextlib.suppress(ValueError):
                v = json.loads(v)
        meta[k] = v.item() if hasattr(v, "item") else v
    return meta


def amplitude_spectrum(time: np.ndarray, signal: np.ndarray, *,
                       detrend: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Single-sided amplitude spectrum of a uniformly sampled signal.

    A sinusoid ``A cos(2 pi f t)`` whose frequency is on the FFT grid gives a
    peak of height ``A`` at ``f``; the mean is removed when ``detrend``.

    Returns
    -------
    (frequency in Hz, amplitude in the signal's unit)

    Example
    -------
    >>> import numpy as np
    >>> t = np.arange(1000) * 1e-3
    >>> f, a = amplitude_spectrum(t, 2.0 * np.cos(2 * np.pi * 50 * t))
    >>> float(f[np.argmax(a)]), round(float(a.max()), 6)
    (50.0, 2.0)
    """
    t = np.asarray(time, dtype=float)
    x = np.asarray(signal, dtype=float)
    if t.size < 2 or t.size != x.size:
        raise ValueError(f"amplitude_spectrum: expected equal-length arrays of >= 2 samples, "
                         f"found {t.size} times and {x.size} values")
    dt = np.diff(t)
    if not np.allclose(dt, dt[0], rtol=1e-6, atol=0.0):
        raise ValueError("amplitude_spectrum: expected uniformly sampled times")
    if detrend:
        x = x - x.mean()
    n = x.size
    spec = np.fft.rfft(x)
    amp = np.abs(spec) / n
    amp[1:] *= 2.0
    if n % 2 == 0:
        amp[-1] /= 2.0
    return np.fft.rfftfreq(n, dt[0]), amp
