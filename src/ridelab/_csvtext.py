"""The part of ridelab's small CSV readers that does not depend on the format: the file's
text with clear errors, and its data lines after a header (measured road profiles,
``ridelab.road.measured``; test logs, ``ridelab.measured.log``)."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Callable, Sequence

from .errors import DataError


def read_text(path, what: str) -> tuple[str, str]:
    """(name, text) of a UTF-8 file (a byte-order mark is dropped); every failure to read it
    is a DataError naming the file and ``what`` was expected there."""
    name = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise DataError(f"{name}: no such file; expected {what}") from None
    except UnicodeDecodeError as exc:
        raise DataError(f"{name}: expected UTF-8 text; got undecodable bytes at position "
                        f"{exc.start}") from None
    except OSError as exc:
        raise DataError(f"{name}: cannot read the file: {exc.strerror or exc}") from None
    return name, text


def data_lines(text: str, name: str, parse_header: Callable[[list[str], str], Sequence],
               comments: list[str] | None = None):
    """Split ``text`` into its header and data rows.

    Blank lines are skipped; lines starting with '#' are comments (their text is appended to
    ``comments`` if given); the first other line is the header, parsed by
    ``parse_header(cells, where)`` into one entry per column whose first item is the column's
    name. Returns (header or None, [(line number, where, cells), ...]); a row whose cell count
    differs from the header's is a DataError naming the line.
    """
    header = None
    rows = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if not stripped:
            continue
        if stripped.startswith("#"):
            if comments is not None:
                comments.append(stripped[1:].strip())
            continue
        cells = next(csv.reader([line]))
        where = f"{name}, line {lineno}"
        if header is None:
            header = parse_header(cells, where)
            continue
        if len(cells) != len(header):
            raise DataError(f"{where}: expected {len(header)} cells (one per header column "
                            f"{', '.join(h[0] for h in header)}); got {len(cells)}: "
                            f"{stripped!r}")
        rows.append((lineno, where, cells))
    return header, rows
