"""Sweep storage: the journal ``sweep.jsonl`` and the table ``sweep.csv``.

Every finished point is one JSON line of the journal (the last line of a point
key wins; fsync'ed at least every 0.2 s); ``sweep.csv`` is the table rebuilt from the journal,
written atomically. The public names are re-exported by
:mod:`rotorcosim.cosim.sweep`.

Example
-------
>>> import tempfile, pathlib
>>> from rotorcosim.cosim.sweep.store import read_sweep_csv, write_sweep_csv
>>> p = pathlib.Path(tempfile.mkdtemp()) / "sweep.csv"
>>> write_sweep_csv(p, ["index", "a"], [{"index": 0, "a": 0.5}])
>>> read_sweep_csv(p)
(['index', 'a'], [{'index': 0, 'a': 0.5}])
"""

from __future__ import annotations

import csv
import json
import logging
import os
import re
import sys
import time
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

from ..results import atomic_write

__all__ = ["GENERIC_COLUMNS", "read_journal", "write_sweep_csv", "read_sweep_csv"]

log = logging.getLogger("rotorcosim.cosim.sweep")

#: columns every row has, in this order, after ``index``, ``point`` and the parameters
GENERIC_COLUMNS: tuple[str, ...] = ("status", "error", "reached_time", "wall_time_s")

#: columns read back as text whatever they look like (a point key is 16 hex digits,
#: which may be all decimal digits or read as a float, e.g. ``55101141439400e0``)
TEXT_COLUMNS: tuple[str, ...] = ("point", "status", "error")


def read_journal(path: str | os.PathLike) -> dict[str, dict[str, Any]]:
    """Records of ``sweep.jsonl`` by point key (the last record of a key wins).

    A line that is not complete JSON (the sweep was killed while writing it)
    is ignored.
    """
    path = Path(path)
    out: dict[str, dict[str, Any]] = {}
    if not path.exists():
        return out
    with open(path, encoding="utf-8") as fh:
        for line in fh:
            line = line.strip()
            if not line:
                continue
            try:
                rec = json.loads(line)
            except json.JSONDecodeError:
                log.warning("%s: ignoring an incomplete journal line", path)
                continue
            if isinstance(rec, dict) and isinstance(rec.get("key"), str):
                out[rec["key"]] = rec
    return out


class _Journal:
    """Append-only ``sweep.jsonl``: one line per finished point.

    Each line is written to the file at once (a killed client loses nothing that
    was appended); ``fsync`` (what survives a power cut) runs at most every
    ``sync_interval`` seconds and in :meth:`sync`, so that thousands of cheap
    points do not wait for the disk one by one. A point lost by a power cut is run
    again on resume.
    """

    def __init__(self, path: Path, sync_interval: float = 0.2):
        self.path = path
        self.sync_interval = sync_interval
        self._last_sync = 0.0
        self._dirty = False
        if path.exists() and path.stat().st_size:
            with open(path, "rb") as fh:
                fh.seek(-1, os.SEEK_END)
                torn = fh.read(1) != b"\n"
            if torn:  # a line cut by a kill: end it so the next record stands alone
                with open(path, "ab") as fh:
                    fh.write(b"\n")

    def append(self, record: Mapping[str, Any]) -> dict[str, Any]:
        """Append one record (NaN/Infinity as Python's json writes them); return it as read back."""
        line = json.dumps(dict(record), default=str)
        with open(self.path, "a", encoding="utf-8") as fh:
            fh.write(line + "\n")
            fh.flush()
            now = time.monotonic()
            if now - self._last_sync >= self.sync_interval:
                os.fsync(fh.fileno())
                self._last_sync, self._dirty = now, False
            else:
                self._dirty = True
        return json.loads(line)

    def sync(self) -> None:
        """``fsync`` what was appended since the last one."""
        if self._dirty:
            with open(self.path, "a", encoding="utf-8") as fh:
                os.fsync(fh.fileno())
            self._dirty = False


def _row(index: int, key: str, point: Mapping[str, float], rec: Mapping[str, Any]) -> dict:
    row: dict[str, Any] = {"index": index, "point": key}
    row.update(point)
    for c in GENERIC_COLUMNS:
        row[c] = rec.get(c)
    # column names interned: a big sweep holds one copy of each, not one per row
    row.update((sys.intern(k), v) for k, v in (rec.get("metrics") or {}).items())
    return row


def _columns(names: Sequence[str], rows: Sequence[Mapping[str, Any]]) -> list[str]:
    cols = ["index", "point", *names, *GENERIC_COLUMNS]
    seen = set(cols)
    for r in rows:
        for k in r:
            if k not in seen:
                seen.add(k)
                cols.append(k)
    return cols


def _cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "True" if v else "False"
    if isinstance(v, float):
        return repr(v)
    return str(v)


def write_sweep_csv(path: str | os.PathLike, columns: Sequence[str],
                    rows: Iterable[Mapping[str, Any]]) -> None:
    """Write the sweep table atomically (temporary file + rename).

    Floats in full precision (``repr``), booleans ``True``/``False``, missing
    values empty. If anything fails, the previous file stays as it was.

    Example
    -------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "sweep.csv"
    >>> write_sweep_csv(p, ["a", "ok"], [{"a": 0.1, "ok": True}, {"a": 0.2}])
    >>> p.read_text().splitlines()
    ['a,ok', '0.1,True', '0.2,']
    """
    with atomic_write(path) as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(list(columns))
        for r in rows:
            w.writerow([_cell(r.get(c)) for c in columns])


def _parse_cell(s: str) -> Any:
    if s == "":
        return None
    if s in ("True", "False"):
        return s == "True"
    try:
        return int(s) if re.fullmatch(r"[-+]?\d+", s) else float(s)
    except ValueError:
        return s


def read_sweep_csv(path: str | os.PathLike) -> tuple[list[str], list[dict[str, Any]]]:
    """Read ``sweep.csv`` back: ``(columns, rows)`` with numbers, booleans and ``None``
    (:data:`TEXT_COLUMNS` stay text)."""
    with open(path, newline="", encoding="utf-8") as fh:
        r = list(csv.reader(fh))
    if not r:
        raise ValueError(f"{path}: empty file, expected a header row")
    cols = r[0]
    rows = []
    for i, line in enumerate(r[1:], start=2):
        if len(line) != len(cols):
            raise ValueError(f"{path}: line {i}: expected {len(cols)} cells, found {len(line)}")
        rows.append({c: (v if c in TEXT_COLUMNS and v != "" else _parse_cell(v))
                     for c, v in zip(cols, line)})
    return cols, rows
