"""A table of runs written as they complete, CSV or Parquet by the file's extension: every
write replaces the file whole (:func:`usrt.atomic_files.atomic_open`), so it always holds
whole rows -- an interrupted sweep keeps what finished -- and a later sweep reads it back
and skips those runs.

Rows are keyed by ``key``, a digest of each run's inputs: a run whose inputs changed is
not taken for one that finished. A row is held as its CSV text (numbers written with
``repr``: they read back to the same float); Parquet (pyarrow, the ``sweep`` extra) stores
the same values typed by column -- whole numbers, numbers, true/false, text -- an empty
field as null."""

import csv
import hashlib
import json
import math
import os
import time

from usrt.atomic_files import atomic_open
from usrt.errors import InputError

KEY = "key"
FORMATS = {".csv": "csv", ".parquet": "parquet"}
COLUMN_TYPES = ("int", "float", "bool", "str")


def table_format(path, option="--out"):
    """"csv" or "parquet", by ``path``'s extension.

    :raises InputError: another extension, or Parquet without pyarrow."""
    ext = os.path.splitext(os.fspath(path))[1].lower()
    if ext not in FORMATS:
        raise InputError(f"{option} {path}: a table is .csv or .parquet, not {ext or 'without an extension'!r}")
    if FORMATS[ext] == "parquet":
        _pyarrow(option, path)
    return FORMATS[ext]


def table_file(out, default_name):
    """The table ``out`` names: itself when it ends in .csv or .parquet, else ``default_name``
    in the folder ``out``."""
    out = os.fspath(out)
    return out if os.path.splitext(out)[1].lower() in FORMATS else os.path.join(out, default_name)


def _pyarrow(option="--out", path=""):
    try:
        import pyarrow
        import pyarrow.parquet
    except ImportError:
        raise InputError(f"{option} {path}: writing Parquet needs pyarrow: pip install 'usrt[sweep]' (or pyarrow), "
                         "or name a .csv table") from None
    return pyarrow, pyarrow.parquet


def column_type(values):
    """The Parquet type of a column holding ``values`` (as given, before their CSV text)."""
    if values and all(isinstance(v, bool) for v in values):
        return "bool"
    if values and all(isinstance(v, int) and not isinstance(v, bool) for v in values):
        return "int"
    if values and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        return "float"
    return "str"   # text, and anything else (a per-link array: its numbers separated by spaces, as in the CSV)


def _value(text, kind):
    """A CSV field's value as ``kind`` (None for an empty number)."""
    if kind == "str":
        return text
    if text == "":
        return None
    if kind == "bool":
        return text == "true"
    return int(text) if kind == "int" else float(text)


def digest(inputs):
    """A short, stable digest of a run's inputs (JSON-able values)."""
    text = json.dumps(inputs, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def cell(value):
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "nan" if math.isnan(value) else repr(value)
    if isinstance(value, (list, tuple)):
        return " ".join(cell(v) for v in value)
    return str(value)


class ResultTable:
    """``columns`` in order (``key`` and ``index`` among them: rows are kept in the order of
    ``index``, a whole number, whichever finished first); ``flush_every`` s between rewrites;
    ``types``: per column one of COLUMN_TYPES, how Parquet stores it (default text).

    :raises InputError: a ``path`` that is neither .csv nor .parquet, or Parquet without pyarrow."""

    def __init__(self, path, columns, index, flush_every=1.0, types=None):
        for need in (KEY, index):
            if need not in columns:
                raise ValueError(f"columns must hold {need!r}")
        types = dict(types or {})
        bad = [c for c, t in types.items() if c not in columns or t not in COLUMN_TYPES]
        if bad:
            raise ValueError(f"types: {bad[0]!r} is not a column or its type is not one of {COLUMN_TYPES}")
        self.path, self.columns, self.index, self.flush_every = os.fspath(path), list(columns), index, flush_every
        self.format = table_format(self.path, "table")
        self.types = {c: types.get(c, "str") for c in self.columns}
        self.rows = {}
        self._written = 0.0
        self._dirty = False

    def resume(self, keys):
        """Read the rows an earlier sweep wrote to ``path`` (none if there is no file);
        returns their keys. ``keys``: every run of this sweep.

        :raises InputError: the file's columns are not this sweep's, or it holds runs that
            are not (another sweep's: this one would lose them)."""
        if not os.path.exists(self.path):
            return set()
        header, records = self._read_parquet() if self.format == "parquet" else self._read_csv()
        if header is None:
            return set()
        if header != self.columns:
            raise InputError(f"{self.path}: its columns are not this sweep's ({', '.join(header[:4])}, ...); "
                             "give another output folder, or remove the file to start again")
        for row in records:
            self.rows[row[KEY]] = row
        foreign = set(self.rows) - set(keys)
        if foreign:
            raise InputError(f"{self.path}: holds {len(foreign)} run(s) of other settings or designs; give another "
                             "output folder, or remove the file to start again")
        return set(self.rows)

    def _read_csv(self):
        with open(self.path, newline="") as f:
            reader = csv.reader(f)
            header = next(reader, None)
            records = []
            for line, values in enumerate(reader, 2):
                if header is not None and len(values) != len(header):
                    raise InputError(f"{self.path}:{line}: {len(values)} fields, expected {len(header)}")
                records.append(dict(zip(header, values)))
        return header, records

    def _read_parquet(self):
        pa, pq = _pyarrow("table", self.path)
        try:
            t = pq.read_table(self.path)
        except (pa.ArrowException, OSError, ValueError) as e:
            raise InputError(f"{self.path}: not a Parquet table ({e})") from None
        return list(t.column_names), [{c: cell(v) for c, v in r.items()} for r in t.to_pylist()]

    def typed(self, row):
        """A row's values by the columns' types (an empty number None), as Parquet holds them."""
        return {c: _value(row[c], self.types[c]) for c in self.columns}

    def add(self, row):
        missing = [c for c in self.columns if c not in row]
        if missing:
            raise ValueError(f"row lacks {', '.join(missing)}")
        self.rows[row[KEY]] = {c: cell(row[c]) for c in self.columns}
        self._dirty = True
        if time.monotonic() - self._written >= self.flush_every:
            self.flush()

    def flush(self):
        if not self._dirty and os.path.exists(self.path):
            return
        if self.format == "parquet":
            self._write_parquet()
        else:
            with atomic_open(self.path) as f:
                w = csv.writer(f, lineterminator="\n")
                w.writerow(self.columns)
                w.writerows([row[c] for c in self.columns] for row in self.sorted_rows())
        self._written, self._dirty = time.monotonic(), False

    def _write_parquet(self):
        pa, pq = _pyarrow("table", self.path)
        kinds = {"int": pa.int64(), "float": pa.float64(), "bool": pa.bool_(), "str": pa.string()}
        rows = [self.typed(r) for r in self.sorted_rows()]
        table = pa.table({c: pa.array([r[c] for r in rows], type=kinds[self.types[c]]) for c in self.columns})
        with atomic_open(self.path, "wb", newline=None) as f:
            pq.write_table(table, f)

    def sorted_rows(self):
        return sorted(self.rows.values(), key=lambda row: int(row[self.index]))
