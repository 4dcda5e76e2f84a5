"""Results kept on disk: rows spooled during a run, and views that read columns on demand.

A run's rows do not stay in memory. :class:`ColumnSpool` is a stream writer
(for a :class:`~rotorcosim.cosim.observers.StreamingObserver`) that appends
every chunk of rows to one raw float64 file per column in a hidden folder of
the run; :class:`SpooledResults` and :class:`StoredResults` (``results.h5``)
are :class:`~rotorcosim.cosim.results.Results` whose columns are read from
their file when asked for (``results[name]``, ``results.time``), a row range
at a time with :meth:`~rotorcosim.cosim.results.Results.column`, so that
writing the files, the summary statistics, the summary hooks and the figures
hold a column (or a block of rows) at a time, never every row of the run.

Example
-------
>>> import numpy as np, tempfile, pathlib
>>> folder = pathlib.Path(tempfile.mkdtemp()) / ".rows"
>>> spool = ColumnSpool(folder); spool.open(("a.y",), ("m",))
>>> spool.append(np.array([0.0, 0.1]), np.array([[1.0], [2.0]])); spool.finish()
>>> r = SpooledResults(spool)
>>> len(r), r["a.y"].tolist(), r.column("time", slice(1, 2)).tolist()
(2, [1.0, 2.0], [0.1])
>>> spool.remove()
"""

from __future__ import annotations

import contextlib
import json
import shutil
from pathlib import Path
from typing import Any, Iterator, Mapping

import numpy as np

from .results import Results, _file_metadata

__all__ = ["ColumnSpool", "SpooledResults", "StoredResults"]


class ColumnSpool:
    """Rows appended during a run to raw float64 files, one per column, in ``folder``.

    A stream writer for :class:`~rotorcosim.cosim.observers.StreamingObserver`
    (``open``, ``append``); :meth:`finish` closes the files for reading,
    :meth:`remove` (or :meth:`abort`) deletes the folder.
    """

    def __init__(self, folder: str | Path):
        self.folder = Path(folder)
        self.rows = 0
        self.names: tuple[str, ...] = ()
        self.units: tuple[str, ...] = ()
        self._files: list = []
        self.tmp = None  # the run stopped before recording started while this is None

    def open(self, names: tuple[str, ...], units: tuple[str, ...]) -> None:
        """Create the folder and one empty file per column (``time`` first)."""
        self.names, self.units = tuple(names), tuple(units)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.tmp = self.folder
        self._files = [open(self._path(j), "wb") for j in range(len(self.names) + 1)]

    def _path(self, j: int) -> Path:
        return self.folder / f"{j}.f8"

    def append(self, time: np.ndarray, values: np.ndarray) -> None:
        """Append rows (``time`` shape ``(n,)``, ``values`` shape ``(n, len(names))``)."""
        if not len(time):
            return
        np.asarray(time, "<f8").tofile(self._files[0])
        values = np.asarray(values, "<f8")
        for j, fh in enumerate(self._files[1:]):
            np.ascontiguousarray(values[:, j]).tofile(fh)
        self.rows += len(time)

    def finish(self) -> None:
        """Close the files (the rows can be read from now on)."""
        for fh in self._files:
            fh.close()
        self._files = []

    def read(self, j: int, lo: int, hi: int) -> np.ndarray:
        """Rows ``lo:hi`` of column ``j`` (``-1``: time)."""
        lo, hi = max(0, lo), min(hi, self.rows)
        if hi <= lo:
            return np.empty(0)
        return np.fromfile(self._path(j + 1), dtype="<f8", count=hi - lo, offset=8 * lo)

    def remove(self) -> None:
        """Delete the folder and its files."""
        for fh in self._files:
            with contextlib.suppress(OSError):
                fh.close()
        self._files = []
        shutil.rmtree(self.folder, ignore_errors=True)

    abort = remove


class _DiskResults(Results):
    """:class:`Results` whose columns stay in a file; subclasses implement :meth:`_read`."""

    def _init(self, names, units, n: int, *, partial: bool, error: str | None,
              metadata: Mapping[str, Any]) -> None:
        self.names = tuple(names)
        self.units = tuple(units) or ("",) * len(self.names)
        self._n = int(n)
        self.partial, self.error = bool(partial), error
        self.metadata = dict(metadata)
        self._col = {name: j for j, name in enumerate(self.names)}

    def _read(self, j: int, lo: int, hi: int) -> np.ndarray:
        raise NotImplementedError

    def __len__(self) -> int:
        return self._n

    @property
    def time(self) -> np.ndarray:  # type: ignore[override]
        """The recorded times, read from the file."""
        return self._read(-1, 0, self._n)

    @property
    def values(self) -> np.ndarray:  # type: ignore[override]
        """Every row, read from the file (the whole run in memory: prefer columns)."""
        if not self.names:
            return np.zeros((self._n, 0))
        return np.column_stack([self._read(j, 0, self._n) for j in range(len(self.names))])

    def __getitem__(self, name: str) -> np.ndarray:
        return self.column(name)

    def column(self, name: str, rows: slice = slice(None)) -> np.ndarray:
        if name == "time":
            j = -1
        elif name in self._col:
            j = self._col[name]
        else:
            raise KeyError(f"no recorded signal {name!r}; recorded: {list(self.names)}")
        lo, hi, step = rows.indices(self._n)
        col = self._read(j, lo, hi) if hi > lo else np.empty(0)
        return col if step == 1 else col[::step]

    def blocks(self, size: int = 8192) -> Iterator[tuple[np.ndarray, np.ndarray]]:
        m = len(self.names)
        for lo in range(0, self._n, size):
            hi = min(lo + size, self._n)
            values = np.empty((hi - lo, m))
            for j in range(m):
                values[:, j] = self._read(j, lo, hi)
            yield self._read(-1, lo, hi), values

    def __repr__(self) -> str:
        return (f"{type(self).__name__}({len(self)} rows, names={self.names!r}, "
                f"partial={self.partial!r})")

    def __eq__(self, other) -> bool:
        return self is other

    __hash__ = object.__hash__


class SpooledResults(_DiskResults):
    """The rows of a :class:`ColumnSpool` as :class:`Results` (columns read on demand)."""

    def __init__(self, spool: ColumnSpool, *, partial: bool = False, error: str | None = None,
                 metadata: Mapping[str, Any] | None = None):
        self.spool = spool
        self._init(spool.names, spool.units, spool.rows, partial=partial, error=error,
                   metadata=metadata or {})

    def _read(self, j: int, lo: int, hi: int) -> np.ndarray:
        return self.spool.read(j, lo, hi)

    def rows_only(self) -> "SpooledResults":
        """The same rows without the run's metadata and report.

        What a figure drawn in another process needs: it pickles to the spool's
        place and the column names, and unpickles without importing the engine.
        """
        return SpooledResults(self.spool, partial=self.partial, error=self.error)


class StoredResults(_DiskResults):
    """A ``results.h5`` as :class:`Results` whose columns are read when asked for.

    ``metadata`` replaces the metadata stored in the file (the run's own, as
    Python objects); without it they are read from the file as
    :func:`~rotorcosim.cosim.results.read_hdf5` reads them.

    Example
    -------
    >>> import numpy as np, tempfile, pathlib
    >>> from rotorcosim.cosim.results import write_hdf5
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "results.h5"
    >>> write_hdf5(Results(time=np.arange(3.0), names=("a",), values=np.ones(3)), p)
    >>> r = StoredResults(p); len(r), r.column("a", slice(1, None)).tolist()
    (3, [1.0, 1.0])
    """

    def __init__(self, path: str | Path, *, metadata: Mapping[str, Any] | None = None):
        import h5py

        self.path = Path(path)
        with h5py.File(self.path, "r") as f:
            names = tuple(json.loads(f.attrs["columns"]))
            units = tuple(str(f["signals"][n].attrs.get("unit", "")) for n in names)
            n = int(f["time"].shape[0])
            partial, error = bool(f.attrs["partial"]), str(f.attrs["error"]) or None
            meta = dict(metadata) if metadata is not None else _file_metadata(f)
        self._init(names, units, n, partial=partial, error=error, metadata=meta)

    def _read(self, j: int, lo: int, hi: int) -> np.ndarray:
        import h5py

        with h5py.File(self.path, "r") as f:
            d = f["time"] if j < 0 else f["signals"][self.names[j]]
            return d[lo:hi]

