"""The CSV of ``pairadvisor solve --batch``: a header naming the columns x, y, theta, omega (in
any order, among others) and optionally speed_ratio (ν = V2/V1; 1 where the column is absent),
then one non-dimensional state per row.

Rows are read in chunks of ``CHUNK``, so memory stays bounded however long the file is. A field
that is not a number becomes NaN and its row carries a one-line reason; blank lines are skipped.
"""

from __future__ import annotations

import csv
import io
import math
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from typing import TextIO

from ..errors import AdvisorError

CHUNK = 4096
#: The longest line read (characters, its end included): a row is a few numbers.
MAX_LINE_CHARS = 1 << 20
COLUMNS = ("x", "y", "theta", "omega")
#: Optional columns and the value a row gets when the header does not name them.
OPTIONAL = (("speed_ratio", 1.0),)


@dataclass(frozen=True)
class Chunk:
    """Consecutive rows of the file: ``rows`` of ``[x, y, theta, omega, speed_ratio]``
    (non-dimensional, radians; NaN where unreadable; speed_ratio 1 without its column) and, row
    for row, ``errors`` (the reason, or None)."""

    rows: list[list[float]]
    errors: list[str | None]


def _open(path: str) -> TextIO:
    if path == "-":
        return io.TextIOWrapper(sys.stdin.buffer, encoding="utf-8", newline="")
    try:
        return open(path, encoding="utf-8", newline="")
    except OSError as e:
        raise AdvisorError(f"cannot read {path}: {e.strerror}") from None


def _lines(f: TextIO, path: str) -> Iterator[str]:
    """The lines of ``f``, each read with a bound: a file without line ends (/dev/zero) was
    read into memory until killed."""
    while True:
        line = f.readline(MAX_LINE_CHARS + 1)
        if not line:
            return
        if len(line) > MAX_LINE_CHARS:
            raise AdvisorError(f"{path}: a line longer than {MAX_LINE_CHARS} characters")
        yield line


def _column_index(reader: Iterator[list[str]], path: str) -> list[int | None]:
    """The positions of x, y, theta, omega and the optional columns (None where absent) in the
    header (the first record)."""
    try:
        header = [h.strip().lower() for h in next(reader)]
    except StopIteration:
        raise AdvisorError(f"{path}: empty file, expected a header x,y,theta,omega") from None
    missing = [c for c in COLUMNS if c not in header]
    if missing:
        raise AdvisorError(
            f"{path}: header must name the columns x,y,theta,omega; missing {','.join(missing)}"
        )
    index: list[int | None] = [header.index(c) for c in COLUMNS]
    return index + [header.index(c) if c in header else None for c, _ in OPTIONAL]


def _chunks(
    reader: Iterator[list[str]], index: list[int | None], path: str, size: int
) -> Iterator[Chunk]:
    names = COLUMNS + tuple(c for c, _ in OPTIONAL)
    defaults = (None,) * len(COLUMNS) + tuple(v for _, v in OPTIONAL)
    rows: list[list[float]] = []
    errors: list[str | None] = []
    line = 1
    for record in reader:
        line += 1
        if not record or all(not f.strip() for f in record):
            continue
        vals: list[float] = []
        err = None
        for name, k, default in zip(names, index, defaults, strict=True):
            if k is None:
                vals.append(default)
                continue
            try:
                vals.append(float(record[k]))
            except (ValueError, IndexError):
                text = record[k] if k < len(record) else ""
                err = err or f"{path} line {line}: column {name}: cannot read {text!r} as a number"
                vals.append(math.nan)
        rows.append(vals)
        errors.append(err)
        if len(rows) == size:
            yield Chunk(rows, errors)
            rows, errors = [], []
    if rows:
        yield Chunk(rows, errors)


def read_chunks(path: str, size: int = CHUNK) -> Iterator[Chunk]:
    """The rows of the CSV file ``path`` (``-`` for stdin), ``size`` rows at a time.

    Raises ``AdvisorError`` (one line, on the first ``next``) when the file cannot be read, is
    empty or its header lacks a column, and (when the iteration reaches it) at text that is
    not UTF-8 or a record the CSV reader refuses (a field over 128 KiB): the chunks before it
    stand. The file is closed when the iteration ends.
    """
    f = _open(path)
    reader = csv.reader(_lines(f, path))
    try:
        index = _column_index(reader, path)
        yield from _chunks(reader, index, path, size)
    except UnicodeDecodeError:  # text is decoded ahead in blocks: the line is a lower bound
        after = f" (after line {reader.line_num})" if reader.line_num else ""
        raise AdvisorError(f"{path}: not UTF-8 text{after}") from None
    except csv.Error as e:  # e.g. a field over csv.field_size_limit() (128 KiB)
        raise AdvisorError(f"{path} line {reader.line_num}: {e}") from None
    finally:
        f.close()
