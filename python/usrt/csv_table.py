"""The CSV tables usrt writes and reads back (solution.csv, setpoints.csv, column by
column with NumPy rather than cell by cell; plant.csv and can_log.csv row by row), and
the lines every one of them starts with.

A table is a few ``#`` comment lines (the run that wrote it, :func:`run_comments`, then
``# units:`` and one unit per column, comma-separated like the header), the header row,
then one row per sample. Numbers carry ``digits`` significant digits (10 by default: far below any
solver tolerance, 17 round-trips a float64 exactly); a value that is not finite is an
empty cell. Readers that skip ``#`` lines (usrt's own, ``pandas.read_csv(...,
comment="#")``, ``numpy.loadtxt``) see a plain CSV.
"""

import csv

import numpy as np

from usrt.errors import InputError

DEFAULT_DIGITS = 10
_CHUNK = 1024  # rows formatted at a time: the text of one chunk (and its floats) is all the writer holds


def run_comments(summary, what):
    """The line that ties a file to its run, ``usrt <version> run <id>: <what>``, from
    the run's summary (summary.json); none for a summary without a run id."""
    run = summary.get("run_id")
    return [f"usrt {summary.get('usrt_version', '')} run {run}: {what}"] if run else []


def write_preamble(f, header, units, comments=()):
    """The ``#`` lines (``comments``, then the units row) and the header, into ``f``."""
    if len(header) != len(units):
        raise ValueError("write_preamble: header and units differ in length")
    for line in comments:
        f.write(f"# {line}\n")
    f.write("# units: " + ",".join(units) + "\n")
    f.write(",".join(header) + "\n")


def check_digits(digits):
    if not (isinstance(digits, int) and not isinstance(digits, bool) and 1 <= digits <= 17):
        raise ValueError(f"digits: expected an integer 1..17, got {digits!r}")
    return digits


def write_table(f, header, units, columns, digits=DEFAULT_DIGITS, comments=(), integer=(), progress=None):
    """Write to the open text file ``f``: ``comments`` (lines without the ``#``), the
    units row, the header and the rows. ``columns``: one per header name, each a float
    array or an object array of strings (written as they are); names in ``integer`` are
    written as whole numbers; ``progress(done, total)`` is called after each chunk of rows."""
    check_digits(digits)
    if not (len(header) == len(units) == len(columns)):
        raise ValueError("write_table: header, units and columns differ in length")
    write_preamble(f, header, units, comments)
    n = len(columns[0]) if columns else 0
    numeric = [not (np.asarray(c).dtype == object) for c in columns]
    formats = ["%d" if name in integer else f"%.{digits}g" if is_num else "%s"
               for name, is_num in zip(header, numeric)]
    row_format = ",".join(formats) + "\n"
    for start in range(0, n, _CHUNK):
        stop = min(start + _CHUNK, n)
        parts = []
        for c, is_num in zip(columns, numeric):
            block = np.asarray(c[start:stop])
            if is_num:
                block = block.astype(float)
                # non-finite values become NaN, formatted "nan" and emptied below
                block = np.where(np.isfinite(block), block, np.nan)
            parts.append(block.tolist())
        text = "".join(row_format % row for row in zip(*parts))
        f.write(_empty_nan(text, numeric))
        if progress is not None:
            progress(stop, n)


def _empty_nan(text, numeric):
    """Empty the cells formatted as "nan" (only numeric cells can hold one: a text column
    is checked not to)."""
    if "nan" not in text:
        return text
    if all(numeric):
        return text.replace("nan", "")
    lines = []
    for line in text.splitlines(True):
        cells = line.rstrip("\n").split(",")
        lines.append(",".join("" if num and cell == "nan" else cell for cell, num in zip(cells, numeric)) + "\n")
    return "".join(lines)


def read_table(path):
    """``(comments, units, header, cells)`` of a table :func:`write_table` wrote:
    ``cells`` maps each column name to an object array of its strings."""
    comments, units = [], None
    with open(path, newline="", encoding="utf-8-sig") as f:
        for line in f:
            if line.startswith("#"):
                text = line[1:].strip()
                if text.startswith("units:"):
                    units = [u.strip() for u in text[len("units:"):].split(",")]
                else:
                    comments.append(text)
                continue
            header = next(csv.reader([line]))
            break
        else:
            raise ValueError(f"{path}: no header row")
        rows = [r for r in csv.reader(line for line in f if not line.startswith("#")) if r]
    for i, r in enumerate(rows):
        if len(r) != len(header):
            raise ValueError(f"{path}: row {i + 1} has {len(r)} cells for {len(header)} columns")
    table = np.array(rows, dtype=object).reshape(len(rows), len(header))
    return comments, units, header, {name: table[:, i] for i, name in enumerate(header)}


def numbers(cells):
    """Floats of a column's strings, NaN for the empty cells."""
    cells = np.asarray(cells, dtype=object)
    out = np.full(len(cells), np.nan)
    filled = cells != ""
    if filled.any():
        out[filled] = np.asarray(cells[filled], dtype=str).astype(float)
    return out


def read_checked(path, required=()):
    """:func:`read_table`, with what is wrong as :class:`usrt.InputError` naming the file:
    not UTF-8, ragged rows, a column of ``required`` missing."""
    try:
        table = read_table(path)
    except UnicodeDecodeError:
        raise InputError(f"{path}: not UTF-8 text") from None
    except ValueError as e:
        raise InputError(str(e)) from None
    check_columns(path, table[3], required)
    return table


def check_columns(path, cells, names):
    """Name the first of ``names`` that the table ``cells`` (of the file ``path``) lacks."""
    for name in names:
        if name not in cells:
            raise InputError(f"{path}: no column {name}")


def column_numbers(path, name, cells):
    """:func:`numbers` of one column of the file ``path``, naming the file, the column,
    the row and the cell that is not a number."""
    try:
        return numbers(cells)
    except ValueError:
        for row, cell in enumerate(cells, start=1):
            try:
                float(cell or "nan")
            except ValueError:
                raise InputError(f"{path}: column {name}, row {row}: {cell!r} is not a number") from None
        raise
