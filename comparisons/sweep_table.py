"""A sweep's table on disk: its columns, what names the sweep its rows belong to, and
reading an interrupted sweep's ``sweep.partial.csv`` back to resume it.

Every row carries the sweep's key (``SweepKey``): the base scenario and its digest, the
method label and the digest of the code behind it, the obstacle height and the grid. A
resumed sweep keeps an earlier session's cells only when every kept row's key is its own,
so no cell of another sweep, scenario, grid or code is mixed into its table.

Each row reaches the file in one ``write(2)`` (``append``), so a kill leaves whole lines;
only a crash of the machine or a full disk can leave a last line without its line end.
"""

from __future__ import annotations

import csv
import os
from collections.abc import Sequence
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np
import pandas as pd

from .errors import ResultsFileError, UsageError

CELL_COLUMNS = ("step_length", "duration", "band", "success", "feasible", "status",
                "energy_J", "max_violation", "worst_constraint", "failed_checks", "solve_s",
                "iterations", "warm_from", "message")
"""The columns of one solved cell (``sweep.solve_band`` says what each holds)."""
STAMP_COLUMNS = ("date", "cpu", "versions", "commit")
"""``environment.stamp()`` of the session that solved the row (a resumed sweep's rows
name the session each was solved in)."""


@dataclass(frozen=True)
class SweepKey:
    """What makes two sessions the same sweep: every row carries these as columns, as
    text."""

    scenario: str
    """The base scenario's name."""
    scenario_hash: str
    """``Scenario.digest()`` of the base scenario (an edited file is another sweep)."""
    method: str
    """The method label as given, overrides included."""
    code_digest: str
    """``code_digest.label_digest`` of the label (the problem's, the method's and its
    options' code, the numerical packages' versions) combined with the source of
    ``comparisons/sweep.py``, which builds each cell, and of ``sweep_warm.py``, which
    rebuilds a resumed sweep's warm starts."""
    obstacle_height_m: str
    """The obstacle height every cell has (m): ``--obstacle`` or the scenario's."""
    lengths: str
    """The step lengths as ``START:STOP:COUNT`` (``grid_text``)."""
    durations: str
    """The swing times as ``START:STOP:COUNT``."""

    def columns(self) -> dict[str, str]:
        """The key as the row's columns."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


KEY_COLUMNS = tuple(f.name for f in fields(SweepKey))
COLUMNS = (*CELL_COLUMNS, *KEY_COLUMNS, *STAMP_COLUMNS)
"""Every column of sweep.partial.csv and sweep.csv, in order."""


def grid_text(values: Sequence[float]) -> str:
    """The axis as ``START:STOP:COUNT`` (one value: the value), exact to the last digit:
    the same text, the same ``np.linspace`` values."""
    values = np.asarray(values, float)
    if values.size == 1:
        return repr(float(values[0]))
    return f"{float(values[0])!r}:{float(values[-1])!r}:{values.size}"


HEADER = ",".join(COLUMNS) + "\n"
"""The header line of the table (the columns' names need no quoting)."""


def row_text(row: dict, key: SweepKey, started: dict[str, str]) -> str:
    """One cell's line of the table: its row (``sweep.solve_band``), the sweep's key and
    the stamp of the session that solved it."""
    frame = pd.DataFrame([{**row, **key.columns(), **started}], columns=list(COLUMNS))
    return frame.to_csv(header=False, index=False, lineterminator="\n")


def append(path: Path, text: str, fresh: bool) -> None:
    """Add ``text`` to ``path`` in one ``write(2)``, so that a kill cannot leave half a
    line (pandas writes in pieces); ``fresh`` replaces what the file held."""
    flags = os.O_WRONLY | os.O_CREAT | (os.O_TRUNC if fresh else os.O_APPEND)
    fd = os.open(path, flags, 0o666)
    try:
        data = text.encode("utf-8")
        while data:  # a regular file takes it whole; loop only for a short write
            data = data[os.write(fd, data):]
    finally:
        os.close(fd)


Cell = tuple[float, float]
"""(step length, swing time) of a cell, the grid's values."""


@dataclass(frozen=True)
class Kept:
    """The cells an earlier session of the sweep left in its table."""

    lines: dict[Cell, str]
    """Each kept cell's line, exactly as it is in the file."""
    has_header: bool
    """The file starts with the header line (False: empty, or its header was cut short)."""
    end: int
    """Bytes of the file that are whole lines: an incomplete last line starts here."""
    dropped: str
    """Why a last line was dropped ('' when none was)."""
    converged: frozenset[Cell] = frozenset()
    """The kept cells whose row says success: the ones that may be warm-start sources."""


def _some(names: list[str]) -> str:
    shown = ", ".join(names[:3])
    return shown + (f" and {len(names) - 3} more" if len(names) > 3 else "")


def _fail(path: Path, what: str) -> ResultsFileError:
    return ResultsFileError(f"{path}: {what}; it cannot be resumed (--overwrite starts the "
                            "sweep again, discarding it)")


def _differs(path: Path, line: int, column: str, values: list[str],
             key: SweepKey) -> UsageError:
    theirs, mine = values[COLUMNS.index(column)], getattr(key, column)
    commit = values[COLUMNS.index("commit")]
    if column == "scenario_hash":
        what = (f"scenario {key.scenario} has changed since its cells were solved "
                f"(scenario_hash {theirs}, now {mine})")
    elif column == "code_digest":
        at = f" at commit {commit}" if commit else ""
        what = (f"code_digest is {theirs}, this code's is {mine}: the code or package "
                f"versions its cells depend on have changed since they were solved{at}")
    else:
        what = f"{column} is {theirs}, this sweep asks for {mine}"
    return UsageError(f"{path}: {what} (line {line}); --resume continues only the same sweep "
                      "(--overwrite starts again, discarding its cells)")


def read_kept(path: Path, key: SweepKey, grid: set[Cell]) -> Kept:
    """The cells of ``path`` (a ``sweep.partial.csv``, or a finished ``sweep.csv``) after
    checking that every row is a cell of the sweep ``key`` on ``grid``. A last line
    without its line end may be cut short (a crash or a full disk): it is dropped, and
    ``Kept.dropped`` says so; every complete line is kept or refused, never dropped.

    Raises:
        UsageError: a row of another sweep (the message names the file, the line and the
            column that differs).
        ResultsFileError: the file is not a sweep's table of this gaitbench: not text, other
            columns, a row with a missing or bad value, a cell off the grid or twice.
    """
    data = path.read_bytes()
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise _fail(path, f"not a text (UTF-8) CSV file (byte {exc.start})") from None
    end = text.rfind("\n") + 1
    body, tail = text[:end], text[end:]
    lines = [line + "\n" for line in body.split("\n")[:-1]]
    dropped = ""
    if tail and lines:
        cell = tail.split(",")
        named = f", cell L={cell[0]} T={cell[1]}" if len(cell) > 2 else ""
        dropped = (f"{path}: its last line (line {len(lines) + 1}{named}) has no line end, "
                   "so it may be cut short: dropped, and its cell solved again")
    elif tail:
        if not ",".join(COLUMNS).startswith(tail):
            raise _fail(path, "not a sweep table of this gaitbench (its only line is not "
                        "a sweep's header)")
        dropped = (f"{path}: its only line has no line end (its header cut short): it holds "
                   "no cell")
    if not lines:
        return Kept({}, False, 0, dropped)
    reader = csv.reader(lines, strict=True)  # a quoted field may hold a line end
    records, first = [], 0
    try:
        for values in reader:
            records.append((first + 1, "".join(lines[first:reader.line_num]), values))
            first = reader.line_num
    except csv.Error as exc:
        raise _fail(path, f"line {first + 1} is not a CSV row ({exc})") from None
    header = records[0][2]
    if tuple(header) != COLUMNS:
        missing = [c for c in COLUMNS if c not in header]
        extra = [c for c in header if c not in COLUMNS]
        why = (f"no {_some(missing)} column" if missing else
               f"unexpected column {_some(extra)}" if extra else
               "its columns in another order")
        raise _fail(path, f"not a sweep table of this gaitbench ({why})")
    kept: dict[Cell, str] = {}
    where: dict[Cell, int] = {}
    converged: set[Cell] = set()
    at = {c: k for k, c in enumerate(COLUMNS)}
    for number, line, values in records[1:]:
        if len(values) != len(COLUMNS):
            raise _fail(path, f"line {number} has {len(values)} fields, a sweep row "
                        f"{len(COLUMNS)}")
        for column in ("scenario", "method", "obstacle_height_m", "lengths", "durations",
                       "scenario_hash", "code_digest"):
            if values[at[column]] != getattr(key, column):
                raise _differs(path, number, column, values, key)
        cell = _cell(path, number, values, at)
        if cell not in grid:
            raise _fail(path, f"line {number}: L={cell[0]!r} T={cell[1]!r} is not a cell of "
                        "the grid it names")
        if cell in kept:
            raise _fail(path, f"line {number}: L={cell[0]!r} T={cell[1]!r} is on line "
                        f"{where[cell]} too")
        kept[cell], where[cell] = line, number
        if values[at["success"]] == "True":
            converged.add(cell)
    return Kept(kept, True, len(body.encode("utf-8")), dropped, frozenset(converged))


def _cell(path: Path, number: int, values: list[str], at: dict[str, int]) -> Cell:
    """The row's cell, after checking the values the sweep's maps read."""
    def number_in(column: str, empty: bool = False) -> float:
        text = values[at[column]]
        if empty and text == "":
            return float("nan")
        try:
            return float(text)
        except ValueError:
            raise _fail(path, f"line {number}: {column} {text!r} is not a number") from None

    for column, allowed in (("success", ("True", "False")),
                            ("feasible", ("True", "False", ""))):
        if values[at[column]] not in allowed:
            raise _fail(path, f"line {number}: {column} {values[at[column]]!r} is not one of "
                        f"{', '.join(repr(a) for a in allowed)}")
    number_in("energy_J", empty=True)
    return number_in("step_length"), number_in("duration")
