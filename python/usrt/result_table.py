"""A CSV table of runs written as they complete: every write replaces the file whole
(:func:`usrt.atomic_files.atomic_open`), so it always holds whole rows -- an interrupted
sweep keeps what finished -- and a later sweep reads it back and skips those runs.

Rows are keyed by ``key``, a digest of each run's inputs: a run whose inputs changed is
not taken for one that finished. Numbers are written with ``repr`` (they read back to the
same float)."""

import csv
import hashlib
import json
import math
import os
import time

from usrt.atomic_files import atomic_open
from usrt.errors import InputError

KEY = "key"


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
    ``index``, a whole number, whichever finished first); ``flush_every`` s between rewrites."""

    def __init__(self, path, columns, index, flush_every=1.0):
        for need in (KEY, index):
            if need not in columns:
                raise ValueError(f"columns must hold {need!r}")
        self.path, self.columns, self.index, self.flush_every = os.fspath(path), list(columns), index, flush_every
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
        with open(self.path, newline="") as f:
            reader = csv.reader(f)
            header = next(reader, None)
            if header is None:
                return set()
            if header != self.columns:
                raise InputError(f"{self.path}: its columns are not this sweep's ({', '.join(header[:4])}, ...); "
                                 "give another output folder, or remove the file to start again")
            for line, values in enumerate(reader, 2):
                if len(values) != len(header):
                    raise InputError(f"{self.path}:{line}: {len(values)} fields, expected {len(header)}")
                row = dict(zip(header, values))
                self.rows[row[KEY]] = row
        foreign = set(self.rows) - set(keys)
        if foreign:
            raise InputError(f"{self.path}: holds {len(foreign)} run(s) of other settings or designs; give another "
                             "output folder, or remove the file to start again")
        return set(self.rows)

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
        with atomic_open(self.path) as f:
            w = csv.writer(f, lineterminator="\n")
            w.writerow(self.columns)
            w.writerows([row[c] for c in self.columns] for row in self.sorted_rows())
        self._written, self._dirty = time.monotonic(), False

    def sorted_rows(self):
        return sorted(self.rows.values(), key=lambda row: int(row[self.index]))
