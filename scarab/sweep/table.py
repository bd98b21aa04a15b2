"""A sweep's results: a CSV table with one row per run, appended as runs finish, so nothing finished is lost.

Each row is written with one ``write`` of the whole line, then flushed and synced to the
disk: a sweep killed at any moment (``kill -9``, a power cut) loses at most the row it
was writing, and that row is a last line without its newline.  ``Journal.open(...,
resume=True)`` drops such a torn line and gives the rows that are whole, so the sweep
runs only the others.  Cells never hold a newline, so one line is one row.

Cells: numbers as Python writes them (a float's ``repr`` reads back to the same float),
``true``/``false``, nothing for None, lists and records as JSON, text as it is.  A
Parquet copy (``write_parquet``) is made from the CSV when pyarrow is installed.
"""
from __future__ import annotations

import csv
import io
import json
import math
import os
from dataclasses import dataclass
from typing import Any, Iterable

from ..errors import ScarabError

#: the columns every table has, around the params (before ``world``) and the figures (after ``detail``)
KEY, WORLD, SEED, STATUS, DETAIL, DIGEST = "key", "world", "seed", "status", "detail", "digest"
FIXED = (KEY, WORLD, SEED, STATUS, DETAIL, DIGEST)


class TableError(ScarabError):
    """A results file that cannot be read or resumed: where, and what to do."""

    def __init__(self, message: str, hint: str | None = None) -> None:
        super().__init__(message)
        self.hint = hint

    def render(self) -> str:
        return f"error: {self}" + (f"\n  hint: {self.hint}" if self.hint else "")


def cell(value: Any) -> str:
    """A value as the text of a cell (one line)."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, str):
        return one_line(value)
    return json.dumps(value, separators=(",", ":"), sort_keys=True)


def one_line(text: str) -> str:
    """Text on one line: its non-blank lines joined with `` / `` (an error's source quote included)."""
    return " / ".join(line.strip() for line in text.splitlines() if line.strip())


def value(text: str) -> Any:
    """A cell's value back: None, a bool, an int, a float, JSON, else the text."""
    if text == "":
        return None
    if text in ("true", "false"):
        return text == "true"
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        pass
    if text[:1] in "[{":
        try:
            return json.loads(text)
        except ValueError:
            pass
    return text


def number(v: Any) -> float | None:
    """A cell's value as a number for statistics (a bool counts 0 or 1), or None."""
    if isinstance(v, bool):
        return float(v)
    if isinstance(v, (int, float)) and math.isfinite(v):
        return float(v)
    return None


def _line(cells: Iterable[str]) -> bytes:
    """One row as one line of CSV (a newline in a cell would make it two: it is joined)."""
    out = io.StringIO()
    csv.writer(out, lineterminator="\n").writerow([one_line(c) if "\n" in c or "\r" in c else c for c in cells])
    return out.getvalue().encode("utf-8")


def _parse(line: bytes) -> list[str] | None:
    """One line's cells, or None when it is not one CSV row."""
    try:
        rows = list(csv.reader([line.decode("utf-8")], strict=True))
    except (UnicodeDecodeError, csv.Error):
        return None
    return rows[0] if len(rows) == 1 else None


@dataclass
class Opened:
    """What ``Journal.open`` found in a file it resumes: the rows by key, and what it dropped."""

    rows: dict[str, list[str]]
    torn: bool = False


class Journal:
    """The results file, open for appending rows (``append``), each one on the disk when it returns."""

    def __init__(self, path: str, columns: list[str], fh) -> None:
        self.path, self.columns, self._fh = path, columns, fh

    @classmethod
    def open(cls, path: str, columns: list[str], resume: bool) -> tuple["Journal", Opened]:
        """Open ``path`` for a sweep with these columns: a new file, or (``resume``) the rows already there.

        Raises:
            TableError: the file exists and ``resume`` is not asked; it has other columns (another
                sweep's); a line other than the last is not a row; a key is there twice.
        """
        exists = os.path.exists(path)
        if exists and not resume:
            raise TableError(f"{path} exists", "--resume goes on with the runs it lacks; "
                             "-o names another file; delete it to start again")
        opened = Opened({})
        end = 0
        if exists:
            opened, end = _read_journal(path, columns)
        try:
            directory = os.path.dirname(os.path.abspath(path))
            os.makedirs(directory, exist_ok=True)
            fh = open(path, "r+b" if exists else "xb")
        except OSError as exc:
            raise TableError(f"cannot write {path}: {exc.strerror or exc}") from None
        fh.truncate(end)  # a torn last line goes; the header is written again if it was torn
        fh.seek(end)
        journal = cls(path, columns, fh)
        if end == 0:
            journal._write(_line(columns))
        return journal, opened

    def append(self, cells: list[str]) -> None:
        """Write one row and make it durable: flushed and synced before this returns."""
        self._write(_line(cells))

    def _write(self, data: bytes) -> None:
        try:
            self._fh.write(data)
            self._fh.flush()
            os.fsync(self._fh.fileno())
        except OSError as exc:  # a full disk: the rows before are whole, --resume goes on once there is room
            raise TableError(f"cannot write {self.path}: {exc.strerror or exc}",
                             "make room, then --resume goes on from the last whole row") from None

    def close(self) -> None:
        self._fh.close()


def read_rows(path: str, columns: list[str]) -> Opened:
    """The whole rows of a results file with these columns, by key (a torn last line left out).

    Raises:
        TableError: as ``Journal.open`` does.
    """
    return _read_journal(path, columns)[0]


def _read_journal(path: str, columns: list[str]) -> tuple[Opened, int]:
    """The whole rows of a results file and the byte where the next row goes (a torn line is dropped)."""
    try:
        with open(path, "rb") as fh:
            data = fh.read()
    except OSError as exc:
        raise TableError(f"cannot read {path}: {exc.strerror or exc}") from None
    lines = data.split(b"\n")
    tail = lines.pop()  # after the last newline: a torn line, or nothing
    opened = Opened({}, torn=bool(tail))
    if not lines:  # not even the header is whole
        return opened, 0
    header = _parse(lines[0])
    if header != columns:
        raise TableError(f"{path}:1: these results have other columns than this sweep's "
                         f"({', '.join(header or ['?'])} instead of {', '.join(columns)})",
                         "it holds another sweep's runs: -o names another file")
    end = len(lines[0]) + 1
    for n, line in enumerate(lines[1:], start=2):
        cells = _parse(line)
        if cells is None or len(cells) != len(columns):
            raise TableError(f"{path}:{n}: damaged line (not a row of {len(columns)} cells)",
                             "only the last line of a results file can be cut short; "
                             "mend or delete this one, then --resume")
        if cells[0] in opened.rows:
            raise TableError(f"{path}:{n}: the run '{cells[0]}' is there twice", "delete one of its rows")
        opened.rows[cells[0]] = cells
        end += len(line) + 1
    return opened, end


@dataclass
class Table:
    """A results table read back: its columns, and its rows as values (``value`` of each cell)."""

    path: str
    columns: list[str]
    rows: list[dict[str, Any]]

    @property
    def params(self) -> list[str]:
        """The param columns: those between ``key`` and ``world``."""
        return self.columns[1:self.columns.index(WORLD)]

    @property
    def figures(self) -> list[str]:
        """The figure columns: those between ``detail`` and ``digest``."""
        return self.columns[self.columns.index(DETAIL) + 1:self.columns.index(DIGEST)]


def _is_results(columns: list[str]) -> bool:
    return (columns[:1] == [KEY] and columns[-1:] == [DIGEST]
            and all(c in columns for c in FIXED)
            and columns.index(WORLD) < columns.index(SEED) < columns.index(STATUS) < columns.index(DETAIL))


def read_table(path: str) -> Table:
    """A sweep's results (CSV, or the Parquet copy), values restored; a torn last CSV line is left out.

    Raises:
        TableError: the file cannot be read, or is not a sweep's results.
    """
    if path.endswith(".parquet"):
        return _read_parquet(path)
    try:
        with open(path, "rb") as fh:
            data = fh.read()
    except OSError as exc:
        raise TableError(f"cannot read {path}: {exc.strerror or exc}") from None
    lines = data.split(b"\n")[:-1]  # what follows the last newline is a row being written
    header = _parse(lines[0]) if lines else None
    if not header or not _is_results(header):
        raise TableError(f"{path}: not a sweep's results (its first line should be the columns "
                         f"key, the params, world, seed, status, detail, the figures, digest)")
    rows = []
    for n, line in enumerate(lines[1:], start=2):
        cells = _parse(line)
        if cells is None or len(cells) != len(header):
            raise TableError(f"{path}:{n}: damaged line (not a row of {len(header)} cells)")
        rows.append({c: (x if c in (KEY, STATUS, DETAIL, DIGEST, WORLD) else value(x)) for c, x in zip(header, cells)})
    return Table(path, header, rows)


def parquet_path(csv_path: str) -> str:
    """Where the Parquet copy of a CSV table goes: beside it, ``.parquet`` for ``.csv``."""
    stem = csv_path[:-4] if csv_path.endswith(".csv") else csv_path
    return stem + ".parquet"


def write_parquet(csv_path: str) -> str | None:
    """Write the Parquet copy of a results table (atomically); its path, or None without pyarrow."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return None
    table = read_table(csv_path)
    arrays = {}
    for c in table.columns:
        column = [r[c] for r in table.rows]
        try:
            arrays[c] = pa.array(column)
        except (pa.ArrowInvalid, pa.ArrowTypeError):  # mixed kinds (a number here, text there): the cells
            arrays[c] = pa.array([None if v is None else cell(v) for v in column], pa.string())
    out = parquet_path(csv_path)
    tmp = out + ".part"
    pq.write_table(pa.table(arrays) if arrays else pa.table({}), tmp)
    os.replace(tmp, out)
    return out


def _read_parquet(path: str) -> Table:
    try:
        import pyarrow.parquet as pq
    except ImportError:
        raise TableError(f"{path}: reading Parquet needs pyarrow", "pip install 'scarab[parquet]', "
                         "or give the CSV table beside it") from None
    try:
        data = pq.read_table(path)
    except (OSError, ValueError) as exc:
        raise TableError(f"cannot read {path}: {exc}") from None
    columns = list(data.column_names)
    if not _is_results(columns):
        raise TableError(f"{path}: not a sweep's results (its columns should be key, the params, "
                         "world, seed, status, detail, the figures, digest)")
    return Table(path, columns, data.to_pylist())


__all__ = ["DETAIL", "DIGEST", "FIXED", "Journal", "KEY", "Opened", "SEED", "STATUS", "Table", "TableError",
           "WORLD", "cell", "number", "one_line", "parquet_path", "read_rows", "read_table", "value", "write_parquet"]
