"""Streaming CSV → JSON lines for ``pairadvisor solve --batch``.

Rows are read, solved and written in chunks of ``CHUNK`` rows, so memory stays bounded however
long the file is. Each output line has the schema of ``pairadvisor solve --json``; a row that
cannot be solved (unparseable, NaN, diverging, …) gets ``"error"`` with the reason and null
fields, the run goes on, and the exit status is non-zero at the end.
"""

from __future__ import annotations

import csv
import io
import json
import math
import sys
from collections.abc import Iterator
from typing import TextIO

import numpy as np

from advisor import AdvisorError, solve_batch

CHUNK = 4096
COLUMNS = ("x", "y", "theta", "omega")


def _open(path: str) -> TextIO:
    if path == "-":
        return io.TextIOWrapper(sys.stdin.buffer, encoding="utf-8", newline="")
    try:
        return open(path, encoding="utf-8", newline="")
    except OSError as e:
        raise AdvisorError(f"cannot read {path}: {e.strerror}") from None


def _chunks(reader: Iterator[list[str]], index: list[int], path: str):
    rows: list[list[float]] = []
    errors: list[str | None] = []
    line = 1
    for record in reader:
        line += 1
        if not record or all(not f.strip() for f in record):
            continue
        vals: list[float] = []
        err = None
        for name, k in zip(COLUMNS, index, strict=True):
            try:
                vals.append(float(record[k]))
            except (ValueError, IndexError):
                text = record[k] if k < len(record) else ""
                err = err or f"{path} line {line}: column {name}: cannot read {text!r} as a number"
                vals.append(math.nan)
        rows.append(vals)
        errors.append(err)
        if len(rows) == CHUNK:
            yield rows, errors
            rows, errors = [], []
    if rows:
        yield rows, errors


def solve_csv(path: str, out: TextIO, *, tie_tol: float) -> int:
    """Solve every row of ``path`` (``-`` for stdin); return the exit status."""
    f = _open(path)
    try:
        reader = csv.reader(f)
        try:
            header = [h.strip().lower() for h in next(reader)]
        except StopIteration:
            raise AdvisorError(f"{path}: empty file, expected a header x,y,theta,omega") from None
        missing = [c for c in COLUMNS if c not in header]
        if missing:
            raise AdvisorError(
                f"{path}: header must name the columns x,y,theta,omega; missing {','.join(missing)}"
            )
        index = [header.index(c) for c in COLUMNS]
        n_rows = n_bad = 0
        for rows, parse_errors in _chunks(reader, index, path):
            a = np.array(rows, dtype=np.float64)
            sol = solve_batch(a[:, 0], a[:, 1], a[:, 2], a[:, 3], tie_tol=tie_tol)
            lines = []
            for i, perr in enumerate(parse_errors):
                row = sol.row(i)
                if perr is not None:
                    row = {k: None for k in row} | {"error": perr}
                if "error" in row:
                    n_bad += 1
                lines.append(json.dumps(row, allow_nan=False))
            out.write("\n".join(lines) + "\n")
            n_rows += len(rows)
    finally:
        if f is not sys.stdin:
            f.close()
    if n_bad:
        sys.stderr.write(
            f"pairadvisor: error: {n_bad} of {n_rows} rows could not be solved "
            '(their lines carry an "error" field)\n'
        )
        return 2
    return 0
