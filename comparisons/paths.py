"""Output directories of the commands, checked before anything is written into them."""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path

import pandas as pd

from .errors import UsageError


def row_log(directory: str | Path, row) -> Path | None:
    """The MCAP log a results row points to (its ``log`` column, relative to the results
    directory unless absolute), or None when the row has none."""
    log = row["log"]
    if pd.isna(log) or not log:
        return None
    return Path(directory) / str(log)


def output_dir(path: str | Path, what: str, create: bool = True) -> Path:
    """``path`` as a directory, created if missing (unless ``create`` is False: then it is
    only checked).

    Raises:
        UsageError: ``path`` exists and is not a directory, or cannot be created (the message
            names the option ``what`` and the path).
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise UsageError(f"{what} {path}: exists and is not a directory")
    if not create:
        return path
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"{what} {path}: cannot create the directory ({exc.strerror})"
                         ) from None
    return path


def check_outputs(directory: Path, names: tuple[str, ...], overwrite: bool) -> None:
    """Refuse to start a command whose output files ``names`` an earlier run left in
    ``directory`` unless ``overwrite`` (a finished sweep or benchmark is not replaced
    unasked). Nothing is deleted here: ``remove_outputs`` does that once the new results
    are in hand, so a command that fails before then leaves the earlier files whole.

    Raises:
        UsageError: one of them exists and ``overwrite`` is False.
    """
    found = [directory / n for n in names if (directory / n).exists()]
    if found and not overwrite:
        raise UsageError(f"{found[0]} exists (an earlier run's output): choose another --out, "
                         "or pass --overwrite to replace it")


def remove_outputs(directory: Path, names: tuple[str, ...]) -> None:
    """Delete the earlier run's files ``names`` from ``directory`` just before the new
    ones are written, so that none is left beside them to be taken for theirs."""
    for name in names:
        (directory / name).unlink(missing_ok=True)


def note_other_files(target: Path, written, stream, suffixes=(".csv", ".png", ".pdf")) -> None:
    """Say on ``stream`` which files of ``target`` with these suffixes this command did not
    write (left from an earlier run into the same directory): they are kept, not deleted,
    but must not be taken for this run's."""
    mine = {Path(p).resolve() for p in written}
    other = sorted(p.name for p in target.iterdir()
                   if p.is_file() and p.suffix in suffixes and p.resolve() not in mine)
    if other:
        shown = ", ".join(other[:6]) + (f" and {len(other) - 6} more" if len(other) > 6 else "")
        print(f"note: {target} also holds {len(other)} file(s) this command did not write "
              f"(kept): {shown}", file=stream)


LOCK_NAME = ".gaitbench.lock"
"""The file of a directory that a writing command holds locked (``directory_lock``)."""


@contextlib.contextmanager
def directory_lock(directory: Path) -> Iterator[None]:
    """Hold ``directory`` for one writing command: a second command on it is refused at
    once instead of both rewriting its tables (each reads a table once and writes it whole,
    so the later writer dropped the other's finished rows; crash audit, 2026-12-21). The
    lock is the operating system's (``flock``), so a killed command leaves none behind;
    where ``fcntl`` is missing (Windows) nothing is locked.

    Raises:
        UsageError: another process holds the directory (its pid named when known).
    """
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX
        yield
        return
    path = directory / LOCK_NAME
    try:
        handle = open(path, "a+")  # noqa: SIM115 - closed by the with below
    except OSError as exc:
        raise UsageError(f"{directory}: cannot write here ({exc.strerror}: {path}); this "
                         "command writes its results into the directory (--dry-run only "
                         "reads)") from None
    with handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.seek(0)
            pid = handle.read().strip()
            raise UsageError(
                f"{directory}: another gaitbench command is writing here"
                + (f" (pid {pid})" if pid else "")
                + "; wait for it to end, or choose another --out") from None
        handle.seek(0)
        handle.truncate()
        handle.write(f"{os.getpid()}\n")
        handle.flush()
        try:
            yield
        finally:
            handle.seek(0)
            handle.truncate()
            fcntl.flock(handle, fcntl.LOCK_UN)


def check_not_data(path: Path, what: str) -> None:
    """Refuse ``path`` as an output file when it holds what the commands read: a results
    table (``results.csv``/``.parquet``, any CSV whose header starts with run_id, any
    Parquet file), an MCAP log or a directory's lock file. ``gaitbench report DIR
    --output DIR/results.csv`` replaced the table with Markdown, and every later command
    refused the directory (crash audit, 2026-12-21).

    Raises:
        UsageError: naming the option ``what`` and the file.
    """
    if not path.is_file():
        return
    try:
        with open(path, "rb") as stream:
            head = stream.read(16)
    except OSError:
        return
    if (path.name in ("results.csv", "results.parquet", LOCK_NAME)
            or head.startswith((b"run_id,", b"\x89MCAP", b"PAR1"))):
        raise UsageError(f"{what} {path}: is a results table or a run's log, which this "
                         "command reads; choose another file")


def not_its_log(metadata: dict, scenario, made_by) -> str:
    """Why a readable log does not hold a results row's run ('' when it does): another
    scenario's, or made by other code or options (its stats' code digest against the
    row's ``code_digest``). A log copied over another run's was taken for it, and plot and
    features drew the wrong motion (crash audit, 2026-12-21)."""
    logged = (metadata.get("run") or {}).get("scenario")
    if isinstance(scenario, str) and isinstance(logged, str) and logged != scenario:
        return f"its log holds a run of {logged}, not {scenario}"
    digest = (metadata.get("stats") or {}).get("code_digest")
    if isinstance(made_by, str) and made_by and isinstance(digest, str) and digest != made_by:
        return "its log holds another method's or other options' run (code digest differs)"
    return ""
